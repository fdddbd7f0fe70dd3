// SPDX-License-Identifier: GPL-3.0-or-later
//
// A memory order of the points that follows space (Morton / Z-order curve), used
// inside the iterative solvers: with it, the rows of the kNN-graph matrices gather
// from nearby memory and the sparse products run faster than on points in random
// order (measurements: benchmark/README.md, "Morton order against random order").
// Internal header.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_LOCALITY_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_LOCALITY_H

#include <CGAL/Point_set_EMD_3/internal/huge_pages.h>
#include <CGAL/Point_set_EMD_3/internal/sparse_types.h>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#ifdef CGAL_LINKED_WITH_TBB
#  include <tbb/blocked_range.h>
#  include <tbb/parallel_for.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// \cond SKIP_IN_MANUAL

/// The index type of the flat neighbour lists (k per point): 32-bit, half the memory of
/// `std::size_t` (the sparse matrices index with `int` anyway; check_point_set() keeps
/// n (k + 1) below 2^31).
typedef std::uint32_t Neighbor_index;

/// B's outer vector o (column of a column-major B, row of a row-major one) is A's
/// outer vector `source(o)`, with its inner indices renumbered by `inner(i)` and
/// sorted: the core of a symmetric permutation, and of the expansion of a matrix over
/// distinct points to all their copies. B gets `outer_count` outer vectors and
/// `inner_size` inner ones; A may be uncompressed. Each outer vector is written by
/// one task into its own slots, so the result does not depend on `parallel`.
template <class Sparse, class Source_of, class Inner_of>
void gather_outer_vectors(const Sparse& A, Sparse& B, Eigen::Index outer_count, Eigen::Index inner_size,
                          Source_of source, Inner_of inner, bool parallel = false)
{
  Sparse Ac; // a compressed copy only if A is not compressed
  const Sparse* a = &A;
  if (!A.isCompressed()) {
    Ac = A;
    Ac.makeCompressed();
    a = &Ac;
  }
  const int* ptr = a->outerIndexPtr();
  const int* idx = a->innerIndexPtr();
  const double* val = a->valuePtr();
  Eigen::Index nnz = 0;
  for (Eigen::Index o = 0; o < outer_count; ++o) {
    const std::size_t s = source(o);
    nnz += ptr[s + 1] - ptr[s];
  }
  if (Sparse::IsRowMajor)
    allocate_compressed(B, outer_count, inner_size, nnz);
  else
    allocate_compressed(B, inner_size, outer_count, nnz);
  int* bptr = B.outerIndexPtr();
  int* bidx = B.innerIndexPtr();
  double* bval = B.valuePtr();
  bptr[0] = 0;
  for (Eigen::Index o = 0; o < outer_count; ++o) {
    const std::size_t s = source(o);
    bptr[o + 1] = bptr[o] + (ptr[s + 1] - ptr[s]);
  }
  auto vectors = [&](Eigen::Index b, Eigen::Index e) {
    std::vector<std::pair<int, double>> entries;
    for (Eigen::Index o = b; o < e; ++o) {
      const std::size_t s = source(o);
      entries.clear();
      for (int p = ptr[s]; p < ptr[s + 1]; ++p)
        entries.emplace_back(int(inner(std::size_t(idx[p]))), val[p]);
      std::sort(entries.begin(), entries.end(),
                [](const std::pair<int, double>& x, const std::pair<int, double>& y) { return x.first < y.first; });
      for (std::size_t t = 0; t < entries.size(); ++t) {
        bidx[bptr[o] + int(t)] = entries[t].first;
        bval[bptr[o] + int(t)] = entries[t].second;
      }
    }
  };
#ifdef CGAL_LINKED_WITH_TBB
  if (parallel && outer_count >= 8192) {
    tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, outer_count, 4096),
                      [&](const tbb::blocked_range<Eigen::Index>& r) { vectors(r.begin(), r.end()); });
    return;
  }
#else
  (void)parallel;
#endif
  vectors(0, outer_count);
}

/// A permutation of n points: `old_index(i)` is the caller's index of internal
/// point i.  The default-constructed order is the identity (nothing is copied).
class Locality_order
{
public:
  Locality_order() = default;

