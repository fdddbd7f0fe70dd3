// SPDX-License-Identifier: GPL-3.0-or-later
//
// The reconstruction solver of Eq. 11-12: (LᵀL + τ² I) U = Lᵀ R for the displacement of
// the points, factorised or by PCG with the two-level preconditioner.
// Internal header: users never include it directly.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_RECONSTRUCTION_SOLVER_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_RECONSTRUCTION_SOLVER_H

#include <CGAL/Point_set_EMD_3/internal/block_conjugate_gradient.h>
#include <CGAL/Point_set_EMD_3/internal/block_jacobi_smoother.h>
#include <CGAL/Point_set_EMD_3/internal/huge_pages.h>
#include <CGAL/Point_set_EMD_3/internal/locality.h>
#include <CGAL/Point_set_EMD_3/internal/sparse_cholesky.h>
#include <CGAL/Point_set_EMD_3/internal/sparse_row_kernels.h>
#include <CGAL/Point_set_EMD_3/internal/sparse_types.h>
#include <CGAL/Point_set_EMD_3/internal/trace.h>
#include <CGAL/Point_set_EMD_3/internal/two_level_preconditioner.h>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <memory>
#include <stdexcept>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// \cond SKIP_IN_MANUAL

/// How `Reconstruction_solver` solves its system.
enum class Reconstruction_mode
{
  /// One Cholesky factorisation of LᵀL + τ² I in the constructor; solves are two
  /// triangular solves (cheap, exact).  The default.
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
  /// number (to about 4 / jacobi_threshold): at the τ of emd_smooth_point_set, Jacobi
  /// with its set-up is faster than the two-level preconditioner, and block Jacobi
  /// (below) saves iterations, but its blocks cost as much time as they save
  /// (measurements: benchmark/README.md, "The reconstruction's preconditioners").
  /// 0 disables.
  double jacobi_threshold = 0.05;
  /// Iterative, with point coordinates (Morton order): CG preconditioned by the exact
  /// inverses of LᵀL + τ² I on blocks of `smoother_block_size` consecutive points
  /// (`Block_jacobi_smoother`), no coarse space, when block_jacobi_threshold · mean
  /// diag(LᵀL) <= τ² < jacobi_threshold · mean diag(LᵀL) (point Jacobi without
  /// coordinates).  One-level preconditioners need more iterations as τ shrinks, the
  /// two-level one about the same, but its set-up (aggregation, coarse factorisation,
  /// block smoother, damping estimate) costs many one-level iterations.  At the class
  /// default τ = 0.1 mean|L_ii| block Jacobi is the faster for the set-up and first
  /// solve, and a later solve costs about the same either way, so the threshold sits
  /// between the default and half the default τ (measurements: benchmark/README.md,
  /// "The reconstruction's preconditioners").  0 disables.
  double block_jacobi_threshold = 0.004;
};

/// What the last solve of a `Reconstruction_solver` did.
struct Reconstruction_solve_report
{
  bool iterative = false;
  int iterations = 0; ///< largest PCG iteration count over the columns
  double relative_residual = 0.; ///< largest relative residual over the columns (PCG)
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
  Reconstruction_solver(const SpMat& L, double tau,
                        Cholesky_ordering ordering = Cholesky_ordering::Automatic)
    : m_Lt(L.transpose()), m_tau2(tau * tau), m_cholesky(ordering)
  {
    if (L.rows() != L.cols())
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
    if (L.rows() != L.cols())
      throw std::invalid_argument("Reconstruction_solver: L must be square");
    if (points != nullptr && Eigen::Index(points->size()) == L.rows()) {
      m_order = Locality_order(*points);
      m_points = m_order.values_to_internal(*points);
    }
    SpMat Li = m_order.permute_matrix(L, options.parallel);
    Li.makeCompressed();
    transpose_matrix(Li, m_Lt);
    if (mode == Reconstruction_mode::Factorized)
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
    if (m_mode == Reconstruction_mode::Iterative)
      return solve_iterative(rhs, m_options.tolerance, initial_guess);
    return solve_factorized(rhs);
  }

  /// (LᵀL + τ² I) U = B.
  Eigen::MatrixXd solve_normal(const Eigen::MatrixXd& B) const
  {
    if (m_mode == Reconstruction_mode::Iterative)
      return solve_normal_iterative(B, m_options.tolerance, nullptr);
    return solve_normal_factorized(B);
  }

