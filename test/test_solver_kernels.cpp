// SPDX-License-Identifier: GPL-3.0-or-later
//
// The solvers' kernels and their platform, each against a reference:
// - the run-time AVX2 + FMA build of the sparse row kernel and of the smoother's blocks
//   against their baseline build and Eigen's product;
// - the sparse storage conversions into memory advised for huge pages against Eigen's;
// - block CG over several row chunks: bitwise the same in parallel or not, and solving
//   the system; the Ritz values of its coefficients against a dense eigensolver;
// - OpenBLAS runs with one thread during a decomposition, and gets its count back after
//   it, also after a cancellation.

#include "EMD_test_util.h"

#include <CGAL/Point_set_EMD_3/Point_set_mode_decomposition.h>
#include <CGAL/Point_set_EMD_3/internal/blas_threads.h>
#include <CGAL/Point_set_EMD_3/internal/cpu_dispatch.h>
#include <CGAL/Point_set_EMD_3/internal/envelope_solver.h>
#include <CGAL/Point_set_EMD_3/internal/huge_pages.h>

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

// The decomposition limits OpenBLAS to one thread (its small coarse factorisations and
// solves run in pairs; with two OpenBLAS threads the 10-IMF rows of benchmark/table1
// took twice as long) and restores the count afterwards, also when cancelled. The
// count is read from the progress callback, which runs in the calling thread between
// the IMF levels.
static void test_blas_threads_during_decomposition()
{
  std::cout << "OpenBLAS threads during and after a decomposition" << std::endl;
  const int initial = EI::openblas_threads();
  if (initial == 0 || !EI::set_openblas_threads(2) || EI::openblas_threads() != 2) {
    std::cout << "    skipped: OpenBLAS is not the BLAS of this process (threads " << initial
              << "), or cannot run two threads" << std::endl;
    if (initial > 0) EI::set_openblas_threads(initial);
    return;
  }
  std::vector<Point_with_normal> pwn = sample_torus(1.0, 0.4, 0.04);
  add_gaussian_noise(pwn, 0.005, 5);
  Indexed_cloud c(pwn);
  for (int cancel = 0; cancel < 2; ++cancel) {
    int lowest = 1 << 20, highest = 0, levels = 0;
    const std::function<bool(double)> cb = [&](double p) {
      if (p > 0.4 + 1e-9) { // inside the decomposition stage
        lowest = std::min(lowest, EI::openblas_threads());
        highest = std::max(highest, EI::openblas_threads());
        ++levels;
      }
      return !(cancel && levels == 2);
    };
#ifdef CGAL_LINKED_WITH_TBB
    EMD::Point_set_mode_decomposition<CGAL::Parallel_tag> d;
#else
    EMD::Point_set_mode_decomposition<CGAL::Sequential_tag> d;
#endif
    const bool done = d.compute(c.indices, k, EMD::parameters::number_of_imfs(3, CGAL::parameters::point_map(c.point_map()).callback(cb)));
    const std::string what = cancel ? "cancelled decomposition" : "decomposition";
    check(done == !cancel && levels >= 2, what + ": ran (callbacks in the decomposition stage)", levels);
    check(lowest == 1 && highest == 1, what + ": one OpenBLAS thread during it", highest);
    check(EI::openblas_threads() == 2, what + ": two OpenBLAS threads again after it",
          EI::openblas_threads());
  }
  {
    const EI::Single_threaded_blas_scope outer;
    {
      const EI::Single_threaded_blas_scope inner;
    }
    check(EI::openblas_threads() == 1, "nested scopes: one thread until the outer one ends");
  }
  check(EI::openblas_threads() == 2, "nested scopes: two threads after them");
  { // scopes opened and closed by several threads at once
    std::vector<std::thread> threads;
    std::atomic<int> wrong(0);
    for (int t = 0; t < 4; ++t)
      threads.emplace_back([&] {
        for (int i = 0; i < 200; ++i) {
          const EI::Single_threaded_blas_scope scope;
          if (EI::openblas_threads() != 1) ++wrong;
        }
      });
    for (std::thread& t : threads) t.join();
    check(wrong == 0 && EI::openblas_threads() == 2,
          "scopes in 4 threads: one OpenBLAS thread inside every scope, two after all", double(wrong));
  }
  EI::set_openblas_threads(initial);
}

