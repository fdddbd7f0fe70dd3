// SPDX-License-Identifier: GPL-3.0-or-later
//
// The normals of Eq. 2: read from the user's `normal_map`, or estimated by jet
// fitting (CGAL's Monge_via_jet_fitting) and oriented by a minimum spanning tree, both
// over the package's k-neighbourhoods, as CGAL's jet_estimate_normals() and
// mst_orient_normals() compute them.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_NORMALS_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_NORMALS_H

#include <CGAL/Point_set_EMD_3/exceptions.h>
#include <CGAL/Point_set_EMD_3/internal/point_cloud.h>

#include <CGAL/Point_set_EMD_3/internal/concurrency.h>

#include <CGAL/Eigen_svd.h>
#include <CGAL/Monge_via_jet_fitting.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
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

/// Jet normals as `CGAL::jet_estimate_normals()` with `nb.k` computes them: a Monge
/// jet fit of degree 2 (`CGAL::Monge_via_jet_fitting`) over the point and its k
/// nearest neighbours, nearest first.  Reuses the package's neighbourhoods instead
/// of a second kd-tree.  Unit vectors, unoriented.
template <typename ConcurrencyTag>
std::vector<Vec3> jet_normals(const Local_points& cloud, const Neighborhood& nb)
{
  typedef CGAL::Simple_cartesian<double> K;
  typedef CGAL::Monge_via_jet_fitting<K, K, CGAL::Eigen_svd> Monge_fit;
  const std::size_t n = cloud.size(), k = nb.k;
  std::vector<Vec3> normals(n, Vec3::UnitZ());
  for_each_index<ConcurrencyTag>(0, n, [&](std::size_t i) {
    std::vector<K::Point_3> patch;
    patch.reserve(k + 1);
    const auto push = [&](std::size_t j) {
      const Vec3& q = cloud.local[j];
      patch.emplace_back(q.x(), q.y(), q.z());
    };
    push(i);
    for (std::size_t t = 0; t < k; ++t)
      push(nb.neighbors(i)[t]);
    Monge_fit fit;
    const K::Vector_3 v = fit(patch.begin(), patch.end(), 2, 1).normal_direction();
    const Vec3 m(v.x(), v.y(), v.z());
    const double len = m.norm();
    if (len > 0 && std::isfinite(len))
      normals[i] = m / len;
  });
  return normals;
}

/// Orients `normals` as `CGAL::mst_orient_normals()` with `nb.k` does, on the same
/// graph: an edge i-j whenever j > i is among the k nearest neighbours of i, weighted
/// by 1 - |n_i . n_j| (in single precision, as CGAL).  A minimum spanning tree is grown
/// by Prim's algorithm from the highest point, whose normal is turned upwards (so a
/// closed surface gets outward normals), and each normal is flipped to agree with its
/// parent's.  A component the tree cannot reach is oriented the same way from its own
/// highest point.  Ties between equal weights are broken by the point index, so the
/// result is deterministic.  O(n k log(n k)); no kd-tree, no Boost graph.
inline void orient_normals_by_spanning_tree(const Local_points& cloud, const Neighborhood& nb,
                                            std::vector<Vec3>& normals)
{
  const std::size_t n = cloud.size(), k = nb.k;
  // symmetric adjacency (CSR) of the edges i-j, j > i, j in N_k(i)
  std::vector<std::size_t> degree(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t t = 0; t < k; ++t) {
      const std::size_t j = nb.neighbors(i)[t];
      if (j > i && j < n) { ++degree[i + 1]; ++degree[j + 1]; }
    }
  for (std::size_t i = 0; i < n; ++i)
    degree[i + 1] += degree[i];
  std::vector<std::size_t> adjacency(degree[n]), fill(degree.begin(), degree.end() - 1);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t t = 0; t < k; ++t) {
      const std::size_t j = nb.neighbors(i)[t];
      if (j > i && j < n) { adjacency[fill[i]++] = j; adjacency[fill[j]++] = i; }
    }

  typedef std::tuple<float, std::size_t, std::size_t> Candidate; // weight, point, parent
  std::priority_queue<Candidate, std::vector<Candidate>, std::greater<Candidate>> heap;
  std::vector<float> best(n, std::numeric_limits<float>::infinity());
  std::vector<char> in_tree(n, 0);
  // seeds: the highest point not reached yet (the first one on ties, as CGAL)
  std::vector<std::size_t> by_height(n);
  for (std::size_t i = 0; i < n; ++i)
    by_height[i] = i;
  std::stable_sort(by_height.begin(), by_height.end(), [&](std::size_t a, std::size_t b) {
    return cloud.local[a].z() > cloud.local[b].z();
  });
  for (std::size_t seed : by_height) {
    if (in_tree[seed])
      continue;
    if (normals[seed].z() < 0)
      normals[seed] = -normals[seed];
    heap.emplace(0.f, seed, seed);
    while (!heap.empty()) {
      const auto [w, v, parent] = heap.top();
      heap.pop();
      if (in_tree[v])
        continue;
      in_tree[v] = 1;
      if (normals[parent].dot(normals[v]) < 0)
        normals[v] = -normals[v];
      for (std::size_t t = degree[v]; t < degree[v + 1]; ++t) {
        const std::size_t u = adjacency[t];
        if (in_tree[u])
          continue;
        const float weight = float(std::max(0.0, 1.0 - std::abs(normals[v].dot(normals[u]))));
        if (weight < best[u]) {
          best[u] = weight;
          heap.emplace(weight, u, v);
        }
      }
    }
  }
}

/// Normals for the signal when the user gives none: jet fitting and spanning-tree
/// orientation over the k nearest neighbours, as CGAL's `jet_estimate_normals()`
/// followed by `mst_orient_normals()` with the same k compute them.  Works on the
/// local coordinates, so a translation of the cloud changes nothing.
template <typename ConcurrencyTag>
std::vector<Vec3> estimate_oriented_normals(const Local_points& cloud, const Neighborhood& nb)
{
  std::vector<Vec3> normals = jet_normals<ConcurrencyTag>(cloud, nb);
  orient_normals_by_spanning_tree(cloud, nb, normals);
  return normals;
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_NORMALS_H
