// SPDX-License-Identifier: GPL-3.0-or-later
//
// Envelope (biharmonic interpolation) and reconstruction solvers for a fixed
// point-set Laplacian L (paper: Eq. 9, Eq. 18-19, Eq. 11-12).
// Internal header: users never include it directly.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_ENVELOPE_SOLVER_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_ENVELOPE_SOLVER_H

#include <CGAL/Point_set_EMD_3/internal/sparse_cholesky.h>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cstddef>
#include <stdexcept>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// \cond SKIP_IN_MANUAL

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
  /// Preconditioned conjugate gradient with a two-level preconditioner: Jacobi plus a
  /// coarse-space correction.  The coarse space (smoothed aggregation over the kNN graph)
  /// is built once in the constructor; per call, the small coarse matrix
  /// P̂ᵀ((LᵀL)_FF + m²D)P̂ (P̂ = prolongation with anchor rows removed) is factorised.
  /// 20-50 iterations whatever the anchor density.  The default.
  PCG_two_level
};

struct Envelope_solver_options
{
  Envelope_strategy strategy = Envelope_strategy::PCG_two_level;
  /// σ of the preconditioner, relative to the mean diagonal of LᵀL.
  double relative_shift = 1e-3;
  /// PCG stops when ||b - A x|| <= tolerance ||b|| on the reduced system.  Measured
  /// (benchmark/solver_study.cpp): 1e-6 gives a relative 2-norm difference to the exact
  /// solve of ~1e-6..1.5e-5 and a max difference below 1e-4 of the range of f; 1e-8
  /// gives ~1e-8..1e-7 (resp. 3e-7).
  double tolerance = 1e-6;
  int max_iterations = 2000;
  /// When PCG does not converge within max_iterations, fall back to Direct.
  bool direct_fallback = true;
  Cholesky_ordering ordering = Cholesky_ordering::Automatic;
  /// PCG_two_level: aggregates are the points within `coarsening_hops` kNN hops of a seed.
  int coarsening_hops = 1;
  /// PCG_two_level: a point becomes a seed only if none of its neighbours is aggregated
  /// yet (larger, rounder aggregates, fewer coarse unknowns).
  bool round_aggregates = false;
  /// PCG_two_level: Jacobi smoothing passes of the tentative prolongation (by L).
  int prolongation_smoothing = 1;
  /// PCG_two_level: symmetric multiplicative (V-cycle) instead of additive combination.
  bool multiplicative = true;
  /// PCG_two_level: Jacobi damping.
  double jacobi_damping = 0.7;
};

/// What the last `interpolate()` call did.
struct Envelope_solve_report
{
  Envelope_strategy strategy = Envelope_strategy::Direct;
  int iterations = 0;
  double relative_residual = 0.;
  bool success = false;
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
/// neighbours of point i (itself excluded).  It is only used when m > 0.
class Envelope_solver
{
public:
  typedef Eigen::SparseMatrix<double, Eigen::ColMajor, int> SpMat;

