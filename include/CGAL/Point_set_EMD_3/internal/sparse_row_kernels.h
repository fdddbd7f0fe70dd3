// SPDX-License-Identifier: GPL-3.0-or-later
//
// Sparse matrix times a block of vectors, row by row, with fused epilogues, and its
// run-time dispatch to an AVX2 + FMA build (role: the products of every solve:
// L X, Lᵀ X, P X in Eq. 9, 18-19 and 11-12).
// Internal header: users never include it directly.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_SPARSE_ROW_KERNELS_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_SPARSE_ROW_KERNELS_H

#include <CGAL/Point_set_EMD_3/internal/cpu_dispatch.h>
#include <CGAL/Point_set_EMD_3/internal/huge_pages.h>
#include <CGAL/Point_set_EMD_3/internal/sparse_types.h>

#ifdef CGAL_LINKED_WITH_TBB
#  include <tbb/blocked_range.h>
#  include <tbb/parallel_for.h>
#endif

#include <algorithm>
#include <cstddef>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// \cond SKIP_IN_MANUAL

/// What a sparse product stores for entry k = i r + c of its n x r result, given the
/// product value s (M X + diag ∘ V, 0 where masked): `Store` s itself, `Residual`
/// B_k − s, `Add` U_k + s, `Jacobi_step` U_k + (ω w_k)(B_k − s).  They fuse the vector
/// operations of the preconditioner into the products, which are memory-bound: one
/// pass over the vectors less per operation.
struct Store
{
  CGAL_POINT_SET_EMD_3_KERNEL_BODY double operator()(Eigen::Index, double s) const { return s; }
};
struct Residual
{
  const double* B;
  CGAL_POINT_SET_EMD_3_KERNEL_BODY double operator()(Eigen::Index k, double s) const { return B[k] - s; }
};
struct Add
{
  const double* U;
  CGAL_POINT_SET_EMD_3_KERNEL_BODY double operator()(Eigen::Index k, double s) const { return U[k] + s; }
};
struct Jacobi_step
{
  const double* U;
  const double* w;
  double omega;
  const double* B;
  CGAL_POINT_SET_EMD_3_KERNEL_BODY double operator()(Eigen::Index k, double s) const { return U[k] + (omega * w[k]) * (B[k] - s); }
};

// Rows [b, e) of sparse_times_block() for a block of r columns (R = r known at compile
// time, the R sums then stay in registers; R = 0: any r).  Every column is summed in
// the order of the one-column case.
template <int R, class Epilogue>
CGAL_POINT_SET_EMD_3_KERNEL_BODY void
sparse_rows_body(const Csr_view& M, const double* X, double* Y, Eigen::Index r, Eigen::Index b,
                 Eigen::Index e, const double* diag, const char* mask, const double* V,
                 bool per_column, const Epilogue& epilogue)
{
  constexpr int W = (R > 0) ? R : 4; // columns per pass
  const int* ptr = M.ptr;
  const int* idx = M.idx;
  const double* val = M.val;
  if (R > 0) r = R;
  for (Eigen::Index i = b; i < e; ++i) {
    const bool row_masked = mask != nullptr && !per_column && mask[i];
    for (Eigen::Index c0 = 0; c0 < r; c0 += W) {
      const Eigen::Index nc = (R > 0) ? R : std::min<Eigen::Index>(W, r - c0);
      double s[W];
      for (int c = 0; c < W; ++c) s[c] = 0.;
      if (!row_masked) {
        for (int p = ptr[i]; p < ptr[i + 1]; ++p) {
          const double v = val[p];
          const double* x = X + Eigen::Index(idx[p]) * r + c0;
          for (Eigen::Index c = 0; c < nc; ++c) s[c] += v * x[c];
        }
        if (diag != nullptr)
          for (Eigen::Index c = 0; c < nc; ++c)
            s[c] += diag[per_column ? i * r + c0 + c : i] * V[i * r + c0 + c];
        if (mask != nullptr && per_column)
          for (Eigen::Index c = 0; c < nc; ++c)
            if (mask[i * r + c0 + c]) s[c] = 0.;
      }
      for (Eigen::Index c = 0; c < nc; ++c) Y[i * r + c0 + c] = epilogue(i * r + c0 + c, s[c]);
    }
  }
}

#ifdef CGAL_POINT_SET_EMD_3_CPU_DISPATCH
template <int R, class Epilogue>
CGAL_POINT_SET_EMD_3_TARGET_AVX2_FMA void
sparse_rows_avx2(const Csr_view& M, const double* X, double* Y, Eigen::Index r, Eigen::Index b,
                 Eigen::Index e, const double* diag, const char* mask, const double* V,
                 bool per_column, const Epilogue& epilogue)
{
  sparse_rows_body<R>(M, X, Y, r, b, e, diag, mask, V, per_column, epilogue);
}
#endif

