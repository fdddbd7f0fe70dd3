// SPDX-License-Identifier: GPL-3.0-or-later
//
// Solver study for the envelope (Eq. 9, Eq. 18-19) and reconstruction (Eq. 11-12)
// systems on a synthetic point cloud.  Usage:
//   solver_study [n1 n2 ...] [--k K] [--reps R] [--tol T] [--no-direct] [--jacobi]
//                [--orderings | --only-orderings]
//                [--two-level <hops><smoothing><a|m>[s][q][:tol],...]   e.g. 11ms:1e-6
//                [--no-envelopes] [--recon-taus t1,t2,..] [--recon-tol T]
// ('q': sequential sparse products; τ of the reconstruction relative to mean|L_ii|)
// Run with OPENBLAS_NUM_THREADS=1 on this 2-core machine: 2 threads made CHOLMOD
// factorisations/solves no faster and the 25k case up to 3x slower (threads spin).
// Prints, per size and strategy: setup time, median time per envelope solve,
// PCG iterations, and the error relative to the exact (Direct) solve.
// (PCG preconditioned by one Cholesky factor of LᵀL + σI, which the study first
// compared, left the package with issue 21: 90-190 iterations, each a full triangular
// solve, slower than the two-level PCG; its last version is `PCG_shifted_cholesky` in
// include/CGAL/Point_set_EMD_3/internal/envelope_solver.h at commit 8577df2.)

#include <CGAL/Point_set_EMD_3/internal/envelope_solver.h>
#include <CGAL/Point_set_EMD_3/internal/reconstruction_solver.h>
#include <CGAL/Point_set_EMD_3/internal/sparse_cholesky.h>

#include <CGAL/Simple_cartesian.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Orthogonal_k_neighbor_search.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

namespace PSE = CGAL::Point_set_EMD_3::internal;
typedef CGAL::Simple_cartesian<double> K;
typedef K::Point_3 Point;
typedef CGAL::Search_traits_3<K> Traits;
typedef Eigen::SparseMatrix<double, Eigen::ColMajor, int> SpMat;

static double now()
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

static double median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  return v.empty() ? 0. : v[v.size() / 2];
}

struct Problem
{
  std::vector<Point> points;
  std::vector<PSE::Neighbor_index> nb; // n*k
  std::size_t k = 15;
  SpMat L;
  double mean_abs_diag = 0.;
};

// Noisy, wavy sphere, uniformly sampled.
static void make_cloud(Problem& P, std::size_t n, unsigned seed)
{
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> N01(0., 1.);
  const double h = std::sqrt(4. * M_PI / double(n));
  P.points.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    double x = N01(rng), y = N01(rng), z = N01(rng);
    const double r = std::sqrt(x * x + y * y + z * z);
    x /= r;
    y /= r;
    z /= r;
    const double bump = 1. + 0.05 * std::sin(5. * x) * std::cos(4. * y) + 0.1 * h * N01(rng);
    P.points[i] = Point(bump * x, bump * y, bump * z);
  }
}

// kNN with indices: the tree stores (point, index) pairs.
#include <CGAL/Search_traits_adapter.h>
#include <CGAL/property_map.h>
#include <boost/iterator/counting_iterator.hpp>
typedef CGAL::Search_traits_adapter<std::size_t,
                                    CGAL::Pointer_property_map<Point>::type, Traits>
  Traits_idx;
typedef CGAL::Orthogonal_k_neighbor_search<Traits_idx> Search_idx;
typedef Search_idx::Tree Tree_idx;
typedef Search_idx::Distance Distance_idx;

static void make_knn_indexed(Problem& P)
{
  const std::size_t n = P.points.size(), k = P.k;
  auto pmap = CGAL::make_property_map(P.points);
  Tree_idx tree(boost::counting_iterator<std::size_t>(0), boost::counting_iterator<std::size_t>(n),
                typename Tree_idx::Splitter(), Traits_idx(pmap));
  Distance_idx dist(pmap);
  P.nb.assign(n * k, 0);
  for (std::size_t i = 0; i < n; ++i) {
    Search_idx search(tree, P.points[i], unsigned(k + 1), 0, true, dist);
    std::size_t t = 0;
    for (auto it = search.begin(); it != search.end() && t < k; ++it) {
      if (it->first == i) continue;
      P.nb[i * k + t++] = it->first;
    }
    while (t < k) {
      P.nb[i * k + t] = P.nb[i * k + t - 1];
      ++t;
    } // duplicates: never here
  }
}

