// SPDX-License-Identifier: GPL-3.0-or-later
//
// The fast solvers against exact ones, and the decomposition and smoothing under
// change of scale and origin and under Sequential_tag / Parallel_tag:
// - envelopes (Eq. 9 and 18-19) by two-level PCG against the exact direct solve,
//   documented tolerance: relative 2-norm difference <= 1e-6 at solver tolerance 1e-8,
//   <= 1e-4 at the decomposition's default tolerance (1e-6), with and without point
//   coordinates (Morton order, linear coarse space), with dense and sparse anchors;
// - reconstruction (Eq. 12) by warm-started PCG (two-level, block Jacobi, or Jacobi for a large τ)
//   against the factorised solve,
//   documented tolerance: relative difference <= 1e-6, and a displacement
//   difference below 1e-6 h;
// - the whole decomposition at the default solver tolerance against tight solves
//   (IMFs, residue, reconstructed points);
// - the parts of the envelopes' two-level preconditioner: the block smoother, the
//   coarse factor's ordering and its single-precision copy.
// The kernels and their platform: test_solver_kernels.cpp.

#include "EMD_test_util.h"

#include <CGAL/Point_set_EMD_3/Point_set_mode_decomposition.h>
#include <CGAL/Point_set_EMD_3/internal/blas_threads.h>
#include <CGAL/Point_set_EMD_3/internal/cpu_dispatch.h>
#include <CGAL/Point_set_EMD_3/internal/decomposition.h>
#include <CGAL/Point_set_EMD_3/internal/envelope_solver.h>
#include <CGAL/Point_set_EMD_3/internal/reconstruction_solver.h>
#include <CGAL/Point_set_EMD_3/internal/huge_pages.h>
#include <CGAL/emd_smooth_point_set.h>
#include <CGAL/point_set_laplacian_matrix.h>

#include <Eigen/SparseCholesky>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <random>
#include <thread>

using namespace EMD_test;
namespace EMD = CGAL::Point_set_EMD_3;
namespace EI = CGAL::Point_set_EMD_3::internal;

static const unsigned int k = 15;

// mean |L_ii|: the scale of τ and μ (Point_set_mode_decomposition's s).
static double mean_abs_diagonal(const Eigen::SparseMatrix<double>& L)
{
  double sum = 0;
  for (Eigen::Index i = 0; i < L.rows(); ++i)
    sum += std::abs(L.coeff(i, i));
  return L.rows() > 0 ? sum / double(L.rows()) : 0.0;
}

// The common input of the solver tests: a noisy torus, its decomposition (1 IMF), the
// isotropic L, the neighbourhoods, the signal and its extrema, the coordinates.
struct Solver_problem
{
  EMD::Point_set_mode_decomposition<CGAL::Sequential_tag> d;
  Eigen::SparseMatrix<double> L;
  EI::Neighborhood nb;
  Eigen::VectorXd f;
  std::vector<std::size_t> maxima, minima;
  std::vector<Eigen::Vector3d> xyz;
  double mean_diag = 0; // mean |L_ii|

  Solver_problem()
  {
    std::vector<Point_with_normal> pwn = sample_torus(1.0, 0.4, 0.03);
    add_gaussian_noise(pwn, 0.005, 3);
    Indexed_cloud c(pwn);
    d.compute(c.indices, k, EMD::parameters::number_of_imfs(1, CGAL::parameters::point_map(c.point_map())));
    L = CGAL::point_set_laplacian_matrix<CGAL::Sequential_tag>(
      c.indices, k, CGAL::parameters::point_map(c.point_map()));
    const std::size_t n = c.size();
    nb.k = k;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j : d.neighbors(i)) {
        nb.index.push_back(EI::Neighbor_index(j));
        nb.squared_distance.push_back(0.0);
      }
    f = Eigen::Map<const Eigen::VectorXd>(d.signal().data(), Eigen::Index(n));
    EI::find_extrema(nb, f, maxima, minima);
    for (std::size_t i = 0; i < n; ++i)
      xyz.emplace_back(pwn[i].first.x(), pwn[i].first.y(), pwn[i].first.z());
    mean_diag = mean_abs_diagonal(L);
  }
  std::size_t size() const { return std::size_t(f.size()); }
  // An n x 3 right-hand side for Eq. 12 (no structure, scaled like L).
  Eigen::MatrixXd reconstruction_rhs() const
  {
    Eigen::MatrixXd rhs(Eigen::Index(size()), 3);
    for (std::size_t i = 0; i < size(); ++i)
      for (int a = 0; a < 3; ++a)
        rhs(Eigen::Index(i), a) = std::sin(3.0 * double(i % 97) + a) * mean_diag * 1e-3;
    return rhs;
  }
};