// block_conjugate_gradient() over several row chunks (`cg_row_chunk`): with its vector
// operations in parallel or not, and for a column alone or in a pair, every iterate is
// bitwise the same (fixed chunks, per-chunk sums added in chunk order); and it solves
// the system (against Eigen's sparse Cholesky). A 1-D biharmonic-like SPD matrix of
// 2.6 chunks.
static void test_block_cg_chunked_reductions()
{
  std::cout << "Block CG over several row chunks: parallel / sequential, pair / single" << std::endl;
  const Eigen::Index n = EI::cg_row_chunk * 2 + EI::cg_row_chunk * 3 / 5;
  std::vector<Eigen::Triplet<double>> tr;
  for (Eigen::Index i = 0; i < n; ++i) {
    tr.emplace_back(i, i, 6.02 + 0.01 * double(i % 7)); // eigenvalues in [0.02, 16.1]
    for (Eigen::Index o : {1, 2}) {
      const double v = (o == 1) ? -4.0 : 1.0;
      if (i + o < n) {
        tr.emplace_back(i, i + o, v);
        tr.emplace_back(i + o, i, v);
      }
    }
  }
  Eigen::SparseMatrix<double> A(n, n);
  A.setFromTriplets(tr.begin(), tr.end());
  auto apply_A = [&](const EI::Row_block& X, EI::Row_block& Y) { Y = A * X; };
  const Eigen::VectorXd d = A.diagonal();
  auto apply_P = [&](const EI::Row_block& R, EI::Row_block& Z, const std::vector<char>&) {
    Z = d.cwiseInverse().asDiagonal() * R;
  };
  EI::Row_block B(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) {
    B(i, 0) = std::cos(0.001 * double(i));
    B(i, 1) = 1.0 + 0.5 * std::sin(0.011 * double(i));
  }
  const int max_it = 300; // not converged at 1e-10: many steps of every reduction
  auto run = [&](const EI::Row_block& rhs, bool parallel, EI::Block_PCG_report& rep) {
    EI::Row_block X = EI::Row_block::Zero(n, rhs.cols());
    rep = EI::block_conjugate_gradient(apply_A, apply_P, rhs, X, 1e-10, max_it, parallel);
    return X;
  };
  EI::Block_PCG_report rs, rp, r0, r1;
  const EI::Row_block Xs = run(B, false, rs), Xp = run(B, true, rp);
  const EI::Row_block X0 = run(B.col(0), true, r0), X1 = run(B.col(1), false, r1);
  check((Xs - Xp).cwiseAbs().maxCoeff() == 0. && rs.lanczos_alpha == rp.lanczos_alpha &&
          rs.lanczos_beta == rp.lanczos_beta,
        "parallel and sequential vector operations: bitwise the same iterates and coefficients");
  check((Xs.col(0) - X0).cwiseAbs().maxCoeff() == 0. && (Xs.col(1) - X1).cwiseAbs().maxCoeff() == 0. &&
          rs.lanczos_alpha[0] == r0.lanczos_alpha[0] && rs.lanczos_alpha[1] == r1.lanczos_alpha[0] &&
          rs.lanczos_beta[0] == r0.lanczos_beta[0] && rs.lanczos_beta[1] == r1.lanczos_beta[0],
        "a column in a pair: bitwise the one-column iterates and coefficients");
  // three columns that stop at different steps (per-column tolerances): each column,
  // and its step count, as alone, in parallel or not
  EI::Row_block B3(n, 3);
  B3.leftCols(2) = B;
  for (Eigen::Index i = 0; i < n; ++i) B3(i, 2) = (i % 3 == 0) ? 1.0 : -0.5;
  const std::vector<double> tols = {1e-3, 1e-10, 1e-6};
  EI::Row_block X3s = EI::Row_block::Zero(n, 3), X3p = X3s;
  const EI::Block_PCG_report q3s = EI::block_conjugate_gradient(apply_A, apply_P, B3, X3s, tols, 5000, false);
  const EI::Block_PCG_report q3p = EI::block_conjugate_gradient(apply_A, apply_P, B3, X3p, tols, 5000, true);
  bool same = (X3s - X3p).cwiseAbs().maxCoeff() == 0. && q3s.column_iterations == q3p.column_iterations;
  for (Eigen::Index c = 0; c < 3; ++c) {
    EI::Row_block Xc = EI::Row_block::Zero(n, 1);
    const EI::Block_PCG_report qc =
      EI::block_conjugate_gradient(apply_A, apply_P, EI::Row_block(B3.col(c)), Xc, tols[std::size_t(c)], 5000, c == 1);
    same = same && (X3s.col(c) - Xc).cwiseAbs().maxCoeff() == 0. &&
      qc.column_iterations[0] == q3s.column_iterations[std::size_t(c)] &&
      qc.lanczos_alpha[0] == q3s.lanczos_alpha[std::size_t(c)];
  }
  check(same && q3s.converged && q3s.column_iterations[0] < q3s.column_iterations[2] &&
          q3s.column_iterations[2] < q3s.column_iterations[1],
        "three columns stopping at different steps: each bitwise as alone, parallel or not (steps of the first)",
        double(q3s.column_iterations[0]));
  // the same CG, run to convergence, against a direct solve
  EI::Row_block X = EI::Row_block::Zero(n, 2);
  const EI::Block_PCG_report rc = EI::block_conjugate_gradient(apply_A, apply_P, B, X, 1e-10, 20000, true);
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(A);
  const Eigen::MatrixXd exact = ldlt.solve(Eigen::MatrixXd(B));
  const double err = (Eigen::MatrixXd(X) - exact).norm() / exact.norm();
  check(rc.converged && err < 1e-6, "converged to 1e-10: relative difference to the direct solve", err);
}

