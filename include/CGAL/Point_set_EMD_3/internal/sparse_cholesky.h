// SPDX-License-Identifier: GPL-3.0-or-later
//
// Sparse Cholesky factorisation of a symmetric positive definite matrix with a
// reusable symbolic analysis, plus a preconditioned conjugate-gradient helper.
//
// Backend: CHOLMOD (SuiteSparse) supernodal LL' when CGAL_POINT_SET_EMD_3_USE_CHOLMOD
// is defined (the CMake target CGAL::Point_set_EMD_3 defines it when CHOLMOD is found),
// Eigen::SimplicialLDLT otherwise.  Internal header: users never include it directly.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_SPARSE_CHOLESKY_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_SPARSE_CHOLESKY_H

#include <CGAL/assertions.h>
#include <CGAL/Point_set_EMD_3/internal/cpu_dispatch.h>
#include <CGAL/Point_set_EMD_3/internal/sparse_types.h>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#ifdef CGAL_POINT_SET_EMD_3_USE_CHOLMOD
#  include <cholmod.h>
#else
#  include <Eigen/SparseCholesky>
#endif

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// \cond SKIP_IN_MANUAL

#ifdef CGAL_POINT_SET_EMD_3_USE_CHOLMOD
/// A copy of a CHOLMOD supernodal factor (A(p, p) = L Lᵀ) with its values rounded to
/// single precision, and the solve A x = b on it: forward and backward substitution
/// over the supernodes, the arithmetic in double precision.  The operator applied,
/// Pᵀ(L̃ L̃ᵀ)⁻¹P with L̃ the rounded factor, is fixed and symmetric to double rounding; it
/// differs from A⁻¹ by about the float rounding times the condition number of A, which
/// a preconditioner tolerates (the envelope solves of Table 1 take the same iteration
/// counts; measurements: benchmark/README.md, "2026-12-17 (third session), ce7fe8f:
/// single-precision coarse solves").  It streams half the bytes of CHOLMOD's
/// double-precision solve, which also makes two BLAS-2 calls (dtrsv, dgemv) per
/// supernode and substitution: the coarse solves of the envelope V-cycle read their
/// factor twice per iteration.
class Single_precision_supernodal_factor
{
public:
  /// Copies `L`; false (and empty) unless `L` is a numeric real supernodal LLᵀ factor
  /// with int indices.
  bool assign(const cholmod_factor& L)
  {
    clear();
    if (!L.is_super || !L.is_ll || L.xtype != CHOLMOD_REAL || L.dtype != CHOLMOD_DOUBLE ||
        L.itype != CHOLMOD_INT || L.x == nullptr || L.Perm == nullptr)
      return false;
    const std::size_t nsuper = L.nsuper, n = L.n;
    const int* super = static_cast<const int*>(L.super);
    const int* pi = static_cast<const int*>(L.pi);
    const int* px = static_cast<const int*>(L.px);
    const int* rows = static_cast<const int*>(L.s);
    const int* perm = static_cast<const int*>(L.Perm);
    const double* x = static_cast<const double*>(L.x);
    m_super.assign(super, super + nsuper + 1);
    m_pi.assign(pi, pi + nsuper + 1);
    m_px.assign(px, px + nsuper + 1);
    m_rows.assign(rows, rows + m_pi.back());
    m_perm.assign(perm, perm + n);
    m_values.resize(std::size_t(m_px.back()));
    std::size_t widest = 0;
    for (std::size_t s = 0; s < nsuper; ++s)
      widest = std::max(widest, std::size_t(m_pi[s + 1] - m_pi[s]));
    for (std::size_t k = 0; k < m_values.size(); ++k)
      m_values[k] = static_cast<float>(x[k]);
    m_y.resize(n);
    m_w.resize(widest);
    return true;
  }

  void clear()
  {
    m_super.clear();
    m_pi.clear();
    m_px.clear();
    m_rows.clear();
    m_perm.clear();
    m_values.clear();
  }

  bool empty() const { return m_super.empty(); }

