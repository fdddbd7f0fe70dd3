// SPDX-License-Identifier: GPL-3.0-or-later
//
// The normals of Eq. 2: read from the user's `normal_map`, or estimated with
// CGAL's jet fitting and oriented with CGAL's minimum spanning tree.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_NORMALS_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_NORMALS_H

#include <CGAL/Point_set_EMD_3/exceptions.h>
#include <CGAL/Point_set_EMD_3/internal/point_cloud.h>

#include <CGAL/Simple_cartesian.h>
#include <CGAL/jet_estimate_normals.h>
#include <CGAL/mst_orient_normals.h>
#include <CGAL/property_map.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <tuple>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// Reads the user's normals and normalises them. Throws `Invalid_input` on a zero
/// or non-finite normal.
template <typename PointRange, typename NormalMap>
std::vector<Vec3> read_normals(const PointRange& points, NormalMap normal_map)
{
  std::vector<Vec3> normals;
  normals.reserve(points.size());
  std::size_t index = 0;
  for (const auto& item : points) {
    const auto& v = get(normal_map, item);
    const Vec3 n(CGAL::to_double(v.x()), CGAL::to_double(v.y()), CGAL::to_double(v.z()));
    const double len = n.norm();
    if (!std::isfinite(len) || !(len > 0)) {
      std::ostringstream os;
      os << "the normal of point " << index << " is zero or not finite";
      throw Invalid_input(os.str());
    }
    normals.push_back(n / len);
    ++index;
  }
  return normals;
}

/// Estimates normals with `CGAL::jet_estimate_normals` (k neighbours) and orients
/// them with `CGAL::mst_orient_normals` (k neighbours; the seed is the highest
/// point, oriented upwards, so closed surfaces get outward normals). Works on the
/// local coordinates, so a translation of the cloud changes nothing.
template <typename ConcurrencyTag>
std::vector<Vec3> estimate_oriented_normals(const Local_points& cloud, unsigned int k)
{
  typedef CGAL::Simple_cartesian<double> K;
  typedef std::tuple<K::Point_3, K::Vector_3, std::size_t> Item;
  std::vector<Item> items;
  items.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3& q = cloud.local[i];
    items.emplace_back(K::Point_3(q.x(), q.y(), q.z()), K::Vector_3(0, 0, 0), i);
  }
  const auto point_map = CGAL::Nth_of_tuple_property_map<0, Item>();
  const auto normal_map = CGAL::Nth_of_tuple_property_map<1, Item>();
  CGAL::jet_estimate_normals<ConcurrencyTag>(
    items, k, CGAL::parameters::point_map(point_map).normal_map(normal_map));
  // The spanning tree orients the component of the neighbour graph that holds the
  // highest point and moves the points it could not reach to the end; orient each
  // further component from its own highest point.
  auto first = items.begin();
  while (first != items.end()) {
    std::vector<Item> rest(first, items.end());
    if (rest.size() <= k)
      break; // too small to orient: keep the jet orientation
    const auto unoriented = CGAL::mst_orient_normals(
      rest, k, CGAL::parameters::point_map(point_map).normal_map(normal_map));
    const std::size_t oriented = std::size_t(unoriented - rest.begin());
    std::copy(rest.begin(), rest.end(), first);
    if (oriented == 0)
      break;
    first += std::ptrdiff_t(oriented);
  }
  std::vector<Vec3> normals(cloud.size(), Vec3::UnitZ());
  for (const Item& it : items) {
    const K::Vector_3& v = std::get<1>(it);
    Vec3 n(v.x(), v.y(), v.z());
    const double len = n.norm();
    if (len > 0 && std::isfinite(len))
      normals[std::get<2>(it)] = n / len;
  }
  return normals;
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_NORMALS_H
