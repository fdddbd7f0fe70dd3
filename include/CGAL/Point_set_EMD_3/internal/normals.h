// SPDX-License-Identifier: GPL-3.0-or-later
//
// The normals of Eq. 2: read from the user's `normal_map`, or estimated by jet
// fitting (CGAL's Monge_via_jet_fitting) and oriented by a minimum spanning tree, both
// over the package's k-neighbourhoods, as CGAL's jet_estimate_normals() and
// mst_orient_normals() compute them.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_NORMALS_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_NORMALS_H

#include <CGAL/Point_set_EMD_3/exceptions.h>
#include <CGAL/Point_set_EMD_3/internal/local_geometry.h>
#include <CGAL/Point_set_EMD_3/internal/point_cloud.h>

#include <CGAL/Point_set_EMD_3/internal/concurrency.h>
#include <CGAL/Point_set_EMD_3/internal/huge_pages.h>

#include <CGAL/Eigen_svd.h>
#include <CGAL/Named_function_parameters.h>
#include <CGAL/boost/graph/named_params_helper.h>
#include <Eigen/Dense>
#include <CGAL/Monge_via_jet_fitting.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <sstream>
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
    Vec3 n(CGAL::to_double(v.x()), CGAL::to_double(v.y()), CGAL::to_double(v.z()));
    double len = n.norm();
    if (n.allFinite() && !(std::isfinite(len) && len > 0) && n.cwiseAbs().maxCoeff() > 0) {
      n /= n.cwiseAbs().maxCoeff(); // a normal so long or short that its norm over- or underflows
      len = n.norm();
    }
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

/// The normal of the degree-2 jet fitted at point i, as `CGAL::Monge_via_jet_fitting`
/// (degree 2, Monge degree 1) defines it: the points are the point and its k nearest
/// neighbours; the fitting frame is their principal-component frame `frame`
/// (`principal_frame()`: covariance about their centroid, height along the axis of
/// least variance, already computed for the Laplacian) with its origin at p_i;
/// the height is fitted in the least-squares sense by
///   z = a0 + a1 x + a2 y + a3 x²/2 + a4 x y + a5 y²/2,
/// with x and y divided by the mean of |x| and |y| (CGAL's column scaling), and the
/// normal is (-a1, -a2, 1) taken back to the world frame.  The same least-squares
/// problem as CGAL's, solved by a column-pivoting QR of the 6 columns instead of an
/// SVD of a dynamically allocated matrix: faster, and the normals differ from CGAL's
/// by about 1e-11 (measurements: benchmark/README.md, "Jet normals by QR").  Returns
/// false when the columns are rank-deficient (e.g. collinear neighbours) or the result
/// is not finite; the caller then uses CGAL's fit, which returns the minimum-norm
/// solution.
inline bool jet_normal_by_qr(const Local_points& cloud, const Neighborhood& nb,
                             const Local_frame& frame, std::size_t i, Vec3& normal)
{
  typedef Eigen::Matrix<double, Eigen::Dynamic, 6> Design;
  const std::size_t k = nb.k, m = k + 1;
  const Neighbor_index* nbr = nb.neighbors(i);
  const Vec3& pi = cloud.local[i];
  // world -> fitting frame: rows are the axes of decreasing variance (the two tangent
  // axes may be any orthonormal pair: the fitted jet does not depend on it)
  Eigen::Matrix3d to_fitting;
  to_fitting.row(0) = frame.tangent1.transpose();
  to_fitting.row(1) = frame.tangent2.transpose();
  to_fitting.row(2) = frame.normal.transpose();
  Eigen::Matrix<double, Eigen::Dynamic, 3> q(m, 3);
  q.row(0).setZero();
  for (std::size_t a = 0; a < k; ++a)
    q.row(a + 1) = (to_fitting * (cloud.local[nbr[a]] - pi)).transpose();
  const double scale = (q.col(0).cwiseAbs().sum() + q.col(1).cwiseAbs().sum()) / (2.0 * double(m));
  if (!(scale > 0) || !std::isfinite(scale))
    return false;
  Design M(m, 6);
  for (std::size_t r = 0; r < m; ++r) {
    const double x = q(r, 0) / scale, y = q(r, 1) / scale;
    M(r, 0) = 1.0;
    M(r, 1) = x;
    M(r, 2) = y;
    M(r, 3) = 0.5 * x * x;
    M(r, 4) = x * y;
    M(r, 5) = 0.5 * y * y;
  }
  const Eigen::ColPivHouseholderQR<Design> qr(M);
  if (qr.rank() < 6)
    return false;
  const Eigen::Matrix<double, 6, 1> a = qr.solve(q.col(2));
  const Vec3 n = to_fitting.transpose() * Vec3(-a[1] / scale, -a[2] / scale, 1.0);
  const double len = n.norm();
  if (!(len > 0) || !std::isfinite(len))
    return false;
  normal = n / len;
  return true;
}