// The arrays of two sparse matrices are the same (compressed, same order, same values).
template <class A, class B>
static bool same_arrays(const A& a, const B& b)
{
  if (a.rows() != b.rows() || a.cols() != b.cols() || a.nonZeros() != b.nonZeros() ||
      !a.isCompressed() || !b.isCompressed() || int(A::IsRowMajor) != int(B::IsRowMajor))
    return false;
  return std::equal(a.outerIndexPtr(), a.outerIndexPtr() + a.outerSize() + 1, b.outerIndexPtr()) &&
    std::equal(a.innerIndexPtr(), a.innerIndexPtr() + a.nonZeros(), b.innerIndexPtr()) &&
    std::equal(a.valuePtr(), a.valuePtr() + a.nonZeros(), b.valuePtr());
}

// sparse_types.h: the storage conversions and transposes that fill memory advised for
// huge pages give exactly Eigen's arrays; the helpers give the values asked for.
static void test_storage_conversions()
{
  std::cout << "Sparse storage conversions into advised memory against Eigen's" << std::endl;
  typedef Eigen::SparseMatrix<double, Eigen::ColMajor, int> Col;
  typedef Eigen::SparseMatrix<double, Eigen::RowMajor, int> Row;
  // 300k x 200k, 6 entries per column, some columns empty: 9.6 MB of values (above the
  // advice threshold), left uncompressed by insert()
  const Eigen::Index rows = 300000, cols = 200000;
  Col A(rows, cols);
  A.reserve(Eigen::VectorXi::Constant(cols, 6));
  std::uint64_t state = 12345;
  auto next = [&state]() { state = state * 6364136223846793005ULL + 1442695040888963407ULL; return state >> 17; };
  for (Eigen::Index j = 0; j < cols; ++j) {
    if (j % 97 == 0) continue;
    std::vector<Eigen::Index> r;
    while (r.size() < 6) {
      const Eigen::Index i = Eigen::Index(next() % std::uint64_t(rows));
      if (std::find(r.begin(), r.end(), i) == r.end()) r.push_back(i);
    }
    for (Eigen::Index i : r) A.insert(i, j) = double(next() % 1000) / 7.0 - 50.0;
  }
  check(!A.isCompressed(), "the test matrix is uncompressed");

  Row R_eigen = A;
  R_eigen.makeCompressed();
  Row R;
  EI::convert_storage_order(A, R);
  check(same_arrays(R, R_eigen), "column-major to row-major: Eigen's arrays");

  Col C_eigen = R_eigen;
  Col C;
  EI::convert_storage_order(R, C);
  check(same_arrays(C, C_eigen), "row-major to column-major: Eigen's arrays");

  Col T_eigen = A.transpose();
  T_eigen.makeCompressed();
  Col T;
  EI::transpose_matrix(A, T);
  check(same_arrays(T, T_eigen), "transpose, column-major: Eigen's arrays");
  Row Tr_eigen = R_eigen.transpose();
  Tr_eigen.makeCompressed();
  Row Tr;
  EI::transpose_matrix(R, Tr);
  check(same_arrays(Tr, Tr_eigen), "transpose, row-major: Eigen's arrays");

  std::vector<std::size_t> v(3, 7);
  EI::assign_on_huge_pages(v, std::size_t(2) << 20, std::size_t(5)); // grows: fresh, advised
  check(v.size() == (std::size_t(2) << 20) && std::all_of(v.begin(), v.end(), [](std::size_t x) { return x == 5; }),
        "assign_on_huge_pages: size and values");
  EI::assign_on_huge_pages(v, 10, std::size_t(1)); // shrinks: the same storage
  check(v.size() == 10 && std::all_of(v.begin(), v.end(), [](std::size_t x) { return x == 1; }),
        "assign_on_huge_pages to a smaller size");
  EI::Row_block X;
  EI::resize_on_huge_pages(X, 1 << 20, 2);
  check(X.rows() == (1 << 20) && X.cols() == 2, "resize_on_huge_pages: dimensions");
}

