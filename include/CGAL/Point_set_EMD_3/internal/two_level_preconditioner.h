// SPDX-License-Identifier: GPL-3.0-or-later
//
// The two-level preconditioner of the envelope and reconstruction systems: a V-cycle of
// (block-)Jacobi smoothing and a coarse-space correction, the coarse space built by
// smoothed aggregation over the kNN graph (role: the preconditioner of Eq. 18-19 and 12).
// Internal header: users never include it directly.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_TWO_LEVEL_PRECONDITIONER_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_TWO_LEVEL_PRECONDITIONER_H

#include <CGAL/Point_set_EMD_3/internal/block_conjugate_gradient.h>
#include <CGAL/Point_set_EMD_3/internal/block_jacobi_smoother.h>
#include <CGAL/Point_set_EMD_3/internal/concurrency.h>
#include <CGAL/Point_set_EMD_3/internal/huge_pages.h>
#include <CGAL/Point_set_EMD_3/internal/locality.h>
#include <CGAL/Point_set_EMD_3/internal/smoothed_aggregation.h>
#include <CGAL/Point_set_EMD_3/internal/sparse_cholesky.h>
#include <CGAL/Point_set_EMD_3/internal/sparse_row_kernels.h>
#include <CGAL/Point_set_EMD_3/internal/trace.h>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <utility>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// \cond SKIP_IN_MANUAL