static void test_envelope_and_reconstruction_accuracy()
{
  std::cout << "Fast solvers against exact solves" << std::endl;
  Solver_problem P;
  auto& d = P.d;
  const std::size_t n = P.size();
  const Eigen::SparseMatrix<double>& L = P.L;
  const EI::Neighborhood& nb = P.nb;
  const Eigen::VectorXd& f = P.f;
  const std::vector<std::size_t>& maxima = P.maxima;
  const std::vector<std::size_t>& minima = P.minima;
  const double mean_diag = P.mean_diag;
  std::cout << "    " << n << " points, " << maxima.size() << " maxima, " << minima.size()
            << " minima" << std::endl;

  EI::Envelope_solver_options exact_options, fast_options;
  exact_options.strategy = EI::Envelope_strategy::Direct;
  fast_options.tolerance = 1e-8;
  EI::Envelope_solver exact(L, nb.index, exact_options), fast(L, nb.index, fast_options);
  for (double m : {0.0, 0.1 * mean_diag}) {
    const Eigen::VectorXd ge = exact.interpolate(maxima, f, m), gf = fast.interpolate(maxima, f, m);
    const double rel = (ge - gf).norm() / ge.norm();
    bool anchors_exact = true;
    for (std::size_t a : maxima)
      anchors_exact = anchors_exact && gf[Eigen::Index(a)] == f[Eigen::Index(a)];
    check(rel < 1e-6, m == 0 ? "Eq. 9 envelope: PCG vs direct (rel. 2-norm)" : "Eq. 18-19 envelope: PCG vs direct (rel. 2-norm)", rel);
    check(anchors_exact, "  anchors interpolated exactly");
  }

  const double tau = 0.1 * mean_diag;
  EI::Reconstruction_solver iterative(L, tau, EI::Reconstruction_mode::Iterative);
  EI::Reconstruction_solver factorised(L, tau);
  const Eigen::MatrixXd rhs = P.reconstruction_rhs();
  const Eigen::MatrixXd Ue = factorised.solve(rhs), Ui = iterative.solve(rhs, nullptr);
  const double rel = (Ue - Ui).norm() / Ue.norm();
  check(iterative.uses_jacobi() && !iterative.uses_block_jacobi(),
        "  without coordinates, tau = 0.1 s: point Jacobi (blocks need the Morton order)");
  check(rel < 1e-6, "Eq. 12: PCG vs factorised (rel.)", rel);
  EI::Reconstruction_solver_options two_level;
  two_level.block_jacobi_threshold = 0.;
  EI::Reconstruction_solver iterative_two_level(L, tau, EI::Reconstruction_mode::Iterative, two_level);
  const Eigen::MatrixXd Ut = iterative_two_level.solve(rhs, nullptr);
  check(!iterative_two_level.uses_jacobi() && iterative_two_level.coarse_size() > 0 &&
          (Ue - Ut).norm() / Ue.norm() < 1e-6,
        "Eq. 12 without coordinates, two-level (block_jacobi_threshold = 0): PCG vs factorised (rel.)",
        (Ue - Ut).norm() / Ue.norm());
  // The class: iterative first reconstruction, then exact after prepare_resynthesis().
  const std::vector<double> r = d.residue();
  const std::vector<Eigen::Vector3d> p_iterative = d.reconstruct(r);
  d.prepare_resynthesis();
  const std::vector<Eigen::Vector3d> p_exact = d.reconstruct(r);
  double worst = 0;
  for (std::size_t i = 0; i < n; ++i)
    worst = std::max(worst, (p_iterative[i] - p_exact[i]).norm());
  check(worst < 1e-6 * d.spacing(),
        "reconstruct(): iterative vs after prepare_resynthesis() (max / h)", worst / d.spacing());
  const Eigen::MatrixXd Uw = iterative.solve(1.5 * rhs, &Ui);
  const double relw = (Uw - factorised.solve(1.5 * rhs)).norm() / Uw.norm();
  check(relw < 1e-6, "Eq. 12: warm-started re-solve vs factorised (rel.)", relw);
}