// The run-time AVX2 + FMA build of the kernels (internal/cpu_dispatch.h) against their
// baseline build:
// - the sparse row kernel against Eigen's product: a random 20000 x 20000 matrix of 16
//   entries per row, 1, 2, 3 and 5 columns, with the per-column diagonal, mask and the
//   residual epilogue of the envelope operator;
// - that the dispatched call does run the fused multiply-adds: on a row 1·(−1) +
//   (1+2⁻³⁰)·(1+2⁻³⁰), and on a 2 x 2 smoother block likewise, the baseline gives the
//   twice-rounded sum and the FMA build the once-rounded one, which differ by 2⁻⁶⁰.
// Without the dispatch (or on a processor without AVX2 + FMA) the two calls are the
// same function: bitwise equal.
static void test_cpu_dispatch()
{
  const bool fma = EI::has_avx2_fma();
  std::cout << "Kernels: the run-time AVX2 + FMA build (" << (fma ? "in use" : "not in use")
            << ") against the build of the program's flags" << std::endl;
  typedef Eigen::SparseMatrix<double, Eigen::RowMajor, int> Row;
  const Eigen::Index n = 20000;
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> col(0, int(n) - 1);
  std::uniform_real_distribution<double> val(-1.0, 1.0);
  std::vector<Eigen::Triplet<double, int>> T;
  for (Eigen::Index i = 0; i < n; ++i)
    for (int t = 0; t < 16; ++t) T.emplace_back(int(i), (t == 0) ? int(i) : col(rng), val(rng));
  Row M(n, n);
  M.setFromTriplets(T.begin(), T.end());
  M.makeCompressed();
  const EI::Csr_view V = EI::csr(M);
  for (int r : {1, 2, 3, 5}) {
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> X(n, r), B(n, r), D(n, r);
    std::vector<char> mask(std::size_t(n * r), 0);
    for (Eigen::Index i = 0; i < n; ++i)
      for (int c = 0; c < r; ++c) {
        X(i, c) = val(rng);
        B(i, c) = val(rng);
        D(i, c) = (i % 7 == 0) ? 0.5 : 0.0;
        mask[std::size_t(i * r + c)] = (i % 53 == c) ? 1 : 0;
      }
    // reference: B − (M X + D ∘ X); where masked the product is 0 before the epilogue: B
    Eigen::MatrixXd ref = B - (M * Eigen::MatrixXd(X) + Eigen::MatrixXd(D.cwiseProduct(X)));
    for (Eigen::Index i = 0; i < n; ++i)
      for (int c = 0; c < r; ++c)
        if (mask[std::size_t(i * r + c)]) ref(i, c) = B(i, c);
    std::vector<double> y_base(std::size_t(n * r)), y_dispatch(std::size_t(n * r));
    const EI::Residual epilogue{B.data()};
    auto body = [&](auto R) {
      EI::sparse_rows_body<decltype(R)::value>(V, X.data(), y_base.data(), r, 0, n, D.data(), mask.data(), X.data(), true, epilogue);
    };
    auto dispatched = [&](auto R) {
      EI::sparse_rows<decltype(R)::value>(V, X.data(), y_dispatch.data(), r, 0, n, D.data(), mask.data(), X.data(), true, epilogue);
    };
    switch (r) {
    case 1:
      body(std::integral_constant<int, 1>());
      dispatched(std::integral_constant<int, 1>());
      break;
    case 2:
      body(std::integral_constant<int, 2>());
      dispatched(std::integral_constant<int, 2>());
      break;
    case 3:
      body(std::integral_constant<int, 3>());
      dispatched(std::integral_constant<int, 3>());
      break;
    default:
      body(std::integral_constant<int, 0>());
      dispatched(std::integral_constant<int, 0>());
      break;
    }
    double d_base = 0, d_dispatch = 0, d_pair = 0, scale = 0;
    for (Eigen::Index i = 0; i < n; ++i)
      for (int c = 0; c < r; ++c) {
        const std::size_t k = std::size_t(i * r + c);
        scale = std::max(scale, std::abs(ref(i, c)));
        d_base = std::max(d_base, std::abs(y_base[k] - ref(i, c)));
        d_dispatch = std::max(d_dispatch, std::abs(y_dispatch[k] - ref(i, c)));
        d_pair = std::max(d_pair, std::abs(y_dispatch[k] - y_base[k]));
      }
    const std::string cols = std::to_string(r) + " column(s)";
    check(d_base <= 1e-13 * scale, "  sparse rows, the program's build against Eigen, " + cols, d_base / scale);
    check(d_dispatch <= 1e-13 * scale, "  sparse rows, the dispatched call against Eigen, " + cols, d_dispatch / scale);
    if (!fma)
      check(d_pair == 0.0, "  sparse rows: both calls are the program's build, bitwise equal, " + cols);
    else
      check(d_pair <= 1e-13 * scale, "  sparse rows: the two builds agree to rounding, " + cols, d_pair / scale);
  }

  // a row whose sum tells one rounding from two
  const double e30 = std::ldexp(1.0, -30), twice = std::ldexp(1.0, -29), once = twice + std::ldexp(1.0, -60);
  Row F(1, 2);
  F.insert(0, 0) = 1.0;
  F.insert(0, 1) = 1.0 + e30;
  F.makeCompressed();
  const double x2[2] = {-1.0, 1.0 + e30};
  double y_body = 0, y_call = 0;
  EI::sparse_rows_body<1>(EI::csr(F), x2, &y_body, 1, 0, 1, nullptr, nullptr, nullptr, false, EI::Store());
  EI::sparse_rows<1>(EI::csr(F), x2, &y_call, 1, 0, 1, nullptr, nullptr, nullptr, false, EI::Store());
  // a 2 x 2 block (column-major, float) whose first row does the same: 1·(−1) + (1+2⁻²⁰)·(1+2⁻⁴⁰)
  const float blk[4] = {1.0f, 0.0f, 1.0f + std::ldexp(1.0f, -20), 1.0f};
  const double xb[2] = {-1.0, 1.0 + std::ldexp(1.0, -40)};
  const double b_twice = std::ldexp(1.0, -20) + std::ldexp(1.0, -40), b_once = b_twice + std::ldexp(1.0, -60);
  double yb_body[2] = {0, 0}, yb_call[2] = {0, 0};
  EI::Block_jacobi_smoother::block_times_body<1>(blk, xb, yb_body, 2, 1, 1.0, false);
  EI::Block_jacobi_smoother::block_times<1>(blk, xb, yb_call, 2, 1, 1.0, false);
  if (fma) {
    check(y_body == twice && y_call == once,
          "  sparse rows: baseline build rounds twice, the dispatched call once (FMA)", y_call - y_body);
    check(yb_body[0] == b_twice && yb_call[0] == b_once,
          "  smoother block: baseline build rounds twice, the dispatched call once (FMA)", yb_call[0] - yb_body[0]);
  } else {
    check(y_body == y_call && (y_body == twice || y_body == once),
          "  sparse rows: the same function either way (one or two roundings, by the program's flags)");
    check(yb_body[0] == yb_call[0] && (yb_body[0] == b_twice || yb_body[0] == b_once),
          "  smoother block: the same function either way");
  }
}