/// Settings of the two-level preconditioner (see `Envelope_strategy::PCG_two_level`).
struct Two_level_settings
{
  /// Aggregates are the points within `coarsening_hops` kNN hops of a seed.
  /// (2 with round aggregates and the linear coarse space: about 13 points per coarse
  /// unknown at k = 15; 1 hop gives many more coarse unknowns and slower coarse solves,
  /// 3 hops more iterations; measurements: benchmark/README.md,
  /// "Aggregates of 2 kNN hops".)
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
  /// (`Sparse_cholesky::set_single_precision_solves()`): CHOLMOD's own solve makes two
  /// BLAS-2 calls per supernode and substitution, a large overhead on the small
  /// supernodes of a coarse factor, and the PCG iterations stay the same (measurements:
  /// benchmark/README.md, "2026-12-17 (third session), ce7fe8f: single-precision coarse
  /// solves").  `Reconstruction_solver_options` turns it off: its solves have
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
    if (points != nullptr && Eigen::Index(points->size()) != n) points = nullptr;
    const Trace_timer build_timer, step_timer;
    SpMat P = smoothed_aggregation_prolongation(L, adj_ptr, adj, settings.linear_coarse_space ? points : nullptr,
                                                settings.coarsening_hops, settings.round_aggregates,
                                                settings.prolongation_smoothing);
    trace_solves("build: aggregate+smooth %.3f s\n", step_timer.seconds());
    Trace_timer products_timer;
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
    for (Eigen::Index j = 0; j < nc; ++j) m_diag_pos[std::size_t(j)] = find(j, j);
    m_work[0] = Workspace();
    m_work[1] = Workspace();
    m_work[0].matrix = m_pattern;
    trace_solves("build: products+pattern %.3f s\n", products_timer.seconds());
    products_timer.restart();
    m_built = ok && analyze_coarse_pattern(m_pattern, m_work[0].coarse);
    trace_solves("build: analysis %.3f s\n", products_timer.seconds());
    m_work[0].coarse.set_single_precision_solves(m_settings.single_precision_coarse_solves);
    m_work[0].ready = m_built;
    trace_solves("coarse n %ld, pattern nnz %ld, factor nnz %.0f, flops %.3g; build total %.3f s\n", long(nc),
                 long(m_pattern.nonZeros()), m_work[0].coarse.factor_nonzeros(), m_work[0].coarse.factor_flops(),
                 build_timer.seconds());
    return m_built;
  }

  /// Prepares workspace `slot` (0 or 1): each has its own coarse factor and work
  /// vectors: the two columns of a block solve (different anchors) are set up and
  /// corrected concurrently.
  bool prepare_workspace(int slot)
  {
    if (!m_built || slot < 0 || slot > 1) return false;
    Workspace& w = m_work[slot];
    if (w.ready) return true;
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
    if (!prepare_workspace(slot)) return false;
    if (m_blocks.built()) m_blocks.set_anchors(is_anchor, d, slot);
    Trace_timer step_timer;
    std::vector<double> vals = m_base;
    const Eigen::Index n = m_n, nc = m_P.cols();
    std::vector<int> anchors;
    for (Eigen::Index i = 0; i < n; ++i)
      if (is_anchor[std::size_t(i)]) anchors.push_back(int(i));
    const Eigen::Index na = Eigen::Index(anchors.size());
    bool ok = true;
    if (na > 0) {
      // Lᴧ: the columns of L at the anchors (n x na); Pa = ZP (na x nc)
      std::vector<Eigen::Triplet<double, int>> T;
      T.reserve(std::size_t(L.nonZeros() / std::max<Eigen::Index>(1, n) + 1) * anchors.size());
      for (Eigen::Index a = 0; a < na; ++a)
        for (SpMat::InnerIterator it(L, anchors[std::size_t(a)]); it; ++it)
          T.emplace_back(int(it.row()), int(a), it.value());
      SpMat LA(n, na);
      LA.setFromTriplets(T.begin(), T.end());
      T.clear();
      for (Eigen::Index a = 0; a < na; ++a)
        for (Sp_row_matrix::InnerIterator it(m_Pr, anchors[std::size_t(a)]); it; ++it)
          T.emplace_back(int(a), int(it.col()), it.value());
      Sp_row_matrix Pa(na, nc);
      Pa.setFromTriplets(T.begin(), T.end());
      const Sp_row_matrix LAt = LA.transpose(); // na x n
      const Sp_row_matrix G = LAt * m_Cr; // ZAP = LᴧᵀLP, na x nc
      const Sp_row_matrix H = LAt * Sp_row_matrix(LA); // ZAZᵀ, na x na
      const Sp_row_matrix PaT = Pa.transpose(); // nc x na
      const Sp_row_matrix X = PaT * G; // (ZP)ᵀ(ZAP)
      const Sp_row_matrix HPa = H * Pa;
      const Sp_row_matrix Y = PaT * HPa; // (ZP)ᵀ(ZAZᵀ)(ZP)
      ok = ok && scatter_rows(X, -1., vals, true) && scatter_rows(Y, 1., vals, false);
    }
    if (d.size() == n && d.cwiseAbs().maxCoeff() > 0.) {
      std::vector<Eigen::Triplet<double, int>> T;
      Eigen::Index nd = 0;
      for (Eigen::Index i = 0; i < n; ++i) {
        if (is_anchor[std::size_t(i)] || !(d[i] > 0.)) continue;
        const double s = std::sqrt(d[i]);
        for (Sp_row_matrix::InnerIterator it(m_Pr, i); it; ++it)
          T.emplace_back(int(nd), int(it.col()), s * it.value());
        ++nd;
      }
      Sp_row_matrix Pd(nd, nc);
      Pd.setFromTriplets(T.begin(), T.end());
      const Sp_row_matrix PdT = Pd.transpose();
      const Sp_row_matrix W = PdT * Pd;
      ok = ok && scatter_rows(W, 1., vals, false);
    }
    const double corrections_seconds = step_timer.seconds();
    step_timer.restart();
    if (!ok) return false; // cannot happen: the pattern contains every product's pattern
    // coarse unknowns whose aggregate lies entirely in Λ: decoupled, unit-scaled diagonal
    std::vector<char> empty(std::size_t(nc), 1);
    for (Eigen::Index j = 0; j < nc; ++j)
      for (SpMat::InnerIterator it(m_P, j); it; ++it)
        if (!is_anchor[std::size_t(it.row())] && it.value() != 0.) {
          empty[std::size_t(j)] = 0;
          break;
        }
    const double scan_seconds = step_timer.seconds();
    step_timer.restart();
    const bool done = finish(vals, &empty, m_work[slot]);
    trace_solves("set_anchors(slot %d, %ld anchors): corrections %.3f s, empty scan %.3f s, finish %.3f s\n", slot,
                 long(na), corrections_seconds, scan_seconds, step_timer.seconds());
    return done;
  }

  /// Coarse matrix Pᵀ(LᵀL + s I)P (no anchors); numeric factorisation.
  bool set_shift(double s)
  {
    if (!m_built) return false;
    std::vector<double> vals = m_base;
    for (std::size_t t = 0; t < vals.size(); ++t) vals[t] += s * m_ptp[t];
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
    if (!m_settings.multiplicative) {
      out.noalias() = (om * inv_diag).asDiagonal() * R;
      coarse_correct(R, out, mask, w);
      return;
    }
    // symmetric V-cycle: pre-smooth, coarse correction, post-smooth (the blocks exist
    // only for the multiplicative form)
    const bool blocks = m_blocks.built() && mask == nullptr;
    if (blocks) {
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
    if (blocks)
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
    if (blocks) {
      out.resize(R.rows(), R.cols());
      for (Eigen::Index c = 0; c < R.cols(); ++c)
        if (!coarse[c]) out.col(c).setZero();
      m_blocks.apply(R, out, m_block_damping, false, coarse);
    } else {
      out.noalias() = (om * inv_diag).cwiseProduct(R);
    }
    if (!m_settings.multiplicative) {
      coarse_correct_pair(R, out, mask, coarse);
      return;
    }
    apply_A_then(out, w.w2, Residual{R.data()}); // R − A out
    coarse_correct_pair(w.w2, out, mask, coarse);
    // post-smoothing
    if (blocks) {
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
    Trace_timer step_timer;
    m_blocks = Block_jacobi_smoother();
    m_block_lambda = 0.;
    if (!m_settings.multiplicative) return false; // the additive form keeps point Jacobi
    if (!m_blocks.build(L, Lrows.ptr, Lrows.idx, Lrows.val, block_size, m_settings.parallel, shift)) {
      m_blocks = Block_jacobi_smoother();
      return false;
    }
    const double blocks_seconds = step_timer.seconds();
    step_timer.restart();
    const double lambda = estimate_block_lambda_max(L, Lrows, shift);
    if (!(lambda > 0.) || !std::isfinite(lambda)) {
      m_blocks = Block_jacobi_smoother();
      return false;
    }
    m_block_lambda = lambda;
    m_block_damping = std::min(m_settings.block_damping, 1.8 / lambda);
    trace_solves("block smoother: blocks of %d, lambda_max(B^-1 A) ~ %.3f, damping %.3f; blocks %.3f s, estimate %.3f s\n",
                 m_blocks.block_size(), lambda, m_block_damping, blocks_seconds, step_timer.seconds());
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

  /// About the PCG iteration count of one envelope (measurements: benchmark/README.md,
  /// "2026-12-15, 2e82e5a: a run, the spectrum of the preconditioned operator, what
  /// was tried").
  static constexpr double coarse_solves_per_factorisation = 35.;

  /// The arithmetic of one numeric factorisation of `chol` and of the
  /// `coarse_solves_per_factorisation` solves that follow it (4 flops per factor entry
  /// each); -1 if the backend does not say.
  static double coarse_factor_cost(const Sparse_cholesky& chol)
  {
    const double fl = chol.factor_flops(), lnz = chol.factor_nonzeros();
    if (!(fl >= 0.) || !(lnz >= 0.)) return -1.;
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
    double trace_p = 0, trace_c = 0; // seconds in the prolongation products, coarse solves (trace.h)
  };

  // out += mask(P Ac⁻¹ Pᵀ W); W vanishes on the anchors, so PᵀW = P̂ᵀW.
  void coarse_correct(const Row_block& W, Row_block& out, const char* mask, Workspace& w)
  {
    const bool par = m_settings.parallel;
    Trace_timer timer;
    double products_seconds = 0, solve_seconds = 0;
    sparse_times_block(m_Pt, W, w.wc, par);
    w.bc = w.wc; // column-major copy for the coarse solve
    products_seconds += timer.seconds();
    timer.restart();
    if (!w.coarse.solve(w.bc, w.xc) || w.xc.rows() != w.bc.rows() || w.xc.cols() != w.bc.cols())
      w.xc = Eigen::MatrixXd::Zero(w.bc.rows(), w.bc.cols()); // no correction
    solve_seconds += timer.seconds();
    timer.restart();
    w.wc = w.xc;
    sparse_times_block(m_Pr, w.wc, w.w3, par, nullptr, mask);
    out += w.w3;
    w.trace_p += products_seconds + timer.seconds();
    w.trace_c += solve_seconds;
  }
  // coarse_correct() for the columns of W (at most two), column c with the factor of
  // workspace c (skipped when !coarse[c]); two coarse solves run concurrently.
  void coarse_correct_pair(const Row_block& W, Row_block& out, const char* mask, const bool coarse[2])
  {
    const bool par = m_settings.parallel;
    Workspace& w = m_work[0];
    Trace_timer timer;
    double products_seconds = 0, solve_seconds = 0;
    sparse_times_block(m_Pt, W, w.wc, par);
    products_seconds += timer.seconds();
    timer.restart();
    const Eigen::Index r = W.cols();
    CGAL_assertion(r <= 2);
    auto solve = [&](int c) {
      Workspace& wk = m_work[c];
      if (c >= r || !coarse[c]) return;
      wk.bc = w.wc.col(c);
      if (!wk.coarse.solve(wk.bc, wk.xc) || wk.xc.rows() != wk.bc.rows() || wk.xc.cols() != 1)
        wk.xc = Eigen::MatrixXd::Zero(wk.bc.rows(), 1); // no correction: PCG still converges, slower
    };
    run_concurrently(
      par && r == 2 && coarse[0] && coarse[1], [&] { solve(0); }, [&] { solve(1); });
    solve_seconds += timer.seconds();
    timer.restart();
    for (int c = 0; c < int(r); ++c) {
      if (coarse[c])
        w.wc.col(c) = m_work[c].xc.col(0);
      else
        w.wc.col(c).setZero();
    }
    // out += mask(P xc), in place
    sparse_times_block_then(csr(m_Pr), w.wc.data(), out.data(), r, par, nullptr, mask, nullptr, true,
                            Add{out.data()});
    w.trace_p += products_seconds + timer.seconds();
    w.trace_c += solve_seconds;
  }

public:
  // seconds in the prolongation products, coarse solves (0 without the trace, trace.h)
  double trace_p() const { return m_work[0].trace_p + m_work[1].trace_p; }
  double trace_c() const { return m_work[0].trace_c + m_work[1].trace_c; }

private:
  bool finish(std::vector<double>& vals, const std::vector<char>* empty, Workspace& w)
  {
    const Eigen::Index nc = m_P.cols();
    double dmax = 0.;
    for (Eigen::Index j = 0; j < nc; ++j) dmax = std::max(dmax, vals[m_diag_pos[std::size_t(j)]]);
    if (!(dmax > 0.)) dmax = 1.;
    if (empty != nullptr) {
      const int* ptr = m_pattern.outerIndexPtr();
      const int* idx = m_pattern.innerIndexPtr();
      for (Eigen::Index j = 0; j < nc; ++j)
        for (int p = ptr[j]; p < ptr[j + 1]; ++p)
          if ((*empty)[std::size_t(j)] || (*empty)[std::size_t(idx[p])])
            vals[std::size_t(p)] = (idx[p] == j) ? dmax : 0.;
    }
    for (Eigen::Index j = 0; j < nc; ++j) vals[m_diag_pos[std::size_t(j)]] += 1e-12 * dmax;
    std::copy(vals.begin(), vals.end(), w.matrix.valuePtr());
    return w.coarse.factorize(w.matrix);
  }

  /// Symbolic analysis of the coarse pattern with the cheaper of two orderings: the
  /// backend's default (CHOLMOD: AMD, with METIS tried only when AMD's factor needs at
  /// least 500 flops per entry and has 5 times the entries of the matrix, which the
  /// coarse matrices measured did not reach) and METIS nested dissection.  The coarse
  /// matrix is factorised twice per decomposition level and solved some 35 times per
  /// factorisation, so the choice is made on `coarse_factor_cost()`; which ordering is
  /// cheaper depends on the cloud (measurements: benchmark/README.md, "2026-12-16 (second
  /// session), 86a11b4: the coarse factor's ordering; what else was measured").
  /// Without METIS (or with the Eigen fallback) the default stays.
  static bool analyze_coarse_pattern(const SpMat& pattern, Sparse_cholesky& chol)
  {
    chol = Sparse_cholesky(Cholesky_ordering::Automatic);
    if (!chol.analyze(pattern)) return false;
    const double cost_default = coarse_factor_cost(chol);
    if (!(cost_default > 0.)) return true;
    Sparse_cholesky metis(Cholesky_ordering::METIS);
    if (metis.analyze(pattern)) {
      const double cost_metis = coarse_factor_cost(metis);
      if (cost_metis > 0. && cost_metis < cost_default) chol = std::move(metis);
    }
    return true;
  }

  std::size_t find(Eigen::Index i, Eigen::Index j) const
  {
    const int* b = m_pattern.innerIndexPtr() + m_pattern.outerIndexPtr()[j];
    const int* e = m_pattern.innerIndexPtr() + m_pattern.outerIndexPtr()[j + 1];
    const int* p = std::lower_bound(b, e, int(i));
    if (p == e || *p != i) return std::size_t(-1);
    return std::size_t(p - m_pattern.innerIndexPtr());
  }

  // vals += scale * upper(T), T column-major symmetric (entries with row <= col used)
  bool scatter(const SpMat& T, double scale, std::vector<double>& vals, bool) const
  {
    for (Eigen::Index j = 0; j < T.outerSize(); ++j)
      for (SpMat::InnerIterator it(T, j); it; ++it) {
        if (it.row() > j) continue;
        const std::size_t p = find(it.row(), j);
        if (p == std::size_t(-1)) return false;
        vals[p] += scale * it.value();
      }
    return true;
  }

  // vals += scale * upper(T + Tᵀ) if `symmetrise`, else scale * upper(T) (T symmetric);
  // T row-major.
  bool scatter_rows(const Sp_row_matrix& T, double scale, std::vector<double>& vals,
                    bool symmetrise) const
  {
    for (Eigen::Index i = 0; i < T.outerSize(); ++i)
      for (Sp_row_matrix::InnerIterator it(T, i); it; ++it) {
        const Eigen::Index j = it.col();
        if (!symmetrise && i > j) continue;
        const std::size_t p = find(std::min(i, j), std::max(i, j));
        if (p == std::size_t(-1)) return false;
        vals[p] += ((symmetrise && i == j) ? 2. : 1.) * scale * it.value();
      }
    return true;
  }

  // Power iteration x ← B⁻¹Ax / ||B⁻¹Ax|| (A = LᵀL + shift I, B its anchor-free
  // blocks) from a fixed start; returns the last Rayleigh quotient xᵀAx / xᵀBx, times
  // 1.05 (the quotient approaches λmax from below).
  double estimate_block_lambda_max(const SpMat& L, const Csr_view& Lrows, double shift) const
  {
    const Eigen::Index n = L.rows();
    if (n == 0) return 0.;
    Eigen::VectorXd x(n), t(n), Ax(n), Bx, z;
    for (Eigen::Index i = 0; i < n; ++i) x[i] = std::sin(0.7 * double(i) + 0.3) + 0.5 * std::cos(0.013 * double(i));
    double lambda = 0.;
    for (int it = 0; it < 20; ++it) {
      x /= x.norm();
      sparse_times_block(Lrows, x.data(), t.data(), 1, m_settings.parallel);
      sparse_times_block(transposed_csr(L), t.data(), Ax.data(), 1, m_settings.parallel);
      Ax += shift * x;
      m_blocks.multiply_blocks(x, Bx);
      const double xBx = x.dot(Bx);
      if (!(xBx > 0.)) return 0.;
      lambda = x.dot(Ax) / xBx;
      m_blocks.solve_blocks(Ax, z);
      if (!(z.norm() > 0.)) break;
      x = z;
    }
    return 1.05 * lambda;
  }

  Two_level_settings m_settings;
  Eigen::Index m_n = 0;
  Block_jacobi_smoother m_blocks;
  double m_block_damping = 0.8, m_block_lambda = 0.;
  SpMat m_P; // prolongation n x nc
  Sp_row_matrix m_Pr, m_Pt, m_Cr;
  SpMat m_pattern; // upper triangle of the coarse pattern
  std::vector<double> m_base, m_ptp;
  std::vector<std::size_t> m_diag_pos;
  bool m_built = false;
  Workspace m_work[2];
};

/// \endcond

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_TWO_LEVEL_PRECONDITIONER_H