// The path compute() takes: the solvers get the coordinates, so they sort the points
// along a Morton curve and use the coarse space that reproduces linear functions.
static void test_solvers_with_coordinates()
{
  std::cout << "Fast solvers with point coordinates (Morton order, linear coarse space)" << std::endl;
  Solver_problem P;
  const std::size_t n = P.size();
  const Eigen::SparseMatrix<double>& L = P.L;
  const EI::Neighborhood& nb = P.nb;
  const Eigen::VectorXd& f = P.f;
  const std::vector<std::size_t>& maxima = P.maxima;
  const double mean_diag = P.mean_diag;
  const std::vector<Eigen::Vector3d>& xyz = P.xyz;
  std::vector<std::size_t> sparse; // about 12 anchors: the envelopes of the late IMF levels
  for (std::size_t t = 0; t < maxima.size(); t += std::max<std::size_t>(1, maxima.size() / 12))
    sparse.push_back(maxima[t]);
  std::cout << "    " << n << " points, " << maxima.size() << " maxima, " << sparse.size()
            << " sparse anchors" << std::endl;

  // `tight` and `by_default` choose Jacobi for the maxima (dense anchors) and the
  // two-level preconditioner for the sparse anchors; `two_level` and `constant_space`
  // use the two-level one for both.
  EI::Envelope_solver_options exact_options, tight, by_default, two_level, constant_space;
  exact_options.strategy = EI::Envelope_strategy::Direct;
  tight.tolerance = 1e-8;
  by_default.tolerance = EI::Decomposition_settings().solver_tolerance;
  two_level.tolerance = 1e-8;
  two_level.jacobi_anchor_fraction = 0;
  constant_space.tolerance = 1e-8;
  constant_space.linear_coarse_space = false;
  constant_space.jacobi_anchor_fraction = 0;
  EI::Envelope_solver exact(L, nb.index, exact_options), fast(L, nb.index, tight, &xyz),
    fast_default(L, nb.index, by_default, &xyz), fast_two_level(L, nb.index, two_level, &xyz),
    fast_constant(L, nb.index, constant_space, &xyz);
  const bool maxima_are_dense = double(maxima.size()) >= tight.jacobi_anchor_fraction * double(n);
  const bool sparse_are_sparse = double(sparse.size()) < tight.jacobi_anchor_fraction * double(n);
  check(maxima_are_dense && sparse_are_sparse,
        "the maxima are at least jacobi_anchor_fraction of the points, the sparse anchors fewer",
        double(maxima.size()) / double(n));
  for (const std::vector<std::size_t>* anchors :
       std::initializer_list<const std::vector<std::size_t>*>{&maxima, &sparse})
    for (double m : {0.0, 0.1 * mean_diag}) {
      const std::string what = std::string(m == 0 ? "Eq. 9" : "Eq. 18-19") +
        (anchors == &sparse ? ", sparse anchors" : ", all maxima");
      const Eigen::VectorXd ge = exact.interpolate(*anchors, f, m);
      const Eigen::VectorXd gf = fast.interpolate(*anchors, f, m);
      const EI::Envelope_strategy chosen = fast.last_report().strategy;
      const Eigen::VectorXd gt = fast_two_level.interpolate(*anchors, f, m);
      const int its_linear = fast_two_level.last_report().iterations;
      const Eigen::VectorXd gd = fast_default.interpolate(*anchors, f, m);
      const Eigen::VectorXd gc = fast_constant.interpolate(*anchors, f, m);
      const int its_constant = fast_constant.last_report().iterations;
      bool anchors_exact = true;
      for (std::size_t a : *anchors)
        anchors_exact = anchors_exact && gf[Eigen::Index(a)] == f[Eigen::Index(a)] &&
          gd[Eigen::Index(a)] == f[Eigen::Index(a)];
      check(chosen == (anchors == &sparse ? EI::Envelope_strategy::PCG_two_level : EI::Envelope_strategy::PCG_jacobi),
            what + ": Jacobi for dense anchors, two-level for sparse ones");
      check((ge - gf).norm() / ge.norm() < 1e-6, what + ": PCG (tolerance 1e-8) vs direct (rel. 2-norm)",
            (ge - gf).norm() / ge.norm());
      check((ge - gt).norm() / ge.norm() < 1e-6,
            what + ": two-level PCG always (tolerance 1e-8) vs direct (rel. 2-norm)",
            (ge - gt).norm() / ge.norm());
      check((ge - gd).norm() / ge.norm() < 1e-4,
            what + ": PCG (default tolerance) vs direct (rel. 2-norm, documented bound 1e-4)",
            (ge - gd).norm() / ge.norm());
      check((ge - gc).norm() / ge.norm() < 1e-6, what + ": constant coarse space vs direct (rel.)",
            (ge - gc).norm() / ge.norm());
      check(anchors_exact, "  anchors interpolated exactly, in the caller's order");
      check(its_linear < its_constant || anchors != &sparse,
            what + ": PCG iterations, linear / constant coarse space", double(its_linear) / its_constant);
    }

  // interpolate_pair(), as decompose_signal() calls it: the two envelopes are solved as
  // the two columns of one block PCG (products shared, coarse factors and solves
  // concurrent with TBB), and must equal two interpolate() calls, whatever the strategy
  // each pair member takes (Jacobi and two-level columns in one block), unless the
  // partner rule applies (jacobi_partner_factor, checked below).
  std::vector<std::size_t> sparse_minima; // about 12 of the minima
  for (std::size_t t = 0; t < P.minima.size(); t += std::max<std::size_t>(1, P.minima.size() / 12))
    sparse_minima.push_back(P.minima[t]);
  EI::Envelope_solver_options sequential_options = by_default;
  sequential_options.parallel = false;
  EI::Envelope_solver paired(L, nb.index, by_default, &xyz), sequential(L, nb.index, sequential_options, &xyz);
  // Repeated anchors: dense by the length of the lists, sparse by their distinct
  // entries (the solves decide on the distinct ones; the pair must agree with them).
  std::vector<std::size_t> repeated_maxima, repeated_minima;
  while (double(repeated_maxima.size()) < 2 * by_default.jacobi_anchor_fraction * double(n)) {
    repeated_maxima.insert(repeated_maxima.end(), sparse.begin(), sparse.end());
    repeated_minima.insert(repeated_minima.end(), sparse_minima.begin(), sparse_minima.end());
  }
  const std::vector<std::size_t>* pairs[][2] = {{&sparse, &sparse_minima}, {&maxima, &sparse_minima}, {&maxima, &P.minima}, {&repeated_maxima, &repeated_minima}};
  for (double m : {0.0, 0.1 * mean_diag})
    for (const auto& pair : pairs) {
      const auto both = paired.interpolate_pair(*pair[0], *pair[1], f, m);
      const int its_upper = paired.last_report().iterations, its_lower = paired.last_second_report().iterations;
      const Eigen::VectorXd upper = sequential.interpolate(*pair[0], f, m);
      const int its_upper_alone = sequential.last_report().iterations;
      const Eigen::VectorXd lower = sequential.interpolate(*pair[1], f, m);
      const int its_lower_alone = sequential.last_report().iterations;
      const double diff = std::max((both.first - upper).norm() / upper.norm(),
                                   (both.second - lower).norm() / lower.norm());
      const std::string what = std::string(m == 0 ? "Eq. 9" : "Eq. 18-19") + ", " +
        std::to_string(pair[0]->size()) + " and " + std::to_string(pair[1]->size()) +
        " anchors: interpolate_pair() == two interpolate() calls, bitwise (rel. difference)";
      check(diff == 0., what, diff);
      check(its_upper == its_upper_alone && its_lower == its_lower_alone,
            "  and the same PCG iterations (upper, lower)", double(its_upper) + 1e-3 * its_lower);
    }

  // A pair whose second member has nearly as many anchors as a Jacobi first one takes
  // Jacobi for both (jacobi_partner_factor): each column then follows bitwise a Jacobi
  // solve of its own, and the second needs at most about 1.5 times the first's
  // iterations. With fewer, the second keeps the two-level preconditioner.
  EI::Envelope_solver_options jacobi_options = sequential_options;
  jacobi_options.strategy = EI::Envelope_strategy::PCG_jacobi;
  EI::Envelope_solver jacobi_alone(L, nb.index, jacobi_options, &xyz);
  auto spread = [](const std::vector<std::size_t>& from, std::size_t count) { // `count` of them, evenly
    std::vector<std::size_t> out;
    for (std::size_t t = 0; t < count; ++t)
      out.push_back(from[t * from.size() / count]);
    return out;
  };
  const double dense_count = by_default.jacobi_anchor_fraction * double(n);
  check(double(maxima.size()) >= 1.1 * dense_count && double(P.minima.size()) >= dense_count,
        "the maxima and minima are densely anchored (fraction of the points)", double(P.minima.size()) / double(n));
  const std::vector<std::size_t> upper_anchors = spread(maxima, std::size_t(1.1 * dense_count));
  for (double share : {0.5 * (1.0 + by_default.jacobi_partner_factor), 0.75 * by_default.jacobi_partner_factor}) {
    const std::vector<std::size_t> lower = spread(P.minima, std::size_t(share * double(upper_anchors.size())));
    const bool near = share >= by_default.jacobi_partner_factor;
    for (double m : {0.0, 0.1 * mean_diag}) {
      const auto both = paired.interpolate_pair(upper_anchors, lower, f, m);
      const int its_upper = paired.last_report().iterations, its_lower = paired.last_second_report().iterations;
      const EI::Envelope_strategy lower_strategy = paired.last_second_report().strategy;
      const Eigen::VectorXd upper = jacobi_alone.interpolate(upper_anchors, f, m);
      const Eigen::VectorXd lower_alone =
        near ? jacobi_alone.interpolate(lower, f, m) : sequential.interpolate(lower, f, m);
      const std::string what = std::string(m == 0 ? "Eq. 9, " : "Eq. 18-19, ") + std::to_string(upper_anchors.size()) +
        " and " + std::to_string(lower.size()) + " anchors";
      check(double(lower.size()) < dense_count && paired.last_report().strategy == EI::Envelope_strategy::PCG_jacobi &&
              lower_strategy == (near ? EI::Envelope_strategy::PCG_jacobi : EI::Envelope_strategy::PCG_two_level),
            what + (near ? ": Jacobi for both" : ": Jacobi, then two-level"));
      const double diff = std::max((both.first - upper).norm() / upper.norm(),
                                   (both.second - lower_alone).norm() / lower_alone.norm());
      check(diff == 0., "  each column bitwise as its own solve with that preconditioner (rel. difference)", diff);
      const Eigen::VectorXd ge = exact.interpolate(lower, f, m);
      check((ge - both.second).norm() / ge.norm() < 1e-4, "  second column vs direct (rel. 2-norm, bound 1e-4)",
            (ge - both.second).norm() / ge.norm());
      check(!near || its_lower <= 2 * its_upper, "  Jacobi iterations, second / first column",
            double(its_lower) / double(its_upper));
    }
  }

  const double tau = 0.1 * mean_diag;
  EI::Reconstruction_solver iterative(L, tau, EI::Reconstruction_mode::Iterative,
                                      EI::Reconstruction_solver_options(), &xyz);
  EI::Reconstruction_solver factorised(L, tau);
  const Eigen::MatrixXd rhs = P.reconstruction_rhs();
  const Eigen::MatrixXd Ue = factorised.solve(rhs), Ui = iterative.solve(rhs, nullptr);
  check((Ue - Ui).norm() / Ue.norm() < 1e-6, "Eq. 12 with coordinates: PCG vs factorised (rel.)",
        (Ue - Ui).norm() / Ue.norm());
  const Eigen::MatrixXd Uf = iterative.solve_factorized(rhs);
  check((Ue - Uf).norm() / Ue.norm() < 1e-10, "Eq. 12 with coordinates: factorised in Morton order (rel.)",
        (Ue - Uf).norm() / Ue.norm());
  const Eigen::MatrixXd Uw = iterative.solve(1.5 * rhs, &Ui);
  check((Uw - factorised.solve(1.5 * rhs)).norm() / Uw.norm() < 1e-6,
        "Eq. 12 with coordinates: warm-started re-solve vs factorised (rel.)",
        (Uw - factorised.solve(1.5 * rhs)).norm() / Uw.norm());
  check(iterative.uses_block_jacobi() && !iterative.uses_jacobi() && iterative.coarse_size() == 0,
        "  tau = 0.1 s: block Jacobi, no coarse space (block_jacobi_threshold)");

  // tau = 0.5 s (emd_smooth_point_set without the feature-aware operator): the
  // shift is large, Jacobi is chosen.
  const double tau_smooth = 0.5 * mean_diag;
  EI::Reconstruction_solver jacobi(L, tau_smooth, EI::Reconstruction_mode::Iterative,
                                   EI::Reconstruction_solver_options(), &xyz);
  EI::Reconstruction_solver factorised_smooth(L, tau_smooth);
  const Eigen::MatrixXd Uj = jacobi.solve(rhs, nullptr), Ufs = factorised_smooth.solve(rhs);
  check(jacobi.uses_jacobi() && jacobi.last_report().success,
        "  tau = 0.5 s: Jacobi-preconditioned CG is used and converges (iterations)",
        jacobi.last_report().iterations);
  check((Ufs - Uj).norm() / Ufs.norm() < 1e-6, "Eq. 12, tau = 0.5 s, Jacobi: PCG vs factorised (rel.)",
        (Ufs - Uj).norm() / Ufs.norm());
}