  /// x = Pᵀ(L̃ L̃ᵀ)⁻¹P b, (P b)_k = b[Perm[k]], with b and x of size n (they may be the
  /// same array).  Precondition: `!empty()`.
  void solve(const double* b, double* x) const
  {
    CGAL_precondition(!empty());
    const std::size_t n = m_perm.size();
    double* y = m_y.data();
    for (std::size_t k = 0; k < n; ++k) y[k] = b[m_perm[k]];
#  ifdef CGAL_POINT_SET_EMD_3_CPU_DISPATCH
    if (has_avx2_fma())
      substitutions_avx2(y);
    else
#  endif
      substitutions(y);
    for (std::size_t k = 0; k < n; ++k) x[m_perm[k]] = y[k];
  }

private:
  CGAL_POINT_SET_EMD_3_KERNEL_BODY void substitutions(double* y) const
  {
    forward_substitution(y);
    backward_substitution(y);
  }

#  ifdef CGAL_POINT_SET_EMD_3_CPU_DISPATCH
  // substitutions() in its AVX2 + FMA build (cpu_dispatch.h)
  CGAL_POINT_SET_EMD_3_TARGET_AVX2_FMA void substitutions_avx2(double* y) const { substitutions(y); }
#  endif

  // L̃ y' = y.  Supernode s: columns [super[s], super[s+1]), its rows m_rows[pi[s] ..
  // pi[s+1]) (the first ones are its columns), values column-major from px[s].
  CGAL_POINT_SET_EMD_3_KERNEL_BODY void forward_substitution(double* y) const
  {
    double* w = m_w.data();
    for (std::size_t s = 0; s + 1 < m_super.size(); ++s) {
      const int ncol = m_super[s + 1] - m_super[s], nrow = m_pi[s + 1] - m_pi[s];
      const int* rows = m_rows.data() + m_pi[s];
      const float* X = m_values.data() + m_px[s];
      for (int i = 0; i < nrow; ++i) w[i] = y[rows[i]];
      for (int j = 0; j < ncol; ++j) {
        const float* col = X + std::size_t(j) * std::size_t(nrow);
        const double xj = w[j] / double(col[j]);
        w[j] = xj;
        for (int i = j + 1; i < nrow; ++i) w[i] -= double(col[i]) * xj;
      }
      for (int i = 0; i < nrow; ++i) y[rows[i]] = w[i];
    }
  }

  // L̃ᵀ y' = y, supernodes and their columns in reverse order.
  CGAL_POINT_SET_EMD_3_KERNEL_BODY void backward_substitution(double* y) const
  {
    double* w = m_w.data();
    for (std::size_t s = m_super.size() - 1; s-- > 0;) {
      const int ncol = m_super[s + 1] - m_super[s], nrow = m_pi[s + 1] - m_pi[s];
      const int* rows = m_rows.data() + m_pi[s];
      const float* X = m_values.data() + m_px[s];
      for (int i = 0; i < nrow; ++i) w[i] = y[rows[i]];
      for (int j = ncol - 1; j >= 0; --j) {
        const float* col = X + std::size_t(j) * std::size_t(nrow);
        w[j] = (w[j] - dot(col, w, j + 1, nrow)) / double(col[j]);
      }
      for (int j = 0; j < ncol; ++j) y[rows[j]] = w[j];
    }
  }

  // Σ_{i∈[b, e)} col[i] w[i] in four partial sums (a single chain would wait on the
  // latency of every addition).
  CGAL_POINT_SET_EMD_3_KERNEL_BODY static double dot(const float* col, const double* w, int b, int e)
  {
    double s0 = 0., s1 = 0., s2 = 0., s3 = 0.;
    int i = b;
    for (; i + 4 <= e; i += 4) {
      s0 += double(col[i]) * w[i];
      s1 += double(col[i + 1]) * w[i + 1];
      s2 += double(col[i + 2]) * w[i + 2];
      s3 += double(col[i + 3]) * w[i + 3];
    }
    for (; i < e; ++i) s0 += double(col[i]) * w[i];
    return (s0 + s1) + (s2 + s3);
  }