// Gaussian-weight Laplacian of the brief: w_ij = exp(-d²/(4α)), 4α = (mean k-th
// neighbour distance)²/2, rows scaled so that Σ_j w_ij |p_j − p_i|² = 4, L_ii = −Σ_j w_ij.
static void make_laplacian(Problem& P)
{
  const std::size_t n = P.points.size(), k = P.k;
  double mean_kth = 0.;
  for (std::size_t i = 0; i < n; ++i)
    mean_kth += std::sqrt(CGAL::squared_distance(P.points[i], P.points[P.nb[i * k + k - 1]]));
  mean_kth /= double(n);
  const double four_alpha = mean_kth * mean_kth / 2.;
  std::vector<Eigen::Triplet<double, int>> T;
  T.reserve(n * (k + 1));
  double sdiag = 0.;
  std::vector<double> w(k), d2(k);
  for (std::size_t i = 0; i < n; ++i) {
    double s = 0.;
    for (std::size_t t = 0; t < k; ++t) {
      d2[t] = CGAL::squared_distance(P.points[i], P.points[P.nb[i * k + t]]);
      w[t] = std::exp(-d2[t] / four_alpha);
      s += w[t] * d2[t];
    }
    const double scale = 4. / s;
    double rs = 0.;
    for (std::size_t t = 0; t < k; ++t) {
      T.emplace_back(int(i), int(P.nb[i * k + t]), w[t] * scale);
      rs += w[t] * scale;
    }
    T.emplace_back(int(i), int(i), -rs);
    sdiag += rs;
  }
  P.L.resize(int(n), int(n));
  P.L.setFromTriplets(T.begin(), T.end());
  P.L.makeCompressed();
  P.mean_abs_diag = sdiag / double(n);
}

// Signals: white noise smoothed `passes` times by neighbour averaging, plus a slow wave.
static Eigen::VectorXd make_signal(const Problem& P, int passes, unsigned seed)
{
  const std::size_t n = P.points.size(), k = P.k;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> N01(0., 1.);
  Eigen::VectorXd f(n), g(n);
  for (std::size_t i = 0; i < n; ++i) f[i] = N01(rng);
  for (int p = 0; p < passes; ++p) {
    for (std::size_t i = 0; i < n; ++i) {
      double s = f[i];
      for (std::size_t t = 0; t < k; ++t) s += f[P.nb[i * k + t]];
      g[i] = s / double(k + 1);
    }
    f.swap(g);
  }
  f /= f.cwiseAbs().maxCoeff();
  for (std::size_t i = 0; i < n; ++i) f[i] += 0.5 * std::sin(3. * P.points[i].x() + 2. * P.points[i].z());
  return f;
}

static std::vector<std::size_t> extrema(const Problem& P, const Eigen::VectorXd& f, bool maxima)
{
  const std::size_t n = P.points.size(), k = P.k;
  std::vector<std::size_t> a;
  for (std::size_t i = 0; i < n; ++i) {
    bool ext = true;
    for (std::size_t t = 0; t < k && ext; ++t) {
      const double fj = f[P.nb[i * k + t]];
      ext = maxima ? (f[i] > fj) : (f[i] < fj);
    }
    if (ext) a.push_back(i);
  }
  return a;
}

struct Case
{
  std::string name;
  Eigen::VectorXd f;
  std::vector<std::size_t> anchors;
};