static std::vector<Point> smoothed(std::vector<Point_with_normal> pwn, bool parallel)
{
  Indexed_cloud c(pwn);
#ifdef CGAL_LINKED_WITH_TBB
  if (parallel)
    CGAL::emd_smooth_point_set<CGAL::Parallel_tag>(c.indices, k, CGAL::parameters::point_map(c.point_map()));
  else
#endif
    CGAL::emd_smooth_point_set<CGAL::Sequential_tag>(c.indices, k, CGAL::parameters::point_map(c.point_map()));
  (void)parallel;
  return c.points;
}

// A cloud's Laplacian in the Morton order, as the solvers use it (blocks of consecutive
// points are patches), the points in that order, and the aggregation graph: the pattern
// of L's columns without the diagonal.
struct Morton_laplacian
{
  std::vector<Eigen::Vector3d> points;
  Eigen::SparseMatrix<double> L;
  std::vector<std::size_t> adj_ptr;
  std::vector<EI::Neighbor_index> adj;

  template <typename Tag>
  static Morton_laplacian build(const std::vector<Point_with_normal>& pwn)
  {
    Morton_laplacian m;
    Indexed_cloud c(pwn);
    std::vector<Eigen::Vector3d> xyz;
    for (const Point_with_normal& p : pwn) xyz.emplace_back(p.first.x(), p.first.y(), p.first.z());
    const EI::Locality_order order(xyz);
    m.L = order.permute_matrix(CGAL::point_set_laplacian_matrix<Tag>(c.indices, k,
                                                                     CGAL::parameters::point_map(c.point_map())));
    m.points = order.values_to_internal(xyz);
    const Eigen::Index n = m.L.rows();
    m.adj_ptr.assign(std::size_t(n) + 1, 0);
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::SparseMatrix<double>::InnerIterator it(m.L, i); it; ++it)
        if (it.row() != i) m.adj.push_back(EI::Neighbor_index(it.row()));
      m.adj_ptr[std::size_t(i) + 1] = m.adj.size();
    }
    return m;
  }
};