// The Ritz values that the PCG coefficients give (`lanczos_ritz_values()`, the
// preconditioner diagnostic of the trace build) against the eigenvalues of M⁻¹A from a
// dense eigensolver: Jacobi-preconditioned CG on a small SPD matrix with spread
// eigenvalues, two columns, 2n steps (the extreme Ritz values have converged to the
// extreme eigenvalues; n steps are not enough in floating point), then 8 steps (they
// bound the spectrum from inside).
static void test_lanczos_ritz_values()
{
  std::cout << "Ritz values of the PCG coefficients against a dense eigensolver" << std::endl;
  const Eigen::Index n = 24;
  std::vector<Eigen::Triplet<double>> tr;
  for (Eigen::Index i = 0; i < n; ++i) {
    tr.emplace_back(i, i, std::pow(10.0, 3.0 * double((i * 7) % n) / double(n - 1)));
    if (i + 1 < n) {
      tr.emplace_back(i, i + 1, -0.3);
      tr.emplace_back(i + 1, i, -0.3);
    }
  }
  Eigen::SparseMatrix<double> A(n, n);
  A.setFromTriplets(tr.begin(), tr.end());
  const Eigen::VectorXd d = (A.diagonal().array() + 1.0).matrix(); // a diagonal preconditioner, not A's own diagonal
  auto apply_A = [&](const EI::Row_block& X, EI::Row_block& Y) { Y = A * X; };
  auto apply_P = [&](const EI::Row_block& R, EI::Row_block& Z, const std::vector<char>&) {
    Z = d.cwiseInverse().asDiagonal() * R;
  };
  EI::Row_block B(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) {
    B(i, 0) = 1.0 + 0.5 * std::cos(0.3 * double(i));
    B(i, 1) = 1.0 + 0.5 * std::sin(0.11 * double(i * i));
  }
  // M⁻¹A is similar to D^-1/2 A D^-1/2
  const Eigen::VectorXd s = d.cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd S = s.asDiagonal() * Eigen::MatrixXd(A) * s.asDiagonal();
  const Eigen::VectorXd lambda = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(S).eigenvalues();
  for (const bool long_run : {true, false}) { // 2n steps, then 8
    EI::Row_block X = EI::Row_block::Zero(n, 2);
    const EI::Block_PCG_report rep =
      EI::block_conjugate_gradient(apply_A, apply_P, B, X, 0., long_run ? int(2 * n) : 8);
    for (std::size_t c = 0; c < 2; ++c) {
      const Eigen::VectorXd ritz = EI::lanczos_ritz_values(rep.lanczos_alpha[c], rep.lanczos_beta[c]);
      const Eigen::Index steps = rep.column_iterations[c];
      const std::string what = "column " + std::to_string(c) + ", " + std::to_string(steps) + " steps";
      if (!check(ritz.size() == steps && steps == (long_run ? 2 * n : 8),
                 what + ": one Ritz value per step", double(ritz.size())))
        continue;
      if (long_run) {
        // (rounding makes the Lanczos vectors lose orthogonality once a Ritz value has
        // converged, so the interior ones are not all found; the extreme ones are)
        const double err = std::max(std::abs(ritz[0] - lambda[0]) / lambda[0],
                                    std::abs(ritz[steps - 1] - lambda[n - 1]) / lambda[n - 1]);
        check(err < 1e-8, what + ": extreme Ritz values vs extreme eigenvalues (max rel.)", err);
      } else {
        check(ritz[0] >= lambda[0] * (1 - 1e-9) && ritz[steps - 1] <= lambda[n - 1] * (1 + 1e-9) &&
                ritz[steps - 1] / ritz[0] > 0.5 * lambda[n - 1] / lambda[0],
              what + ": extreme Ritz values inside the spectrum and near its ends (ratio / condition number)",
              (ritz[steps - 1] / ritz[0]) / (lambda[n - 1] / lambda[0]));
      }
    }
  }
}

int main()
{
  test_cpu_dispatch();
  test_lanczos_ritz_values();
  test_storage_conversions();
  test_block_cg_chunked_reductions();
  test_blas_threads_during_decomposition();
  return finish("test_solver_kernels");
}