  std::vector<int> m_super, m_pi, m_px, m_rows, m_perm;
  std::vector<float> m_values;
  mutable std::vector<double> m_y, m_w; // workspace of solve()
};
#endif

/// Fill-reducing ordering used by `Sparse_cholesky::analyze()`.
enum class Cholesky_ordering
{
  Automatic, ///< the backend's default (CHOLMOD: AMD, then METIS if AMD fills a lot)
  AMD, ///< approximate minimum degree
  METIS, ///< METIS nested dissection (CHOLMOD only; AMD in the Eigen fallback)
  NESDIS ///< CHOLMOD's own nested dissection (CHOLMOD only; AMD in the fallback)
};

/// Cholesky factorisation of a sparse symmetric positive definite matrix.
///
/// The matrix is given as a column-major `Eigen::SparseMatrix<double>` that stores
/// both triangles or only the upper one (the CHOLMOD backend reads the upper
/// triangle, the Eigen backend the upper triangle too).  Usage:
/// `analyze(A)` once per sparsity pattern, then `factorize(A')` for every matrix A'
/// with the same pattern (explicit zeros count as entries), then `solve(B)` as often
/// as needed.  `compute(A)` = `analyze(A)` + `factorize(A)`.
///
/// `solve()` is `const` but uses internal workspace: one object must not be used by
/// several threads at the same time.  Objects are movable, not copyable.
class Sparse_cholesky
{
public:
  typedef internal::SpMat SpMat;

  explicit Sparse_cholesky(Cholesky_ordering ordering = Cholesky_ordering::Automatic)
    : m_ordering(ordering)
  {
#ifdef CGAL_POINT_SET_EMD_3_USE_CHOLMOD
    m_common.reset(new cholmod_common);
    cholmod_start(m_common.get());
    cholmod_common& c = *m_common;
    c.print = 0; // errors are reported through info()
    c.error_handler = nullptr;
    c.supernodal = CHOLMOD_SUPERNODAL;
    c.final_ll = 1;
    switch (ordering) {
    case Cholesky_ordering::Automatic:
      break;
    case Cholesky_ordering::AMD:
      c.nmethods = 1;
      c.method[0].ordering = CHOLMOD_AMD;
      c.postorder = 1;
      break;
    case Cholesky_ordering::METIS:
      c.nmethods = 1;
      c.method[0].ordering = CHOLMOD_METIS;
      c.postorder = 1;
      break;
    case Cholesky_ordering::NESDIS:
      c.nmethods = 1;
      c.method[0].ordering = CHOLMOD_NESDIS;
      c.postorder = 1;
      break;
    }
#endif
  }

  ~Sparse_cholesky() { release(); }

  Sparse_cholesky(const Sparse_cholesky&) = delete;
  Sparse_cholesky& operator=(const Sparse_cholesky&) = delete;

  Sparse_cholesky(Sparse_cholesky&& other) noexcept { swap(other); }
  Sparse_cholesky& operator=(Sparse_cholesky&& other) noexcept
  {
    if (this != &other) {
      release();
      swap(other);
    }
    return *this;
  }

  /// With CHOLMOD: every later `factorize()` keeps a single-precision copy of the factor
  /// and releases CHOLMOD's double-precision values; `solve()` works on the copy
  /// (`Single_precision_supernodal_factor`): for preconditioners, whose solves are
  /// read-bound.  Turned off after a factorisation, `solve()` works in double precision
  /// again after the next `factorize()`.  No effect with the Eigen fallback.
  void set_single_precision_solves(bool on)
  {
    m_single_precision = on;
#ifdef CGAL_POINT_SET_EMD_3_USE_CHOLMOD
    if (!on) {
      m_single.clear();
      // the double-precision values were released: factorize() again before solving
      if (m_double_released) m_factorized = false;
    }
#endif
  }
  bool single_precision_solves() const { return m_single_precision; }
  /// Whether `solve()` currently uses the single-precision copy of the factor.
  bool solving_in_single_precision() const
  {
#ifdef CGAL_POINT_SET_EMD_3_USE_CHOLMOD
    return m_factorized && !m_single.empty();
#else
    return false;
#endif
  }