// The ordering of the coarse factor: the cheaper (by `coarse_factor_cost()`) of the
// backend's default and METIS, on a cloud large enough (about 55k points, the coarse
// space of the package: Morton order, linear coarse functions) for METIS to win.
static void test_coarse_ordering()
{
  std::cout << "Ordering of the coarse factor" << std::endl;
  const Morton_laplacian M = Morton_laplacian::build<CGAL::Parallel_tag>(sample_torus(1.0, 0.4, 0.017));
  const Eigen::Index n = M.L.rows();
  EI::Two_level_preconditioner tl;
  check(tl.build(M.L, M.adj_ptr, M.adj, EI::Two_level_settings(), &M.points), "the coarse space is built");
  typedef EI::Two_level_preconditioner TL;
  EI::Sparse_cholesky by_default(EI::Cholesky_ordering::Automatic), by_metis(EI::Cholesky_ordering::METIS);
  const bool analysed = by_default.analyze(tl.coarse_pattern());
  const double chosen = TL::coarse_factor_cost(tl.coarse_cholesky());
  const double cost_default = TL::coarse_factor_cost(by_default);
  const bool metis = by_metis.analyze(tl.coarse_pattern()) && TL::coarse_factor_cost(by_metis) > 0.;
  const double cost_metis = metis ? TL::coarse_factor_cost(by_metis) : cost_default;
  std::cout << "    " << n << " points, " << tl.coarse_size() << " coarse unknowns; cost (flops + 140 x entries): default "
            << cost_default << ", METIS " << (metis ? cost_metis : -1.) << ", chosen " << chosen << std::endl;
  check(analysed && chosen == std::min(cost_default, cost_metis),
        "coarse factor: the cheaper ordering (chosen / cheapest)", chosen / std::min(cost_default, cost_metis));
  if (metis && cost_default > 0.)
    check(cost_metis < cost_default, "on this cloud METIS is the cheaper (METIS / default)", cost_metis / cost_default);
}

// The single-precision copy of a supernodal factor (the coarse solves of the V-cycle):
// on the coarse pattern of the package's two-level preconditioner, with strictly
// diagonally dominant values, its solve agrees with CHOLMOD's double-precision one to
// the rounding of the factor, and the operator it applies (the inverse of L̃L̃ᵀ, L̃ the
// rounded factor) is symmetric to double rounding, as the conjugate gradient it
// preconditions needs.  The copy follows every factorisation and the flag (and its
// copies); the preconditioner's own coarse factors use it.
static void test_single_precision_factor()
{
#ifdef CGAL_POINT_SET_EMD_3_USE_CHOLMOD
  std::cout << "Single-precision supernodal factor" << std::endl;
  const Morton_laplacian M = Morton_laplacian::build<CGAL::Parallel_tag>(sample_torus(1.0, 0.4, 0.03));
  EI::Two_level_preconditioner tl;
  check(tl.build(M.L, M.adj_ptr, M.adj, EI::Two_level_settings(), &M.points), "the coarse space is built");
  EI::Sparse_cholesky::SpMat A = tl.coarse_pattern(); // upper triangle
  const Eigen::Index nc = A.rows();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd row_sum = Eigen::VectorXd::Zero(nc);
  for (Eigen::Index j = 0; j < nc; ++j)
    for (EI::Sparse_cholesky::SpMat::InnerIterator it(A, j); it; ++it)
      if (it.row() != j) {
        it.valueRef() = u(rng);
        row_sum[it.row()] += std::abs(it.value());
        row_sum[j] += std::abs(it.value());
      }
  for (Eigen::Index j = 0; j < nc; ++j) A.coeffRef(j, j) = 1.2 * row_sum[j] + 1.0;
  EI::Sparse_cholesky single, exact;
  single.set_single_precision_solves(true);
  const bool factorised = single.compute(A) && exact.compute(A);
  check(factorised && single.solving_in_single_precision() && !exact.solving_in_single_precision(),
        "factorised; only the first solves in single precision");
  if (!factorised) return;
  Eigen::MatrixXd B(nc, 2);
  for (Eigen::Index i = 0; i < B.size(); ++i) B.data()[i] = u(rng);
  Eigen::MatrixXd Xs, Xe;
  check(single.solve(B, Xs) && exact.solve(B, Xe), "both solve");
  const Eigen::SparseMatrix<double> full = A.selfadjointView<Eigen::Upper>();
  const double residual = (full * Xe - B).norm() / B.norm();
  check(residual < 1e-13, "double-precision solve: relative residual", residual);
  const double rel = (Xs - Xe).norm() / Xe.norm();
  std::cout << "    " << nc << " unknowns, " << single.factor_nonzeros() << " factor entries" << std::endl;
  check(rel < 1e-5 && rel > 0., "single-precision solve vs double (rel. 2-norm; rounding of the factor)", rel);
  const double uMv = B.col(0).dot(Xs.col(1)), vMu = B.col(1).dot(Xs.col(0));
  const double asym = std::abs(uMv - vMu) / (B.col(0).norm() * Xs.col(1).norm());
  check(asym < 1e-12, "single-precision solve: symmetric operator, |u.M^-1 v - v.M^-1 u| (rel.)", asym);

  // new values on the same pattern: the copy is refreshed (a stale one would be off by 2x)
  EI::Sparse_cholesky::SpMat A2 = A;
  for (Eigen::Index j = 0; j < nc; ++j) A2.coeffRef(j, j) *= 2.0;
  Eigen::MatrixXd X2s, X2e;
  const bool refactorised = single.factorize(A2) && exact.factorize(A2) && single.solve(B, X2s) &&
    exact.solve(B, X2e);
  check(refactorised && (X2s - X2e).norm() / X2e.norm() < 1e-5,
        "after a second factorisation: single vs double (rel.)", refactorised ? (X2s - X2e).norm() / X2e.norm() : -1.);
  // the flag travels with copy_analysis(); turned off, the double-precision values
  // (released after each single-precision copy) come back with the next factorize()
  EI::Sparse_cholesky copy;
  const bool copied = copy.copy_analysis(single, A) && copy.factorize(A);
  check(copied && copy.single_precision_solves() && copy.solving_in_single_precision(),
        "copy_analysis() keeps single-precision solves");
  single.set_single_precision_solves(false);
  Eigen::MatrixXd X2d;
  check(!single.solving_in_single_precision() && !single.solve(B, X2d),
        "flag off: no solve on the released double-precision factor");
  const bool off = single.factorize(A2) && !single.solving_in_single_precision() && single.solve(B, X2d) &&
    refactorised;
  const double rel_off = off ? (X2d - X2e).norm() / X2e.norm() : -1.;
  check(off && rel_off < 1e-14, "flag off, factorised again: the double-precision solve (rel. to CHOLMOD's)", rel_off);
  // the two-level preconditioner's coarse factor (slot 0; slot 1 copies its analysis and
  // flag with copy_analysis(), checked above)
  std::vector<char> is_anchor(std::size_t(M.L.rows()), 0);
  for (std::size_t i = 0; i < is_anchor.size(); i += 97) is_anchor[i] = 1;
  const Eigen::VectorXd no_d;
  const bool set = tl.set_anchors(M.L, is_anchor, no_d, 0) && tl.prepare_workspace(1) &&
    tl.set_anchors(M.L, is_anchor, no_d, 1);
  check(set && tl.coarse_cholesky().solving_in_single_precision(),
        "the preconditioner's coarse factor solves in single precision");
#endif
}

