// SPDX-License-Identifier: GPL-3.0-or-later
//
// Writing reconstructed positions back through the user's point map.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_WRITE_POINTS_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_WRITE_POINTS_H

#include <CGAL/Point_set_EMD_3/exceptions.h>

#include <Eigen/Core>

#include <cmath>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// Writes `positions` (input order) through `point_map`. Checks every value first,
/// so that either all points are written or none.
template <typename PointRange, typename PointMap>
void write_positions(PointRange& points, PointMap point_map,
                     const std::vector<Eigen::Vector3d>& positions)
{
  for (const Eigen::Vector3d& p : positions)
    if (!p.allFinite())
      throw Numerical_failure("a reconstructed position is not finite");
  typedef typename boost::property_traits<PointMap>::value_type Point;
  std::size_t i = 0;
  for (auto& item : points) {
    const Eigen::Vector3d& p = positions[i++];
    put(point_map, item, Point(p.x(), p.y(), p.z()));
  }
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_WRITE_POINTS_H
