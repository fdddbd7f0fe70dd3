// SPDX-License-Identifier: GPL-3.0-or-later
//
// The coarse space of the two-level preconditioner: smoothed aggregation over the kNN
// graph, with a constant or a linear (point coordinates) tentative prolongation
// (role: the prolongation P of the coarse correction of Eq. 18-19 and 12).
// Internal header: users never include it directly.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_SMOOTHED_AGGREGATION_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_SMOOTHED_AGGREGATION_H

#include <CGAL/Point_set_EMD_3/internal/locality.h>
#include <CGAL/Point_set_EMD_3/internal/sparse_types.h>

#include <Eigen/Core>
#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// \cond SKIP_IN_MANUAL

inline SpMat tentative_constant_prolongation(const std::vector<int>& agg, int nc)
{
  const Eigen::Index n = Eigen::Index(agg.size());
  std::vector<Eigen::Triplet<double, int>> T;
  T.reserve(std::size_t(n));
  for (Eigen::Index i = 0; i < n; ++i) T.emplace_back(int(i), agg[std::size_t(i)], 1.);
  SpMat P(n, nc);
  P.setFromTriplets(T.begin(), T.end());
  return P;
}

// Per aggregate: the indicator and, when the aggregate spans a surface patch, the
// coordinates along its two principal axes scaled to [-1, 1].
inline SpMat tentative_linear_prolongation(const std::vector<int>& agg, int nc,
                                           const std::vector<Eigen::Vector3d>& points)
{
  const std::size_t n = agg.size();
  std::vector<std::vector<std::size_t>> members(static_cast<std::size_t>(nc));
  for (std::size_t i = 0; i < n; ++i) members[std::size_t(agg[i])].push_back(i);
  std::vector<Eigen::Triplet<double, int>> T;
  T.reserve(3 * n);
  int col = 0;
  for (const std::vector<std::size_t>& mem : members) {
    for (std::size_t i : mem) T.emplace_back(int(i), col, 1.);
    ++col;
    if (mem.size() < 4) continue;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (std::size_t i : mem) c += points[i];
    c /= double(mem.size());
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (std::size_t i : mem) C += (points[i] - c) * (points[i] - c).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
    if (eig.info() != Eigen::Success || !(eig.eigenvalues()[1] > 1e-6 * eig.eigenvalues()[2]))
      continue;
    for (int axis = 2; axis >= 1; --axis) {
      const Eigen::Vector3d e = eig.eigenvectors().col(axis);
      double umax = 0.;
      for (std::size_t i : mem) umax = std::max(umax, std::abs((points[i] - c).dot(e)));
      if (!(umax > 0.)) continue;
      for (std::size_t i : mem) T.emplace_back(int(i), col, (points[i] - c).dot(e) / umax);
      ++col;
    }
  }
  SpMat P(Eigen::Index(n), col);
  P.setFromTriplets(T.begin(), T.end());
  return P;
}

// Seeds by a greedy pass over the points; the aggregate of a seed = the not yet
// aggregated points within `coarsening_hops` hops.  Tentative prolongation =
// aggregate indicators, then smoothed by  I + ω L/|L_ii|  (ω = 2/3).
inline SpMat smoothed_aggregation_prolongation(const SpMat& L, const std::vector<std::size_t>& adj_ptr,
                                               const std::vector<Neighbor_index>& adj,
                                               const std::vector<Eigen::Vector3d>* points,
                                               int coarsening_hops, bool round_aggregates,
                                               int prolongation_smoothing)
{
  const Eigen::Index n = L.rows();
  std::vector<int> agg(std::size_t(n), -1);
  int nc = 0;
  std::vector<std::size_t> front, next;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (agg[std::size_t(i)] >= 0) continue;
    bool free_nb = true; // a seed only if none of its neighbours is aggregated
    if (round_aggregates)
      for (std::size_t t = adj_ptr[std::size_t(i)]; t < adj_ptr[std::size_t(i) + 1] && free_nb; ++t)
        free_nb = agg[adj[t]] < 0;
    if (!free_nb) continue;
    agg[std::size_t(i)] = nc;
    front.assign(1, std::size_t(i));
    for (int h = 0; h < coarsening_hops; ++h) {
      next.clear();
      for (std::size_t p : front)
        for (std::size_t t = adj_ptr[p]; t < adj_ptr[p + 1]; ++t) {
          const std::size_t q = adj[t];
          if (agg[q] < 0) {
            agg[q] = nc;
            next.push_back(q);
          }
        }
      front.swap(next);
    }
    ++nc;
  }
  // leftovers: join the aggregate of an aggregated neighbour (repeat until done)
  bool changed = true;
  while (changed) {
    changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (agg[std::size_t(i)] >= 0) continue;
      for (std::size_t t = adj_ptr[std::size_t(i)]; t < adj_ptr[std::size_t(i) + 1]; ++t) {
        const int a = agg[adj[t]];
        if (a >= 0) {
          agg[std::size_t(i)] = a;
          changed = true;
          break;
        }
      }
    }
  }
  for (Eigen::Index i = 0; i < n; ++i)
    if (agg[std::size_t(i)] < 0) agg[std::size_t(i)] = nc++; // isolated points
  SpMat P = (points != nullptr) ? tentative_linear_prolongation(agg, nc, *points)
                                : tentative_constant_prolongation(agg, nc);
  // smoother S = I + ω D⁻¹ L, D = |diag L|
  SpMat S = L;
  Eigen::VectorXd dinv = Eigen::VectorXd::Zero(n);
  for (Eigen::Index j = 0; j < n; ++j)
    for (SpMat::InnerIterator it(L, j); it; ++it)
      if (it.row() == j) dinv[j] = (it.value() != 0.) ? 1. / std::abs(it.value()) : 0.;
  const double omega = 2. / 3.;
  for (Eigen::Index j = 0; j < n; ++j)
    for (SpMat::InnerIterator it(S, j); it; ++it) {
      it.valueRef() *= omega * dinv[it.row()];
      if (it.row() == j) it.valueRef() += 1.;
    }
  // Eigen's pruned(reference) drops |v| <= reference * 1e-12, so this drops only
  // |v| <= 1e-15 (cancellations). Dropping real tails gives no gain: fewer coarse
  // factorisation flops, but more PCG iterations (measurements: benchmark/README.md,
  // "2026-12-17 (fourth session), 00a5fa9: run-time AVX2 + FMA kernels; what the two
  // 10-IMF rows would need").
  for (int p = 0; p < prolongation_smoothing; ++p)
    P = SpMat(S * P).pruned(1e-3);
  P.makeCompressed();
  return P;
}

/// \endcond

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_SMOOTHED_AGGREGATION_H