// The block-Jacobi smoother of the envelope preconditioner (blocks of consecutive
// points in the Morton order): its damping estimate against the exact largest
// eigenvalue of B⁻¹LᵀL (dense generalized eigenproblem on a small cloud), and its
// effect on the iteration count against point Jacobi on the sparse-anchor envelope.
static void test_block_smoother()
{
  std::cout << "Block-Jacobi smoother of the two-level preconditioner" << std::endl;
  {
    std::vector<Point_with_normal> pwn = sample_torus(1.0, 0.4, 0.085);
    add_gaussian_noise(pwn, 0.01, 5);
    const Morton_laplacian M = Morton_laplacian::build<CGAL::Sequential_tag>(pwn);
    const Eigen::SparseMatrix<double>& L = M.L;
    const Eigen::Index n = L.rows();
    const std::vector<std::size_t>& adj_ptr = M.adj_ptr;
    const std::vector<EI::Neighbor_index>& adj = M.adj;
    const int block = 24;
    EI::Two_level_preconditioner tl;
    EI::Two_level_settings settings;
    settings.parallel = false;
    const EI::Sp_row_matrix Lr(L);
    const bool built = tl.build(L, adj_ptr, adj, settings) && tl.build_block_smoother(L, EI::csr(Lr), block);
    check(built && tl.uses_block_smoother(), "the block smoother is built");
    // ground truth: λmax of A x = λ B x, A = LᵀL, B = its diagonal blocks
    const Eigen::MatrixXd A = Eigen::MatrixXd(Eigen::SparseMatrix<double>(L.transpose() * L));
    Eigen::MatrixXd B = Eigen::MatrixXd::Zero(n, n);
    for (Eigen::Index b = 0; b < n; b += block) {
      const Eigen::Index s = std::min<Eigen::Index>(block, n - b);
      B.block(b, b, s, s) = A.block(b, b, s, s);
    }
    Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(A, B, Eigen::EigenvaluesOnly);
    const double lambda = eig.eigenvalues().maxCoeff();
    std::cout << "    " << n << " points, exact lambda_max(B^-1 A) " << lambda << ", estimate "
              << tl.block_lambda_max() << ", damping " << tl.block_damping() << std::endl;
    check(eig.info() == Eigen::Success && tl.block_lambda_max() / 1.05 <= lambda * (1 + 1e-9),
          "damping estimate: the Rayleigh quotient is at most lambda_max (estimate / 1.05 / exact)",
          tl.block_lambda_max() / 1.05 / lambda);
    check(tl.block_lambda_max() / 1.05 >= 0.9 * lambda,
          "damping estimate: the Rayleigh quotient is within 10 % of lambda_max (estimate / 1.05 / exact)",
          tl.block_lambda_max() / 1.05 / lambda);
    check(tl.block_damping() * lambda < 2.0,
          "the smoothing steps converge, so the V-cycle is positive definite (damping x lambda_max < 2)",
          tl.block_damping() * lambda);
  }

  Solver_problem P;
  std::vector<std::size_t> sparse;
  for (std::size_t t = 0; t < P.maxima.size(); t += std::max<std::size_t>(1, P.maxima.size() / 12))
    sparse.push_back(P.maxima[t]);
  EI::Envelope_solver_options exact_options, blocks, points;
  exact_options.strategy = EI::Envelope_strategy::Direct;
  points.smoother_block_size = 0; // point Jacobi
  EI::Envelope_solver exact(P.L, P.nb.index, exact_options), with_blocks(P.L, P.nb.index, blocks, &P.xyz),
    with_points(P.L, P.nb.index, points, &P.xyz);
  for (double m : {0.0, 0.1 * P.mean_diag}) {
    const std::string what = std::string(m == 0 ? "Eq. 9" : "Eq. 18-19") + ", 12 anchors";
    const Eigen::VectorXd ge = exact.interpolate(sparse, P.f, m);
    const Eigen::VectorXd gb = with_blocks.interpolate(sparse, P.f, m);
    const int its_blocks = with_blocks.last_report().iterations;
    const Eigen::VectorXd gp = with_points.interpolate(sparse, P.f, m);
    const int its_points = with_points.last_report().iterations;
    check(with_blocks.two_level().uses_block_smoother() && !with_points.two_level().uses_block_smoother(),
          what + ": the default uses the block smoother, block size 0 point Jacobi");
    check(with_blocks.last_report().strategy == EI::Envelope_strategy::PCG_two_level &&
            with_blocks.last_report().success && with_points.last_report().success,
          what + ": both converge by two-level PCG (no direct fallback)");
    check((ge - gb).norm() / ge.norm() < 1e-4,
          what + ": block smoother vs direct (rel. 2-norm, documented bound 1e-4)", (ge - gb).norm() / ge.norm());
    check((ge - gp).norm() / ge.norm() < 1e-4,
          what + ": point Jacobi vs direct (rel. 2-norm, documented bound 1e-4)", (ge - gp).norm() / ge.norm());
    check(its_blocks < its_points, what + ": PCG iterations, block smoother / point Jacobi",
          double(its_blocks) / its_points);
  }

  // the reconstruction (Eq. 12) at the class default τ = 0.1 mean|L_ii|, with the
  // two-level preconditioner (block_jacobi_threshold = 0)
  const double tau = 0.1 * P.mean_diag;
  EI::Reconstruction_solver_options two_level, no_blocks;
  two_level.block_jacobi_threshold = 0.;
  no_blocks.block_jacobi_threshold = 0.;
  no_blocks.smoother_block_size = 0;
  EI::Reconstruction_solver factorised(P.L, tau),
    rec_blocks(P.L, tau, EI::Reconstruction_mode::Iterative, two_level, &P.xyz),
    rec_points(P.L, tau, EI::Reconstruction_mode::Iterative, no_blocks, &P.xyz);
  const Eigen::MatrixXd rhs = P.reconstruction_rhs();
  const Eigen::MatrixXd Ue = factorised.solve(rhs), Ub = rec_blocks.solve(rhs), Up = rec_points.solve(rhs);
  const int its_blocks = rec_blocks.last_report().iterations, its_points = rec_points.last_report().iterations;
  check(rec_blocks.uses_block_smoother() && !rec_points.uses_block_smoother() && rec_blocks.coarse_size() > 0,
        "Eq. 12, two-level: block size 24 uses the block smoother, block size 0 point Jacobi");
  check(rec_blocks.last_report().iterative && rec_blocks.last_report().success,
        "Eq. 12: the block-smoothed PCG converges (no factorised fallback)");
  check((Ue - Ub).norm() / Ue.norm() < 1e-6, "Eq. 12: block smoother vs factorised (rel.)",
        (Ue - Ub).norm() / Ue.norm());
  check(its_blocks < its_points, "Eq. 12: PCG iterations, block smoother / point Jacobi",
        double(its_blocks) / its_points);

  // the default at this τ: one-level block Jacobi (no coarse space), against point
  // Jacobi alone (jacobi_threshold lowered to take that path) and the factorisation
  EI::Reconstruction_solver_options point_jacobi;
  point_jacobi.jacobi_threshold = 1e-6;
  EI::Reconstruction_solver rec_default(P.L, tau, EI::Reconstruction_mode::Iterative,
                                        EI::Reconstruction_solver_options(), &P.xyz),
    rec_jacobi(P.L, tau, EI::Reconstruction_mode::Iterative, point_jacobi, &P.xyz);
  const Eigen::MatrixXd Ud = rec_default.solve(rhs), Uj = rec_jacobi.solve(rhs);
  const int its_default = rec_default.last_report().iterations, its_jacobi = rec_jacobi.last_report().iterations;
  check(rec_default.uses_block_jacobi() && rec_default.coarse_size() == 0 && rec_jacobi.uses_jacobi() &&
          !rec_jacobi.uses_block_jacobi(),
        "Eq. 12, default options: block Jacobi without a coarse space; low jacobi_threshold: point Jacobi");
  check(rec_default.last_report().iterative && rec_default.last_report().success,
        "Eq. 12: the block-Jacobi PCG converges (no factorised fallback)");
  check((Ue - Ud).norm() / Ue.norm() < 1e-6, "Eq. 12: block Jacobi vs factorised (rel.)",
        (Ue - Ud).norm() / Ue.norm());
  check((Ue - Uj).norm() / Ue.norm() < 1e-6, "Eq. 12: point Jacobi vs factorised (rel.)",
        (Ue - Uj).norm() / Ue.norm());
  check(its_default < its_jacobi, "Eq. 12: PCG iterations, block Jacobi / point Jacobi",
        double(its_default) / its_jacobi);
  const Eigen::MatrixXd Uw = rec_default.solve(1.5 * rhs, &Ud), Uw_exact = factorised.solve(1.5 * rhs);
  check((Uw - Uw_exact).norm() / Uw_exact.norm() < 1e-6,
        "Eq. 12: block Jacobi, warm-started re-solve vs factorised (rel.)",
        (Uw - Uw_exact).norm() / Uw_exact.norm());

  // Fewer points than a block: the one block is the whole system, its inverse (float)
  // nearly exact, so CG needs at most a few steps.
  {
    std::vector<Point_with_normal> patch = sample_plane_grid(4, 5, 0.1, 0.3, 9);
    add_gaussian_noise(patch, 0.01, 10);
    Indexed_cloud c(patch);
    const Eigen::SparseMatrix<double> Ls = CGAL::point_set_laplacian_matrix<CGAL::Sequential_tag>(
      c.indices, 8, CGAL::parameters::point_map(c.point_map()));
    const double mean_abs = mean_abs_diagonal(Ls);
    std::vector<Eigen::Vector3d> xyz;
    for (const Point_with_normal& p : patch) xyz.emplace_back(p.first.x(), p.first.y(), p.first.z());
    const double tau_s = 0.1 * mean_abs;
    EI::Reconstruction_solver small(Ls, tau_s, EI::Reconstruction_mode::Iterative,
                                    EI::Reconstruction_solver_options(), &xyz),
      small_exact(Ls, tau_s);
    Eigen::MatrixXd B(Ls.rows(), 3);
    for (Eigen::Index i = 0; i < B.rows(); ++i)
      B.row(i) << std::sin(1.0 + double(i)), std::cos(2.0 * double(i)), double(i % 3) - 1.0;
    B *= mean_abs;
    const Eigen::MatrixXd Us = small.solve(B), Use = small_exact.solve(B);
    check(small.uses_block_jacobi() && small.last_report().success && small.last_report().iterations <= 3,
          "Eq. 12, 20 points (one block): block Jacobi converges in at most 3 steps",
          small.last_report().iterations);
    check((Us - Use).norm() / Use.norm() < 1e-6, "  and matches the factorisation (rel.)",
          (Us - Use).norm() / Use.norm());
  }
}

