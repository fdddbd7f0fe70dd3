// SPDX-License-Identifier: GPL-3.0-or-later
//
// Preconditioned conjugate gradient on a block of right-hand sides, each column with its
// own scalars, with deterministic chunked dot products and the Lanczos estimate of the
// spectrum (role: the iteration of the envelope solves, Eq. 18-19, and of the
// reconstruction, Eq. 12).
// Internal header: users never include it directly.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_BLOCK_CONJUGATE_GRADIENT_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_BLOCK_CONJUGATE_GRADIENT_H

#include <CGAL/Point_set_EMD_3/internal/concurrency.h>
#include <CGAL/Point_set_EMD_3/internal/sparse_row_kernels.h>
#include <CGAL/Point_set_EMD_3/internal/sparse_types.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// \cond SKIP_IN_MANUAL

/// How a conjugate-gradient solve of one column ended.
struct PCG_report
{
  int iterations = 0;
  double relative_residual = 0.; ///< ||b - A x|| / ||b|| at exit (recursive residual)
  bool converged = false;
};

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
    for (std::size_t ch = c0; ch < c1; ++ch)
      body(Eigen::Index(ch) * cg_row_chunk, std::min(n, Eigen::Index(ch + 1) * cg_row_chunk));
  });
}

// Σ_{i in [b, e)} x[i ra] y[i rb] in four partial sums (rows i mod 4).
inline double strided_dot(const double* x, Eigen::Index ra, const double* y, Eigen::Index rb,
                          Eigen::Index b, Eigen::Index e)
{
  double s[4] = {0., 0., 0., 0.};
  Eigen::Index i = b;
  for (; i + 4 <= e; i += 4)
    for (int t = 0; t < 4; ++t) s[t] += x[(i + t) * ra] * y[(i + t) * rb];
  for (; i < e; ++i) s[i % 4] += x[i * ra] * y[i * rb];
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
  if (m < 2)
    return Eigen::VectorXd();
  Eigen::VectorXd diag(m), off(m - 1);
  for (Eigen::Index j = 0; j < m; ++j)
    diag[j] = 1. / alpha[std::size_t(j)] + (j > 0 ? beta[std::size_t(j - 1)] / alpha[std::size_t(j - 1)] : 0.);
  for (Eigen::Index j = 0; j + 1 < m; ++j)
    off[j] = std::sqrt(beta[std::size_t(j)]) / alpha[std::size_t(j)];
  if (!diag.allFinite() || !off.allFinite()) // a breakdown (α = 0): no estimate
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
  for (std::size_t ch = 0; ch < nch; ++ch)
    for (Eigen::Index c = 0; c < r; ++c)
      if (active[std::size_t(c)]) sums[std::size_t(c)] += partial[ch * std::size_t(r) + std::size_t(c)];
}

// The dot products of the columns of A and B that `active` selects, each as `column_dot()`.
inline void column_dots(const Row_block& A, const Row_block& B, const std::vector<char>& active,
                        std::vector<double>& dots, bool parallel = false)
{
  const Eigen::Index n = A.rows(), r = A.cols();
  std::vector<double> partial(std::size_t(cg_chunks(n) * r), 0.);
  for_each_row_chunk(n, parallel, [&](Eigen::Index b, Eigen::Index e) {
    const std::size_t ch = std::size_t(b / cg_row_chunk);
    for (Eigen::Index c = 0; c < r; ++c)
      if (active[std::size_t(c)])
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
    for (Eigen::Index c = 0; c < r; ++c) {
      if (!active[std::size_t(c)]) continue;
      const double a = alpha[std::size_t(c)];
      double* x = X.data() + c;
      double* res = R.data() + c;
      const double* p = P.data() + c;
      const double* q = Q.data() + c;
      for (Eigen::Index i = b; i < e; ++i) {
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
    for (Eigen::Index c = 0; c < r; ++c) {
      if (!active[std::size_t(c)]) continue;
      const double bc = beta[std::size_t(c)];
      double* p = P.data() + c;
      const double* z = Z.data() + c;
      for (Eigen::Index i = b; i < e; ++i) p[i * r] = z[i * r] + bc * p[i * r];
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
  if (X.rows() != n || X.cols() != r) X = Row_block::Zero(n, r);
  std::vector<double> bn(nr), rn(nr), rz(nr), dots, alpha(nr, 0.), beta(nr, 0.), rn2;
  std::vector<char> done(nr, 0), active(nr, 0);
  rep.column_iterations.assign(nr, 0);
  rep.lanczos_alpha.assign(nr, {});
  rep.lanczos_beta.assign(nr, {});
  Row_block R, Z, P, Q;
  for (Row_block* M : {&R, &Z, &P, &Q}) resize_on_huge_pages(*M, n, r);
  apply_A(X, Q);
  R = B - Q;
  int n_done = 0;
  for (Eigen::Index c = 0; c < r; ++c) {
    bn[c] = column_norm(B, c);
    rn[c] = column_norm(R, c);
    if (bn[c] == 0.) {
      X.col(c).setZero();
      rn[c] = 0.;
    }
    if (rn[c] <= tolerances[c] * bn[c]) {
      done[c] = 1;
      ++n_done;
      R.col(c).setZero();
    }
  }
  auto set_active = [&] {
    for (std::size_t c = 0; c < nr; ++c) active[c] = !done[c];
  };
  if (n_done < r) {
    set_active();
    apply_P(R, Z, active);
    P = Z;
    column_dots(R, Z, active, rz, parallel);
    for (int it = 0; it < max_iterations && n_done < r; ++it) {
      apply_A(P, Q);
      set_active();
      column_dots(P, Q, active, dots, parallel);
      for (std::size_t c = 0; c < nr; ++c) {
        if (!active[c]) continue;
        if (!(dots[c] > 0.)) { // loss of positive definiteness: give up on this column
          done[c] = 2;
          ++n_done;
          active[c] = 0;
          R.col(Eigen::Index(c)).setZero();
          P.col(Eigen::Index(c)).setZero();
          continue;
        }
        alpha[c] = rz[c] / dots[c];
        rep.lanczos_alpha[c].push_back(alpha[c]);
      }
      cg_update_columns(X, R, P, Q, alpha, active, rn2, parallel);
      for (std::size_t c = 0; c < nr; ++c) {
        if (!active[c]) continue;
        rn[c] = std::sqrt(rn2[c]);
        rep.column_iterations[c] = it + 1;
        if (rn[c] <= tolerances[c] * bn[c]) {
          done[c] = 1;
          ++n_done;
          R.col(Eigen::Index(c)).setZero();
          P.col(Eigen::Index(c)).setZero();
        }
      }
      if (n_done == r) break;
      set_active();
      apply_P(R, Z, active);
      column_dots(R, Z, active, dots, parallel);
      for (std::size_t c = 0; c < nr; ++c) {
        if (!active[c]) continue;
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
  for (std::size_t c = 0; c < nr; ++c) {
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

/// \endcond

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_BLOCK_CONJUGATE_GRADIENT_H