  Envelope_solver(const SpMat& L, const std::vector<std::size_t>& neighbors,
                  const Envelope_solver_options& options = Envelope_solver_options())
    : m_L(L), m_Lt(L.transpose()), m_neighbors(neighbors), m_options(options),
      m_cholesky(options.ordering)
  {
    const Eigen::Index n = L.rows();
    if(L.cols() != n)
      throw std::invalid_argument("Envelope_solver: L must be square");
    m_k = (n > 0) ? neighbors.size() / static_cast<std::size_t>(n) : 0;
    if(m_k * static_cast<std::size_t>(n) != neighbors.size())
      throw std::invalid_argument("Envelope_solver: neighbors must have n*k entries");
    m_L.makeCompressed();
    m_Lt.makeCompressed();

    m_diagA = Eigen::VectorXd::Zero(n); // diag(LᵀL) = squared column norms of L
    for(Eigen::Index j = 0; j < n; ++j)
      for(SpMat::InnerIterator it(m_L, j); it; ++it)
        m_diagA[j] += it.value() * it.value();
    m_mean_diag = (n > 0) ? m_diagA.mean() : 1.;
    if(!(m_mean_diag > 0.)) m_mean_diag = 1.;

    if(options.strategy == Envelope_strategy::PCG_jacobi)
      return;
    if(options.strategy == Envelope_strategy::PCG_two_level) {
      setup_coarse_space();
      return;
    }
    m_Aupper = SpMat(m_Lt * m_L).triangularView<Eigen::Upper>();
    m_Aupper.makeCompressed();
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
    m_report = Envelope_solve_report();
    m_report.strategy = m_options.strategy;
    if(f.size() != n)
      throw std::invalid_argument("Envelope_solver::interpolate: f has the wrong size");
    if(anchors.empty()) {
      m_report.success = true;
      return Eigen::VectorXd::Zero(n);
    }

    // anchor mask and f̂ = f on Λ, 0 elsewhere
    std::vector<char> is_anchor(static_cast<std::size_t>(n), 0);
    Eigen::VectorXd fhat = Eigen::VectorXd::Zero(n);
    double mean_anchor = 0.;
    for(std::size_t a : anchors) {
      if(a >= static_cast<std::size_t>(n))
        throw std::out_of_range("Envelope_solver::interpolate: anchor index");
      is_anchor[a] = 1;
      fhat[Eigen::Index(a)] = f[Eigen::Index(a)];
    }
    std::size_t n_anchors = 0;
    for(Eigen::Index i = 0; i < n; ++i)
      if(is_anchor[std::size_t(i)]) { mean_anchor += fhat[i]; ++n_anchors; }
    mean_anchor /= double(n_anchors);

    // weighted term of Eq. 18 (m > 0): diagonal D and vector c on the free set
    Eigen::VectorXd D = Eigen::VectorXd::Zero(n), c = Eigen::VectorXd::Zero(n);
    const double m2 = m * m;
    if(m2 > 0. && m_k > 0) {
      for(Eigen::Index i = 0; i < n; ++i) {
        if(!is_anchor[std::size_t(i)]) continue;
        const std::size_t* nb = m_neighbors.data() + std::size_t(i) * m_k;
        for(std::size_t t = 0; t < m_k; ++t) {
          const std::size_t j = nb[t];
          if(j >= std::size_t(n) || is_anchor[j]) continue;
          D[Eigen::Index(j)] += m2;
          c[Eigen::Index(j)] += m2 * f[i];
        }
      }
    }

    // right-hand side on F: −(LᵀL f̂)_F + m² c
    Eigen::VectorXd b = -(m_Lt * (m_L * fhat)) + c;
    mask(b, is_anchor);

    Eigen::VectorXd g;
    if(m_options.strategy == Envelope_strategy::Direct)
      g = solve_direct(is_anchor, fhat, D, b);
    else {
      g = solve_pcg(is_anchor, fhat, mean_anchor, D, b, initial_guess);
      if(!m_report.success && m_options.direct_fallback) {
        if(!m_direct_ready) {
          if(m_Aupper.size() == 0) {
            m_Aupper = SpMat(m_Lt * m_L).triangularView<Eigen::Upper>();
            m_Aupper.makeCompressed();
          }
          setup_direct();
        }
        const int its = m_report.iterations;
        g = solve_direct(is_anchor, fhat, D, b);
        m_report.iterations = its;
        m_report.strategy = Envelope_strategy::Direct;
      }
    }
    for(std::size_t a : anchors) g[Eigen::Index(a)] = f[Eigen::Index(a)];
    return g;
  }

  const Envelope_solve_report& last_report() const { return m_report; }
  const Envelope_solver_options& options() const { return m_options; }
  /// σ of the preconditioner (absolute).
  double shift() const { return m_options.relative_shift * m_mean_diag; }
  double mean_diagonal() const { return m_mean_diag; }
  const Sparse_cholesky& cholesky() const { return m_cholesky; }
  /// PCG_two_level: number of coarse unknowns.
  Eigen::Index coarse_size() const { return m_P.cols(); }

private:
  // Seeds by a greedy pass over the points; the aggregate of a seed = the not yet
  // aggregated points within `coarsening_hops` kNN hops.  Tentative prolongation =
  // aggregate indicators, then smoothed by  I + ω L/|L_ii|  (ω = 2/3).
  void setup_coarse_space()
  {
    const Eigen::Index n = m_L.rows();
    std::vector<int> agg(std::size_t(n), -1);
    int nc = 0;
    std::vector<std::size_t> front, next;
    for(Eigen::Index i = 0; i < n; ++i) {
      if(agg[std::size_t(i)] >= 0) continue;
      // a seed only if none of its neighbours is aggregated (keeps aggregates round)
      bool free_nb = true;
      for(std::size_t t = 0; t < m_k && free_nb && m_options.round_aggregates; ++t)
        free_nb = agg[m_neighbors[std::size_t(i) * m_k + t]] < 0;
      if(!free_nb) continue;
      agg[std::size_t(i)] = nc;
      front.assign(1, std::size_t(i));
      for(int h = 0; h < m_options.coarsening_hops; ++h) {
        next.clear();
        for(std::size_t p : front)
          for(std::size_t t = 0; t < m_k; ++t) {
            const std::size_t q = m_neighbors[p * m_k + t];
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
        for(std::size_t t = 0; t < m_k; ++t) {
          const int a = agg[m_neighbors[std::size_t(i) * m_k + t]];
          if(a >= 0) { agg[std::size_t(i)] = a; changed = true; break; }
        }
      }
    }
    for(Eigen::Index i = 0; i < n; ++i)
      if(agg[std::size_t(i)] < 0) agg[std::size_t(i)] = nc++; // isolated points
    std::vector<Eigen::Triplet<double, int>> T;
    T.reserve(std::size_t(n));
    for(Eigen::Index i = 0; i < n; ++i) T.emplace_back(int(i), agg[std::size_t(i)], 1.);
    SpMat P(n, nc);
    P.setFromTriplets(T.begin(), T.end());
    // smoother S = I + ω D⁻¹ L, D = |diag L|
    SpMat S = m_L;
    Eigen::VectorXd dinv(n);
    for(Eigen::Index j = 0; j < n; ++j) dinv[j] = 0.;
    for(Eigen::Index j = 0; j < n; ++j)
      for(SpMat::InnerIterator it(m_L, j); it; ++it)
        if(it.row() == j) dinv[j] = (it.value() != 0.) ? 1. / std::abs(it.value()) : 0.;
    const double omega = 2. / 3.;
    for(Eigen::Index j = 0; j < n; ++j)
      for(SpMat::InnerIterator it(S, j); it; ++it) {
        it.valueRef() *= omega * dinv[it.row()];
        if(it.row() == j) it.valueRef() += 1.;
      }
    for(int p = 0; p < m_options.prolongation_smoothing; ++p)
      P = SpMat(S * P).pruned(1e-3); // drop tiny tails to keep P sparse
    P.makeCompressed();
    m_P = P;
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
                               const Eigen::VectorXd& D, const Eigen::VectorXd& b)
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
    m_report.success = m_direct_ready && chol.factorize(B);
    if(!m_report.success)
      return fhat;
    Eigen::MatrixXd X;
    m_report.success = chol.solve(Eigen::MatrixXd(rhs), X);
    if(!m_report.success)
      return fhat;
    return X.col(0);
  }