// sparse_rows_body(), in its AVX2 + FMA build where the processor has it (cpu_dispatch.h)
template <int R, class Epilogue>
void sparse_rows(const Csr_view& M, const double* X, double* Y, Eigen::Index r, Eigen::Index b,
                 Eigen::Index e, const double* diag, const char* mask, const double* V,
                 bool per_column, const Epilogue& epilogue)
{
#ifdef CGAL_POINT_SET_EMD_3_CPU_DISPATCH
  if (has_avx2_fma()) {
    sparse_rows_avx2<R>(M, X, Y, r, b, e, diag, mask, V, per_column, epilogue);
    return;
  }
#endif
  sparse_rows_body<R>(M, X, Y, r, b, e, diag, mask, V, per_column, epilogue);
}

/// Y = epilogue(M X (+ diag ∘ V when `diag` is given; V = X if `V` is nullptr)), rows i
/// with mask[i] != 0 set to zero before the epilogue.  M: compressed row-major sparse;
/// X, V, Y: row-major n x r blocks (Y must not alias X or V; it may be the U of `Add`).
/// With `per_column`, `diag` and `mask` are row-major n x r arrays too: entry (i, c)
/// has its own diagonal and mask (systems with different anchors, multiplied in one
/// pass over M).  With `parallel` and TBB, rows are split into blocks handled by
/// different threads; every output row is summed by one thread in a fixed order, so
/// the result is bitwise identical to the sequential one.
template <class Epilogue>
void sparse_times_block_then(const Csr_view& M, const double* X, double* Y, Eigen::Index r,
                             bool parallel, const double* diag, const char* mask,
                             const double* V, bool per_column, const Epilogue& epilogue)
{
  if (V == nullptr) V = X;
  if (r == 1) per_column = false; // the same layout
  const Eigen::Index n = M.rows;
  auto rows = [=, &M, &epilogue](Eigen::Index b, Eigen::Index e) {
    switch (r) {
    case 1:
      sparse_rows<1>(M, X, Y, r, b, e, diag, mask, V, false, epilogue);
      return;
    case 2:
      sparse_rows<2>(M, X, Y, r, b, e, diag, mask, V, per_column, epilogue);
      return;
    case 3:
      sparse_rows<3>(M, X, Y, r, b, e, diag, mask, V, per_column, epilogue);
      return;
    default:
      sparse_rows<0>(M, X, Y, r, b, e, diag, mask, V, per_column, epilogue);
      return;
    }
  };
#ifdef CGAL_LINKED_WITH_TBB
  // in parallel when long, or short with long rows (Pᵀ: a few thousand coarse rows of
  // some 30 entries each)
  if (parallel && (n >= 8192 || (n >= 1024 && Eigen::Index(M.ptr[n]) >= 65536))) {
    tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, n, n >= 8192 ? 2048 : 512),
                      [&](const tbb::blocked_range<Eigen::Index>& R) { rows(R.begin(), R.end()); });
    return;
  }
#else
  (void)parallel;
#endif
  rows(0, n);
}

/// Y = M X (+ diag ∘ V), masked: `sparse_times_block_then()` with `Store`.
inline void sparse_times_block(const Csr_view& M, const double* X, double* Y, Eigen::Index r,
                               bool parallel, const double* diag = nullptr,
                               const char* mask = nullptr, const double* V = nullptr,
                               bool per_column = false)
{
  sparse_times_block_then(M, X, Y, r, parallel, diag, mask, V, per_column, Store());
}

inline void sparse_times_block(const Sp_row_matrix& M, const double* X, double* Y, Eigen::Index r,
                               bool parallel, const double* diag = nullptr,
                               const char* mask = nullptr, const double* V = nullptr)
{
  sparse_times_block(csr(M), X, Y, r, parallel, diag, mask, V);
}

inline void sparse_times_block(const Csr_view& M, const Row_block& X, Row_block& Y,
                               bool parallel, const double* diag = nullptr,
                               const char* mask = nullptr, const Row_block* V = nullptr,
                               bool per_column = false)
{
  Y.resize(M.rows, X.cols());
  sparse_times_block(M, X.data(), Y.data(), X.cols(), parallel, diag, mask,
                     V != nullptr ? V->data() : nullptr, per_column);
}

inline void sparse_times_block(const Sp_row_matrix& M, const Row_block& X, Row_block& Y,
                               bool parallel, const double* diag = nullptr,
                               const char* mask = nullptr, const Row_block* V = nullptr,
                               bool per_column = false)
{
  sparse_times_block(csr(M), X, Y, parallel, diag, mask, V, per_column);
}

/// \endcond

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_SPARSE_ROW_KERNELS_H