  /// Sorts the points along a Morton curve of their bounding box (21 bits per axis);
  /// ties are broken by index, so the order is deterministic. Points already in
  /// that order give the identity.
  explicit Locality_order(const std::vector<Eigen::Vector3d>& points)
  {
    const std::size_t n = points.size();
    if (n < 2) return;
    Eigen::Vector3d lo = points[0], hi = points[0];
    for (const Eigen::Vector3d& p : points) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    const double extent = (hi - lo).maxCoeff();
    if (!(extent > 0.) || !std::isfinite(extent)) return;
    const double scale = double((1u << 21) - 1) / extent;
    std::vector<std::pair<std::uint64_t, std::size_t>> keys(n);
    for (std::size_t i = 0; i < n; ++i) {
      std::uint64_t key = 0;
      for (int axis = 0; axis < 3; ++axis) {
        const double c = std::clamp((points[i][axis] - lo[axis]) * scale, 0., double((1u << 21) - 1));
        key |= spread_bits(std::uint64_t(c)) << axis;
      }
      keys[i] = {key, i};
    }
    std::sort(keys.begin(), keys.end());
    bool sorted = true; // points already in this order (build_local_geometry() puts them so)
    for (std::size_t i = 0; i < n && sorted; ++i)
      sorted = keys[i].second == i;
    if (sorted) return;
    m_old.resize(n);
    m_new.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      m_old[i] = keys[i].second;
      m_new[keys[i].second] = i;
    }
  }

  bool is_identity() const { return m_old.empty(); }
  std::size_t old_index(std::size_t i) const { return is_identity() ? i : m_old[i]; }
  std::size_t new_index(std::size_t i) const { return is_identity() ? i : m_new[i]; }

  /// B(i, j) = A(old(i), old(j)).
  /// Square A only.  Column j of B is column old(j) of A with its rows renumbered and
  /// sorted: O(nnz log(nnz per column)), no triplets.
  SpMat permute_matrix(const SpMat& A, bool parallel = false) const
  {
    // One named result for every return (NRVO): Eigen 3.4's SparseMatrix has no move
    // constructor, and a copy of L costs fresh memory (page faults) and a memcpy.
    SpMat B;
    if (is_identity() || A.rows() != A.cols() || std::size_t(A.rows()) != m_old.size()) {
      B = A;
      return B;
    }
    const Eigen::Index n = A.cols();
    gather_outer_vectors(
        A, B, n, n, [this](Eigen::Index j) { return m_old[std::size_t(j)]; },
        [this](std::size_t i) { return m_new[i]; }, parallel);
    return B;
  }

  /// Rows in internal order: Y.row(i) = X.row(old(i)).
  template <typename Matrix>
  Matrix rows_to_internal(const Matrix& X) const
  {
    if (is_identity()) return X;
    Matrix Y(X.rows(), X.cols());
    for (Eigen::Index i = 0; i < X.rows(); ++i) Y.row(i) = X.row(Eigen::Index(m_old[std::size_t(i)]));
    return Y;
  }

  /// Rows in the caller's order: Y.row(old(i)) = X.row(i).
  template <typename Matrix>
  Matrix rows_to_external(const Matrix& X) const
  {
    if (is_identity()) return X;
    Matrix Y(X.rows(), X.cols());
    for (Eigen::Index i = 0; i < X.rows(); ++i) Y.row(Eigen::Index(m_old[std::size_t(i)])) = X.row(i);
    return Y;
  }

  template <typename T>
  std::vector<T> values_to_internal(const std::vector<T>& v) const
  {
    if (is_identity()) return v;
    std::vector<T> out(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) out[i] = v[m_old[i]];
    return out;
  }

  /// Flat neighbour lists (k per point, caller's indices) in internal order and indices.
  std::vector<Neighbor_index> neighbors_to_internal(const std::vector<Neighbor_index>& nb, std::size_t k) const
  {
    if (is_identity() || k == 0) return nb;
    const std::size_t n = m_old.size();
    std::vector<Neighbor_index> out;
    assign_on_huge_pages(out, nb.size(), Neighbor_index(0));
    for (std::size_t i = 0; i < n && (i + 1) * k <= nb.size(); ++i)
      for (std::size_t t = 0; t < k; ++t) {
        const std::size_t j = nb[m_old[i] * k + t];
        out[i * k + t] = Neighbor_index((j < n) ? m_new[j] : j);
      }
    return out;
  }

private:
  // The bits of x (21 used) spread to every third bit.
  static std::uint64_t spread_bits(std::uint64_t x)
  {
    x &= 0x1fffff;
    x = (x | (x << 32)) & 0x1f00000000ffffULL;
    x = (x | (x << 16)) & 0x1f0000ff0000ffULL;
    x = (x | (x << 8)) & 0x100f00f00f00f00fULL;
    x = (x | (x << 4)) & 0x10c30c30c30c30c3ULL;
    x = (x | (x << 2)) & 0x1249249249249249ULL;
    return x;
  }

  std::vector<std::size_t> m_old, m_new;
};

/// \endcond

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_LOCALITY_H
