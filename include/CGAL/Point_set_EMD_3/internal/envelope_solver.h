// SPDX-License-Identifier: GPL-3.0-or-later
//
// The envelope solver: the biharmonic interpolation of Eq. 9 and its feature-aware
// form, Eq. 18-19, for a fixed Laplacian and a new set of anchors (the extrema) per
// call; both envelopes of a sifting step are solved together.
// Internal header: users never include it directly.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_ENVELOPE_SOLVER_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_ENVELOPE_SOLVER_H

#include <CGAL/Point_set_EMD_3/internal/block_conjugate_gradient.h>
#include <CGAL/Point_set_EMD_3/internal/concurrency.h>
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
#include <chrono>
#include <cmath>
#include <cstddef>
#include <memory>
#include <stdexcept>
#include <utility>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// \cond SKIP_IN_MANUAL

/// How `Envelope_solver::interpolate()` solves its system.
enum class Envelope_strategy
{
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
  /// see `Envelope_solver_options::jacobi_anchor_fraction` and `jacobi_partner_factor`);
  /// per call, the small coarse matrix
  /// P̂ᵀ((LᵀL)_FF + m²D)P̂ (P̂ = prolongation with anchor rows removed) is factorised.
  /// With the linear coarse space (point coordinates given) the iteration count hardly
  /// depends on the anchor density, and the block smoother lowers it; with the constant
  /// one it grows steeply when the anchors are few (measurements: benchmark/README.md,
  /// "Two-level envelope PCG: linear and constant coarse spaces").  The default.
  PCG_two_level
};

/// Options of `Envelope_solver`; the settings of the two-level preconditioner
/// (`coarsening_hops`, `round_aggregates`, `prolongation_smoothing`,
/// `multiplicative`, `jacobi_damping`, `smoother_block_size`, `block_damping`,
/// `parallel`) are inherited from `Two_level_settings`.
struct Envelope_solver_options : Two_level_settings
{
  Envelope_strategy strategy = Envelope_strategy::PCG_two_level;
  /// PCG stops when ||b - A x|| <= tolerance ||b|| on the reduced system.  The envelopes
  /// then differ from the exact solve by a small multiple of the tolerance, relative
  /// (measurements: benchmark/README.md, "The envelope solves' tolerance").
  double tolerance = 1e-6;
  /// PCG_two_level: a call whose anchors are at least this fraction of the points is
  /// solved with the Jacobi preconditioner instead; the coarse space is built only when
  /// a call with sparser anchors first needs it.  Dense anchors leave only small free
  /// gaps, and the reduced system is well conditioned: on the first IMF level Jacobi's
  /// iterations (one product with LᵀL each) take about as long as the two-level ones
  /// (three products and a coarse solve each) with their per-call set-up, and no coarse
  /// space has to be built; on the second level Jacobi needs far more iterations, so the
  /// threshold lies between the anchor fractions of the two levels (measurements:
  /// benchmark/README.md, "Jacobi for densely anchored envelopes").  0 disables it, and
  /// the pair rule of `jacobi_partner_factor` with it.
  double jacobi_anchor_fraction = 0.03;
  /// In a pair of envelopes solved as one block, a column with at least this times the
  /// anchors of the other column also uses Jacobi when the other does (Jacobi's
  /// iterations grow about as 1/anchors, so it needs at most about 1.5 times the
  /// other's): the block iterates until that column has converged anyway, and the
  /// coarse space and its set-up cost more time and memory than the extra iterations
  /// (benchmark/README.md, "Memory at 100k points: 272 → 136 MiB (seventh session)").
  double jacobi_partner_factor = 2.0 / 3.0;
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
    if (L.cols() != n)
      throw std::invalid_argument("Envelope_solver: L must be square");
    m_k = (n > 0) ? neighbors.size() / static_cast<std::size_t>(n) : 0;
    if (m_k * static_cast<std::size_t>(n) != neighbors.size())
      throw std::invalid_argument("Envelope_solver: neighbors must have n*k entries");
    if (points != nullptr && Eigen::Index(points->size()) != n) points = nullptr;
    Trace_timer step_timer;
    if (points != nullptr) m_order = Locality_order(*points);
    const double order_seconds = step_timer.seconds();
    step_timer.restart();
    assign_by_swap(m_L, m_order.permute_matrix(L, options.parallel));
    const double permute_seconds = step_timer.seconds();
    step_timer.restart();
    m_neighbors = m_order.neighbors_to_internal(neighbors, m_k);
    std::vector<Eigen::Vector3d> ordered_points =
      (points != nullptr) ? m_order.values_to_internal(*points) : std::vector<Eigen::Vector3d>();
    m_L.makeCompressed();
    convert_storage_order(m_L, m_Lr); // L, row-major; Lᵀ is read from the arrays of m_L