  /// Name of the active backend, for logs and benchmarks.
  static const char* backend_name()
  {
#ifdef CGAL_POINT_SET_EMD_3_USE_CHOLMOD
    return "CHOLMOD supernodal LLt";
#else
    return "Eigen SimplicialLDLT";
#endif
  }

  /// Symbolic analysis (ordering + symbolic factor). Once per sparsity pattern.
  bool analyze(const SpMat& A)
  {
    m_info = Eigen::InvalidInput;
    m_analyzed = m_factorized = false; // a failed analysis leaves nothing to factorise
    if (A.rows() != A.cols())
      return false;
    m_n = A.rows();
#ifdef CGAL_POINT_SET_EMD_3_USE_CHOLMOD
    free_factor();
    cholmod_sparse view = make_view(A);
    {
      // One analysis at a time in the process: METIS, which CHOLMOD may call for the
      // ordering, keeps its random state in globals, and two concurrent analyses (two
      // tiles of emd_smooth_point_set_in_tiles()) then got different orderings from one
      // run to the next, and different results.
      static std::mutex analysis_mutex;
      std::lock_guard<std::mutex> lock(analysis_mutex);
      m_factor = cholmod_analyze(&view, m_common.get());
    }
    if (m_factor == nullptr || m_common->status < CHOLMOD_OK) {
      free_factor();
      return false;
    }
#else
    m_ldlt.reset(new Eigen::SimplicialLDLT<SpMat, Eigen::Upper, Eigen::AMDOrdering<int>>());
    m_ldlt->analyzePattern(A);
    if (m_ldlt->info() != Eigen::Success)
      return false;
#endif
    m_analyzed = true;
    m_info = Eigen::Success;
    return true;
  }

  /// The symbolic analysis of `other` (analysed on `pattern`), for a second numeric
  /// factorisation of the same pattern that can run concurrently with `other`'s: with
  /// CHOLMOD the symbolic factor is copied, with its own workspace; otherwise `pattern`
  /// is analysed again.
  bool copy_analysis(const Sparse_cholesky& other, const SpMat& pattern)
  {
    if (!other.m_analyzed)
      return false;
    *this = Sparse_cholesky(other.m_ordering);
    m_single_precision = other.m_single_precision;
#ifdef CGAL_POINT_SET_EMD_3_USE_CHOLMOD
    (void)pattern; // the copy carries the analysis
    m_factor = cholmod_copy_factor(other.m_factor, m_common.get());
    if (m_factor == nullptr || m_common->status < CHOLMOD_OK) {
      free_factor();
      return false;
    }
    m_n = other.m_n;
    m_analyzed = true;
    m_info = Eigen::Success;
    return true;
#else
    return analyze(pattern);
#endif
  }

  /// Numeric factorisation of a matrix with the pattern given to `analyze()`.
  bool factorize(const SpMat& A)
  {
    m_factorized = false;
#ifdef CGAL_POINT_SET_EMD_3_USE_CHOLMOD
    m_single.clear();
    m_double_released = false;
#endif
    if (!m_analyzed || A.rows() != m_n || A.cols() != m_n) {
      m_info = Eigen::InvalidInput;
      return false;
    }
#ifdef CGAL_POINT_SET_EMD_3_USE_CHOLMOD
    cholmod_sparse view = make_view(A);
    const int ok = cholmod_factorize(&view, m_factor, m_common.get());
    if (!ok || m_common->status == CHOLMOD_NOT_POSDEF || static_cast<Eigen::Index>(m_factor->minor) < m_n) {
      m_info = Eigen::NumericalIssue;
      return false;
    }
    if (m_common->status < CHOLMOD_OK) {
      m_info = Eigen::NumericalIssue;
      return false;
    }
    if (m_single_precision && m_single.assign(*m_factor)) {
      // The solves read the copy only: CHOLMOD's values go (half the factor's memory
      // at the peak of a decomposition), its symbolic factor stays for the next
      // factorize().  Left as it is if the factor is not supernodal.
      if (!cholmod_change_factor(CHOLMOD_PATTERN, 1, 1, 1, 1, m_factor, m_common.get())) {
        m_info = Eigen::NumericalIssue;
        return false;
      }
      m_double_released = true;
    }
#else
    m_ldlt->factorize(A);
    if (m_ldlt->info() != Eigen::Success) {
      m_info = m_ldlt->info();
      return false;
    }
    // SimplicialLDLT does not fail on indefinite matrices: check D > 0.
    const auto& D = m_ldlt->vectorD();
    for (Eigen::Index i = 0; i < D.size(); ++i)
      if (!(D[i] > 0)) {
        m_info = Eigen::NumericalIssue;
        return false;
      }
#endif
    m_factorized = true;
    m_info = Eigen::Success;
    return true;
  }