  /// PCG whatever the mode (the preconditioner is built on first use).
  Eigen::MatrixXd solve_iterative(const Eigen::MatrixXd& rhs, double tolerance,
                                  const Eigen::MatrixXd* initial_guess = nullptr) const
  {
    if (!setup_iterative_lazily() || rhs.rows() != m_Lt.cols()) {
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
    if (!setup_iterative_lazily() || B.rows() != m_Lt.cols()) {
      m_report = Reconstruction_solve_report();
      return Eigen::MatrixXd();
    }
    return solve_block_in_caller_order(Row_block(m_order.rows_to_internal(B)), tolerance, initial_guess);
  }

  /// Exact solve whatever the mode (factorises on first use).
  Eigen::MatrixXd solve_factorized(const Eigen::MatrixXd& rhs) const
  {
    if (rhs.rows() != m_Lt.cols()) {
      m_report = Reconstruction_solve_report();
      return Eigen::MatrixXd();
    }
    return m_order.rows_to_external(
      solve_normal_factorized_internal(Eigen::MatrixXd(m_Lt * m_order.rows_to_internal(rhs))));
  }

  Eigen::MatrixXd solve_normal_factorized(const Eigen::MatrixXd& B) const
  {
    if (B.rows() != m_Lt.cols()) {
      m_report = Reconstruction_solve_report();
      return Eigen::MatrixXd();
    }
    return m_order.rows_to_external(solve_normal_factorized_internal(m_order.rows_to_internal(B)));
  }

  /// Makes the factorisation of LᵀL + τ² I now (no-op if done); false on failure.
  bool factorize() const
  {
    if (m_factorization_tried) return m_cholesky.factorized();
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
    if (m_mode == Reconstruction_mode::Iterative && !m_factorization_tried)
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
    if (!factorize()) return Eigen::MatrixXd();
    Eigen::MatrixXd X = m_cholesky.solve(B);
    m_report.success = X.size() > 0;
    return X;
  }

  // B in internal order, the initial guess and the result in the caller's order.
  Eigen::MatrixXd solve_block_in_caller_order(const Row_block& B, double tolerance,
                                              const Eigen::MatrixXd* initial_guess) const
  {
    Eigen::MatrixXd guess;
    if (initial_guess != nullptr && initial_guess->rows() == B.rows() && initial_guess->cols() == B.cols())
      guess = m_order.rows_to_internal(*initial_guess);
    const Eigen::MatrixXd U = solve_block(B, tolerance, guess.size() ? &guess : nullptr);
    return U.size() ? m_order.rows_to_external(U) : U;
  }

  bool setup_iterative_lazily() const
  {
    if (!m_iterative_set_up) {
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
    for (Eigen::Index j = 0; j < n; ++j)
      for (SpMat::InnerIterator it(L, j); it; ++it) m_diag[j] += it.value() * it.value();
    const double mean_diag = (n > 0) ? m_diag.mean() : 0.;
    m_diag.array() += m_tau2;
    m_shift = Eigen::VectorXd::Constant(n, m_tau2);
    m_iterative_set_up = true;
    auto above = [&](double threshold) { return threshold > 0. && m_tau2 >= threshold * mean_diag; };
    m_jacobi = above(m_options.jacobi_threshold);
    if (!m_jacobi && above(m_options.block_jacobi_threshold))
      m_jacobi = !build_block_jacobi(); // point Jacobi without patches (or if a block fails)
    if (m_jacobi || m_block_jacobi) {
      m_iterative_ok = true;
      return;
    }
    // aggregation graph: the off-diagonal pattern of the rows of L (the kNN graph)
    std::vector<std::size_t> ptr(std::size_t(n) + 1, 0);
    std::vector<Neighbor_index> adj;
    adj.reserve(std::size_t(m_Lt.nonZeros()));
    for (Eigen::Index i = 0; i < n; ++i) {
      for (SpMat::InnerIterator it(m_Lt, i); it; ++it) // column i of Lᵀ: row i of L
        if (it.row() != i) adj.push_back(Neighbor_index(it.row()));
      ptr[std::size_t(i) + 1] = adj.size();
    }
    m_two_level.reset(new Two_level_preconditioner());
    m_iterative_ok = m_two_level->build(L, ptr, adj, m_options, m_points.empty() ? nullptr : &m_points) &&
      m_two_level->set_shift(m_tau2);
    // blocks of consecutive points are surface patches only in the Morton order
    if (m_iterative_ok && !m_points.empty() && m_options.smoother_block_size > 1)
      m_two_level->build_block_smoother(L, transposed_csr(m_Lt), m_options.smoother_block_size, m_tau2);
  }

  // The one-level block-Jacobi preconditioner (see `block_jacobi_threshold`): blocks of
  // consecutive points are surface patches only in the Morton order, i.e. with points.
  bool build_block_jacobi() const
  {
    m_block_jacobi = false;
    if (m_points.empty() || m_options.smoother_block_size <= 1) return false;
    if (!m_blocks.build(m_L, transposed_csr(m_Lt).ptr, transposed_csr(m_Lt).idx, transposed_csr(m_Lt).val,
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
      if (m_jacobi)
        out.noalias() = inv_diag.asDiagonal() * r;
      else if (m_block_jacobi) {
        out.resize(r.rows(), r.cols());
        m_blocks.apply_base(r, out, 1., false);
      } else
        m_two_level->apply(r, out, apply_A, inv_diag, nullptr);
    };
    Row_block X;
    if (initial_guess != nullptr && initial_guess->rows() == n && initial_guess->cols() == B.cols())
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
    if (!rep.converged && m_options.factorized_fallback) {
      const int its = rep.iterations;
      Eigen::MatrixXd U = solve_normal_factorized_internal(Eigen::MatrixXd(B));
      m_report.iterations = its;
      return U;
    }
    return Eigen::MatrixXd(X);
  }

  Locality_order m_order; // internal order (identity without points)
  std::vector<Eigen::Vector3d> m_points; // in internal order, for the coarse space
  SpMat m_Lt; // in internal order
  double m_tau2 = 0.;
  Reconstruction_mode m_mode = Reconstruction_mode::Factorized;
  Reconstruction_solver_options m_options;
  mutable Sparse_cholesky m_cholesky;
  mutable bool m_factorization_tried = false;
  // iterative path
  mutable SpMat m_L; // L in internal order (iterative path)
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

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_RECONSTRUCTION_SOLVER_H
