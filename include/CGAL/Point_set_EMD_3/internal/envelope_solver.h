// SPDX-License-Identifier: GPL-3.0-or-later
//
// Envelope (biharmonic interpolation) and reconstruction solvers for a fixed
// point-set Laplacian L (paper: Eq. 9, Eq. 18-19, Eq. 11-12).
// Internal header: users never include it directly.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_ENVELOPE_SOLVER_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_ENVELOPE_SOLVER_H

#include <CGAL/assertions.h>
#include <CGAL/Point_set_EMD_3/internal/block_jacobi_smoother.h>
#include <CGAL/Point_set_EMD_3/internal/cpu_dispatch.h>
#include <CGAL/Point_set_EMD_3/internal/huge_pages.h>
#include <CGAL/Point_set_EMD_3/internal/locality.h>
#include <CGAL/Point_set_EMD_3/internal/sparse_cholesky.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/SparseCore>

#ifdef CGAL_LINKED_WITH_TBB
#  include <tbb/blocked_range.h>
#  include <tbb/parallel_for.h>
#  include <tbb/parallel_invoke.h>
#endif

#include <algorithm>
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
#  include <cstdio>
#endif
#include <chrono>
#include <cmath>
#include <cstddef>
#include <memory>
#include <stdexcept>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// \cond SKIP_IN_MANUAL

typedef Eigen::SparseMatrix<double, Eigen::RowMajor, int> Sp_row_matrix;
/// n x r block of vectors, row-major so that one sparse row meets all r columns at once.
typedef Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Row_block;

/// `target = value` without a copy: Eigen 3.4's SparseMatrix has no move operations, so
/// assigning a temporary copies its arrays into fresh memory (at 250k points, the
/// copies of L were a third of the page faults of `emd_smooth_point_set`).
template <class Sparse>
void assign_by_swap(Sparse& target, Sparse&& value)
{
  target.swap(value);
}

/// The arrays of a compressed row-major sparse matrix, not owned.  A compressed
/// column-major A has the arrays of Aᵀ in row-major storage, so its transpose can be
/// multiplied without a copy (`transposed_csr()`): at 1M points a copy of L costs about
/// 0.5 s in this VM, mostly page faults on the fresh memory.
struct Csr_view
{
  Eigen::Index rows = 0;
  const int* ptr = nullptr;
  const int* idx = nullptr;
  const double* val = nullptr;
};

inline Csr_view csr(const Sp_row_matrix& M)
{
  CGAL_assertion(M.isCompressed());
  return Csr_view{M.rows(), M.outerIndexPtr(), M.innerIndexPtr(), M.valuePtr()};
}