  /// `analyze(A)` followed by `factorize(A)`.
  bool compute(const SpMat& A) { return analyze(A) && factorize(A); }

  /// Solves A X = B for an n-by-r right-hand side (r >= 1). Returns an empty matrix
  /// (and sets info() to InvalidInput) if there is no valid factorisation.
  Eigen::MatrixXd solve(const Eigen::MatrixXd& B) const
  {
    Eigen::MatrixXd X;
    solve(B, X);
    return X;
  }

  /// Same as above, writing the solution into `X` (resized as needed).
  bool solve(const Eigen::MatrixXd& B, Eigen::MatrixXd& X) const
  {
    if (!m_factorized || B.rows() != m_n) {
      m_info = Eigen::InvalidInput;
      X.resize(0, 0);
      return false;
    }
#ifdef CGAL_POINT_SET_EMD_3_USE_CHOLMOD
    if (!m_single.empty()) {
      X.resize(B.rows(), B.cols());
      for (Eigen::Index c = 0; c < B.cols(); ++c)
        m_single.solve(B.col(c).data(), X.col(c).data());
      return true;
    }
    cholmod_dense b;
    std::memset(&b, 0, sizeof(b));
    b.nrow = static_cast<size_t>(B.rows());
    b.ncol = static_cast<size_t>(B.cols());
    b.nzmax = b.nrow * b.ncol;
    b.d = b.nrow;
    b.x = const_cast<double*>(B.data());
    b.xtype = CHOLMOD_REAL;
    b.dtype = CHOLMOD_DOUBLE;
    const int ok = cholmod_solve2(CHOLMOD_A, m_factor, &b, nullptr, &m_X, nullptr,
                                  &m_Y, &m_E, m_common.get());
    if (!ok || m_X == nullptr) {
      m_info = Eigen::NumericalIssue;
      X.resize(0, 0);
      return false;
    }
    X.resize(B.rows(), B.cols());
    std::memcpy(X.data(), m_X->x, sizeof(double) * static_cast<size_t>(B.size()));
#else
    X = m_ldlt->solve(B);
#endif
    return true;
  }

  Eigen::ComputationInfo info() const { return m_info; }
  bool analyzed() const { return m_analyzed; }
  bool factorized() const { return m_factorized; }
  Eigen::Index rows() const { return m_n; }

  /// Number of entries of the Cholesky factor (after `analyze()`), -1 if unknown.
  double factor_nonzeros() const
  {
#ifdef CGAL_POINT_SET_EMD_3_USE_CHOLMOD
    return m_analyzed ? m_common->lnz : -1.;
#else
    return -1.;
#endif
  }