  Eigen::VectorXd solve_pcg(const std::vector<char>& is_anchor, const Eigen::VectorXd& fhat,
                            double mean_anchor, const Eigen::VectorXd& D,
                            const Eigen::VectorXd& b, const Eigen::VectorXd* initial_guess)
  {
    const Eigen::Index n = m_L.rows();
    Eigen::VectorXd tmp(n);
    // operator of the reduced system, on vectors that vanish on Λ
    auto apply_A = [&](const Eigen::VectorXd& v, Eigen::VectorXd& out) {
      tmp.noalias() = m_L * v;
      out.noalias() = m_Lt * tmp;
      out += D.cwiseProduct(v);
      mask(out, is_anchor);
    };
    auto apply_A_ref = [&](const Eigen::VectorXd& v, Eigen::VectorXd& out) { apply_A(v, out); };
    Eigen::VectorXd inv_diag;
    const bool two_level = m_options.strategy == Envelope_strategy::PCG_two_level;
    if(m_options.strategy == Envelope_strategy::PCG_jacobi || two_level) {
      inv_diag = (m_diagA + D).cwiseInverse();
      mask(inv_diag, is_anchor);
    }
    // coarse operator for the two-level preconditioner
    SpMat Phat, Phat_t;
    Sparse_cholesky coarse(Cholesky_ordering::AMD);
    if(two_level) {
      Phat = m_P;
      for(Eigen::Index j = 0; j < Phat.outerSize(); ++j)
        for(SpMat::InnerIterator it(Phat, j); it; ++it)
          if(is_anchor[std::size_t(it.row())]) it.valueRef() = 0.;
      Phat.prune(0.);
      Phat_t = Phat.transpose();
      const SpMat C = m_L * Phat;
      SpMat Ac = SpMat(C.transpose() * C);
      if(D.size() > 0 && D.cwiseAbs().maxCoeff() > 0.)
        Ac += SpMat(Phat_t * D.asDiagonal() * Phat);
      // columns emptied by the anchors: unit diagonal; plus a tiny relative shift
      double dmax = 0.;
      for(Eigen::Index j = 0; j < Ac.outerSize(); ++j)
        for(SpMat::InnerIterator it(Ac, j); it; ++it)
          if(it.row() == j) dmax = std::max(dmax, it.value());
      SpMat I(Ac.rows(), Ac.cols());
      I.setIdentity();
      Ac += (1e-12 * (dmax > 0. ? dmax : 1.)) * I;
      Ac = SpMat(Ac.triangularView<Eigen::Upper>());
      if(!coarse.compute(Ac)) {
        m_report.success = false;
        return fhat;
      }
    }
    Eigen::MatrixXd Z;
    Eigen::VectorXd w1, w2;
    auto apply_P = [&](const Eigen::VectorXd& r, Eigen::VectorXd& out) {
      if(m_options.strategy == Envelope_strategy::PCG_jacobi) {
        out = inv_diag.cwiseProduct(r);
        return;
      }
      if(two_level) {
        const double om = m_options.jacobi_damping;
        if(!m_options.multiplicative) {
          coarse.solve(Eigen::MatrixXd(Phat_t * r), Z);
          out = om * inv_diag.cwiseProduct(r) + Phat * Z.col(0);
          return;
        }
        // symmetric V-cycle: pre-smooth, coarse correction, post-smooth
        out = om * inv_diag.cwiseProduct(r);
        apply_A_ref(out, w1);
        w2 = r - w1;
        coarse.solve(Eigen::MatrixXd(Phat_t * w2), Z);
        out += Phat * Z.col(0);
        apply_A_ref(out, w1);
        w2 = r - w1;
        out += om * inv_diag.cwiseProduct(w2);
        return;
      }
      m_cholesky.solve(r, Z); // r vanishes on Λ already
      out = Z.col(0);
      mask(out, is_anchor);
    };
    if(m_options.strategy == Envelope_strategy::PCG_shifted_cholesky && !m_prec_ok) {
      m_report.success = false;
      return fhat;
    }

    // unknown: x = g − g0 restricted to F, g0 = initial guess on F, f on Λ
    Eigen::VectorXd g0(n);
    if(initial_guess != nullptr && initial_guess->size() == n)
      g0 = *initial_guess;
    else
      g0.setConstant(mean_anchor);
    mask(g0, is_anchor);
    Eigen::VectorXd r0;
    apply_A(g0, r0);
    const Eigen::VectorXd rhs = b - r0;
    Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
    // relative tolerance with respect to the full right-hand side b, not rhs
    const double bn = b.norm(), rn = rhs.norm();
    const double tol = (rn > 0.) ? m_options.tolerance * bn / rn : m_options.tolerance;
    PCG_report rep = preconditioned_conjugate_gradient(apply_A, apply_P, rhs, x, tol,
                                                       m_options.max_iterations);
    m_report.iterations = rep.iterations;
    m_report.relative_residual = (bn > 0.) ? rep.relative_residual * rn / bn : 0.;
    m_report.success = rep.converged;
    Eigen::VectorXd g = g0 + x;
    for(Eigen::Index i = 0; i < n; ++i)
      if(is_anchor[std::size_t(i)]) g[i] = fhat[i];
    return g;
  }