int main(int argc, char** argv)
{
  std::setvbuf(stdout, nullptr, _IOLBF, 0); // progress visible when redirected
  std::vector<std::size_t> sizes;
  std::size_t k = 15;
  int reps = 3;
  bool direct = true, jacobi = false, orderings = false, only_orderings = false;
  std::vector<std::string> two_level;
  double tol = 1e-8, recon_tol = 1e-8;
  std::vector<double> recon_taus = {0.1, 0.5};
  bool envelopes = true;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--k") && a + 1 < argc)
      k = std::size_t(std::atoi(argv[++a]));
    else if (!std::strcmp(argv[a], "--reps") && a + 1 < argc)
      reps = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--tol") && a + 1 < argc)
      tol = std::atof(argv[++a]);
    else if (!std::strcmp(argv[a], "--no-direct"))
      direct = false;
    else if (!std::strcmp(argv[a], "--no-envelopes"))
      envelopes = false;
    else if (!std::strcmp(argv[a], "--recon-tol") && a + 1 < argc)
      recon_tol = std::atof(argv[++a]);
    else if (!std::strcmp(argv[a], "--recon-taus") && a + 1 < argc) {
      recon_taus.clear();
      std::string s = argv[++a];
      std::size_t pos = 0;
      while (pos < s.size()) {
        std::size_t e = s.find(',', pos);
        if (e == std::string::npos) e = s.size();
        recon_taus.push_back(std::atof(s.substr(pos, e - pos).c_str()));
        pos = e + 1;
      }
    } else if (!std::strcmp(argv[a], "--two-level") && a + 1 < argc) {
      std::string s = argv[++a];
      std::size_t pos = 0;
      while (pos < s.size()) {
        std::size_t e = s.find(',', pos);
        if (e == std::string::npos) e = s.size();
        two_level.push_back(s.substr(pos, e - pos));
        pos = e + 1;
      }
    } else if (!std::strcmp(argv[a], "--jacobi"))
      jacobi = true;
    else if (!std::strcmp(argv[a], "--orderings"))
      orderings = true;
    else if (!std::strcmp(argv[a], "--only-orderings"))
      orderings = only_orderings = true;
    else
      sizes.push_back(std::size_t(std::atol(argv[a])));
  }
  if (sizes.empty()) sizes = {25000, 166000};
  const char* obt = std::getenv("OPENBLAS_NUM_THREADS");
  std::printf("backend: %s, OPENBLAS_NUM_THREADS=%s, k=%zu, reps=%d, tol=%g\n",
              PSE::Sparse_cholesky::backend_name(), obt ? obt : "(unset)", k, reps, tol);

  for (std::size_t n : sizes) {
    Problem P;
    P.k = k;
    double t0 = now();
    make_cloud(P, n, 42);
    make_knn_indexed(P);
    const double t_knn = now() - t0;
    t0 = now();
    make_laplacian(P);
    const double t_lap = now() - t0;
    const double m = 0.1 * P.mean_abs_diag;
    std::printf("\n=== n=%zu  kNN %.2fs  Laplacian %.2fs  mean|L_ii|=%.3g  m=%.3g\n",
                n, t_knn, t_lap, P.mean_abs_diag, m);

    std::vector<Case> cases;
    const int passes[3] = {0, 2, 6};
    for (int lvl = 0; lvl < 3; ++lvl) {
      Eigen::VectorXd f = make_signal(P, passes[lvl], 7 + lvl);
      for (int ul = 0; ul < 2; ++ul) {
        Case c;
        c.name = "lvl" + std::to_string(lvl + 1) + (ul ? "-lo" : "-up");
        c.f = f;
        c.anchors = extrema(P, f, ul == 0);
        cases.push_back(c);
      }
    }
    for (const Case& c : cases)
      std::printf("  %s: %zu anchors (%.2f%%)\n", c.name.c_str(), c.anchors.size(),
                  100. * double(c.anchors.size()) / double(n));

    if (orderings) {
      SpMat A = SpMat(SpMat(P.L.transpose()) * P.L).triangularView<Eigen::Upper>();
      A.makeCompressed();
      {
        // LᵀL is singular (constants): shift it as the reconstruction does
        const double s = 1e-4 * P.mean_abs_diag * P.mean_abs_diag;
        for (Eigen::Index j = 0; j < A.cols(); ++j)
          for (SpMat::InnerIterator it(A, j); it; ++it)
            if (it.row() == j) it.valueRef() += s;
      }
      std::printf("  nnz(L)=%ld nnz(triu(LtL))=%ld\n", long(P.L.nonZeros()), long(A.nonZeros()));
      const PSE::Cholesky_ordering ords[4] = {PSE::Cholesky_ordering::Automatic,
                                              PSE::Cholesky_ordering::AMD, PSE::Cholesky_ordering::METIS, PSE::Cholesky_ordering::NESDIS};
      const char* names[4] = {"auto", "AMD", "METIS", "NESDIS"};
      for (int o = 0; o < 4; ++o) {
        PSE::Sparse_cholesky ch(ords[o]);
        double ta = now();
        ch.analyze(A);
        ta = now() - ta;
        double tf = now();
        ch.factorize(A);
        tf = now() - tf;
        Eigen::MatrixXd B = Eigen::MatrixXd::Random(long(n), 1), X;
        double ts = now();
        ch.solve(B, X);
        ts = now() - ts;
        Eigen::MatrixXd B3 = Eigen::MatrixXd::Random(long(n), 3);
        double ts3 = now();
        ch.solve(B3, X);
        ts3 = now() - ts3;
        std::printf("  ordering %-6s analyze %.2fs factorize %.2fs (info %d) solve1 %.3fs solve3 %.3fs"
                    " nnz(factor) %.3g flops %.3g\n",
                    names[o], ta, tf, int(ch.info()), ts, ts3,
                    ch.factor_nonzeros(), ch.factor_flops());
      }
    }

    if (only_orderings) continue;
    if (envelopes) {
      const double ms[2] = {0., m};
      // exact reference
      std::vector<Eigen::VectorXd> exact(cases.size() * 2);
      if (direct) {
        PSE::Envelope_solver_options opt;
        opt.strategy = PSE::Envelope_strategy::Direct;
        double ts = now();
        PSE::Envelope_solver S(P.L, P.nb, opt);
        ts = now() - ts;
        std::vector<double> times;
        for (std::size_t c = 0; c < cases.size(); ++c)
          for (int im = 0; im < 2; ++im) {
            double t = now();
            exact[c * 2 + im] = S.interpolate(cases[c].anchors, cases[c].f, ms[im]);
            times.push_back(now() - t);
            if (!S.last_report().success) std::printf("  Direct FAILED on %s\n", cases[c].name.c_str());
          }
        std::printf("  %-28s setup %6.2fs  per-solve median %6.3fs (min %.3f max %.3f)\n",
                    "Direct (exact)", ts, median(times),
                    *std::min_element(times.begin(), times.end()),
                    *std::max_element(times.begin(), times.end()));
      }

      struct Strat
      {
        std::string name;
        PSE::Envelope_solver_options opt;
      };
      std::vector<Strat> strats;
      if (jacobi) {
        Strat st;
        st.name = "PCG Jacobi";
        st.opt.strategy = PSE::Envelope_strategy::PCG_jacobi;
        st.opt.tolerance = tol;
        st.opt.max_iterations = 20000;
        st.opt.direct_fallback = false;
        strats.push_back(st);
      }
      for (std::string v : two_level) {
        // variant string: <hops><smoothing><a|m>[s][:tol], e.g. "12ms:1e-6"
        Strat st;
        st.name = "PCG two-level " + v;
        double vtol = tol;
        const std::size_t colon = v.find(':');
        if (colon != std::string::npos) {
          vtol = std::atof(v.c_str() + colon + 1);
          v = v.substr(0, colon);
        }
        st.opt.strategy = PSE::Envelope_strategy::PCG_two_level;
        st.opt.coarsening_hops = v[0] - '0';
        st.opt.prolongation_smoothing = v[1] - '0';
        st.opt.multiplicative = v.size() > 2 && v[2] == 'm';
        st.opt.round_aggregates = !(v.size() > 3 && v[3] == 's'); // 's': small aggregates
        st.opt.parallel = v.find('q') == std::string::npos; // 'q': sequential products
        st.opt.tolerance = vtol;
        st.opt.direct_fallback = false;
        st.opt.jacobi_anchor_fraction = 0; // study the two-level preconditioner at every density
        strats.push_back(st);
      }
      for (const Strat& st : strats) {
        double ts = now();
        PSE::Envelope_solver S(P.L, P.nb, st.opt);
        if (st.opt.strategy == PSE::Envelope_strategy::PCG_two_level)
          S.interpolate(std::vector<std::size_t>{0}, Eigen::VectorXd::Zero(P.L.rows())); // builds the coarse space (the set-up time includes one coarse factorisation)
        ts = now() - ts;
        if (st.opt.strategy == PSE::Envelope_strategy::PCG_two_level)
          std::printf("  %-28s setup %6.2fs  coarse unknowns %ld\n", st.name.c_str(), ts, long(S.coarse_size()));
        else
          std::printf("  %-28s setup %6.2fs\n", st.name.c_str(), ts);
        for (std::size_t c = 0; c < cases.size(); ++c)
          for (int im = 0; im < 2; ++im) {
            std::vector<double> times, tsetup, titer;
            Eigen::VectorXd g;
            for (int r = 0; r < reps; ++r) {
              double t = now();
              g = S.interpolate(cases[c].anchors, cases[c].f, ms[im]);
              times.push_back(now() - t);
              tsetup.push_back(S.last_report().setup_seconds);
              titer.push_back(S.last_report().iteration_seconds);
            }
            double rel = -1., relinf = -1.;
            if (direct) {
              const Eigen::VectorXd& e = exact[c * 2 + im];
              rel = (g - e).norm() / e.norm();
              relinf = (g - e).cwiseAbs().maxCoeff() / (cases[c].f.maxCoeff() - cases[c].f.minCoeff());
            }
            std::printf("    %-7s m=%-6s %6.3fs (setup %.3f, its %.3f)  it %4d  res %.1e  conv %d  relerr2 %.2e  errinf/range %.2e\n",
                        cases[c].name.c_str(), im ? "0.1d" : "0", median(times), median(tsetup), median(titer),
                        S.last_report().iterations, S.last_report().relative_residual,
                        int(S.last_report().success), rel, relinf);
          }
      }

    } // envelopes

    // reconstruction (Eq. 11-12): factorised vs iterative, τ_eff = τ · mean|L_ii|
    for (double tau_rel : recon_taus) {
      const double tau = tau_rel * P.mean_abs_diag;
      // realistic right-hand side R = diag(f') N − L P (unit-sphere normals), and an
      // edited one for the re-synthesis (f' scaled by 1.5)
      const Eigen::VectorXd fs = make_signal(P, 2, 11);
      Eigen::MatrixXd Pm(long(n), 3), Nm(long(n), 3);
      for (std::size_t i = 0; i < n; ++i) {
        const Point& p = P.points[i];
        Pm.row(long(i)) << p.x(), p.y(), p.z();
        Nm.row(long(i)) = Pm.row(long(i)).normalized();
      }
      const Eigen::MatrixXd LP = P.L * Pm;
      const double hscale = 0.01 * std::sqrt(4. * M_PI / double(n)); // f' in units of spacing
      Eigen::MatrixXd rhs = (hscale * fs).asDiagonal() * Nm - LP;
      Eigen::MatrixXd rhs2 = (1.5 * hscale * fs).asDiagonal() * Nm - LP;
      double ts = now();
      PSE::Reconstruction_solver RF(P.L, tau);
      ts = now() - ts;
      double t1 = now();
      const Eigen::MatrixXd UF = RF.solve(rhs);
      t1 = now() - t1;
      const Eigen::MatrixXd UF2 = RF.solve(rhs2);
      std::printf("  Reconstruction tau=%.3gd factorised: setup %.2fs (analysis+numeric)  solve(3) %.3fs  info %d\n",
                  tau_rel, ts, t1, int(RF.info()));
      PSE::Reconstruction_solver_options ro;
      ro.tolerance = recon_tol;
      ro.factorized_fallback = false;
      double ti = now();
      PSE::Reconstruction_solver RI(P.L, tau, PSE::Reconstruction_mode::Iterative, ro);
      ti = now() - ti;
      double t2 = now();
      const Eigen::MatrixXd UI = RI.solve(rhs);
      t2 = now() - t2;
      const PSE::Reconstruction_solve_report r1 = RI.last_report();
      double t3 = now();
      const Eigen::MatrixXd UI2 = RI.solve(rhs2, &UI); // re-synthesis, warm start
      t3 = now() - t3;
      const PSE::Reconstruction_solve_report r2 = RI.last_report();
      double t4 = now();
      const Eigen::MatrixXd UI3 = RI.solve(rhs2); // re-synthesis, cold start
      t4 = now() - t4;
      const PSE::Reconstruction_solve_report r3 = RI.last_report();
      auto relerr = [](const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
        return (A - B).norm() / B.norm();
      };
      auto maxerr = [&](const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
        return (A - B).cwiseAbs().maxCoeff() / std::sqrt(4. * M_PI / double(n)); // / spacing
      };
      // no point coordinates here: point Jacobi where the package would use block Jacobi
      std::printf("  Reconstruction tau=%.3gd iterative (tol %.0e, %s, coarse %ld): setup %.2fs  solve(3) %.3fs it %d conv %d"
                  "  relerr %.2e maxerr/spacing %.2e\n",
                  tau_rel, recon_tol,
                  RI.uses_block_jacobi() ? "block Jacobi" : RI.uses_jacobi() ? "Jacobi"
                                                                             : "two-level",
                  long(RI.coarse_size()), ti, t2,
                  r1.iterations, int(r1.success), relerr(UI, UF), maxerr(UI, UF));
      std::printf("      re-synthesis warm %.3fs it %d relerr %.2e | cold %.3fs it %d relerr %.2e\n",
                  t3, r2.iterations, relerr(UI2, UF2), t4, r3.iterations, relerr(UI3, UF2));
    }
  }
  return 0;
}