inline Csr_view transposed_csr(const Eigen::SparseMatrix<double, Eigen::ColMajor, int>& A)
{
  CGAL_assertion(A.isCompressed());
  return Csr_view{A.cols(), A.outerIndexPtr(), A.innerIndexPtr(), A.valuePtr()};
}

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
  if(R > 0) r = R;
  for(Eigen::Index i = b; i < e; ++i) {
    const bool row_masked = mask != nullptr && !per_column && mask[i];
    for(Eigen::Index c0 = 0; c0 < r; c0 += W) {
      const Eigen::Index nc = (R > 0) ? R : std::min<Eigen::Index>(W, r - c0);
      double s[W];
      for(int c = 0; c < W; ++c) s[c] = 0.;
      if(!row_masked) {
        for(int p = ptr[i]; p < ptr[i + 1]; ++p) {
          const double v = val[p];
          const double* x = X + Eigen::Index(idx[p]) * r + c0;
          for(Eigen::Index c = 0; c < nc; ++c) s[c] += v * x[c];
        }
        if(diag != nullptr)
          for(Eigen::Index c = 0; c < nc; ++c)
            s[c] += diag[per_column ? i * r + c0 + c : i] * V[i * r + c0 + c];
        if(mask != nullptr && per_column)
          for(Eigen::Index c = 0; c < nc; ++c)
            if(mask[i * r + c0 + c]) s[c] = 0.;
      }
      for(Eigen::Index c = 0; c < nc; ++c) Y[i * r + c0 + c] = epilogue(i * r + c0 + c, s[c]);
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
  if(has_avx2_fma()) {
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
  if(V == nullptr) V = X;
  if(r == 1) per_column = false; // the same layout
  const Eigen::Index n = M.rows;
  auto rows = [=, &M, &epilogue](Eigen::Index b, Eigen::Index e) {
    switch(r) {
    case 1: sparse_rows<1>(M, X, Y, r, b, e, diag, mask, V, false, epilogue); return;
    case 2: sparse_rows<2>(M, X, Y, r, b, e, diag, mask, V, per_column, epilogue); return;
    case 3: sparse_rows<3>(M, X, Y, r, b, e, diag, mask, V, per_column, epilogue); return;
    default: sparse_rows<0>(M, X, Y, r, b, e, diag, mask, V, per_column, epilogue); return;
    }
  };
#ifdef CGAL_LINKED_WITH_TBB
  // in parallel when long, or short with long rows (Pᵀ: a few thousand coarse rows of
  // some 30 entries each)
  if(parallel && (n >= 8192 || (n >= 1024 && Eigen::Index(M.ptr[n]) >= 65536))) {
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

/// The vector operations of `block_conjugate_gradient()` run over fixed chunks of this
/// many rows, in parallel when asked; a dot product is the sum, in chunk order, of
/// per-chunk sums (each in four partial sums over the rows i mod 4). The chunks do not
/// depend on the number of threads or of columns, so neither do the results: a column
/// of an n x r block gives bitwise the value of the same data in an n x 1 block, with
/// either concurrency tag (Eigen's vectorised dot product depends on the layout).
constexpr Eigen::Index cg_row_chunk = 4096;

inline Eigen::Index cg_chunks(Eigen::Index n) { return (n + cg_row_chunk - 1) / cg_row_chunk; }

/// Calls `body(b, e)` for the rows [b, e) of every chunk of n rows; in parallel when
/// `parallel` and TBB is linked (`for_each_chunk()` over the chunks).
template <class Body>
void for_each_row_chunk(Eigen::Index n, bool parallel, const Body& body)
{
  for_each_chunk(std::size_t(cg_chunks(n)), 1, parallel, [&](std::size_t c0, std::size_t c1) {
    for(std::size_t ch = c0; ch < c1; ++ch)
      body(Eigen::Index(ch) * cg_row_chunk, std::min(n, Eigen::Index(ch + 1) * cg_row_chunk));
  });
}

// Σ_{i in [b, e)} x[i ra] y[i rb] in four partial sums (rows i mod 4).
inline double strided_dot(const double* x, Eigen::Index ra, const double* y, Eigen::Index rb,
                          Eigen::Index b, Eigen::Index e)
{
  double s[4] = {0., 0., 0., 0.};
  Eigen::Index i = b;
  for(; i + 4 <= e; i += 4)
    for(int t = 0; t < 4; ++t) s[t] += x[(i + t) * ra] * y[(i + t) * rb];
  for(; i < e; ++i) s[i % 4] += x[i * ra] * y[i * rb];
  return (s[0] + s[1]) + (s[2] + s[3]);
}

/// Σ_i A(i, a) B(i, b), summed as described at `cg_row_chunk`.
inline double column_dot(const Row_block& A, Eigen::Index a, const Row_block& B, Eigen::Index b)
{
  double sum = 0.; // sequentially, the chunks come in order
  for_each_row_chunk(A.rows(), false, [&](Eigen::Index first, Eigen::Index end) {
    sum += strided_dot(A.data() + a, A.cols(), B.data() + b, B.cols(), first, end);
  });
  return sum;
}

inline double column_norm(const Row_block& A, Eigen::Index c)
{
  return std::sqrt(column_dot(A, c, A, c));
}

/// What `block_conjugate_gradient()` did, over all columns (the `PCG_report` part: the
/// largest iteration count and relative residual) and per column.
struct Block_PCG_report : PCG_report
{
  std::vector<int> column_iterations;
  std::vector<double> column_residuals; ///< ||b_c − A x_c|| / ||b_c|| (recursive residual)
  std::vector<char> column_converged;
  /// Per column, the CG coefficients α_j = (r_j, z_j) / (p_j, A p_j) and
  /// β_j = (r_{j+1}, z_{j+1}) / (r_j, z_j): the Lanczos process of M⁻¹A
  /// (`lanczos_ritz_values()`).
  std::vector<std::vector<double>> lanczos_alpha, lanczos_beta;
};

/// The Ritz values (ascending) of the preconditioned operator M⁻¹A after the PCG steps
/// of one column of a `Block_PCG_report`: the eigenvalues of the Lanczos tridiagonal
/// matrix T_jj = 1/α_j + β_{j-1}/α_{j-1}, T_{j,j+1} = √β_j / α_j.  Its extreme values
/// converge first to those of M⁻¹A; their ratio estimates the condition number that
/// sets the iteration count (a diagnostic of the preconditioner; empty when fewer
/// than two steps were made or a coefficient is not finite).
inline Eigen::VectorXd lanczos_ritz_values(const std::vector<double>& alpha, const std::vector<double>& beta)
{
  const Eigen::Index m = Eigen::Index(std::min(alpha.size(), beta.size() + 1));
  if(m < 2)
    return Eigen::VectorXd();
  Eigen::VectorXd diag(m), off(m - 1);
  for(Eigen::Index j = 0; j < m; ++j)
    diag[j] = 1. / alpha[std::size_t(j)] + (j > 0 ? beta[std::size_t(j - 1)] / alpha[std::size_t(j - 1)] : 0.);
  for(Eigen::Index j = 0; j + 1 < m; ++j)
    off[j] = std::sqrt(beta[std::size_t(j)]) / alpha[std::size_t(j)];
  if(!diag.allFinite() || !off.allFinite()) // a breakdown (α = 0): no estimate
    return Eigen::VectorXd();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es;
  es.computeFromTridiagonal(diag, off, Eigen::EigenvaluesOnly);
  return es.info() == Eigen::Success ? Eigen::VectorXd(es.eigenvalues()) : Eigen::VectorXd();
}

// Adds, in chunk order, the per-chunk sums `partial` (chunks x r, row-major) of the
// columns that `active` selects into `sums` (size r, zeroed first).
inline void sum_chunks(const std::vector<double>& partial, Eigen::Index r, const std::vector<char>& active,
                       std::vector<double>& sums)
{
  sums.assign(std::size_t(r), 0.);
  const std::size_t nch = partial.size() / std::size_t(std::max<Eigen::Index>(r, 1));
  for(std::size_t ch = 0; ch < nch; ++ch)
    for(Eigen::Index c = 0; c < r; ++c)
      if(active[std::size_t(c)]) sums[std::size_t(c)] += partial[ch * std::size_t(r) + std::size_t(c)];
}

// The dot products of the columns of A and B that `active` selects, each as `column_dot()`.
inline void column_dots(const Row_block& A, const Row_block& B, const std::vector<char>& active,
                        std::vector<double>& dots, bool parallel = false)
{
  const Eigen::Index n = A.rows(), r = A.cols();
  std::vector<double> partial(std::size_t(cg_chunks(n) * r), 0.);
  for_each_row_chunk(n, parallel, [&](Eigen::Index b, Eigen::Index e) {
    const std::size_t ch = std::size_t(b / cg_row_chunk);
    for(Eigen::Index c = 0; c < r; ++c)
      if(active[std::size_t(c)])
        partial[ch * std::size_t(r) + std::size_t(c)] = strided_dot(A.data() + c, r, B.data() + c, r, b, e);
  });
  sum_chunks(partial, r, active, dots);
}

// The CG step of the columns c that `active` selects: x += α_c p, r −= α_c q; returns
// their ||r||² in `squared_norms`, summed as `column_dot(R, c, R, c)` (chunk by chunk,
// right after the chunk's update, while it is in cache).
inline void cg_update_columns(Row_block& X, Row_block& R, const Row_block& P, const Row_block& Q,
                              const std::vector<double>& alpha, const std::vector<char>& active,
                              std::vector<double>& squared_norms, bool parallel = false)
{
  const Eigen::Index n = X.rows(), r = X.cols();
  std::vector<double> partial(std::size_t(cg_chunks(n) * r), 0.);
  for_each_row_chunk(n, parallel, [&](Eigen::Index b, Eigen::Index e) {
    const std::size_t ch = std::size_t(b / cg_row_chunk);
    for(Eigen::Index c = 0; c < r; ++c) {
      if(!active[std::size_t(c)]) continue;
      const double a = alpha[std::size_t(c)];
      double* x = X.data() + c;
      double* res = R.data() + c;
      const double* p = P.data() + c;
      const double* q = Q.data() + c;
      for(Eigen::Index i = b; i < e; ++i) {
        x[i * r] += a * p[i * r];
        res[i * r] -= a * q[i * r];
      }
      partial[ch * std::size_t(r) + std::size_t(c)] = strided_dot(res, r, res, r, b, e);
    }
  });
  sum_chunks(partial, r, active, squared_norms);
}

// P = Z + β_c P for the columns c that `active` selects.
inline void cg_direction_columns(Row_block& P, const Row_block& Z, const std::vector<double>& beta,
                                 const std::vector<char>& active, bool parallel = false)
{
  const Eigen::Index n = P.rows(), r = P.cols();
  for_each_row_chunk(n, parallel, [&](Eigen::Index b, Eigen::Index e) {
    for(Eigen::Index c = 0; c < r; ++c) {
      if(!active[std::size_t(c)]) continue;
      const double bc = beta[std::size_t(c)];
      double* p = P.data() + c;
      const double* z = Z.data() + c;
      for(Eigen::Index i = b; i < e; ++i) p[i * r] = z[i * r] + bc * p[i * r];
    }
  });
}

/// Conjugate gradient on the r columns of B at once (r independent PCG recurrences that
/// share the operator and preconditioner applications).  `apply_A(const Row_block&,
/// Row_block&)`, `apply_P(const Row_block&, Row_block&, const std::vector<char>& active)`
/// (`active[c]`: column c has not stopped yet; the others are zero and may be skipped);
/// both must be linear, act on each column independently and map a zero column to a
/// zero column.  Column c stops when ||b_c − A x_c|| <= tolerances[c] ||b_c||.  Every
/// column follows exactly the arithmetic of a one-column call (its reductions are
/// `column_dot()`, whose summation order does not depend on the number of columns).
/// With `parallel`, the vector operations run in parallel (the same arithmetic).
template <class ApplyA, class ApplyP>
Block_PCG_report block_conjugate_gradient(ApplyA&& apply_A, ApplyP&& apply_P, const Row_block& B,
                                          Row_block& X, const std::vector<double>& tolerances,
                                          int max_iterations, bool parallel = false)
{
  Block_PCG_report rep;
  const Eigen::Index n = B.rows(), r = B.cols();
  const std::size_t nr = std::size_t(r);
  CGAL_assertion(tolerances.size() == nr);
  if(X.rows() != n || X.cols() != r) X = Row_block::Zero(n, r);
  std::vector<double> bn(nr), rn(nr), rz(nr), dots, alpha(nr, 0.), beta(nr, 0.), rn2;
  std::vector<char> done(nr, 0), active(nr, 0);
  rep.column_iterations.assign(nr, 0);
  rep.lanczos_alpha.assign(nr, {});
  rep.lanczos_beta.assign(nr, {});
  Row_block R, Z, P, Q;
  for(Row_block* M : {&R, &Z, &P, &Q}) resize_on_huge_pages(*M, n, r);
  apply_A(X, Q);
  R = B - Q;
  int n_done = 0;
  for(Eigen::Index c = 0; c < r; ++c) {
    bn[c] = column_norm(B, c);
    rn[c] = column_norm(R, c);
    if(bn[c] == 0.) { X.col(c).setZero(); rn[c] = 0.; }
    if(rn[c] <= tolerances[c] * bn[c]) { done[c] = 1; ++n_done; R.col(c).setZero(); }
  }
  auto set_active = [&] {
    for(std::size_t c = 0; c < nr; ++c) active[c] = !done[c];
  };
  if(n_done < r) {
    set_active();
    apply_P(R, Z, active);
    P = Z;
    column_dots(R, Z, active, rz, parallel);
    for(int it = 0; it < max_iterations && n_done < r; ++it) {
      apply_A(P, Q);
      set_active();
      column_dots(P, Q, active, dots, parallel);
      for(std::size_t c = 0; c < nr; ++c) {
        if(!active[c]) continue;
        if(!(dots[c] > 0.)) { // loss of positive definiteness: give up on this column
          done[c] = 2; ++n_done; active[c] = 0;
          R.col(Eigen::Index(c)).setZero(); P.col(Eigen::Index(c)).setZero();
          continue;
        }
        alpha[c] = rz[c] / dots[c];
        rep.lanczos_alpha[c].push_back(alpha[c]);
      }
      cg_update_columns(X, R, P, Q, alpha, active, rn2, parallel);
      for(std::size_t c = 0; c < nr; ++c) {
        if(!active[c]) continue;
        rn[c] = std::sqrt(rn2[c]);
        rep.column_iterations[c] = it + 1;
        if(rn[c] <= tolerances[c] * bn[c]) {
          done[c] = 1; ++n_done;
          R.col(Eigen::Index(c)).setZero(); P.col(Eigen::Index(c)).setZero();
        }
      }
      if(n_done == r) break;
      set_active();
      apply_P(R, Z, active);
      column_dots(R, Z, active, dots, parallel);
      for(std::size_t c = 0; c < nr; ++c) {
        if(!active[c]) continue;
        beta[c] = dots[c] / rz[c];
        rep.lanczos_beta[c].push_back(beta[c]);
        rz[c] = dots[c];
      }
      cg_direction_columns(P, Z, beta, active, parallel);
    }
  }
  rep.converged = true;
  rep.column_residuals.assign(nr, 0.);
  rep.column_converged.assign(nr, 0);
  for(std::size_t c = 0; c < nr; ++c) {
    rep.column_converged[c] = (done[c] == 1);
    rep.column_residuals[c] = (bn[c] > 0.) ? rn[c] / bn[c] : 0.;
    rep.converged = rep.converged && rep.column_converged[c];
    rep.relative_residual = std::max(rep.relative_residual, rep.column_residuals[c]);
    rep.iterations = std::max(rep.iterations, rep.column_iterations[c]);
  }
  return rep;
}

/// The same tolerance for every column.
template <class ApplyA, class ApplyP>
Block_PCG_report block_conjugate_gradient(ApplyA&& apply_A, ApplyP&& apply_P, const Row_block& B,
                                          Row_block& X, double tolerance, int max_iterations,
                                          bool parallel = false)
{
  return block_conjugate_gradient(apply_A, apply_P, B, X,
                                  std::vector<double>(std::size_t(B.cols()), tolerance),
                                  max_iterations, parallel);
}

/// Runs `a` and `b`, concurrently when `concurrent` and TBB is linked.
template <class A, class B>
void run_concurrently(bool concurrent, A&& a, B&& b)
{
#ifdef CGAL_LINKED_WITH_TBB
  if(concurrent) {
    tbb::parallel_invoke(a, b);
    return;
  }
#else
  (void)concurrent;
#endif
  a();
  b();
}

/// Settings of the two-level preconditioner (see `Envelope_strategy::PCG_two_level`).
struct Two_level_settings
{
  /// Aggregates are the points within `coarsening_hops` kNN hops of a seed.
  /// (2 with round aggregates and the linear coarse space: about 13 points per coarse
  /// unknown at k = 15; measured at 166k points, it beat 1 hop (4x more coarse unknowns,
  /// slower coarse solves) and 3 hops (more iterations).)
  int coarsening_hops = 2;
  /// A point becomes a seed only if none of its neighbours is aggregated yet
  /// (larger, rounder aggregates, fewer coarse unknowns).  Needed with the Morton
  /// order: without it, seeds visited in memory order are adjacent and the
  /// aggregates small.
  bool round_aggregates = true;
  /// Jacobi smoothing passes of the tentative prolongation (by L).
  int prolongation_smoothing = 1;
  /// With point coordinates given to the solver: every aggregate contributes, besides
  /// its indicator, the two tangent coordinates of its points (principal axes of the
  /// aggregate), so that the coarse space reproduces linear functions.  The biharmonic
  /// energy of piecewise constants is large; that of piecewise linears is not, which
  /// keeps the iteration counts low when the anchors are few.
  bool linear_coarse_space = true;
  /// Symmetric multiplicative (V-cycle) instead of additive combination.
  bool multiplicative = true;
  /// Jacobi damping.
  double jacobi_damping = 0.7;
  /// Solvers given the point coordinates (Morton order): the V-cycle smooths with the
  /// block-Jacobi smoother on blocks of this many consecutive points
  /// (`Block_jacobi_smoother`) instead of point Jacobi; 0 or 1: point Jacobi.
  int smoother_block_size = 24;
  /// Largest damping of the block-Jacobi smoother; `build_block_smoother()` lowers it
  /// to 1.8 / λ̂ when the estimated largest eigenvalue λ̂ of B⁻¹A (A = LᵀL, or
  /// LᵀL + τ²I for the reconstruction) asks for it.
  double block_damping = 0.8;
  /// The coarse solves use a single-precision copy of the coarse factor
  /// (`Sparse_cholesky::set_single_precision_solves()`).  Measured on the 10-IMF rows
  /// of Table 1 (trace build, both envelopes of levels 1-9): coarse solves 0.57 -> 0.37 s
  /// at 69827 points, 0.087 -> 0.031 s at 16805 (CHOLMOD makes two BLAS-2 calls per
  /// supernode and substitution; its small supernodes dominate there), the same 1311
  /// PCG iterations.  `Reconstruction_solver_options` turns it off: its solves have
  /// three columns, which CHOLMOD takes in one pass over the factor (not measured).
  bool single_precision_coarse_solves = true;
  /// Parallel sparse products with TBB (when CGAL_LINKED_WITH_TBB is defined); every
  /// output entry is summed by one thread in a fixed order: results do not depend on
  /// the number of threads.
  bool parallel = true;
};

/// Two-level preconditioner for  Ã = (LᵀL + diag(d)) restricted to the free points
/// (anchors: rows/columns removed).  Coarse space: smoothed aggregation over a graph
/// (the kNN graph).  The coarse operator PᵀLᵀLP, PᵀP and the symbolic analysis of the
/// coarse Cholesky factor (on the union pattern, explicit zeros kept) are computed once
/// by `build()`; `set_anchors()` only corrects the values for the anchors:
///   P̂ᵀÃP̂ = PᵀAP − (ZP)ᵀ(ZAP) − (ZAP)ᵀ(ZP) + (ZP)ᵀ(ZAZᵀ)(ZP) + Pᵀ diag(d) P
/// (Z = anchor selector, d = 0 on anchors), then factorises numerically.
class Two_level_preconditioner
{
public:
  typedef Eigen::SparseMatrix<double, Eigen::ColMajor, int> SpMat;

  /// `adj_ptr` (size n+1) / `adj`: the aggregation graph in CSR form.
  /// `points` (size n, or nullptr): coordinates for `linear_coarse_space`.
  bool build(const SpMat& L, const std::vector<std::size_t>& adj_ptr,
             const std::vector<Neighbor_index>& adj, const Two_level_settings& settings,
             const std::vector<Eigen::Vector3d>* points = nullptr)
  {
    m_settings = settings;
    const Eigen::Index n = L.rows();
    m_n = n;
    m_blocks = Block_jacobi_smoother(); // `build_block_smoother()` may follow
    m_block_lambda = 0.;
    if(points != nullptr && Eigen::Index(points->size()) != n) points = nullptr;
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    const auto tb0 = std::chrono::steady_clock::now();
#endif
    SpMat P = aggregate_and_smooth(L, adj_ptr, adj, settings.linear_coarse_space ? points : nullptr);
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    const auto tb1 = std::chrono::steady_clock::now();
    std::fprintf(stderr, "build: aggregate+smooth %.3f s\n", std::chrono::duration<double>(tb1 - tb0).count());
#endif
    m_P.swap(P); // swap, not assignment: Eigen 3.4's SparseMatrix has no move operations
    convert_storage_order(m_P, m_Pr);
    assign_by_swap(m_Pt, Sp_row_matrix(m_P.transpose()));
    const SpMat C = L * m_P;
    convert_storage_order(C, m_Cr);
    const Eigen::Index nc = m_P.cols();
    const SpMat base = SpMat(C.transpose() * C);
    const SpMat ptp = SpMat(m_P.transpose() * m_P);
    SpMat I(nc, nc);
    I.setIdentity();
    SpMat patt = SpMat(base.cwiseAbs() + ptp.cwiseAbs() + I);
    m_pattern = SpMat(patt.triangularView<Eigen::Upper>());
    m_pattern.makeCompressed();
    m_base.assign(std::size_t(m_pattern.nonZeros()), 0.);
    m_ptp.assign(m_base.size(), 0.);
    bool ok = scatter(base, 1., m_base, false) && scatter(ptp, 1., m_ptp, false);
    m_diag_pos.resize(std::size_t(nc));
    for(Eigen::Index j = 0; j < nc; ++j) m_diag_pos[std::size_t(j)] = find(j, j);
    m_work[0] = Workspace();
    m_work[1] = Workspace();
    m_work[0].matrix = m_pattern;
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    const auto tb2 = std::chrono::steady_clock::now();
    std::fprintf(stderr, "build: products+pattern %.3f s\n", std::chrono::duration<double>(tb2 - tb1).count());
#endif
    m_built = ok && analyze_coarse_pattern(m_pattern, m_work[0].coarse);
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    std::fprintf(stderr, "build: analysis %.3f s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - tb2).count());
#endif
    m_work[0].coarse.set_single_precision_solves(m_settings.single_precision_coarse_solves);
    m_work[0].ready = m_built;
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    std::fprintf(stderr, "coarse n %ld, pattern nnz %ld, factor nnz %.0f, flops %.3g; build total %.3f s\n", long(nc), long(m_pattern.nonZeros()), m_work[0].coarse.factor_nonzeros(), m_work[0].coarse.factor_flops(), std::chrono::duration<double>(std::chrono::steady_clock::now() - tb0).count());
#endif
    return m_built;
  }

  /// Prepares workspace `slot` (0 or 1): each has its own coarse factor and work
  /// vectors: the two columns of a block solve (different anchors) are set up and
  /// corrected concurrently.
  bool prepare_workspace(int slot)
  {
    if(!m_built || slot < 0 || slot > 1) return false;
    Workspace& w = m_work[slot];
    if(w.ready) return true;
    w.matrix = m_pattern;
    w.ready = w.coarse.copy_analysis(m_work[0].coarse, m_pattern);
    return w.ready;
  }

  /// Coarse matrix for the anchor set (`is_anchor`, size n) and the free diagonal `d`
  /// (size n, or empty for zero); numeric factorisation.  `L`: the matrix given to build().
  /// Concurrent calls must use different workspaces (`prepare_workspace()`).
  bool set_anchors(const SpMat& L, const std::vector<char>& is_anchor, const Eigen::VectorXd& d,
                   int slot = 0)
  {
    if(!prepare_workspace(slot)) return false;
    if(m_blocks.built()) m_blocks.set_anchors(is_anchor, d, slot);
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    const auto ts0 = std::chrono::steady_clock::now();
#endif
    std::vector<double> vals = m_base;
    const Eigen::Index n = m_n, nc = m_P.cols();
    std::vector<int> anchors;
    for(Eigen::Index i = 0; i < n; ++i)
      if(is_anchor[std::size_t(i)]) anchors.push_back(int(i));
    const Eigen::Index na = Eigen::Index(anchors.size());
    bool ok = true;
    if(na > 0) {
      // Lᴧ: the columns of L at the anchors (n x na); Pa = ZP (na x nc)
      std::vector<Eigen::Triplet<double, int>> T;
      T.reserve(std::size_t(L.nonZeros() / std::max<Eigen::Index>(1, n) + 1) * anchors.size());
      for(Eigen::Index a = 0; a < na; ++a)
        for(SpMat::InnerIterator it(L, anchors[std::size_t(a)]); it; ++it)
          T.emplace_back(int(it.row()), int(a), it.value());
      SpMat LA(n, na);
      LA.setFromTriplets(T.begin(), T.end());
      T.clear();
      for(Eigen::Index a = 0; a < na; ++a)
        for(Sp_row_matrix::InnerIterator it(m_Pr, anchors[std::size_t(a)]); it; ++it)
          T.emplace_back(int(a), int(it.col()), it.value());
      Sp_row_matrix Pa(na, nc);
      Pa.setFromTriplets(T.begin(), T.end());
      const Sp_row_matrix LAt = LA.transpose();        // na x n
      const Sp_row_matrix G = LAt * m_Cr;               // ZAP = LᴧᵀLP, na x nc
      const Sp_row_matrix H = LAt * Sp_row_matrix(LA);  // ZAZᵀ, na x na
      const Sp_row_matrix PaT = Pa.transpose();         // nc x na
      const Sp_row_matrix X = PaT * G;                  // (ZP)ᵀ(ZAP)
      const Sp_row_matrix HPa = H * Pa;
      const Sp_row_matrix Y = PaT * HPa;                // (ZP)ᵀ(ZAZᵀ)(ZP)
      ok = ok && scatter_rows(X, -1., vals, true) && scatter_rows(Y, 1., vals, false);
    }
    if(d.size() == n && d.cwiseAbs().maxCoeff() > 0.) {
      std::vector<Eigen::Triplet<double, int>> T;
      Eigen::Index nd = 0;
      for(Eigen::Index i = 0; i < n; ++i) {
        if(is_anchor[std::size_t(i)] || !(d[i] > 0.)) continue;
        const double s = std::sqrt(d[i]);
        for(Sp_row_matrix::InnerIterator it(m_Pr, i); it; ++it)
          T.emplace_back(int(nd), int(it.col()), s * it.value());
        ++nd;
      }
      Sp_row_matrix Pd(nd, nc);
      Pd.setFromTriplets(T.begin(), T.end());
      const Sp_row_matrix PdT = Pd.transpose();
      const Sp_row_matrix W = PdT * Pd;
      ok = ok && scatter_rows(W, 1., vals, false);
    }
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    const auto ts1 = std::chrono::steady_clock::now();
#endif
    if(!ok) return false; // cannot happen: the pattern contains every product's pattern
    // coarse unknowns whose aggregate lies entirely in Λ: decoupled, unit-scaled diagonal
    std::vector<char> empty(std::size_t(nc), 1);
    for(Eigen::Index j = 0; j < nc; ++j)
      for(SpMat::InnerIterator it(m_P, j); it; ++it)
        if(!is_anchor[std::size_t(it.row())] && it.value() != 0.) { empty[std::size_t(j)] = 0; break; }
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    const auto ts2 = std::chrono::steady_clock::now();
    const bool done = finish(vals, &empty, m_work[slot]);
    std::fprintf(stderr, "set_anchors(slot %d, %ld anchors): corrections %.3f s, empty scan %.3f s, finish %.3f s\n", slot, long(na),
                 std::chrono::duration<double>(ts1 - ts0).count(), std::chrono::duration<double>(ts2 - ts1).count(),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - ts2).count());
    return done;
#else
    return finish(vals, &empty, m_work[slot]);
#endif
  }

  /// Coarse matrix Pᵀ(LᵀL + s I)P (no anchors); numeric factorisation.
  bool set_shift(double s)
  {
    if(!m_built) return false;
    std::vector<double> vals = m_base;
    for(std::size_t t = 0; t < vals.size(); ++t) vals[t] += s * m_ptp[t];
    return finish(vals, nullptr, m_work[0]);
  }

  /// out = M⁻¹ R.  `apply_A` applies the fine operator (masked), `inv_diag` its inverse
  /// diagonal (zero on anchors), `mask` (or nullptr) the anchors.  With the block
  /// smoother (`build_block_smoother()`) and no mask (the reconstruction), the V-cycle
  /// smooths with its anchor-free blocks; with a mask, with point Jacobi.
  template <class ApplyA>
  void apply(const Row_block& R, Row_block& out, ApplyA&& apply_A, const Eigen::VectorXd& inv_diag,
             const char* mask, int slot = 0)
  {
    Workspace& w = m_work[slot];
    const double om = m_settings.jacobi_damping;
    if(!m_settings.multiplicative) {
      out.noalias() = (om * inv_diag).asDiagonal() * R;
      coarse_correct(R, out, mask, w);
      return;
    }
    // symmetric V-cycle: pre-smooth, coarse correction, post-smooth (the blocks exist
    // only for the multiplicative form)
    const bool blocks = m_blocks.built() && mask == nullptr;
    if(blocks) {
      out.resize(R.rows(), R.cols());
      m_blocks.apply_base(R, out, m_block_damping, false);
    } else {
      out.noalias() = (om * inv_diag).asDiagonal() * R;
    }
    apply_A(out, w.w1);
    w.w2 = R - w.w1;
    coarse_correct(w.w2, out, mask, w);
    apply_A(out, w.w1);
    w.w2 = R - w.w1;
    if(blocks)
      m_blocks.apply_base(w.w2, out, m_block_damping, true);
    else
      out.noalias() += (om * inv_diag).asDiagonal() * w.w2;
  }

  /// `apply()` for one or two systems at once, one per column of R (n x r, r <= 2): the
  /// upper and lower envelopes of a sifting step.  `inv_diag` (n x r) and `mask` (n x r,
  /// row-major) are per column; column c is corrected with the coarse factor of
  /// workspace c when `coarse[c]` (`set_anchors(..., c)` made it).  A column gets
  /// bitwise the same value as alone; the fine and prolongation products read their
  /// matrices once for both columns.  With the block smoother, a column without a coarse
  /// factor comes back zero (the caller smooths it with point Jacobi).
  template <class ApplyAThen>
  void apply_block(const Row_block& R, Row_block& out, ApplyAThen&& apply_A_then,
                   const Row_block& inv_diag, const char* mask, const bool coarse[2])
  {
    Workspace& w = m_work[0];
    const double om = m_settings.jacobi_damping;
    // pre-smoothing: ωB⁻¹R with the blocks (which exist only for the multiplicative
    // form; columns without a coarse factor are zero, the caller smooths them with
    // point Jacobi), else ωD⁻¹R
    const bool blocks = m_blocks.built();
    if(blocks) {
      out.resize(R.rows(), R.cols());
      for(Eigen::Index c = 0; c < R.cols(); ++c)
        if(!coarse[c]) out.col(c).setZero();
      m_blocks.apply(R, out, m_block_damping, false, coarse);
    } else {
      out.noalias() = (om * inv_diag).cwiseProduct(R);
    }
    if(!m_settings.multiplicative) {
      coarse_correct_pair(R, out, mask, coarse);
      return;
    }
    apply_A_then(out, w.w2, Residual{R.data()});                          // R − A out
    coarse_correct_pair(w.w2, out, mask, coarse);
    // post-smoothing
    if(blocks) {
      apply_A_then(out, w.w2, Residual{R.data()});
      m_blocks.apply(w.w2, out, m_block_damping, true, coarse);
    } else {
      apply_A_then(out, w.w2, Jacobi_step{out.data(), inv_diag.data(), om, R.data()});
      out.swap(w.w2);
    }
  }

  /// Replaces point Jacobi in `apply_block()` and `apply()` by the block-Jacobi smoother
  /// on blocks of `block_size` consecutive points of L (n x n; `Lrows`: its rows),
  /// for the operator LᵀL + shift I (`apply_block()`: shift 0, the anchors and the
  /// diagonal per call; `apply()`: the reconstruction's τ²).  The damping is
  /// `Two_level_settings::block_damping`, lowered to 1.8 / λ̂ if needed, where λ̂ is the
  /// largest eigenvalue of B⁻¹(LᵀL + shift I) estimated by 20 power iterations (the
  /// smoothing steps of the V-cycle must satisfy ω λmax < 2 for the preconditioner to
  /// stay positive definite).  Returns false (and keeps point Jacobi) if a block cannot
  /// be factorised or the estimate fails.
  bool build_block_smoother(const SpMat& L, const Csr_view& Lrows, int block_size, double shift = 0.)
  {
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    const auto tb0 = std::chrono::steady_clock::now();
#endif
    m_blocks = Block_jacobi_smoother();
    m_block_lambda = 0.;
    if(!m_settings.multiplicative) return false; // the additive form keeps point Jacobi
    if(!m_blocks.build(L, Lrows.ptr, Lrows.idx, Lrows.val, block_size, m_settings.parallel, shift)) {
      m_blocks = Block_jacobi_smoother();
      return false;
    }
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    const auto tb1 = std::chrono::steady_clock::now();
#endif
    const double lambda = estimate_block_lambda_max(L, Lrows, shift);
    if(!(lambda > 0.) || !std::isfinite(lambda)) {
      m_blocks = Block_jacobi_smoother();
      return false;
    }
    m_block_lambda = lambda;
    m_block_damping = std::min(m_settings.block_damping, 1.8 / lambda);
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    std::fprintf(stderr, "block smoother: blocks of %d, lambda_max(B^-1 A) ~ %.3f, damping %.3f; blocks %.3f s, estimate %.3f s\n",
                 m_blocks.block_size(), lambda, m_block_damping, std::chrono::duration<double>(tb1 - tb0).count(),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - tb1).count());
#endif
    return true;
  }
  bool uses_block_smoother() const { return m_blocks.built(); }
  double block_damping() const { return m_block_damping; }
  /// λ̂ of `build_block_smoother()` (0 if not estimated).
  double block_lambda_max() const { return m_block_lambda; }

  Eigen::Index coarse_size() const { return m_P.cols(); }
  const SpMat& prolongation() const { return m_P; }
  bool built() const { return m_built; }
  const Sparse_cholesky& coarse_cholesky() const { return m_work[0].coarse; }
  /// The upper triangle of the coarse matrices' common pattern.
  const SpMat& coarse_pattern() const { return m_pattern; }

  /// About the PCG iteration count of one envelope (30-45 measured on the Table 1 clouds).
  static constexpr double coarse_solves_per_factorisation = 35.;

  /// The arithmetic of one numeric factorisation of `chol` and of the
  /// `coarse_solves_per_factorisation` solves that follow it (4 flops per factor entry
  /// each); -1 if the backend does not say.
  static double coarse_factor_cost(const Sparse_cholesky& chol)
  {
    const double fl = chol.factor_flops(), lnz = chol.factor_nonzeros();
    if(!(fl >= 0.) || !(lnz >= 0.)) return -1.;
    return fl + coarse_solves_per_factorisation * 4. * lnz;
  }

private:
  // The per-solve state: coarse matrix values and factor, work vectors.
  struct Workspace
  {
    SpMat matrix; // the coarse pattern with this solve's values
    Sparse_cholesky coarse{Cholesky_ordering::Automatic};
    bool ready = false;
    Row_block w1, w2, w3, wc;
    Eigen::MatrixXd bc, xc;
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    double trace_p = 0, trace_c = 0;
#endif
  };

  // out += mask(P Ac⁻¹ Pᵀ W); W vanishes on the anchors, so PᵀW = P̂ᵀW.
  void coarse_correct(const Row_block& W, Row_block& out, const char* mask, Workspace& w)
  {
    const bool par = m_settings.parallel;
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    auto t0 = std::chrono::steady_clock::now();
#endif
    sparse_times_block(m_Pt, W, w.wc, par);
    w.bc = w.wc; // column-major copy for the coarse solve
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    auto t1 = std::chrono::steady_clock::now();
#endif
    if(!w.coarse.solve(w.bc, w.xc) || w.xc.rows() != w.bc.rows() || w.xc.cols() != w.bc.cols())
      w.xc = Eigen::MatrixXd::Zero(w.bc.rows(), w.bc.cols()); // no correction
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    auto t2 = std::chrono::steady_clock::now();
#endif
    w.wc = w.xc;
    sparse_times_block(m_Pr, w.wc, w.w3, par, nullptr, mask);
    out += w.w3;
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    auto t3 = std::chrono::steady_clock::now();
    w.trace_p += std::chrono::duration<double>(t1 - t0 + t3 - t2).count();
    w.trace_c += std::chrono::duration<double>(t2 - t1).count();
#endif
  }
  // coarse_correct() for the columns of W (at most two), column c with the factor of
  // workspace c (skipped when !coarse[c]); two coarse solves run concurrently.
  void coarse_correct_pair(const Row_block& W, Row_block& out, const char* mask, const bool coarse[2])
  {
    const bool par = m_settings.parallel;
    Workspace& w = m_work[0];
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    auto t0 = std::chrono::steady_clock::now();
#endif
    sparse_times_block(m_Pt, W, w.wc, par);
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    auto t1 = std::chrono::steady_clock::now();
#endif
    const Eigen::Index r = W.cols();
    CGAL_assertion(r <= 2);
    auto solve = [&](int c) {
      Workspace& wk = m_work[c];
      if(c >= r || !coarse[c]) return;
      wk.bc = w.wc.col(c);
      if(!wk.coarse.solve(wk.bc, wk.xc) || wk.xc.rows() != wk.bc.rows() || wk.xc.cols() != 1)
        wk.xc = Eigen::MatrixXd::Zero(wk.bc.rows(), 1); // no correction: PCG still converges, slower
    };
    run_concurrently(par && r == 2 && coarse[0] && coarse[1], [&] { solve(0); }, [&] { solve(1); });
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    auto t2 = std::chrono::steady_clock::now();
#endif
    for(int c = 0; c < int(r); ++c) {
      if(coarse[c]) w.wc.col(c) = m_work[c].xc.col(0);
      else w.wc.col(c).setZero();
    }
    // out += mask(P xc), in place
    sparse_times_block_then(csr(m_Pr), w.wc.data(), out.data(), r, par, nullptr, mask, nullptr, true,
                            Add{out.data()});
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    auto t3 = std::chrono::steady_clock::now();
    w.trace_p += std::chrono::duration<double>(t1 - t0 + t3 - t2).count();
    w.trace_c += std::chrono::duration<double>(t2 - t1).count();
#endif
  }

#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
public:
  // seconds in the prolongation products, coarse solves
  double trace_p() const { return m_work[0].trace_p + m_work[1].trace_p; }
  double trace_c() const { return m_work[0].trace_c + m_work[1].trace_c; }
private:
#endif

  bool finish(std::vector<double>& vals, const std::vector<char>* empty, Workspace& w)
  {
    const Eigen::Index nc = m_P.cols();
    double dmax = 0.;
    for(Eigen::Index j = 0; j < nc; ++j) dmax = std::max(dmax, vals[m_diag_pos[std::size_t(j)]]);
    if(!(dmax > 0.)) dmax = 1.;
    if(empty != nullptr) {
      const int* ptr = m_pattern.outerIndexPtr();
      const int* idx = m_pattern.innerIndexPtr();
      for(Eigen::Index j = 0; j < nc; ++j)
        for(int p = ptr[j]; p < ptr[j + 1]; ++p)
          if((*empty)[std::size_t(j)] || (*empty)[std::size_t(idx[p])])
            vals[std::size_t(p)] = (idx[p] == j) ? dmax : 0.;
    }
    for(Eigen::Index j = 0; j < nc; ++j) vals[m_diag_pos[std::size_t(j)]] += 1e-12 * dmax;
    std::copy(vals.begin(), vals.end(), w.matrix.valuePtr());
    return w.coarse.factorize(w.matrix);
  }

  /// Symbolic analysis of the coarse pattern with the cheaper of two orderings: the
  /// backend's default (CHOLMOD: AMD, with METIS tried only when AMD's factor needs at
  /// least 500 flops per entry and has 5 times the entries of the matrix; the coarse
  /// matrices measured need 140-440) and METIS nested dissection.  The coarse matrix
  /// is factorised twice per decomposition level and solved some 35 times per
  /// factorisation, so the choice is made on `coarse_factor_cost()`.  Measured on the
  /// Table 1 clouds (flops, factor entries):
  /// 16805 points AMD 1.77e7 / 129k, METIS 1.77e7 / 133k (AMD kept); 69827 points AMD
  /// 2.61e8 / 913k, METIS 2.05e8 / 857k; 165954 points AMD 1.30e9 / 2.97M, METIS
  /// 8.5e8 / 2.56M.  Without METIS (or with the Eigen fallback) the default stays.
  static bool analyze_coarse_pattern(const SpMat& pattern, Sparse_cholesky& chol)
  {
    chol = Sparse_cholesky(Cholesky_ordering::Automatic);
    if(!chol.analyze(pattern)) return false;
    const double cost_default = coarse_factor_cost(chol);
    if(!(cost_default > 0.)) return true;
    Sparse_cholesky metis(Cholesky_ordering::METIS);
    if(metis.analyze(pattern)) {
      const double cost_metis = coarse_factor_cost(metis);
      if(cost_metis > 0. && cost_metis < cost_default) chol = std::move(metis);
    }
    return true;
  }

  std::size_t find(Eigen::Index i, Eigen::Index j) const
  {
    const int* b = m_pattern.innerIndexPtr() + m_pattern.outerIndexPtr()[j];
    const int* e = m_pattern.innerIndexPtr() + m_pattern.outerIndexPtr()[j + 1];
    const int* p = std::lower_bound(b, e, int(i));
    if(p == e || *p != i) return std::size_t(-1);
    return std::size_t(p - m_pattern.innerIndexPtr());
  }

  // vals += scale * upper(T), T column-major symmetric (entries with row <= col used)
  bool scatter(const SpMat& T, double scale, std::vector<double>& vals, bool) const
  {
    for(Eigen::Index j = 0; j < T.outerSize(); ++j)
      for(SpMat::InnerIterator it(T, j); it; ++it) {
        if(it.row() > j) continue;
        const std::size_t p = find(it.row(), j);
        if(p == std::size_t(-1)) return false;
        vals[p] += scale * it.value();
      }
    return true;
  }

  // vals += scale * upper(T + Tᵀ) if `symmetrise`, else scale * upper(T) (T symmetric);
  // T row-major.
  bool scatter_rows(const Sp_row_matrix& T, double scale, std::vector<double>& vals,
                    bool symmetrise) const
  {
    for(Eigen::Index i = 0; i < T.outerSize(); ++i)
      for(Sp_row_matrix::InnerIterator it(T, i); it; ++it) {
        const Eigen::Index j = it.col();
        if(!symmetrise && i > j) continue;
        const std::size_t p = find(std::min(i, j), std::max(i, j));
        if(p == std::size_t(-1)) return false;
        vals[p] += ((symmetrise && i == j) ? 2. : 1.) * scale * it.value();
      }
    return true;
  }

  // Seeds by a greedy pass over the points; the aggregate of a seed = the not yet
  // aggregated points within `coarsening_hops` hops.  Tentative prolongation =
  // aggregate indicators, then smoothed by  I + ω L/|L_ii|  (ω = 2/3).
  SpMat aggregate_and_smooth(const SpMat& L, const std::vector<std::size_t>& adj_ptr,
                             const std::vector<Neighbor_index>& adj,
                             const std::vector<Eigen::Vector3d>* points) const
  {
    const Eigen::Index n = L.rows();
    std::vector<int> agg(std::size_t(n), -1);
    int nc = 0;
    std::vector<std::size_t> front, next;
    for(Eigen::Index i = 0; i < n; ++i) {
      if(agg[std::size_t(i)] >= 0) continue;
      bool free_nb = true; // a seed only if none of its neighbours is aggregated
      if(m_settings.round_aggregates)
        for(std::size_t t = adj_ptr[std::size_t(i)]; t < adj_ptr[std::size_t(i) + 1] && free_nb; ++t)
          free_nb = agg[adj[t]] < 0;
      if(!free_nb) continue;
      agg[std::size_t(i)] = nc;
      front.assign(1, std::size_t(i));
      for(int h = 0; h < m_settings.coarsening_hops; ++h) {
        next.clear();
        for(std::size_t p : front)
          for(std::size_t t = adj_ptr[p]; t < adj_ptr[p + 1]; ++t) {
            const std::size_t q = adj[t];
            if(agg[q] < 0) { agg[q] = nc; next.push_back(q); }
          }
        front.swap(next);
      }
      ++nc;
    }
    // leftovers: join the aggregate of an aggregated neighbour (repeat until done)
    bool changed = true;
    while(changed) {
      changed = false;
      for(Eigen::Index i = 0; i < n; ++i) {
        if(agg[std::size_t(i)] >= 0) continue;
        for(std::size_t t = adj_ptr[std::size_t(i)]; t < adj_ptr[std::size_t(i) + 1]; ++t) {
          const int a = agg[adj[t]];
          if(a >= 0) { agg[std::size_t(i)] = a; changed = true; break; }
        }
      }
    }
    for(Eigen::Index i = 0; i < n; ++i)
      if(agg[std::size_t(i)] < 0) agg[std::size_t(i)] = nc++; // isolated points
    SpMat P = (points != nullptr) ? tentative_linear_prolongation(agg, nc, *points)
                                  : tentative_constant_prolongation(agg, nc);
    // smoother S = I + ω D⁻¹ L, D = |diag L|
    SpMat S = L;
    Eigen::VectorXd dinv = Eigen::VectorXd::Zero(n);
    for(Eigen::Index j = 0; j < n; ++j)
      for(SpMat::InnerIterator it(L, j); it; ++it)
        if(it.row() == j) dinv[j] = (it.value() != 0.) ? 1. / std::abs(it.value()) : 0.;
    const double omega = 2. / 3.;
    for(Eigen::Index j = 0; j < n; ++j)
      for(SpMat::InnerIterator it(S, j); it; ++it) {
        it.valueRef() *= omega * dinv[it.row()];
        if(it.row() == j) it.valueRef() += 1.;
      }
    // Eigen's pruned(reference) drops |v| <= reference * 1e-12, so this drops only
    // |v| <= 1e-15 (cancellations). Dropping real tails (|v| <= 1e-2 / 3e-2 of entries
    // of at most 1) was measured at 16805 points: 2 % / 30 % more PCG iterations for
    // 8 % / 21 % fewer coarse factorisation flops, no gain.
    for(int p = 0; p < m_settings.prolongation_smoothing; ++p)
      P = SpMat(S * P).pruned(1e-3);
    P.makeCompressed();
    return P;
  }

  static SpMat tentative_constant_prolongation(const std::vector<int>& agg, int nc)
  {
    const Eigen::Index n = Eigen::Index(agg.size());
    std::vector<Eigen::Triplet<double, int>> T;
    T.reserve(std::size_t(n));
    for(Eigen::Index i = 0; i < n; ++i) T.emplace_back(int(i), agg[std::size_t(i)], 1.);
    SpMat P(n, nc);
    P.setFromTriplets(T.begin(), T.end());
    return P;
  }

  // Per aggregate: the indicator and, when the aggregate spans a surface patch, the
  // coordinates along its two principal axes scaled to [-1, 1].
  static SpMat tentative_linear_prolongation(const std::vector<int>& agg, int nc,
                                             const std::vector<Eigen::Vector3d>& points)
  {
    const std::size_t n = agg.size();
    std::vector<std::vector<std::size_t>> members(static_cast<std::size_t>(nc));
    for(std::size_t i = 0; i < n; ++i) members[std::size_t(agg[i])].push_back(i);
    std::vector<Eigen::Triplet<double, int>> T;
    T.reserve(3 * n);
    int col = 0;
    for(const std::vector<std::size_t>& mem : members) {
      for(std::size_t i : mem) T.emplace_back(int(i), col, 1.);
      ++col;
      if(mem.size() < 4) continue;
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for(std::size_t i : mem) c += points[i];
      c /= double(mem.size());
      Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
      for(std::size_t i : mem) C += (points[i] - c) * (points[i] - c).transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
      if(eig.info() != Eigen::Success || !(eig.eigenvalues()[1] > 1e-6 * eig.eigenvalues()[2]))
        continue;
      for(int axis = 2; axis >= 1; --axis) {
        const Eigen::Vector3d e = eig.eigenvectors().col(axis);
        double umax = 0.;
        for(std::size_t i : mem) umax = std::max(umax, std::abs((points[i] - c).dot(e)));
        if(!(umax > 0.)) continue;
        for(std::size_t i : mem) T.emplace_back(int(i), col, (points[i] - c).dot(e) / umax);
        ++col;
      }
    }
    SpMat P(Eigen::Index(n), col);
    P.setFromTriplets(T.begin(), T.end());
    return P;
  }

  // Power iteration x ← B⁻¹Ax / ||B⁻¹Ax|| (A = LᵀL + shift I, B its anchor-free
  // blocks) from a fixed start; returns the last Rayleigh quotient xᵀAx / xᵀBx, times
  // 1.05 (the quotient approaches λmax from below).
  double estimate_block_lambda_max(const SpMat& L, const Csr_view& Lrows, double shift) const
  {
    const Eigen::Index n = L.rows();
    if(n == 0) return 0.;
    Eigen::VectorXd x(n), t(n), Ax(n), Bx, z;
    for(Eigen::Index i = 0; i < n; ++i) x[i] = std::sin(0.7 * double(i) + 0.3) + 0.5 * std::cos(0.013 * double(i));
    double lambda = 0.;
    for(int it = 0; it < 20; ++it) {
      x /= x.norm();
      sparse_times_block(Lrows, x.data(), t.data(), 1, m_settings.parallel);
      sparse_times_block(transposed_csr(L), t.data(), Ax.data(), 1, m_settings.parallel);
      Ax += shift * x;
      m_blocks.multiply_blocks(x, Bx);
      const double xBx = x.dot(Bx);
      if(!(xBx > 0.)) return 0.;
      lambda = x.dot(Ax) / xBx;
      m_blocks.solve_blocks(Ax, z);
      if(!(z.norm() > 0.)) break;
      x = z;
    }
    return 1.05 * lambda;
  }

  Two_level_settings m_settings;
  Eigen::Index m_n = 0;
  Block_jacobi_smoother m_blocks;
  double m_block_damping = 0.8, m_block_lambda = 0.;
  SpMat m_P;                  // prolongation n x nc
  Sp_row_matrix m_Pr, m_Pt, m_Cr;
  SpMat m_pattern;            // upper triangle of the coarse pattern
  std::vector<double> m_base, m_ptp;
  std::vector<std::size_t> m_diag_pos;
  bool m_built = false;
  Workspace m_work[2];
};


/// How `Envelope_solver::interpolate()` solves its system.
enum class Envelope_strategy
{
  /// Preconditioned conjugate gradient on the reduced system (free unknowns only);
  /// preconditioner: one Cholesky factorisation of  LᵀL + σ I  made in the constructor,
  /// applied as  r ↦ R_F (LᵀL + σI)⁻¹ R_Fᵀ r  (zero-extend, solve, restrict).
  /// Iterative, to the tolerance of the options.  Measured: 90-190 iterations, each
  /// costing a full triangular solve: slower than PCG_two_level.
  PCG_shifted_cholesky,
  /// Exact: the anchors are eliminated symmetrically inside the full pattern of LᵀL
  /// (their rows/columns zeroed, diagonal kept), so that the symbolic analysis made in
  /// the constructor is reused; one numeric factorisation per call.
  Direct,
  /// Preconditioned conjugate gradient with the diagonal (Jacobi) preconditioner; no
  /// factorisation at all.  Only for small or well-anchored problems.
  PCG_jacobi,
  /// Preconditioned conjugate gradient with a two-level preconditioner: a V-cycle of
  /// block-Jacobi smoothing (point Jacobi without point coordinates) and a coarse-space
  /// correction.  The coarse space (smoothed aggregation over the kNN graph)
  /// is built once, by the first call that needs it (densely anchored calls use Jacobi,
  /// see `Envelope_solver_options::jacobi_anchor_fraction`); per call, the small coarse matrix
  /// P̂ᵀ((LᵀL)_FF + m²D)P̂ (P̂ = prolongation with anchor rows removed) is factorised.
  /// With the linear coarse space (point coordinates given) and point Jacobi, 30-75
  /// iterations at tolerance 1e-8 whatever the anchor density (measured from 20 000
  /// down to 4 anchors at 70k-166k points; the block smoother takes about 30 % fewer);
  /// with the constant one, 40 iterations for dense anchors but up to 370 for a few
  /// anchors.  The default.
  PCG_two_level
};

/// Options of `Envelope_solver`; the settings of the two-level preconditioner
/// (`coarsening_hops`, `round_aggregates`, `prolongation_smoothing`,
/// `multiplicative`, `jacobi_damping`, `smoother_block_size`, `block_damping`,
/// `parallel`) are inherited from `Two_level_settings`.
struct Envelope_solver_options : Two_level_settings
{
  Envelope_strategy strategy = Envelope_strategy::PCG_two_level;
  /// σ of the preconditioner, relative to the mean diagonal of LᵀL.
  double relative_shift = 1e-3;
  /// PCG stops when ||b - A x|| <= tolerance ||b|| on the reduced system.  Measured
  /// (benchmark/solver_study.cpp): 1e-6 gives a relative 2-norm difference to the exact
  /// solve of ~1e-6..1.5e-5 and a max difference below 1e-4 of the range of f; 1e-8
  /// gives ~1e-8..1e-7 (resp. 3e-7).
  double tolerance = 1e-6;
  /// PCG_two_level: a call whose anchors are at least this fraction of the points is
  /// solved with the Jacobi preconditioner instead; the coarse space is built only when
  /// a call with sparser anchors first needs it.  Dense anchors leave only small free
  /// gaps, and the reduced system is well conditioned: at 100k points with 6 % anchors
  /// (the first IMF level), Jacobi takes about 150 iterations of one product with LᵀL
  /// each, as long as the 30-40 two-level iterations (three products and a coarse solve
  /// each) plus their per-call set-up, and no coarse space has to be built (0.55 s).
  /// At 1.3 % anchors (the second level) Jacobi needs 500-600 iterations.  0 disables.
  double jacobi_anchor_fraction = 0.03;
  int max_iterations = 2000;
  /// When PCG does not converge within max_iterations, fall back to Direct.
  bool direct_fallback = true;
  Cholesky_ordering ordering = Cholesky_ordering::Automatic;
};

/// What the last `interpolate()` call did (for `interpolate_pair()`: one per envelope).
struct Envelope_solve_report
{
  Envelope_strategy strategy = Envelope_strategy::Direct;
  int iterations = 0;
  double relative_residual = 0.;
  bool success = false;
  /// Wall-clock seconds of the per-call preconditioner setup (PCG_two_level: coarse
  /// operator correction + numeric factorisation; not the one-time build of the coarse
  /// space) and of the iterations (in a pair: of the block solve of both envelopes).
  double setup_seconds = 0.;
  double iteration_seconds = 0.;
};

/// Biharmonic interpolation with hard anchors on a fixed Laplacian L (n x n):
///
///  minimise  ||L g||²  +  m² Σ_{i∈Λ} Σ_{j∈N(i), j∉Λ} (g_j − f_i)²   subject to g_i = f_i, i∈Λ
///
/// m = 0 is Eq. 9 of the paper (hard-anchor biharmonic interpolation), m > 0 our reading
/// of Eq. 18-19 (the anchors' values are also pulled onto their free k-neighbours).
/// The normal equations on the free set F are
///   ((LᵀL)_FF + m² D) g_F = −(LᵀL)_FΛ f_Λ + m² c,
/// D_jj = #{i∈Λ : j∈N(i)}, c_j = Σ_{i∈Λ : j∈N(i)} f_i.
///
/// Constructed once per Laplacian; every call to `interpolate()` may use a different
/// anchor set.  `neighbors` is flat, size n·k: entries [i·k, (i+1)·k) are the k
/// neighbours of point i (itself excluded).  It is used when m > 0 and, for
/// PCG_two_level, to build the coarse space.
class Envelope_solver
{
public:
  typedef Eigen::SparseMatrix<double, Eigen::ColMajor, int> SpMat;

  /// `points` (optional, size n): the point coordinates, for the linear coarse space of
  /// PCG_two_level (`Two_level_settings::linear_coarse_space`).
  /// With `points`, the solver also works internally on the points sorted along a
  /// Morton curve (`Locality_order`), which speeds up its sparse products; its results
  /// are in the caller's order.
  Envelope_solver(const SpMat& L, const std::vector<Neighbor_index>& neighbors,
                  const Envelope_solver_options& options = Envelope_solver_options(),
                  const std::vector<Eigen::Vector3d>* points = nullptr)
    : m_options(options), m_cholesky(options.ordering)
  {
    const Eigen::Index n = L.rows();
    if(L.cols() != n)
      throw std::invalid_argument("Envelope_solver: L must be square");
    m_k = (n > 0) ? neighbors.size() / static_cast<std::size_t>(n) : 0;
    if(m_k * static_cast<std::size_t>(n) != neighbors.size())
      throw std::invalid_argument("Envelope_solver: neighbors must have n*k entries");
    if(points != nullptr && Eigen::Index(points->size()) != n) points = nullptr;
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    const auto tc0 = std::chrono::steady_clock::now();
#endif
    if(points != nullptr) m_order = Locality_order(*points);
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    const auto tc1 = std::chrono::steady_clock::now();
#endif
    assign_by_swap(m_L, m_order.permute_matrix(L, options.parallel));
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    const auto tc2 = std::chrono::steady_clock::now();
#endif
    m_neighbors = m_order.neighbors_to_internal(neighbors, m_k);
    std::vector<Eigen::Vector3d> ordered_points =
      (points != nullptr) ? m_order.values_to_internal(*points) : std::vector<Eigen::Vector3d>();
    m_L.makeCompressed();
    convert_storage_order(m_L, m_Lr); // L, row-major; Lᵀ is read from the arrays of m_L

    m_diagA = Eigen::VectorXd::Zero(n); // diag(LᵀL) = squared column norms of L
    for(Eigen::Index j = 0; j < n; ++j)
      for(SpMat::InnerIterator it(m_L, j); it; ++it)
        m_diagA[j] += it.value() * it.value();
    m_mean_diag = (n > 0) ? m_diagA.mean() : 1.;
    if(!(m_mean_diag > 0.)) m_mean_diag = 1.;
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    const auto tc3 = std::chrono::steady_clock::now();
    std::fprintf(stderr, "envelope solver: morton %.3f permute %.3f copies %.3f\n",
                 std::chrono::duration<double>(tc1 - tc0).count(), std::chrono::duration<double>(tc2 - tc1).count(),
                 std::chrono::duration<double>(tc3 - tc2).count());
#endif

    if(options.strategy == Envelope_strategy::PCG_jacobi)
      return;
    if(options.strategy == Envelope_strategy::PCG_two_level) {
      m_ordered_points = std::move(ordered_points); // for the coarse space, built on first need
      return;
    }
    assign_by_swap(m_Aupper, normal_matrix_upper());
    if(options.strategy == Envelope_strategy::PCG_shifted_cholesky)
      setup_preconditioner();
    if(options.strategy == Envelope_strategy::Direct)
      setup_direct();
  }

  /// g (size n) with g_i = f_i exactly for i in `anchors`. `initial_guess` (size n,
  /// optional) starts the iterative strategies (e.g. the previous sifting envelope);
  /// without it they start from the mean anchor value.
  Eigen::VectorXd interpolate(const std::vector<std::size_t>& anchors,
                              const Eigen::VectorXd& f, double m = 0.,
                              const Eigen::VectorXd* initial_guess = nullptr)
  {
    const Eigen::Index n = m_L.rows();
    if(f.size() != n)
      throw std::invalid_argument("Envelope_solver::interpolate: f has the wrong size");
    const std::vector<std::size_t> a = anchors_to_internal(anchors);
    const Eigen::VectorXd guess = guess_to_internal(initial_guess);
    const Eigen::VectorXd g = interpolate_in_internal_order(
      a, m_order.rows_to_internal(f), m, guess.size() ? &guess : nullptr, m_report);
    return m_order.rows_to_external(g);
  }

  /// The upper and lower envelopes of one sifting step: `interpolate(maxima, f, m,
  /// upper_guess)` and `interpolate(minima, f, m, lower_guess)`, with the same results.
  /// The iterative strategies solve the two systems as the two columns of one block
  /// PCG: every product with L, Lᵀ and the prolongation reads the matrix once for both
  /// (the products are memory-bound: at 70k points a pass for two columns costs 0.35 ms
  /// on two threads, two concurrent passes for one column 0.62 ms), the two coarse
  /// factorisations and coarse solves run concurrently.  `last_report()` and
  /// `last_second_report()` describe the two solves.
  std::pair<Eigen::VectorXd, Eigen::VectorXd>
  interpolate_pair(const std::vector<std::size_t>& maxima, const std::vector<std::size_t>& minima,
                   const Eigen::VectorXd& f, double m,
                   const Eigen::VectorXd* upper_guess = nullptr,
                   const Eigen::VectorXd* lower_guess = nullptr)
  {
    const Eigen::Index n = m_L.rows();
    if(f.size() != n)
      throw std::invalid_argument("Envelope_solver::interpolate: f has the wrong size");
    const std::vector<std::size_t> a = anchors_to_internal(maxima), b = anchors_to_internal(minima);
    const Eigen::VectorXd fi = m_order.rows_to_internal(f);
    const Eigen::VectorXd ga = guess_to_internal(upper_guess), gb = guess_to_internal(lower_guess);
    const bool block = (m_options.strategy == Envelope_strategy::PCG_two_level ||
                        m_options.strategy == Envelope_strategy::PCG_jacobi) &&
                       !a.empty() && !b.empty();
    Eigen::VectorXd upper, lower;
    if(!block) {
      upper = interpolate_in_internal_order(a, fi, m, ga.size() ? &ga : nullptr, m_report);
      lower = interpolate_in_internal_order(b, fi, m, gb.size() ? &gb : nullptr, m_second_report);
    } else {
      m_report = Envelope_solve_report();
      m_second_report = Envelope_solve_report();
      const Envelope_system sa = make_system(a, fi, m), sb = make_system(b, fi, m);
      bool setup_failed = false;
      std::vector<Eigen::VectorXd> g = solve_pcg({&sa, &sb}, {ga.size() ? &ga : nullptr, gb.size() ? &gb : nullptr},
                                                 {&m_report, &m_second_report}, &setup_failed);
      if(setup_failed) { // each envelope on its own, as two interpolate() calls would do
        upper = interpolate_in_internal_order(a, fi, m, ga.size() ? &ga : nullptr, m_report);
        lower = interpolate_in_internal_order(b, fi, m, gb.size() ? &gb : nullptr, m_second_report);
      } else {
        upper = finish_solve(sa, std::move(g[0]), a, fi, m_report);
        lower = finish_solve(sb, std::move(g[1]), b, fi, m_second_report);
      }
    }
    return {m_order.rows_to_external(upper), m_order.rows_to_external(lower)};
  }

  const Envelope_solve_report& last_second_report() const { return m_second_report; }

private:
  std::vector<std::size_t> anchors_to_internal(const std::vector<std::size_t>& anchors) const
  {
    const std::size_t n = std::size_t(m_L.rows());
    std::vector<std::size_t> a(anchors.size());
    for(std::size_t t = 0; t < anchors.size(); ++t) {
      if(anchors[t] >= n)
        throw std::out_of_range("Envelope_solver::interpolate: anchor index");
      a[t] = m_order.new_index(anchors[t]);
    }
    return a;
  }

  Eigen::VectorXd guess_to_internal(const Eigen::VectorXd* guess) const
  {
    if(guess == nullptr || guess->size() != m_L.rows())
      return Eigen::VectorXd();
    return m_order.rows_to_internal(*guess);
  }

  // The system of one envelope on the free set F (internal order): anchor mask, f̂ = f
  // on Λ and 0 elsewhere, the diagonal m²D of Eq. 18 and the right-hand side b.
  struct Envelope_system
  {
    std::vector<char> is_anchor;
    Eigen::VectorXd fhat, D, b;
    double mean_anchor = 0.;
  };

  Envelope_system make_system(const std::vector<std::size_t>& anchors, const Eigen::VectorXd& f,
                              double m) const
  {
    const Eigen::Index n = m_L.rows();
    Envelope_system sys;
    sys.is_anchor.assign(static_cast<std::size_t>(n), 0);
    set_zero_on_huge_pages(sys.fhat, n, 1);
    for(std::size_t a : anchors) {
      if(a >= static_cast<std::size_t>(n))
        throw std::out_of_range("Envelope_solver::interpolate: anchor index");
      sys.is_anchor[a] = 1;
      sys.fhat[Eigen::Index(a)] = f[Eigen::Index(a)];
    }
    std::size_t n_anchors = 0;
    for(Eigen::Index i = 0; i < n; ++i)
      if(sys.is_anchor[std::size_t(i)]) { sys.mean_anchor += sys.fhat[i]; ++n_anchors; }
    sys.mean_anchor /= double(std::max<std::size_t>(1, n_anchors));

    // weighted term of Eq. 18 (m > 0): diagonal D and vector c on the free set
    Eigen::VectorXd c;
    set_zero_on_huge_pages(sys.D, n, 1);
    set_zero_on_huge_pages(c, n, 1);
    const double m2 = m * m;
    if(m2 > 0. && m_k > 0) {
      for(Eigen::Index i = 0; i < n; ++i) {
        if(!sys.is_anchor[std::size_t(i)]) continue;
        const Neighbor_index* nb = m_neighbors.data() + std::size_t(i) * m_k;
        for(std::size_t t = 0; t < m_k; ++t) {
          const std::size_t j = nb[t];
          if(j >= std::size_t(n) || sys.is_anchor[j]) continue;
          sys.D[Eigen::Index(j)] += m2;
          c[Eigen::Index(j)] += m2 * f[i];
        }
      }
    }

    // right-hand side on F: −(LᵀL f̂)_F + m² c
    Eigen::VectorXd tmp;
    resize_on_huge_pages(tmp, n, 1);
    resize_on_huge_pages(sys.b, n, 1);
    sparse_times_block(m_Lr, sys.fhat.data(), tmp.data(), 1, m_options.parallel);
    sparse_times_block(transposed_csr(m_L), tmp.data(), sys.b.data(), 1, m_options.parallel);
    sys.b = c - sys.b;
    mask(sys.b, sys.is_anchor);
    return sys;
  }

  // `report` receives what the call did.
  Eigen::VectorXd interpolate_in_internal_order(const std::vector<std::size_t>& anchors,
                                                const Eigen::VectorXd& f, double m,
                                                const Eigen::VectorXd* initial_guess,
                                                Envelope_solve_report& report)
  {
    const Eigen::Index n = m_L.rows();
    report = Envelope_solve_report();
    report.strategy = m_options.strategy;
    if(f.size() != n)
      throw std::invalid_argument("Envelope_solver::interpolate: f has the wrong size");
    if(anchors.empty()) {
      report.success = true;
      return Eigen::VectorXd::Zero(n);
    }
    const Envelope_system sys = make_system(anchors, f, m);
    Eigen::VectorXd g;
    if(m_options.strategy == Envelope_strategy::Direct)
      g = solve_direct(sys.is_anchor, sys.fhat, sys.D, sys.b, report);
    else
      g = std::move(solve_pcg({&sys}, {initial_guess}, {&report})[0]);
    return finish_solve(sys, std::move(g), anchors, f, report);
  }

  // The Direct fallback of a PCG solve that failed (when the options allow it), then
  // the exact anchor values.
  Eigen::VectorXd finish_solve(const Envelope_system& sys, Eigen::VectorXd g,
                               const std::vector<std::size_t>& anchors, const Eigen::VectorXd& f,
                               Envelope_solve_report& report)
  {
    if(!report.success && m_options.direct_fallback &&
       m_options.strategy != Envelope_strategy::Direct) {
      if(!m_direct_ready) {
        if(m_Aupper.size() == 0)
          assign_by_swap(m_Aupper, normal_matrix_upper());
        setup_direct();
      }
      const int its = report.iterations;
      g = solve_direct(sys.is_anchor, sys.fhat, sys.D, sys.b, report);
      report.iterations = its;
      report.strategy = Envelope_strategy::Direct;
    }
    for(std::size_t a : anchors) g[Eigen::Index(a)] = f[Eigen::Index(a)];
    return g;
  }

public:
  const Envelope_solve_report& last_report() const { return m_report; }
  const Envelope_solver_options& options() const { return m_options; }
  /// σ of the preconditioner (absolute).
  double shift() const { return m_options.relative_shift * m_mean_diag; }
  double mean_diagonal() const { return m_mean_diag; }
  const Sparse_cholesky& cholesky() const { return m_cholesky; }
  /// PCG_two_level: number of coarse unknowns.
  Eigen::Index coarse_size() const { return m_two_level.coarse_size(); }
  const Two_level_preconditioner& two_level() const { return m_two_level; }

private:
  // upper triangle of LᵀL (only the direct strategies need it)
  SpMat normal_matrix_upper() const
  {
    const SpMat Lt = m_L.transpose();
    SpMat A = SpMat(Lt * m_L).triangularView<Eigen::Upper>();
    A.makeCompressed();
    return A;
  }

  static void mask(Eigen::VectorXd& v, const std::vector<char>& is_anchor)
  {
    for(Eigen::Index i = 0; i < v.size(); ++i)
      if(is_anchor[std::size_t(i)]) v[i] = 0.;
  }

  void setup_preconditioner()
  {
    SpMat M = m_Aupper;
    const double sigma = shift();
    // the diagonal is structurally present in LᵀL (a column of L is never empty
    // when L has a non-zero diagonal); add σ, inserting defensively if absent
    bool all_diag = true;
    for(Eigen::Index j = 0; j < M.cols(); ++j) {
      double* d = nullptr;
      for(SpMat::InnerIterator it(M, j); it; ++it)
        if(it.row() == j) { d = &it.valueRef(); break; }
      if(d) *d += sigma; else { all_diag = false; break; }
    }
    if(!all_diag) {
      SpMat I(M.rows(), M.cols());
      I.setIdentity();
      M = SpMat(m_Aupper + sigma * I);
    }
    m_prec_ok = m_cholesky.compute(M);
  }

  void setup_direct()
  {
    Sparse_cholesky& chol = (m_options.strategy == Envelope_strategy::Direct)
                              ? m_cholesky : m_direct_cholesky;
    chol = Sparse_cholesky(m_options.ordering);
    m_direct_ready = chol.analyze(m_Aupper);
  }

  Eigen::VectorXd solve_direct(const std::vector<char>& is_anchor, const Eigen::VectorXd& fhat,
                               const Eigen::VectorXd& D, const Eigen::VectorXd& b,
                               Envelope_solve_report& report)
  {
    Sparse_cholesky& chol = (m_options.strategy == Envelope_strategy::Direct)
                              ? m_cholesky : m_direct_cholesky;
    // B: same pattern as the upper triangle of LᵀL; anchor rows/columns zeroed with
    // their diagonal kept (so that B stays well scaled), m² D added on the free diagonal.
    SpMat B = m_Aupper;
    const Eigen::Index n = B.cols();
    for(Eigen::Index j = 0; j < n; ++j) {
      const bool aj = is_anchor[std::size_t(j)] != 0;
      for(SpMat::InnerIterator it(B, j); it; ++it) {
        const Eigen::Index i = it.row();
        if(i == j) { if(!aj) it.valueRef() += D[j]; }
        else if(aj || is_anchor[std::size_t(i)]) it.valueRef() = 0.;
      }
    }
    Eigen::VectorXd rhs = b;
    for(Eigen::Index i = 0; i < n; ++i)
      if(is_anchor[std::size_t(i)]) rhs[i] = m_diagA[i] * fhat[i];
    report.success = m_direct_ready && chol.factorize(B);
    if(!report.success)
      return fhat;
    Eigen::MatrixXd X;
    report.success = chol.solve(Eigen::MatrixXd(rhs), X);
    if(!report.success)
      return fhat;
    return X.col(0);
  }

  // PCG on one or two systems, as the columns of one block solve (column c uses
  // workspace c of the two-level preconditioner).  A column follows bitwise the
  // arithmetic it has alone.  On failure the reports say so and the column is f̂.
  std::vector<Eigen::VectorXd> solve_pcg(const std::vector<const Envelope_system*>& sys,
                                         const std::vector<const Eigen::VectorXd*>& guesses,
                                         const std::vector<Envelope_solve_report*>& reports,
                                         bool* setup_failed = nullptr)
  {
    if(setup_failed != nullptr) *setup_failed = false;
    const Eigen::Index n = m_L.rows(), r = Eigen::Index(sys.size());
    CGAL_assertion(r >= 1 && r <= 2 && guesses.size() == sys.size() && reports.size() == sys.size());
    const bool par = m_options.parallel;
    const Envelope_strategy strategy = m_options.strategy;
    std::vector<Eigen::VectorXd> fail;
    for(const Envelope_system* s : sys) fail.push_back(s->fhat);

    // per column: strategy, diagonal m²D, anchor mask, inverse diagonal
    bool coarse[2] = {false, false};
    Row_block D, inv_diag;
    resize_on_huge_pages(D, n, r);
    resize_on_huge_pages(inv_diag, n, r);
    std::vector<char> msk(static_cast<std::size_t>(n * r));
    for(Eigen::Index c = 0; c < r; ++c) {
      const Envelope_system& s = *sys[std::size_t(c)];
      const bool jacobi = strategy == Envelope_strategy::PCG_jacobi ||
                          (strategy == Envelope_strategy::PCG_two_level && densely_anchored(s.is_anchor));
      coarse[c] = strategy == Envelope_strategy::PCG_two_level && !jacobi;
      reports[std::size_t(c)]->strategy = jacobi ? Envelope_strategy::PCG_jacobi : strategy;
      D.col(c) = s.D;
      for(Eigen::Index i = 0; i < n; ++i) msk[std::size_t(i * r + c)] = s.is_anchor[std::size_t(i)];
      Eigen::VectorXd inv = (m_diagA + s.D).cwiseInverse();
      mask(inv, s.is_anchor);
      inv_diag.col(c) = inv;
    }
    if(strategy == Envelope_strategy::PCG_shifted_cholesky && !m_prec_ok) {
      for(Envelope_solve_report* rep : reports) rep->success = false;
      return fail;
    }

    // set-up: the coarse space (once), then each column's coarse factor, concurrently
    bool ok[2] = {true, true};
    if(coarse[0] || coarse[1])
      build_two_level(); // a no-op after the first call
    if(r == 2 && coarse[1])
      ok[1] = m_two_level.prepare_workspace(1); // before the concurrent set-up: reads slot 0
    auto set_up = [&](int c) {
      const auto t0 = std::chrono::steady_clock::now();
      if(c < r && coarse[c] && ok[c])
        ok[c] = m_two_level.set_anchors(m_L, sys[std::size_t(c)]->is_anchor, sys[std::size_t(c)]->D, c);
      if(c < r)
        reports[std::size_t(c)]->setup_seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    };
    run_concurrently(par && r == 2 && coarse[0] && coarse[1], [&] { set_up(0); }, [&] { set_up(1); });
    if(!ok[0] || !ok[1]) { // a preconditioner could not be set up (cannot happen in practice)
      if(setup_failed != nullptr) *setup_failed = true;
      for(Envelope_solve_report* rep : reports) rep->success = false;
      return fail;
    }

    // operator of the reduced systems, on blocks whose column c vanishes on Λ_c
    Row_block tmp;
    resize_on_huge_pages(tmp, n, r);
    auto apply_A_then = [&](const Row_block& v, Row_block& out, const auto& epilogue) {
      tmp.resize(v.rows(), v.cols());
      sparse_times_block(m_Lr, v, tmp, par);
      out.resize(v.rows(), v.cols());
      sparse_times_block_then(transposed_csr(m_L), tmp.data(), out.data(), v.cols(), par, D.data(),
                              msk.data(), v.data(), true, epilogue);
    };
    auto apply_A = [&](const Row_block& v, Row_block& out) { apply_A_then(v, out, Store()); };
    Eigen::MatrixXd Zc;
    auto apply_P = [&](const Row_block& R, Row_block& out, const std::vector<char>& active) {
      // the V-cycle only while a two-level column is still iterating
      const bool coarse_now[2] = {coarse[0] && active[0] != 0, r == 2 && coarse[1] && active[1] != 0};
      if(coarse_now[0] || coarse_now[1])
        m_two_level.apply_block(R, out, apply_A_then, inv_diag, msk.data(), coarse_now);
      else if(strategy == Envelope_strategy::PCG_shifted_cholesky) {
        m_cholesky.solve(Eigen::MatrixXd(R), Zc); // R vanishes on Λ already
        out = Zc;
        for(Eigen::Index i = 0; i < n; ++i)
          for(Eigen::Index c = 0; c < r; ++c)
            if(msk[std::size_t(i * r + c)]) out(i, c) = 0.;
        return;
      } else {
        out.noalias() = inv_diag.cwiseProduct(R);
        return;
      }
      for(Eigen::Index c = 0; c < r; ++c)
        if(!coarse_now[c]) out.col(c) = inv_diag.col(c).cwiseProduct(R.col(c)); // Jacobi, or a zero column
    };

    // unknowns: x_c = g_c − g0_c on F, g0 = the initial guess, or the mean anchor value
    const auto t_iter = std::chrono::steady_clock::now();
    Row_block G0, B;
    resize_on_huge_pages(G0, n, r);
    resize_on_huge_pages(B, n, r);
    for(Eigen::Index c = 0; c < r; ++c) {
      const Envelope_system& s = *sys[std::size_t(c)];
      const Eigen::VectorXd* guess = guesses[std::size_t(c)];
      Eigen::VectorXd g0 = (guess != nullptr && guess->size() == n)
                             ? *guess : Eigen::VectorXd::Constant(n, s.mean_anchor);
      mask(g0, s.is_anchor);
      G0.col(c) = g0;
      B.col(c) = s.b;
    }
    Row_block r0;
    apply_A(G0, r0);
    const Row_block rhs = B - r0;
    // relative tolerance with respect to the full right-hand side b, not rhs
    std::vector<double> bn(static_cast<std::size_t>(r), 0.), rn(bn), tol(bn);
    for(Eigen::Index c = 0; c < r; ++c) {
      const std::size_t cc = std::size_t(c);
      bn[cc] = column_norm(B, c);
      rn[cc] = column_norm(rhs, c);
      tol[cc] = (rn[cc] > 0.) ? m_options.tolerance * bn[cc] / rn[cc] : m_options.tolerance;
    }
    Row_block x = Row_block::Zero(n, r);
    const Block_PCG_report rep = block_conjugate_gradient(apply_A, apply_P, rhs, x, tol,
                                                          m_options.max_iterations, par);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_iter).count();
#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
    for(std::size_t c = 0; c < std::size_t(r); ++c) {
      const Eigen::VectorXd ritz = lanczos_ritz_values(rep.lanczos_alpha[c], rep.lanczos_beta[c]);
      if(ritz.size() < 4) continue;
      std::fprintf(stderr, "ritz values of M^-1 A, column %zu (%s, %ld steps): %.4g %.4g %.4g %.4g ... %.4g; ratio %.3g\n",
                   c, coarse[c] ? "two-level" : "no coarse space", long(ritz.size()), ritz[0], ritz[1], ritz[2], ritz[3],
                   ritz[ritz.size() - 1], ritz[ritz.size() - 1] / ritz[0]);
    }
#endif
    std::vector<Eigen::VectorXd> g(static_cast<std::size_t>(r));
    for(Eigen::Index c = 0; c < r; ++c) {
      const std::size_t cc = std::size_t(c);
      Envelope_solve_report& report = *reports[cc];
      report.iterations = rep.column_iterations[cc];
      report.relative_residual = (bn[cc] > 0.) ? rep.column_residuals[cc] * rn[cc] / bn[cc] : 0.;
      report.success = rep.column_converged[cc] != 0;
      report.iteration_seconds = seconds;
      g[cc] = Eigen::VectorXd(G0.col(c)) + Eigen::VectorXd(x.col(c));
      for(Eigen::Index i = 0; i < n; ++i)
        if(sys[cc]->is_anchor[std::size_t(i)]) g[cc][i] = sys[cc]->fhat[i];
    }
    return g;
  }

  // At least `jacobi_anchor_fraction` of the points are anchors (Jacobi is then used).
  bool densely_anchored(const std::vector<char>& is_anchor) const
  {
    const double fraction = m_options.jacobi_anchor_fraction;
    const double anchors = double(std::count(is_anchor.begin(), is_anchor.end(), char(1)));
    return fraction > 0. && m_L.rows() > 0 && anchors >= fraction * double(m_L.rows());
  }

  // Builds the coarse space once; a failed build is not retried (the solves then fall
  // back to Direct).
  void build_two_level()
  {
    if(m_two_level_tried)
      return;
    m_two_level_tried = true;
    const std::size_t n = std::size_t(m_L.rows());
    std::vector<std::size_t> adj_ptr(n + 1);
    for(std::size_t i = 0; i <= n; ++i) adj_ptr[i] = i * m_k;
    const bool built = m_two_level.build(m_L, adj_ptr, m_neighbors, m_options,
                                         m_ordered_points.empty() ? nullptr : &m_ordered_points);
    // blocks of consecutive points are surface patches only in the Morton order
    if(built && !m_ordered_points.empty() && m_options.smoother_block_size > 1)
      m_two_level.build_block_smoother(m_L, csr(m_Lr), m_options.smoother_block_size);
  }

  Locality_order m_order;     // internal order of the points (identity without points)
  std::vector<Eigen::Vector3d> m_ordered_points; // PCG_two_level: coordinates, internal order
  SpMat m_L, m_Aupper;  // in internal order
  Sp_row_matrix m_Lr; // row-major L for the (parallel) products; Lᵀ: transposed_csr(m_L)
  Two_level_preconditioner m_two_level;
  std::vector<Neighbor_index> m_neighbors;
  std::size_t m_k = 0;
  Envelope_solver_options m_options;
  Eigen::VectorXd m_diagA;
  double m_mean_diag = 1.;
  Sparse_cholesky m_cholesky;        // preconditioner, or the Direct factorisation
  Sparse_cholesky m_direct_cholesky; // Direct fallback of the iterative strategies
  bool m_prec_ok = false;
  bool m_direct_ready = false;
  Envelope_solve_report m_report, m_second_report;
  bool m_two_level_tried = false;
};

/// How `Reconstruction_solver` solves its system.
enum class Reconstruction_mode
{
  /// One Cholesky factorisation of LᵀL + τ² I in the constructor; solves are two
  /// triangular solves (cheap, exact).  The default, as before.
  Factorized,
  /// PCG with the two-level preconditioner of `Envelope_strategy::PCG_two_level`
  /// (coarse space over the graph of L) when τ is small, with block Jacobi alone for a
  /// moderate τ (the class default) and with point Jacobi alone when τ is large (see
  /// `Reconstruction_solver_options::block_jacobi_threshold` and `jacobi_threshold`);
  /// set up in the constructor.  The factorisation is only made if the factorised path
  /// is asked for (`solve_factorized()`, `factorize()`) or PCG fails with
  /// `factorized_fallback`.
  Iterative
};

/// Options of `Reconstruction_solver`; the two-level preconditioner settings are
/// inherited from `Two_level_settings`.
struct Reconstruction_solver_options : Two_level_settings
{
  Reconstruction_solver_options() { single_precision_coarse_solves = false; }
  Cholesky_ordering ordering = Cholesky_ordering::Automatic;
  /// Iterative: PCG stops when ||b_c − A u_c|| <= tolerance ||b_c|| for every column c.
  double tolerance = 1e-8;
  int max_iterations = 1000;
  /// Iterative: when PCG does not converge, factorise (once) and solve exactly.
  bool factorized_fallback = true;
  /// Iterative: plain Jacobi-preconditioned CG, with no coarse space to set up, when
  /// τ² >= jacobi_threshold · mean diag(LᵀL).  The shift then bounds the condition
  /// number (to about 4 / jacobi_threshold).  Measured at 100k points with
  /// τ = 0.5 mean|L_ii| (emd_smooth_point_set, ratio about 0.2): 48-57 iterations, 0.35 s
  /// per reconstruction including the set-up, against 0.8-0.9 s with the two-level
  /// preconditioner; block Jacobi (below) takes 35-41 iterations there, but its blocks
  /// cost as much time as they save.  0 disables.
  double jacobi_threshold = 0.05;
  /// Iterative, with point coordinates (Morton order): CG preconditioned by the exact
  /// inverses of LᵀL + τ² I on blocks of `smoother_block_size` consecutive points
  /// (`Block_jacobi_smoother`), no coarse space, when block_jacobi_threshold · mean
  /// diag(LᵀL) <= τ² < jacobi_threshold · mean diag(LᵀL) (point Jacobi without
  /// coordinates).  One-level preconditioners need more iterations as τ shrinks, the
  /// two-level one about the same, but its set-up (aggregation, coarse factorisation,
  /// block smoother, damping estimate) costs as much as 50-100 one-level iterations.
  /// Measured at 69827 points (set-up + first solve, tolerance 1e-8): ratio 0.0084 (the
  /// class default τ = 0.1 mean|L_ii|) block Jacobi 118 iterations, 0.46 s, two-level
  /// 27 iterations, 0.73 s; ratio 0.0021: 204 iterations, 0.68 s against 34, 0.84 s;
  /// ratio 0.00053: 360 iterations, 1.36 s against 41, 1.21 s.  A later solve with the
  /// same solver costs about the same either way at ratio 0.0084 (0.38 against 0.37 s),
  /// so the threshold sits between the default and half the default τ.  0 disables.
  double block_jacobi_threshold = 0.004;
};

/// What the last solve of a `Reconstruction_solver` did.
struct Reconstruction_solve_report
{
  bool iterative = false;
  int iterations = 0;           ///< largest PCG iteration count over the columns
  double relative_residual = 0.;///< largest relative residual over the columns (PCG)
  bool success = false;
};

/// Reconstruction (Eq. 11-12): solves
///   (LᵀL + τ² I) U = Lᵀ R
/// for an n x r right-hand side R (r = 3 for point coordinates).  With
/// R = diag(f') N − L P this gives the displacement U = P' − P minimising Eq. 11,
/// which avoids cancellation for georeferenced coordinates; `solve_normal(B)` solves
/// (LᵀL + τ² I) U = B for a caller-assembled right-hand side.
///
/// Factorized mode (the 2- and 3-argument constructors): LᵀL + τ² I is factorised in the
/// constructor.  Iterative mode: see `Reconstruction_mode::Iterative`.  The solve
/// functions are `const` but update internal workspace (and may factorise lazily): one
/// object must not be used by several threads at the same time.
class Reconstruction_solver
{
public:
  typedef Eigen::SparseMatrix<double, Eigen::ColMajor, int> SpMat;

  Reconstruction_solver(const SpMat& L, double tau,
                        Cholesky_ordering ordering = Cholesky_ordering::Automatic)
    : m_Lt(L.transpose()), m_tau2(tau * tau), m_cholesky(ordering)
  {
    if(L.rows() != L.cols())
      throw std::invalid_argument("Reconstruction_solver: L must be square");
    m_options.ordering = ordering;
    m_Lt.makeCompressed();
    factorize();
  }

  /// With `points` (size n), the solver works internally on the points sorted along a
  /// Morton curve (faster sparse products) and the coarse space of the iterative mode
  /// reproduces linear functions (`Two_level_settings::linear_coarse_space`); results
  /// are in the caller's order.
  Reconstruction_solver(const SpMat& L, double tau, Reconstruction_mode mode,
                        const Reconstruction_solver_options& options = Reconstruction_solver_options(),
                        const std::vector<Eigen::Vector3d>* points = nullptr)
    : m_tau2(tau * tau), m_mode(mode), m_options(options), m_cholesky(options.ordering)
  {
    if(L.rows() != L.cols())
      throw std::invalid_argument("Reconstruction_solver: L must be square");
    if(points != nullptr && Eigen::Index(points->size()) == L.rows()) {
      m_order = Locality_order(*points);
      m_points = m_order.values_to_internal(*points);
    }
    SpMat Li = m_order.permute_matrix(L, options.parallel);
    Li.makeCompressed();
    transpose_matrix(Li, m_Lt);
    if(mode == Reconstruction_mode::Factorized)
      factorize();
    else {
      m_L.swap(Li);
      setup_iterative();
    }
  }

  /// U with (LᵀL + τ² I) U = Lᵀ R (Factorized: exact; Iterative: PCG to the tolerance
  /// of the options, started from `initial_guess` (n x r) when given, e.g. the previous
  /// displacement).
  Eigen::MatrixXd solve(const Eigen::MatrixXd& rhs) const { return solve(rhs, nullptr); }

  Eigen::MatrixXd solve(const Eigen::MatrixXd& rhs, const Eigen::MatrixXd* initial_guess) const
  {
    if(m_mode == Reconstruction_mode::Iterative)
      return solve_iterative(rhs, m_options.tolerance, initial_guess);
    return solve_factorized(rhs);
  }

  /// (LᵀL + τ² I) U = B.
  Eigen::MatrixXd solve_normal(const Eigen::MatrixXd& B) const
  {
    if(m_mode == Reconstruction_mode::Iterative)
      return solve_normal_iterative(B, m_options.tolerance, nullptr);
    return solve_normal_factorized(B);
  }

  /// PCG whatever the mode (the preconditioner is built on first use).
  Eigen::MatrixXd solve_iterative(const Eigen::MatrixXd& rhs, double tolerance,
                                  const Eigen::MatrixXd* initial_guess = nullptr) const
  {
    if(!setup_iterative_lazily() || rhs.rows() != m_Lt.cols()) {
      m_report = Reconstruction_solve_report();
      return Eigen::MatrixXd();
    }
    Row_block R = m_order.rows_to_internal(rhs), B;
    sparse_times_block(transposed_csr(m_L), R, B, m_options.parallel);
    return solve_block_in_caller_order(B, tolerance, initial_guess);
  }

  Eigen::MatrixXd solve_normal_iterative(const Eigen::MatrixXd& B, double tolerance,
                                         const Eigen::MatrixXd* initial_guess = nullptr) const
  {
    if(!setup_iterative_lazily() || B.rows() != m_Lt.cols()) {
      m_report = Reconstruction_solve_report();
      return Eigen::MatrixXd();
    }
    return solve_block_in_caller_order(Row_block(m_order.rows_to_internal(B)), tolerance, initial_guess);
  }

  /// Exact solve whatever the mode (factorises on first use).
  Eigen::MatrixXd solve_factorized(const Eigen::MatrixXd& rhs) const
  {
    if(rhs.rows() != m_Lt.cols()) {
      m_report = Reconstruction_solve_report();
      return Eigen::MatrixXd();
    }
    return m_order.rows_to_external(
      solve_normal_factorized_internal(Eigen::MatrixXd(m_Lt * m_order.rows_to_internal(rhs))));
  }

  Eigen::MatrixXd solve_normal_factorized(const Eigen::MatrixXd& B) const
  {
    if(B.rows() != m_Lt.cols()) {
      m_report = Reconstruction_solve_report();
      return Eigen::MatrixXd();
    }
    return m_order.rows_to_external(solve_normal_factorized_internal(m_order.rows_to_internal(B)));
  }

  /// Makes the factorisation of LᵀL + τ² I now (no-op if done); false on failure.
  bool factorize() const
  {
    if(m_factorization_tried) return m_cholesky.factorized();
    m_factorization_tried = true;
    SpMat Lc = m_Lt.transpose();
    SpMat I(Lc.rows(), Lc.cols());
    I.setIdentity();
    SpMat M = SpMat(m_Lt * Lc + m_tau2 * I).triangularView<Eigen::Upper>();
    M.makeCompressed();
    return m_cholesky.compute(M);
  }

  bool is_factorized() const { return m_cholesky.factorized(); }
  Reconstruction_mode mode() const { return m_mode; }
  const Reconstruction_solver_options& options() const { return m_options; }
  const Reconstruction_solve_report& last_report() const { return m_report; }
  /// Iterative: number of coarse unknowns of the preconditioner.
  Eigen::Index coarse_size() const { return m_two_level ? m_two_level->coarse_size() : 0; }

  /// Factorized: the factorisation's status.  Iterative: Success if the preconditioner
  /// was set up (or, once made, the factorisation's status).
  Eigen::ComputationInfo info() const
  {
    if(m_mode == Reconstruction_mode::Iterative && !m_factorization_tried)
      return (m_iterative_set_up && m_iterative_ok) ? Eigen::Success : Eigen::NumericalIssue;
    return m_cholesky.info();
  }
  /// Iterative: true if the Jacobi preconditioner was chosen (see `jacobi_threshold`;
  /// also below it, at a τ that asks for block Jacobi, when no point coordinates were
  /// given or a block could not be inverted).
  bool uses_jacobi() const { return m_jacobi; }
  /// Iterative: true if the one-level block-Jacobi preconditioner was chosen (see
  /// `block_jacobi_threshold`).
  bool uses_block_jacobi() const { return m_block_jacobi; }
  /// Iterative mode with the two-level preconditioner: its V-cycle uses the block smoother.
  bool uses_block_smoother() const { return m_two_level && m_two_level->uses_block_smoother(); }
  const Sparse_cholesky& cholesky() const { return m_cholesky; }

private:
  // B (and the result) in internal order.
  Eigen::MatrixXd solve_normal_factorized_internal(const Eigen::MatrixXd& B) const
  {
    m_report = Reconstruction_solve_report();
    if(!factorize()) return Eigen::MatrixXd();
    Eigen::MatrixXd X = m_cholesky.solve(B);
    m_report.success = X.size() > 0;
    return X;
  }

  // B in internal order, the initial guess and the result in the caller's order.
  Eigen::MatrixXd solve_block_in_caller_order(const Row_block& B, double tolerance,
                                              const Eigen::MatrixXd* initial_guess) const
  {
    Eigen::MatrixXd guess;
    if(initial_guess != nullptr && initial_guess->rows() == B.rows() && initial_guess->cols() == B.cols())
      guess = m_order.rows_to_internal(*initial_guess);
    const Eigen::MatrixXd U = solve_block(B, tolerance, guess.size() ? &guess : nullptr);
    return U.size() ? m_order.rows_to_external(U) : U;
  }

  bool setup_iterative_lazily() const
  {
    if(!m_iterative_set_up) {
      transpose_matrix(m_Lt, m_L); // compressed
      setup_iterative();
    }
    return m_iterative_ok;
  }

  // The products read L from the arrays of m_Lt (transposed_csr(m_Lt)) and Lᵀ from
  // those of m_L (transposed_csr(m_L)): no row-major copies.
  void setup_iterative() const
  {
    const SpMat& L = m_L;
    const Eigen::Index n = L.rows();
    m_diag = Eigen::VectorXd::Zero(n); // diag(LᵀL) + τ²
    for(Eigen::Index j = 0; j < n; ++j)
      for(SpMat::InnerIterator it(L, j); it; ++it) m_diag[j] += it.value() * it.value();
    const double mean_diag = (n > 0) ? m_diag.mean() : 0.;
    m_diag.array() += m_tau2;
    m_shift = Eigen::VectorXd::Constant(n, m_tau2);
    m_iterative_set_up = true;
    auto above = [&](double threshold) { return threshold > 0. && m_tau2 >= threshold * mean_diag; };
    m_jacobi = above(m_options.jacobi_threshold);
    if(!m_jacobi && above(m_options.block_jacobi_threshold))
      m_jacobi = !build_block_jacobi(); // point Jacobi without patches (or if a block fails)
    if(m_jacobi || m_block_jacobi) {
      m_iterative_ok = true;
      return;
    }
    // aggregation graph: the off-diagonal pattern of the rows of L (the kNN graph)
    std::vector<std::size_t> ptr(std::size_t(n) + 1, 0);
    std::vector<Neighbor_index> adj;
    adj.reserve(std::size_t(m_Lt.nonZeros()));
    for(Eigen::Index i = 0; i < n; ++i) {
      for(SpMat::InnerIterator it(m_Lt, i); it; ++it) // column i of Lᵀ: row i of L
        if(it.row() != i) adj.push_back(Neighbor_index(it.row()));
      ptr[std::size_t(i) + 1] = adj.size();
    }
    m_two_level.reset(new Two_level_preconditioner());
    m_iterative_ok = m_two_level->build(L, ptr, adj, m_options, m_points.empty() ? nullptr : &m_points) &&
                     m_two_level->set_shift(m_tau2);
    // blocks of consecutive points are surface patches only in the Morton order
    if(m_iterative_ok && !m_points.empty() && m_options.smoother_block_size > 1)
      m_two_level->build_block_smoother(L, transposed_csr(m_Lt), m_options.smoother_block_size, m_tau2);
  }

  // The one-level block-Jacobi preconditioner (see `block_jacobi_threshold`): blocks of
  // consecutive points are surface patches only in the Morton order, i.e. with points.
  bool build_block_jacobi() const
  {
    m_block_jacobi = false;
    if(m_points.empty() || m_options.smoother_block_size <= 1) return false;
    if(!m_blocks.build(m_L, transposed_csr(m_Lt).ptr, transposed_csr(m_Lt).idx, transposed_csr(m_Lt).val,
                       m_options.smoother_block_size, m_options.parallel, m_tau2)) {
      m_blocks = Block_jacobi_smoother();
      return false;
    }
    m_blocks.discard_assembled_blocks();
    m_block_jacobi = true;
    return true;
  }

  Eigen::MatrixXd solve_block(const Row_block& B, double tolerance,
                              const Eigen::MatrixXd* initial_guess) const
  {
    const Eigen::Index n = B.rows();
    const bool par = m_options.parallel;
    Row_block tmp;
    auto apply_A = [&](const Row_block& v, Row_block& out) {
      tmp.resize(v.rows(), v.cols());
      sparse_times_block(transposed_csr(m_Lt), v, tmp, par);
      sparse_times_block(transposed_csr(m_L), tmp, out, par, m_shift.data(), nullptr, &v);
    };
    const Eigen::VectorXd inv_diag = m_diag.cwiseInverse();
    auto apply_P = [&](const Row_block& r, Row_block& out, const std::vector<char>&) {
      if(m_jacobi)
        out.noalias() = inv_diag.asDiagonal() * r;
      else if(m_block_jacobi) {
        out.resize(r.rows(), r.cols());
        m_blocks.apply_base(r, out, 1., false);
      } else
        m_two_level->apply(r, out, apply_A, inv_diag, nullptr);
    };
    Row_block X;
    if(initial_guess != nullptr && initial_guess->rows() == n && initial_guess->cols() == B.cols())
      X = *initial_guess;
    else
      X = Row_block::Zero(n, B.cols());
    const PCG_report rep = block_conjugate_gradient(apply_A, apply_P, B, X, tolerance,
                                                    m_options.max_iterations, m_options.parallel);
    m_report = Reconstruction_solve_report();
    m_report.iterative = true;
    m_report.iterations = rep.iterations;
    m_report.relative_residual = rep.relative_residual;
    m_report.success = rep.converged;
    if(!rep.converged && m_options.factorized_fallback) {
      const int its = rep.iterations;
      Eigen::MatrixXd U = solve_normal_factorized_internal(Eigen::MatrixXd(B));
      m_report.iterations = its;
      return U;
    }
    return Eigen::MatrixXd(X);
  }

  Locality_order m_order;                 // internal order (identity without points)
  std::vector<Eigen::Vector3d> m_points;  // in internal order, for the coarse space
  SpMat m_Lt;                             // in internal order
  double m_tau2 = 0.;
  Reconstruction_mode m_mode = Reconstruction_mode::Factorized;
  Reconstruction_solver_options m_options;
  mutable Sparse_cholesky m_cholesky;
  mutable bool m_factorization_tried = false;
  // iterative path
  mutable SpMat m_L;                      // L in internal order (iterative path)
  mutable Eigen::VectorXd m_diag, m_shift;
  mutable std::unique_ptr<Two_level_preconditioner> m_two_level;
  mutable bool m_iterative_set_up = false, m_iterative_ok = false, m_jacobi = false, m_block_jacobi = false;
  mutable Block_jacobi_smoother m_blocks; // the block-Jacobi preconditioner (m_block_jacobi)
  mutable Reconstruction_solve_report m_report;
};

/// \endcond

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_ENVELOPE_SOLVER_H
