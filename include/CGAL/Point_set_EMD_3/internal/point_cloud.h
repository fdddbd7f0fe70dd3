// SPDX-License-Identifier: GPL-3.0-or-later
//
// The package's working copy of a point range: coordinates relative to a local
// origin (so that georeferenced inputs at 5e6 lose no precision), the k nearest
// neighbours of every point, and the spacing from which every default derives.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_POINT_CLOUD_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_POINT_CLOUD_H

#include <CGAL/Point_set_EMD_3/exceptions.h>
#include <CGAL/Point_set_EMD_3/internal/concurrency.h>
#include <CGAL/Point_set_EMD_3/internal/huge_pages.h>
#include <CGAL/Point_set_EMD_3/internal/locality.h>

#include <CGAL/Kd_tree.h>
#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Search_traits_adapter.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/property_map.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

typedef Eigen::Vector3d Vec3;

/// Points in local coordinates: position of point i is `origin + local[i]`.
struct Local_points
{
  Vec3 origin = Vec3::Zero();
  std::vector<Vec3> local;
  std::size_t size() const { return local.size(); }
};

/// Reads the points through `point_map`, checking that every coordinate is finite.
/// Nothing is written. Throws `Invalid_input`.
template <typename PointRange, typename PointMap>
Local_points read_points(const PointRange& points, PointMap point_map)
{
  Local_points cloud;
  std::vector<Vec3> absolute;
  absolute.reserve(points.size());
  std::size_t index = 0;
  for (const auto& item : points) {
    const auto& p = get(point_map, item);
    const Vec3 q(CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z()));
    if (!std::isfinite(q.x()) || !std::isfinite(q.y()) || !std::isfinite(q.z())) {
      std::ostringstream os;
      os << "point " << index << " has a non-finite coordinate";
      throw Invalid_input(os.str());
    }
    absolute.push_back(q);
    ++index;
  }
  if (absolute.empty())
    throw Invalid_input("the point range is empty");

  // Local origin: the centre of the bounding box. Differences of nearby
  // georeferenced coordinates are exact in double, so nothing is lost here.
  Vec3 lo = absolute.front(), hi = absolute.front();
  for (const Vec3& q : absolute) {
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  cloud.origin = 0.5 * (lo + hi);
  cloud.local.resize(absolute.size());
  for (std::size_t i = 0; i < absolute.size(); ++i)
    cloud.local[i] = absolute[i] - cloud.origin;
  return cloud;
}

/// Checks the conditions shared by every function of the package.
/// Throws `Invalid_input` naming the problem.
inline void check_point_set(const Local_points& cloud, unsigned int k)
{
  if (k < 2) {
    std::ostringstream os;
    os << "k = " << k << " neighbours: k must be at least 2";
    throw Invalid_input(os.str());
  }
  if (cloud.size() < std::size_t(k) + 1) {
    std::ostringstream os;
    os << "only " << cloud.size() << " points for k = " << k
       << " neighbours: at least k + 1 = " << (std::size_t(k) + 1) << " points are needed";
    throw Invalid_input(os.str());
  }
  // The sparse matrices have int indices, with k + 1 entries per row.
  if (double(cloud.size()) * double(k + 1) > double(std::numeric_limits<int>::max())) {
    std::ostringstream os;
    os << cloud.size() << " points with k = " << k
       << " neighbours: n (k + 1) must stay below 2^31 in one set of solves";
    throw Invalid_input(os.str());
  }
  bool identical = true;
  for (const Vec3& q : cloud.local)
    if (q != cloud.local.front()) {
      identical = false;
      break;
    }
  if (identical)
    throw Invalid_input("all points are identical");

  // Global principal axes: a collinear set has no tangent plane anywhere, and
  // neither the structure measure (Eq. 16) nor the Laplacian (Eq. 8) is defined.
  Vec3 centroid = Vec3::Zero();
  for (const Vec3& q : cloud.local)
    centroid += q;
  centroid /= double(cloud.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Vec3& q : cloud.local)
    cov += (q - centroid) * (q - centroid).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov, Eigen::EigenvaluesOnly);
  const Vec3 lambda = eig.eigenvalues(); // ascending
  // (The eigen solver is accurate to ~1e-16 of the largest eigenvalue.)
  if (!(lambda(1) > 1e-12 * lambda(2)))
    throw Invalid_input("the points are collinear: no tangent plane, so the structure "
                        "measure (Eq. 16) and the Laplacian (Eq. 8) are undefined");
}