/// Jet normals as `CGAL::jet_estimate_normals()` with `nb.k` computes them: a jet fit
/// of degree 2 over the point and its k nearest neighbours in the principal frames
/// `frames` of `compute_principal_frames()` (`jet_normal_by_qr()`, or
/// `CGAL::Monge_via_jet_fitting` itself where that fit is rank-deficient).  A degree-2
/// jet has 6 coefficients: with k < 5 neighbours (CGAL's fit would violate its
/// precondition) the normal is the principal-component normal, the degree-1 fit.
/// Reuses the package's neighbourhoods instead of a second kd-tree.  Unit vectors,
/// unoriented.
template <typename ConcurrencyTag>
std::vector<Vec3> jet_normals(const Local_points& cloud, const Neighborhood& nb,
                              const std::vector<Local_frame>& frames)
{
  typedef CGAL::Simple_cartesian<double> K;
  typedef CGAL::Monge_via_jet_fitting<K, K, CGAL::Eigen_svd> Monge_fit;
  const std::size_t n = cloud.size(), k = nb.k;
  std::vector<Vec3> normals(n, Vec3::UnitZ());
  for_each_index<ConcurrencyTag>(0, n, [&](std::size_t i) {
    if (k < 5) {
      normals[i] = frames[i].normal;
      return;
    }
    if (jet_normal_by_qr(cloud, nb, frames[i], i, normals[i]))
      return;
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
    normals[i] = (len > 0 && std::isfinite(len)) ? Vec3(m / len) : Vec3::UnitZ();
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
/// result is deterministic.  O(n k log n); no kd-tree, no Boost graph.
inline void orient_normals_by_spanning_tree(const Local_points& cloud, const Neighborhood& nb,
                                            std::vector<Vec3>& normals)
{
  typedef std::uint32_t Index; // L has int indices: n < 2^31
  const std::size_t n = cloud.size(), k = nb.k;
  if (n >= std::size_t(std::numeric_limits<std::int32_t>::max()))
    throw Invalid_input("too many points for the normal orientation (at most 2^31 - 2)");
  // symmetric adjacency (CSR) of the edges i-j, j > i, j in N_k(i)
  std::vector<std::size_t> degree(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t t = 0; t < k; ++t) {
      const std::size_t j = nb.neighbors(i)[t];
      if (j > i && j < n) {
        ++degree[i + 1];
        ++degree[j + 1];
      }
    }
  for (std::size_t i = 0; i < n; ++i)
    degree[i + 1] += degree[i];
  std::vector<Index> adjacency;
  assign_on_huge_pages(adjacency, degree[n], Index(0));
  {
    std::vector<std::size_t> fill(degree.begin(), degree.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t t = 0; t < k; ++t) {
        const std::size_t j = nb.neighbors(i)[t];
        if (j > i && j < n) {
          adjacency[fill[i]++] = Index(j);
          adjacency[fill[j]++] = Index(i);
        }
      }
  }

  // Prim's algorithm with an indexed binary heap of the points outside the tree, keyed
  // by (best weight, point index).  A point's candidate parent changes only when a
  // strictly lighter edge reaches it, so the tree is the one a lazy priority queue of
  // (weight, point, parent) triples gives, with n heap entries at most instead of nk.
  const Index none = std::numeric_limits<Index>::max();
  std::vector<float> best(n, std::numeric_limits<float>::infinity());
  std::vector<Index> parent(n, none), heap, position(n, none);
  std::vector<char> in_tree(n, 0);
  heap.reserve(n);
  const auto lighter = [&](Index a, Index b) {
    return best[a] < best[b] || (best[a] == best[b] && a < b);
  };
  const auto place = [&](std::size_t slot, Index v) { heap[slot] = v; position[v] = Index(slot); };
  const auto sift_up = [&](std::size_t slot) {
    const Index v = heap[slot];
    while (slot > 0) {
      const std::size_t up = (slot - 1) / 2;
      if (!lighter(v, heap[up]))
        break;
      place(slot, heap[up]);
      slot = up;
    }
    place(slot, v);
  };
  const auto pop = [&]() {
    const Index top = heap.front(), last = heap.back();
    heap.pop_back();
    position[top] = none;
    if (heap.empty())
      return top;
    std::size_t slot = 0;
    for (;;) {
      std::size_t child = 2 * slot + 1;
      if (child >= heap.size())
        break;
      if (child + 1 < heap.size() && lighter(heap[child + 1], heap[child]))
        ++child;
      if (!lighter(heap[child], last))
        break;
      place(slot, heap[child]);
      slot = child;
    }
    place(slot, last);
    return top;
  };

  // seeds: the highest point not reached yet (the first one on ties, as CGAL)
  std::vector<Index> by_height(n);
  for (std::size_t i = 0; i < n; ++i)
    by_height[i] = Index(i);
  std::stable_sort(by_height.begin(), by_height.end(), [&](Index a, Index b) {
    return cloud.local[a].z() > cloud.local[b].z();
  });
  for (const Index seed : by_height) {
    if (in_tree[seed])
      continue;
    if (normals[seed].z() < 0)
      normals[seed] = -normals[seed];
    best[seed] = 0.f;
    parent[seed] = seed;
    heap.push_back(seed);
    position[seed] = 0;
    while (!heap.empty()) {
      const Index v = pop();
      in_tree[v] = 1;
      if (normals[parent[v]].dot(normals[v]) < 0)
        normals[v] = -normals[v];
      for (std::size_t t = degree[v]; t < degree[v + 1]; ++t) {
        const Index u = adjacency[t];
        if (in_tree[u])
          continue;
        const float weight = float(std::max(0.0, 1.0 - std::abs(normals[v].dot(normals[u]))));
        if (!(weight < best[u]))
          continue;
        best[u] = weight;
        parent[u] = v;
        if (position[u] == none) {
          heap.push_back(u);
          sift_up(heap.size() - 1);
        } else {
          sift_up(position[u]);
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
std::vector<Vec3> estimate_oriented_normals(const Local_points& cloud, const Neighborhood& nb,
                                            const std::vector<Local_frame>& frames)
{
  std::vector<Vec3> normals = jet_normals<ConcurrencyTag>(cloud, nb, frames);
  orient_normals_by_spanning_tree(cloud, nb, normals);
  return normals;
}

/// The user's normals for Eq. 2 (`normal_map`), checked and normalised; empty when
/// the user gives none.
template <typename PointRange, typename NamedParameters>
std::vector<Vec3> given_normals(const PointRange& points, const NamedParameters& np)
{
  if constexpr (!CGAL::parameters::is_default_parameter<NamedParameters,
                                                        CGAL::internal_np::normal_t>::value)
    return read_normals(points, CGAL::parameters::get_parameter(np, CGAL::internal_np::normal_map));
  else
    return std::vector<Vec3>();
}

/// The normals of the signal: `given` (from `given_normals()`) unless it is empty,
/// else estimated over the k-neighbourhoods of `g` (see `estimate_oriented_normals()`).
template <typename ConcurrencyTag>
std::vector<Vec3> signal_normals(std::vector<Vec3> given, const Local_geometry& g)
{
  if (!given.empty())
    return given;
  return estimate_oriented_normals<ConcurrencyTag>(g.cloud, g.neighborhood, g.frames);
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_NORMALS_H