static void test_smoothing_invariance_and_tags()
{
  std::cout << "emd_smooth_point_set: scale, origin and concurrency tag" << std::endl;
  const double side = 1.0, h = cube_grid_spacing(side, 0.04);
  std::vector<Point_with_normal> pwn = sample_cube(side, 0.04);
  add_gaussian_noise(pwn, 0.5 * h, 23);
  const double s = 1000.0;
  std::vector<Point_with_normal> moved = pwn;
  for (auto& p : moved)
    p.first = Point(s * p.first.x() + 5e6, s * p.first.y() + 5e6, s * p.first.z());
  const std::vector<Point> a = smoothed(pwn, false), b = smoothed(moved, false);
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Point back((b[i].x() - 5e6) / s, (b[i].y() - 5e6) / s, b[i].z() / s);
    worst = std::max(worst, std::sqrt(CGAL::squared_distance(a[i], back)));
  }
  check(worst < 1e-6 * h, "x1000 and +(5e6, 5e6, 0): same result, scaled and moved (max / h)",
        worst / h);
#ifdef CGAL_LINKED_WITH_TBB
  const std::vector<Point> p = smoothed(pwn, true);
  double diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    diff = std::max(diff, std::sqrt(CGAL::squared_distance(a[i], p[i])));
  check(diff < 1e-9 * h, "Sequential_tag and Parallel_tag agree (max / h)", diff / h);