/// The k nearest neighbours of every point (the point itself excluded), sorted by
/// increasing distance, with their squared distances.
struct Neighborhood
{
  std::size_t k = 0;
  std::vector<Neighbor_index> index; // n * k
  std::vector<double> squared_distance; // n * k

  std::size_t size() const { return k == 0 ? 0 : index.size() / k; }
  const Neighbor_index* neighbors(std::size_t i) const { return index.data() + i * k; }
  const double* squared_distances(std::size_t i) const
  {
    CGAL_assertion(!squared_distance.empty()); // released by a finished decomposition
    return squared_distance.data() + i * k;
  }
};

template <typename ConcurrencyTag>
bool compute_neighborhood(const Local_points& cloud, unsigned int k, Neighborhood& nb,
                          Progress& progress)
{
  typedef CGAL::Simple_cartesian<double> K;
  typedef K::Point_3 Point;
  std::vector<Point> pts;
  pts.reserve(cloud.size());
  for (const Vec3& q : cloud.local)
    pts.emplace_back(q.x(), q.y(), q.z());

  typedef CGAL::Pointer_property_map<Point>::type Index_map;
  typedef CGAL::Search_traits_3<K> Base_traits;
  typedef CGAL::Search_traits_adapter<std::size_t, Index_map, Base_traits> Traits;
  typedef CGAL::Orthogonal_k_neighbor_search<Traits> Search;
  typedef typename Search::Tree Tree;
  typedef typename Search::Distance Distance;

  const Index_map index_map = CGAL::make_property_map(pts);
  Tree tree(boost::counting_iterator<std::size_t>(0),
            boost::counting_iterator<std::size_t>(pts.size()),
            typename Tree::Splitter(), Traits(index_map));
  tree.build();
  const Distance distance(index_map);

  const std::size_t n = cloud.size();
  nb.k = k;
  assign_on_huge_pages(nb.index, n * k, Neighbor_index(0));
  assign_on_huge_pages(nb.squared_distance, n * k, 0.0);
  return for_each_index_with_progress<ConcurrencyTag>(
    n, [&](std::size_t i) {
      Search search(tree, pts[i], k + 1, 0, true, distance);
      Neighbor_index* out = nb.index.data() + i * k;
      double* d2 = nb.squared_distance.data() + i * k;
      std::size_t m = 0;
      for (auto it = search.begin(); it != search.end() && m < k; ++it) {
        if (it->first == i)
          continue; // the query point itself
        out[m] = Neighbor_index(it->first);
        d2[m] = it->second;
        ++m;
      }
    },
    progress);
}

/// The k nearest of the neighbours in `wide` (k <= wide.k): the lists
/// `compute_neighborhood()` gives for k (up to the order of equidistant
/// neighbours), without a second search.
inline void nearest_neighbors_of(const Neighborhood& wide, std::size_t k, Neighborhood& nb)
{
  const std::size_t n = wide.size();
  nb.k = k;
  assign_on_huge_pages(nb.index, n * k, Neighbor_index(0));
  assign_on_huge_pages(nb.squared_distance, n * k, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t a = 0; a < k; ++a) {
      nb.index[i * k + a] = wide.neighbors(i)[a];
      nb.squared_distance[i * k + a] = wide.squared_distances(i)[a];
    }
}

/// Mean distance to the nearest neighbour: the "mean spacing" h from which the
/// package's defaults derive (the paper's "mean nearest-neighbour distance").
inline double mean_spacing(const Neighborhood& nb)
{
  double sum = 0;
  const std::size_t n = nb.size();
  for (std::size_t i = 0; i < n; ++i)
    sum += std::sqrt(nb.squared_distances(i)[0]);
  return sum / double(n);
}

/// Mean distance to the k-th (farthest) neighbour: the neighbourhood radius.
inline double mean_neighborhood_radius(const Neighborhood& nb)
{
  double sum = 0;
  const std::size_t n = nb.size();
  for (std::size_t i = 0; i < n; ++i)
    sum += std::sqrt(nb.squared_distances(i)[nb.k - 1]);
  return sum / double(n);
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_POINT_CLOUD_H