    m_diagA = Eigen::VectorXd::Zero(n); // diag(LᵀL) = squared column norms of L
    for (Eigen::Index j = 0; j < n; ++j)
      for (SpMat::InnerIterator it(m_L, j); it; ++it)
        m_diagA[j] += it.value() * it.value();
    m_mean_diag = (n > 0) ? m_diagA.mean() : 1.;
    if (!(m_mean_diag > 0.)) m_mean_diag = 1.;
    trace_solves("envelope solver: morton %.3f permute %.3f copies %.3f\n", order_seconds, permute_seconds,
                 step_timer.seconds());

    if (options.strategy == Envelope_strategy::PCG_jacobi)
      return;
    if (options.strategy == Envelope_strategy::PCG_two_level) {
      m_ordered_points = std::move(ordered_points); // for the coarse space, built on first need
      return;
    }
    assign_by_swap(m_Aupper, normal_matrix_upper());
    if (options.strategy == Envelope_strategy::Direct)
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
    if (f.size() != n)
      throw std::invalid_argument("Envelope_solver::interpolate: f has the wrong size");
    const std::vector<std::size_t> a = anchors_to_internal(anchors);
    const Eigen::VectorXd guess = guess_to_internal(initial_guess);
    const Eigen::VectorXd g = interpolate_in_internal_order(
      a, m_order.rows_to_internal(f), m, guess.size() ? &guess : nullptr, m_report);
    return m_order.rows_to_external(g);
  }

  /// The upper and lower envelopes of one sifting step: `interpolate(maxima, f, m,
  /// upper_guess)` and `interpolate(minima, f, m, lower_guess)`, bitwise the same results,
  /// unless a member nearly as densely anchored as a Jacobi partner takes Jacobi too
  /// (`Envelope_solver_options::jacobi_partner_factor`); then within the solver's tolerance.
  /// The iterative strategies solve the two systems as the two columns of one block
  /// PCG: every product with L, Lᵀ and the prolongation reads the matrix once for both
  /// (the products are memory-bound, so a pass for two columns costs much less than two
  /// concurrent passes for one; measurements: benchmark/README.md, "The previous run
  /// (f74ae18, 17:41-17:50, a fast phase)"), the two coarse factorisations and coarse
  /// solves run concurrently.  `last_report()` and `last_second_report()` describe the
  /// two solves.
  std::pair<Eigen::VectorXd, Eigen::VectorXd>
  interpolate_pair(const std::vector<std::size_t>& maxima, const std::vector<std::size_t>& minima,
                   const Eigen::VectorXd& f, double m,
                   const Eigen::VectorXd* upper_guess = nullptr,
                   const Eigen::VectorXd* lower_guess = nullptr)
  {
    const Eigen::Index n = m_L.rows();
    if (f.size() != n)
      throw std::invalid_argument("Envelope_solver::interpolate: f has the wrong size");
    const std::vector<std::size_t> a = anchors_to_internal(maxima), b = anchors_to_internal(minima);
    const Eigen::VectorXd fi = m_order.rows_to_internal(f);
    const Eigen::VectorXd ga = guess_to_internal(upper_guess), gb = guess_to_internal(lower_guess);
    const bool block = (m_options.strategy == Envelope_strategy::PCG_two_level ||
                        m_options.strategy == Envelope_strategy::PCG_jacobi) &&
      !a.empty() && !b.empty();
    Eigen::VectorXd upper, lower;
    if (!block) {
      upper = interpolate_in_internal_order(a, fi, m, ga.size() ? &ga : nullptr, m_report);
      lower = interpolate_in_internal_order(b, fi, m, gb.size() ? &gb : nullptr, m_second_report);
    } else {
      m_report = Envelope_solve_report();
      m_second_report = Envelope_solve_report();
      const Envelope_system sa = make_system(a, fi, m), sb = make_system(b, fi, m);
      bool setup_failed = false;
      std::vector<Eigen::VectorXd> g = solve_pcg({&sa, &sb}, {ga.size() ? &ga : nullptr, gb.size() ? &gb : nullptr},
                                                 {&m_report, &m_second_report}, &setup_failed);
      if (setup_failed) { // each envelope on its own, as two interpolate() calls would do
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
    for (std::size_t t = 0; t < anchors.size(); ++t) {
      if (anchors[t] >= n)
        throw std::out_of_range("Envelope_solver::interpolate: anchor index");
      a[t] = m_order.new_index(anchors[t]);
    }
    return a;
  }

  Eigen::VectorXd guess_to_internal(const Eigen::VectorXd* guess) const
  {
    if (guess == nullptr || guess->size() != m_L.rows())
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
    for (std::size_t a : anchors) {
      if (a >= static_cast<std::size_t>(n))
        throw std::out_of_range("Envelope_solver::interpolate: anchor index");
      sys.is_anchor[a] = 1;
      sys.fhat[Eigen::Index(a)] = f[Eigen::Index(a)];
    }
    std::size_t n_anchors = 0;
    for (Eigen::Index i = 0; i < n; ++i)
      if (sys.is_anchor[std::size_t(i)]) {
        sys.mean_anchor += sys.fhat[i];
        ++n_anchors;
      }
    sys.mean_anchor /= double(std::max<std::size_t>(1, n_anchors));

    // weighted term of Eq. 18 (m > 0): diagonal D and vector c on the free set
    Eigen::VectorXd c;
    set_zero_on_huge_pages(sys.D, n, 1);
    set_zero_on_huge_pages(c, n, 1);
    const double m2 = m * m;
    if (m2 > 0. && m_k > 0) {
      for (Eigen::Index i = 0; i < n; ++i) {
        if (!sys.is_anchor[std::size_t(i)]) continue;
        const Neighbor_index* nb = m_neighbors.data() + std::size_t(i) * m_k;
        for (std::size_t t = 0; t < m_k; ++t) {
          const std::size_t j = nb[t];
          if (j >= std::size_t(n) || sys.is_anchor[j]) continue;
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
    if (f.size() != n)
      throw std::invalid_argument("Envelope_solver::interpolate: f has the wrong size");
    if (anchors.empty()) {
      report.success = true;
      return Eigen::VectorXd::Zero(n);
    }
    const Envelope_system sys = make_system(anchors, f, m);
    Eigen::VectorXd g;
    if (m_options.strategy == Envelope_strategy::Direct)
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
    if (!report.success && m_options.direct_fallback &&
        m_options.strategy != Envelope_strategy::Direct) {
      if (!m_direct_ready) {
        if (m_Aupper.size() == 0)
          assign_by_swap(m_Aupper, normal_matrix_upper());
        setup_direct();
      }
      const int its = report.iterations;
      g = solve_direct(sys.is_anchor, sys.fhat, sys.D, sys.b, report);
      report.iterations = its;
      report.strategy = Envelope_strategy::Direct;
    }
    for (std::size_t a : anchors) g[Eigen::Index(a)] = f[Eigen::Index(a)];
    return g;
  }

public:
  const Envelope_solve_report& last_report() const { return m_report; }
  const Envelope_solver_options& options() const { return m_options; }
  /// The mean diagonal of LᵀL.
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
    for (Eigen::Index i = 0; i < v.size(); ++i)
      if (is_anchor[std::size_t(i)]) v[i] = 0.;
  }

  void setup_direct()
  {
    Sparse_cholesky& chol = (m_options.strategy == Envelope_strategy::Direct)
      ? m_cholesky
      : m_direct_cholesky;
    chol = Sparse_cholesky(m_options.ordering);
    m_direct_ready = chol.analyze(m_Aupper);
  }

  Eigen::VectorXd solve_direct(const std::vector<char>& is_anchor, const Eigen::VectorXd& fhat,
                               const Eigen::VectorXd& D, const Eigen::VectorXd& b,
                               Envelope_solve_report& report)
  {
    Sparse_cholesky& chol = (m_options.strategy == Envelope_strategy::Direct)
      ? m_cholesky
      : m_direct_cholesky;
    // B: same pattern as the upper triangle of LᵀL; anchor rows/columns zeroed with
    // their diagonal kept (so that B stays well scaled), m² D added on the free diagonal.
    SpMat B = m_Aupper;
    const Eigen::Index n = B.cols();
    for (Eigen::Index j = 0; j < n; ++j) {
      const bool aj = is_anchor[std::size_t(j)] != 0;
      for (SpMat::InnerIterator it(B, j); it; ++it) {
        const Eigen::Index i = it.row();
        if (i == j) {
          if (!aj) it.valueRef() += D[j];
        } else if (aj || is_anchor[std::size_t(i)])
          it.valueRef() = 0.;
      }
    }
    Eigen::VectorXd rhs = b;
    for (Eigen::Index i = 0; i < n; ++i)
      if (is_anchor[std::size_t(i)]) rhs[i] = m_diagA[i] * fhat[i];
    report.success = m_direct_ready && chol.factorize(B);
    if (!report.success)
      return fhat;
    Eigen::MatrixXd X;
    report.success = chol.solve(Eigen::MatrixXd(rhs), X);
    if (!report.success)
      return fhat;
    return X.col(0);
  }

  // PCG on one or two systems, as the columns of one block solve (column c uses
  // workspace c of the two-level preconditioner).  A column follows bitwise the
  // arithmetic it has alone with the preconditioner chosen for it.  On failure the
  // reports say so and the column is f̂.
  std::vector<Eigen::VectorXd> solve_pcg(const std::vector<const Envelope_system*>& sys,
                                         const std::vector<const Eigen::VectorXd*>& guesses,
                                         const std::vector<Envelope_solve_report*>& reports,
                                         bool* setup_failed = nullptr)
  {
    if (setup_failed != nullptr) *setup_failed = false;
    const Eigen::Index n = m_L.rows(), r = Eigen::Index(sys.size());
    CGAL_assertion(r >= 1 && r <= 2 && guesses.size() == sys.size() && reports.size() == sys.size());
    const bool par = m_options.parallel;
    const Envelope_strategy strategy = m_options.strategy;
    std::vector<Eigen::VectorXd> fail;
    for (const Envelope_system* s : sys) fail.push_back(s->fhat);

    // per column: strategy, diagonal m²D, anchor mask, inverse diagonal
    bool coarse[2] = {false, false};
    Row_block D, inv_diag;
    resize_on_huge_pages(D, n, r);
    resize_on_huge_pages(inv_diag, n, r);
    std::vector<char> msk(static_cast<std::size_t>(n * r));
    // a pair's column that is nearly as densely anchored as a Jacobi partner takes
    // Jacobi too: the block iterates until the partner converges anyway
    bool dense[2] = {false, false};
    double anchors[2] = {0., 0.};
    for (Eigen::Index c = 0; c < r; ++c) {
      const std::vector<char>& a = sys[std::size_t(c)]->is_anchor;
      anchors[c] = double(std::count(a.begin(), a.end(), char(1)));
      dense[c] = densely_anchored(anchors[c]);
    }
    for (Eigen::Index c = 0; c < r; ++c) {
      const Envelope_system& s = *sys[std::size_t(c)];
      const bool near_partner =
        r == 2 && dense[1 - c] && anchors[c] >= m_options.jacobi_partner_factor * anchors[1 - c];
      const bool jacobi = strategy == Envelope_strategy::PCG_jacobi ||
        (strategy == Envelope_strategy::PCG_two_level && (dense[c] || near_partner));
      coarse[c] = strategy == Envelope_strategy::PCG_two_level && !jacobi;
      reports[std::size_t(c)]->strategy = jacobi ? Envelope_strategy::PCG_jacobi : strategy;
      D.col(c) = s.D;
      for (Eigen::Index i = 0; i < n; ++i) msk[std::size_t(i * r + c)] = s.is_anchor[std::size_t(i)];
      Eigen::VectorXd inv = (m_diagA + s.D).cwiseInverse();
      mask(inv, s.is_anchor);
      inv_diag.col(c) = inv;
    }
    // set-up: the coarse space (once), then each column's coarse factor, concurrently
    bool ok[2] = {true, true};
    if (coarse[0] || coarse[1])
      build_two_level(); // a no-op after the first call
    if (r == 2 && coarse[1])
      ok[1] = m_two_level.prepare_workspace(1); // before the concurrent set-up: reads slot 0
    auto set_up = [&](int c) {
      const auto t0 = std::chrono::steady_clock::now();
      if (c < r && coarse[c] && ok[c])
        ok[c] = m_two_level.set_anchors(m_L, sys[std::size_t(c)]->is_anchor, sys[std::size_t(c)]->D, c);
      if (c < r)
        reports[std::size_t(c)]->setup_seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    };
    run_concurrently(
      par && r == 2 && coarse[0] && coarse[1], [&] { set_up(0); }, [&] { set_up(1); });
    if (!ok[0] || !ok[1]) { // a preconditioner could not be set up (cannot happen in practice)
      if (setup_failed != nullptr) *setup_failed = true;
      for (Envelope_solve_report* rep : reports) rep->success = false;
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
    auto apply_P = [&](const Row_block& R, Row_block& out, const std::vector<char>& active) {
      // the V-cycle only while a two-level column is still iterating
      const bool coarse_now[2] = {coarse[0] && active[0] != 0, r == 2 && coarse[1] && active[1] != 0};
      if (coarse_now[0] || coarse_now[1])
        m_two_level.apply_block(R, out, apply_A_then, inv_diag, msk.data(), coarse_now);
      else {
        out.noalias() = inv_diag.cwiseProduct(R);
        return;
      }
      for (Eigen::Index c = 0; c < r; ++c)
        if (!coarse_now[c]) out.col(c) = inv_diag.col(c).cwiseProduct(R.col(c)); // Jacobi, or a zero column
    };

    // unknowns: x_c = g_c − g0_c on F, g0 = the initial guess, or the mean anchor value
    const auto t_iter = std::chrono::steady_clock::now();
    Row_block G0, B;
    resize_on_huge_pages(G0, n, r);
    resize_on_huge_pages(B, n, r);
    for (Eigen::Index c = 0; c < r; ++c) {
      const Envelope_system& s = *sys[std::size_t(c)];
      const Eigen::VectorXd* guess = guesses[std::size_t(c)];
      Eigen::VectorXd g0 = (guess != nullptr && guess->size() == n)
        ? *guess
        : Eigen::VectorXd::Constant(n, s.mean_anchor);
      mask(g0, s.is_anchor);
      G0.col(c) = g0;
      B.col(c) = s.b;
    }
    Row_block r0;
    apply_A(G0, r0);
    const Row_block rhs = B - r0;
    // relative tolerance with respect to the full right-hand side b, not rhs
    std::vector<double> bn(static_cast<std::size_t>(r), 0.), rn(bn), tol(bn);
    for (Eigen::Index c = 0; c < r; ++c) {
      const std::size_t cc = std::size_t(c);
      bn[cc] = column_norm(B, c);
      rn[cc] = column_norm(rhs, c);
      tol[cc] = (rn[cc] > 0.) ? m_options.tolerance * bn[cc] / rn[cc] : m_options.tolerance;
    }
    Row_block x = Row_block::Zero(n, r);
    const Block_PCG_report rep = block_conjugate_gradient(apply_A, apply_P, rhs, x, tol,
                                                          m_options.max_iterations, par);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_iter).count();
    if constexpr (tracing_solves) {
      for (std::size_t c = 0; c < std::size_t(r); ++c) {
        const Eigen::VectorXd ritz = lanczos_ritz_values(rep.lanczos_alpha[c], rep.lanczos_beta[c]);
        if (ritz.size() < 4) continue;
        trace_solves("ritz values of M^-1 A, column %zu (%s, %ld steps): %.4g %.4g %.4g %.4g ... %.4g; ratio %.3g\n",
                     c, coarse[c] ? "two-level" : "no coarse space", long(ritz.size()), ritz[0], ritz[1], ritz[2],
                     ritz[3], ritz[ritz.size() - 1], ritz[ritz.size() - 1] / ritz[0]);
      }
    }
    std::vector<Eigen::VectorXd> g(static_cast<std::size_t>(r));
    for (Eigen::Index c = 0; c < r; ++c) {
      const std::size_t cc = std::size_t(c);
      Envelope_solve_report& report = *reports[cc];
      report.iterations = rep.column_iterations[cc];
      report.relative_residual = (bn[cc] > 0.) ? rep.column_residuals[cc] * rn[cc] / bn[cc] : 0.;
      report.success = rep.column_converged[cc] != 0;
      report.iteration_seconds = seconds;
      g[cc] = Eigen::VectorXd(G0.col(c)) + Eigen::VectorXd(x.col(c));
      for (Eigen::Index i = 0; i < n; ++i)
        if (sys[cc]->is_anchor[std::size_t(i)]) g[cc][i] = sys[cc]->fhat[i];
    }
    return g;
  }

  // `anchors` are at least `jacobi_anchor_fraction` of the points (Jacobi is then used).
  bool densely_anchored(double anchors) const
  {
    const double fraction = m_options.jacobi_anchor_fraction;
    return fraction > 0. && m_L.rows() > 0 && anchors >= fraction * double(m_L.rows());
  }

  // Builds the coarse space once; a failed build is not retried (the solves then fall
  // back to Direct).
  void build_two_level()
  {
    if (m_two_level_tried)
      return;
    m_two_level_tried = true;
    const std::size_t n = std::size_t(m_L.rows());
    std::vector<std::size_t> adj_ptr(n + 1);
    for (std::size_t i = 0; i <= n; ++i) adj_ptr[i] = i * m_k;
    const bool built = m_two_level.build(m_L, adj_ptr, m_neighbors, m_options,
                                         m_ordered_points.empty() ? nullptr : &m_ordered_points);
    // blocks of consecutive points are surface patches only in the Morton order
    if (built && !m_ordered_points.empty() && m_options.smoother_block_size > 1)
      m_two_level.build_block_smoother(m_L, csr(m_Lr), m_options.smoother_block_size);
  }

  Locality_order m_order; // internal order of the points (identity without points)
  std::vector<Eigen::Vector3d> m_ordered_points; // PCG_two_level: coordinates, internal order
  SpMat m_L, m_Aupper; // in internal order
  Sp_row_matrix m_Lr; // row-major L for the (parallel) products; Lᵀ: transposed_csr(m_L)
  Two_level_preconditioner m_two_level;
  std::vector<Neighbor_index> m_neighbors;
  std::size_t m_k = 0;
  Envelope_solver_options m_options;
  Eigen::VectorXd m_diagA;
  double m_mean_diag = 1.;
  Sparse_cholesky m_cholesky; // the Direct factorisation
  Sparse_cholesky m_direct_cholesky; // Direct fallback of the iterative strategies
  bool m_direct_ready = false;
  Envelope_solve_report m_report, m_second_report;
  bool m_two_level_tried = false;
};

/// \endcond

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_ENVELOPE_SOLVER_H