#endif
}

// The whole decomposition at the default solver_tolerance (1e-6) against the same
// decomposition with solves to 1e-11 (a relative difference of about 1e-10 to the
// exact solves): the envelope errors of one level enter the signal of the next, so the
// bound on each envelope (1e-4, tested above) is not by itself a bound on the IMFs.
// The reconstruction solves to its own tolerance (1e-8) in both runs.
// Bounds (about 5x what this cube measures: IMFs 5.3e-5, residue 4.6e-6, points
// 6.5e-6 h): the same number of IMFs, every IMF within a relative 2-norm difference of
// 2.5e-4, the residue within 2.5e-5, the points reconstructed from the residue within
// 3e-5 h.  Solves 10x looser (1e-5) exceed all three (measured 6.0e-4, 3.9e-5,
// 5.5e-5 h); on the Table 1 cloud of 16805 points with 10 IMFs the default gave,
// against solves to 1e-10, IMFs within 7e-6 to 4.6e-4, the residue 1.9e-5, the points
// 3.4e-5 h (documented in Point_set_mode_decomposition).
static void test_decomposition_against_tight_solves()
{
  std::cout << "Decomposition at the default solver tolerance against tight solves" << std::endl;
  const double side = 1.0, h = cube_grid_spacing(side, 0.025);
  Indexed_cloud c(noisy_cube(side, 0.025, 0.5 * h, 41));
  const std::size_t imfs = 6;
  auto decompose = [&](EMD::Point_set_mode_decomposition<CGAL::Parallel_tag>& d, double tolerance) {
    d.compute(c.indices, k,
              EMD::parameters::number_of_imfs(imfs, EMD::parameters::solver_tolerance(tolerance, CGAL::parameters::point_map(c.point_map()))));
  };
  EMD::Point_set_mode_decomposition<CGAL::Parallel_tag> fast, tight;
  decompose(fast, 1e-6);
  decompose(tight, 1e-11);
  const std::size_t n = c.size();
  auto rel = [n](const std::vector<double>& a, const std::vector<double>& b) {
    double d = 0, m = 0;
    for (std::size_t i = 0; i < n; ++i) {
      d += (a[i] - b[i]) * (a[i] - b[i]);
      m += b[i] * b[i];
    }
    return std::sqrt(d / m);
  };
  std::cout << "    " << n << " points, " << tight.number_of_imfs() << " IMFs" << std::endl;
  check(fast.number_of_imfs() == tight.number_of_imfs() && tight.number_of_imfs() == imfs,
        "the same number of IMFs (the number asked for)", double(fast.number_of_imfs()));
  double worst_imf = 0;
  for (std::size_t l = 0; l < std::min(fast.number_of_imfs(), tight.number_of_imfs()); ++l)
    worst_imf = std::max(worst_imf, rel(fast.imf(l), tight.imf(l)));
  check(worst_imf > 0., "  the tight solves differ from the default ones (solver_tolerance is used)", worst_imf);
  check(worst_imf < 2.5e-4, "every IMF (rel. 2-norm difference, largest over the IMFs, bound 2.5e-4)", worst_imf);
  const double residue = rel(fast.residue(), tight.residue());
  check(residue < 2.5e-5, "the residue (rel. 2-norm difference, bound 2.5e-5)", residue);
  const std::vector<Eigen::Vector3d> pf = fast.reconstruct(fast.residue()), pt = tight.reconstruct(tight.residue());
  double worst = 0;
  for (std::size_t i = 0; i < n; ++i)
    worst = std::max(worst, (pf[i] - pt[i]).norm());
  check(worst < 3e-5 * h, "the points reconstructed from the residue (max / h, bound 3e-5)", worst / h);
}

int main()
{
  test_decomposition_against_tight_solves();
  test_envelope_and_reconstruction_accuracy();
  test_solvers_with_coordinates();
  test_block_smoother();
  test_coarse_ordering();
  test_single_precision_factor();
  test_smoothing_invariance_and_tags();
  return finish("test_solvers");
}
