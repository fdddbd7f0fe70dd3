// SPDX-License-Identifier: GPL-3.0-or-later
//
// Coincident points: exact duplicates, and points closer than 1e-9 times the mean
// spacing, are processed as one point, their first copy in input order, and every
// copy receives its results. Merged scans, quantised coordinates and a parked
// scanner give clusters of copies larger than k, whose neighbourhoods would
// otherwise have no extent (no tangent plane, no jet, no Laplacian weights).
// The distinct points are then put in spatial order, with the same map.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_COINCIDENT_POINTS_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_COINCIDENT_POINTS_H

#include <CGAL/Point_set_EMD_3/internal/locality.h>
#include <CGAL/Point_set_EMD_3/internal/point_cloud.h>

#include <Eigen/Sparse>

#include <algorithm>
#include <numeric>
#include <utility>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// The map between the input points and the points that are processed: the
/// distinct ones, in spatial order (`spatial_order()`). Empty when it is the
/// identity; then both index spaces are the same.
struct Coincident_points
{
  std::vector<std::size_t> representative; ///< input index -> distinct index
  std::vector<std::size_t> first; ///< distinct index -> its first input index

  bool any() const { return !representative.empty(); }
  std::size_t input_size(std::size_t distinct) const { return any() ? representative.size() : distinct; }

  /// Input index -> distinct index.
  std::size_t distinct(std::size_t i) const { return any() ? representative[i] : i; }
  /// Distinct index -> the input index of its first copy.
  std::size_t input(std::size_t u) const { return any() ? first[u] : u; }

  /// One value per input point from one per distinct point.
  template <typename T>
  std::vector<T> expand(std::vector<T> values) const
  {
    if (!any())
      return values;
    std::vector<T> out;
    out.reserve(representative.size());
    for (std::size_t u : representative)
      out.push_back(values[u]);
    return out;
  }

  /// One value per distinct point (its first copy's) from one per input point.
  template <typename T>
  std::vector<T> compact(std::vector<T> values) const
  {
    if (!any() || values.empty())
      return values;
    std::vector<T> out;
    out.reserve(first.size());
    for (std::size_t i : first)
      out.push_back(values[i]);
    return out;
  }

  /// This map followed by `next` (distinct indices of this map -> those of `next`).
  void then(const Coincident_points& next)
  {
    if (!next.any())
      return;
    if (!any()) {
      *this = next;
      return;
    }
    for (std::size_t& u : representative)
      u = next.representative[u];
    std::vector<std::size_t> f(next.first.size());
    for (std::size_t v = 0; v < f.size(); ++v)
      f[v] = first[next.first[v]];
    first.swap(f);
  }
};

/// Keeps one point per group (`root[i]`: the member of the group of point i that
/// stands for it) in `cloud`, in the order of `cloud`, and returns the map; empty if
/// no group has two.
inline Coincident_points merge_groups(Local_points& cloud, const std::vector<std::size_t>& root)
{
  const std::size_t n = cloud.size();
  Coincident_points map;
  std::size_t distinct = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (root[i] == i)
      ++distinct;
  if (distinct == n)
    return map;
  map.representative.resize(n);
  map.first.reserve(distinct);
  std::vector<Vec3> local;
  local.reserve(distinct);
  for (std::size_t i = 0; i < n; ++i)
    if (root[i] == i) {
      map.representative[i] = map.first.size();
      map.first.push_back(i);
      local.push_back(cloud.local[i]);
    }
  for (std::size_t i = 0; i < n; ++i)
    map.representative[i] = map.representative[root[i]];
  cloud.local.swap(local);
  return map;
}

/// Merges exact duplicates (equal local coordinates).
inline Coincident_points merge_exact_duplicates(Local_points& cloud)
{
  const std::size_t n = cloud.size();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t(0));
  const auto& p = cloud.local;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (p[a].x() != p[b].x()) return p[a].x() < p[b].x();
    if (p[a].y() != p[b].y()) return p[a].y() < p[b].y();
    if (p[a].z() != p[b].z()) return p[a].z() < p[b].z();
    return a < b;
  });
  std::vector<std::size_t> root(n);
  for (std::size_t s = 0; s < n; ++s)
    root[order[s]] = (s > 0 && p[order[s]] == p[order[s - 1]]) ? root[order[s - 1]] : order[s];
  return merge_groups(cloud, root);
}

/// Merges the points closer than `tolerance` to one of their neighbours in `nb`
/// (chains of such pairs form one group). A group keeps its point whose first copy
/// comes first in input order (`map`: input points -> the points of `cloud`).
inline Coincident_points merge_near_duplicates(Local_points& cloud, const Neighborhood& nb, double tolerance,
                                               const Coincident_points& map)
{
  const std::size_t n = cloud.size();
  std::vector<std::size_t> parent(n);
  std::iota(parent.begin(), parent.end(), std::size_t(0));
  const auto find = [&](std::size_t i) {
    while (parent[i] != i)
      i = parent[i] = parent[parent[i]];
    return i;
  };
  const double t2 = tolerance * tolerance;
  bool merged = false;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t a = 0; a < nb.k; ++a) {
      if (!(nb.squared_distances(i)[a] <= t2))
        break; // sorted by distance
      const std::size_t r = find(i), s = find(nb.neighbors(i)[a]);
      if (r != s) {
        const bool r_first = map.input(r) < map.input(s);
        parent[r_first ? s : r] = r_first ? r : s;
        merged = true;
      }
    }
  if (!merged)
    return Coincident_points();
  std::vector<std::size_t> root(n);
  for (std::size_t i = 0; i < n; ++i)
    root[i] = find(i);
  return merge_groups(cloud, root);
}

/// Puts the points of `cloud` in Morton order (internal/locality.h) and returns the
/// map from their former order. The loops over neighbours then read nearby memory:
/// at 1M points a 1-IMF denoising takes 58 s instead of 139 s (benchmark/README.md,
/// "Spatial order of the points").
inline Coincident_points spatial_order(Local_points& cloud)
{
  const Locality_order order(cloud.local);
  Coincident_points map;
  if (order.is_identity())
    return map;
  const std::size_t n = cloud.size();
  map.representative.resize(n);
  map.first.resize(n);
  std::vector<Vec3> local(n);
  for (std::size_t u = 0; u < n; ++u) {
    map.first[u] = order.old_index(u);
    map.representative[order.old_index(u)] = u;
    local[u] = cloud.local[order.old_index(u)];
  }
  cloud.local.swap(local);
  return map;
}

/// The n × n matrix of the input points from `L` over the distinct ones: each copy
/// gets its point's row, and a column stands for the point's first copy.
inline Eigen::SparseMatrix<double> expand_coincident(const Coincident_points& map,
                                                     const Eigen::SparseMatrix<double, Eigen::RowMajor>& L)
{
  if (!map.any())
    return Eigen::SparseMatrix<double>(L);
  const Eigen::Index n = Eigen::Index(map.representative.size());
  Eigen::SparseMatrix<double, Eigen::RowMajor> out;
  gather_outer_vectors(
      L, out, n, n, [&map](Eigen::Index i) { return map.representative[std::size_t(i)]; },
      [&map](std::size_t c) { return map.first[c]; });
  return Eigen::SparseMatrix<double>(out);
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_COINCIDENT_POINTS_H