  /// Floating point operations of one numeric factorisation, -1 if unknown.
  double factor_flops() const
  {
#ifdef CGAL_POINT_SET_EMD_3_USE_CHOLMOD
    return m_analyzed ? m_common->fl : -1.;
#else
    return -1.;
#endif
  }

private:
#ifdef CGAL_POINT_SET_EMD_3_USE_CHOLMOD
  // A non-owning cholmod view of an Eigen column-major matrix; stype = 1: CHOLMOD
  // reads the upper triangle only, so a matrix storing both triangles is fine.
  static cholmod_sparse make_view(const SpMat& A)
  {
    cholmod_sparse v;
    std::memset(&v, 0, sizeof(v));
    v.nrow = static_cast<size_t>(A.rows());
    v.ncol = static_cast<size_t>(A.cols());
    v.nzmax = static_cast<size_t>(A.nonZeros());
    v.p = const_cast<int*>(A.outerIndexPtr());
    v.i = const_cast<int*>(A.innerIndexPtr());
    v.x = const_cast<double*>(A.valuePtr());
    v.stype = 1;
    v.itype = CHOLMOD_INT;
    v.xtype = CHOLMOD_REAL;
    v.dtype = CHOLMOD_DOUBLE;
    v.sorted = 1;
    v.packed = 1;
    if (!A.isCompressed()) {
      v.nz = const_cast<int*>(A.innerNonZeroPtr());
      v.packed = 0;
    }
    return v;
  }

  void free_factor()
  {
    if (m_common == nullptr) return;
    if (m_factor != nullptr) cholmod_free_factor(&m_factor, m_common.get());
    if (m_X != nullptr) cholmod_free_dense(&m_X, m_common.get());
    if (m_Y != nullptr) cholmod_free_dense(&m_Y, m_common.get());
    if (m_E != nullptr) cholmod_free_dense(&m_E, m_common.get());
    m_factor = nullptr;
    m_X = m_Y = m_E = nullptr;
    m_single.clear();
    m_double_released = false;
  }
#endif

  void release()
  {
#ifdef CGAL_POINT_SET_EMD_3_USE_CHOLMOD
    if (m_common != nullptr) {
      free_factor();
      cholmod_finish(m_common.get());
      m_common.reset();
    }
#else
    m_ldlt.reset();
#endif
    m_analyzed = m_factorized = false;
  }

  void swap(Sparse_cholesky& o) noexcept
  {
    std::swap(m_ordering, o.m_ordering);
    std::swap(m_n, o.m_n);
    std::swap(m_analyzed, o.m_analyzed);
    std::swap(m_factorized, o.m_factorized);
    std::swap(m_info, o.m_info);
    std::swap(m_single_precision, o.m_single_precision);
#ifdef CGAL_POINT_SET_EMD_3_USE_CHOLMOD
    std::swap(m_single, o.m_single);
    std::swap(m_double_released, o.m_double_released);
    std::swap(m_common, o.m_common);
    std::swap(m_factor, o.m_factor);
    std::swap(m_X, o.m_X);
    std::swap(m_Y, o.m_Y);
    std::swap(m_E, o.m_E);
#else
    std::swap(m_ldlt, o.m_ldlt);
#endif
  }

  Cholesky_ordering m_ordering = Cholesky_ordering::Automatic;
  Eigen::Index m_n = 0;
  bool m_analyzed = false;
  bool m_factorized = false;
  bool m_single_precision = false;
  mutable Eigen::ComputationInfo m_info = Eigen::InvalidInput;
#ifdef CGAL_POINT_SET_EMD_3_USE_CHOLMOD
  Single_precision_supernodal_factor m_single; // with m_single_precision, after factorize()
  bool m_double_released = false; // m_factor holds only its symbolic part (m_single is the factor)
  // cholmod_common holds statistics and workspace that the solve updates: mutable.
  mutable std::unique_ptr<cholmod_common> m_common;
  cholmod_factor* m_factor = nullptr;
  mutable cholmod_dense* m_X = nullptr;
  mutable cholmod_dense* m_Y = nullptr;
  mutable cholmod_dense* m_E = nullptr;
#else
  std::unique_ptr<Eigen::SimplicialLDLT<SpMat, Eigen::Upper, Eigen::AMDOrdering<int>>> m_ldlt;
#endif
};

/// \endcond

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_SPARSE_CHOLESKY_H