  SpMat m_L, m_Lt, m_Aupper;
  SpMat m_P; // PCG_two_level: prolongation n x n_c
  std::vector<std::size_t> m_neighbors;
  std::size_t m_k = 0;
  Envelope_solver_options m_options;
  Eigen::VectorXd m_diagA;
  double m_mean_diag = 1.;
  Sparse_cholesky m_cholesky;        // preconditioner, or the Direct factorisation
  Sparse_cholesky m_direct_cholesky; // Direct fallback of the iterative strategies
  bool m_prec_ok = false;
  bool m_direct_ready = false;
  Envelope_solve_report m_report;
};

/// Reconstruction (Eq. 11-12): factorises  LᵀL + τ² I  once; `solve(R)` returns U with
///   (LᵀL + τ² I) U = Lᵀ R
/// for an n x r right-hand side R (r = 3 for point coordinates).  With
/// R = diag(f') N − L P this gives the displacement U = P' − P minimising Eq. 11,
/// which avoids cancellation for georeferenced coordinates; `solve_normal(B)` solves
/// (LᵀL + τ² I) U = B for a caller-assembled right-hand side.
class Reconstruction_solver
{
public:
  typedef Eigen::SparseMatrix<double, Eigen::ColMajor, int> SpMat;

  Reconstruction_solver(const SpMat& L, double tau,
                        Cholesky_ordering ordering = Cholesky_ordering::Automatic)
    : m_Lt(L.transpose()), m_cholesky(ordering)
  {
    if(L.rows() != L.cols())
      throw std::invalid_argument("Reconstruction_solver: L must be square");
    m_Lt.makeCompressed();
    SpMat I(L.rows(), L.cols());
    I.setIdentity();
    SpMat M = SpMat(m_Lt * L + (tau * tau) * I).triangularView<Eigen::Upper>();
    M.makeCompressed();
    m_cholesky.compute(M);
  }

  Eigen::MatrixXd solve(const Eigen::MatrixXd& rhs) const
  {
    return solve_normal(Eigen::MatrixXd(m_Lt * rhs));
  }

  Eigen::MatrixXd solve_normal(const Eigen::MatrixXd& B) const { return m_cholesky.solve(B); }

  Eigen::ComputationInfo info() const { return m_cholesky.info(); }
  const Sparse_cholesky& cholesky() const { return m_cholesky; }

private:
  SpMat m_Lt;
  Sparse_cholesky m_cholesky;
};

/// \endcond

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_ENVELOPE_SOLVER_H
