// SPDX-License-Identifier: GPL-3.0-or-later
//
// Block-Jacobi smoother for the two-level preconditioners of the envelope systems
// (biharmonic interpolation, Eq. 9 and Eq. 18-19) and of the reconstruction (Eq. 12),
// and the one-level block-Jacobi preconditioner of the reconstruction at a moderate τ:
// the exact inverse of Ã = (LᵀL)_FF + diag(d) on small patches of consecutive points.
// Internal header: users never include it directly.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_BLOCK_JACOBI_SMOOTHER_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_BLOCK_JACOBI_SMOOTHER_H

#include <CGAL/assertions.h>
#include <CGAL/Point_set_EMD_3/internal/concurrency.h>
#include <CGAL/Point_set_EMD_3/internal/cpu_dispatch.h>
#include <CGAL/Point_set_EMD_3/internal/sparse_types.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// \cond SKIP_IN_MANUAL

/// Block-Jacobi smoother: the points are cut into blocks of `block_size` consecutive
/// indices (the last one may be smaller).  In the Morton order of the envelope solver
/// (`Locality_order`) consecutive points are close to each other, so a block is a small
/// patch of the surface.  On each block G the smoother applies the exact inverse of
/// Ã_GG, Ã = (LᵀL)_FF + diag(d): anchor rows and columns removed (the inverse is zero
/// there), the free diagonal d of Eq. 18 added.
///
/// Point Jacobi is a weak smoother for the biharmonic operator LᵀL, whose rows have
/// large off-diagonal entries; the blocks invert the strong couplings within a patch
/// exactly, which saves PCG iterations (measurements: benchmark/README.md, "Block-Jacobi
/// smoother against point Jacobi").
///
/// The blocks of the anchor-free operator (d = 0) are factorised once (`build()`);
/// `set_anchors()` refactorises only the blocks that contain an anchor or a point with
/// d > 0, into the storage of one of two slots (the two envelopes of a block solve).
class Block_jacobi_smoother
{
public:
  /// Blocks are at most this large (`build()` clamps the size).
  static constexpr int max_block_size = 64;

  // y = ω M x (or y += ω M x) for an s x s column-major M (s <= max_block_size) and R
  // columns of x and y at stride `stride` (rows of a row-major block).  Column by
  // column of M, so that the inner loop over the rows is independent (vectorised);
  // every y_u is summed in double in the order of v, whatever R.
  template <int R>
  CGAL_POINT_SET_EMD_3_KERNEL_BODY static void block_times_body(const float* M, const double* x, double* y,
                                                                int s, int stride, double omega, bool add)
  {
    double acc[max_block_size * R];
    for (int k = 0; k < s * R; ++k) acc[k] = 0.;
    for (int v = 0; v < s; ++v) {
      const float* m = M + std::size_t(v) * std::size_t(s);
      double xv[R];
      for (int c = 0; c < R; ++c) xv[c] = x[std::size_t(v) * std::size_t(stride) + std::size_t(c)];
      for (int u = 0; u < s; ++u)
        for (int c = 0; c < R; ++c) acc[u * R + c] += double(m[u]) * xv[c];
    }
    for (int u = 0; u < s; ++u)
      for (int c = 0; c < R; ++c) {
        double& o = y[std::size_t(u) * std::size_t(stride) + std::size_t(c)];
        o = add ? o + omega * acc[u * R + c] : omega * acc[u * R + c];
      }
  }

#ifdef CGAL_POINT_SET_EMD_3_CPU_DISPATCH
  template <int R>
  CGAL_POINT_SET_EMD_3_TARGET_AVX2_FMA static void block_times_avx2(const float* M, const double* x, double* y,
                                                                    int s, int stride, double omega, bool add)
  {
    block_times_body<R>(M, x, y, s, stride, omega, add);
  }
#endif

  // block_times_body(), in its AVX2 + FMA build where the processor has it (cpu_dispatch.h;
  // public for the test of both builds)
  template <int R>
  static void block_times(const float* M, const double* x, double* y, int s, int stride,
                          double omega, bool add)
  {
#ifdef CGAL_POINT_SET_EMD_3_CPU_DISPATCH
    if (has_avx2_fma()) {
      block_times_avx2<R>(M, x, y, s, stride, omega, add);
      return;
    }
#endif
    block_times_body<R>(M, x, y, s, stride, omega, add);
  }

  /// `L` (n x n, compressed) and the compressed row-major arrays of L (`row_ptr`,
  /// `row_idx`, `row_val`); the blocks are those of LᵀL + shift I.  Returns false if a
  /// block is not positive definite (e.g. a patch that is a whole connected component
  /// of the neighbour graph: L 1 = 0 there); the smoother must then not be used.
  bool build(const SpMat& L, const int* row_ptr, const int* row_idx, const double* row_val,
             int block_size, bool parallel, double shift = 0.)
  {
    m_built = false;
    m_n = L.rows();
    m_size = std::clamp(block_size, 1, max_block_size);
    m_parallel = parallel;
    const std::size_t ng = std::size_t((m_n + m_size - 1) / m_size);
    const std::size_t s2 = std::size_t(m_size) * std::size_t(m_size);
    m_block.assign(ng * s2, 0.);
    m_inverse.assign(ng * s2, 0.f);
    std::vector<char> ok(ng, 1);
    for_each_chunk(ng, 16, parallel, [&](std::size_t g0, std::size_t g1) {
      std::vector<double> X(s2);
      for (std::size_t g = g0; g < g1; ++g) {
        assemble(L, row_ptr, row_idx, row_val, g);
        const int s = block_rows(g);
        for (int u = 0; u < s; ++u) m_block[g * s2 + std::size_t(u) * std::size_t(s + 1)] += shift;
        ok[g] = invert(m_block.data() + g * s2, X.data(), s);
        std::copy(X.begin(), X.begin() + std::ptrdiff_t(s) * s, m_inverse.begin() + std::ptrdiff_t(g * s2));
      }
    });
    for (int c = 0; c < 2; ++c) m_column[c] = Column();
    m_built = std::find(ok.begin(), ok.end(), char(0)) == ok.end();
    return m_built;
  }

  bool built() const { return m_built; }
  int block_size() const { return m_size; }

  /// Frees the assembled blocks, keeping their inverses: `apply_base()` still works,
  /// `set_anchors()` and `multiply_blocks()` must not be called any more (a
  /// preconditioner without anchors, such as the reconstruction's, needs only the
  /// inverses: 2/3 of the memory saved).
  void discard_assembled_blocks()
  {
    std::vector<double>().swap(m_block);
  }
  bool has_assembled_blocks() const { return m_n == 0 || !m_block.empty(); }

  /// The blocks of slot `slot` (0 or 1) for the anchors `is_anchor` (size n) and the free
  /// diagonal `d` (size n, or empty).  Concurrent calls must use different slots.
  void set_anchors(const std::vector<char>& is_anchor, const Eigen::VectorXd& d, int slot)
  {
    require_assembled_blocks();
    Column& col = m_column[slot];
    const std::size_t ng = groups(), s2 = std::size_t(m_size) * std::size_t(m_size);
    col.own.assign(ng, 0);
    col.offset.assign(ng, 0);
    std::size_t total = 0;
    for (std::size_t g = 0; g < ng; ++g) {
      const Eigen::Index b = Eigen::Index(g) * m_size, e = b + block_rows(g);
      bool changed = false;
      for (Eigen::Index i = b; i < e && !changed; ++i)
        changed = is_anchor[std::size_t(i)] != 0 || (d.size() == m_n && d[i] > 0.);
      if (changed) {
        col.own[g] = 1;
        col.offset[g] = total;
        total += s2;
      }
    }
    col.inverse.resize(total);
    col.ready = true;
    for_each_chunk(ng, 16, m_parallel, [&](std::size_t g0, std::size_t g1) {
      std::vector<double> B(s2), X(s2);
      for (std::size_t g = g0; g < g1; ++g)
        if (col.own[g]) {
          reduced_inverse(g, is_anchor, d, B, X);
          std::copy(X.begin(), X.end(), col.inverse.begin() + std::ptrdiff_t(col.offset[g]));
        }
    });
  }

  /// out = ω B⁻¹ R, or out += ω B⁻¹ R when `add`, for the columns c of the n x r
  /// row-major blocks (r <= 2) with use[c]; column c with the blocks of slot c.  A
  /// block that both columns share (no anchor and d = 0 in either) is read once for
  /// both.  Every entry is summed in the same order whatever r: a column gets bitwise
  /// the same value as alone.
  template <class Block>
  void apply(const Block& R, Block& out, double omega, bool add, const bool use[2]) const
  {
    const Eigen::Index r = R.cols();
    CGAL_assertion(r <= 2);
    for (Eigen::Index c = 0; c < r; ++c) CGAL_assertion(!use[c] || m_column[c].ready);
    const double* x = R.data();
    double* y = out.data();
    for_each_block([&](std::size_t g, Eigen::Index b, int s) {
      const float* M[2] = {nullptr, nullptr};
      for (Eigen::Index c = 0; c < r; ++c)
        if (use[c]) M[c] = inverse(int(c), g);
      if (r == 2 && M[0] != nullptr && M[0] == M[1])
        block_times_columns(M[0], x, y, b, s, 2, omega, add);
      else
        for (Eigen::Index c = 0; c < r; ++c)
          if (M[c] != nullptr) block_times<1>(M[c], x + b * r + c, y + b * r + c, s, int(r), omega, add);
    });
  }

  /// out = ω B⁻¹ R (or out += ω B⁻¹ R) with the blocks of `build()` for every column
  /// of the n x r row-major blocks (the reconstruction, r = 3: no anchors).
  template <class Block>
  void apply_base(const Block& R, Block& out, double omega, bool add) const
  {
    const std::size_t s2 = std::size_t(m_size) * std::size_t(m_size);
    const double* x = R.data();
    double* y = out.data();
    for_each_block([&](std::size_t g, Eigen::Index b, int s) {
      block_times_columns(m_inverse.data() + g * s2, x, y, b, s, R.cols(), omega, add);
    });
  }

  /// x ↦ B x with the anchor-free blocks (for the damping estimate), one column.
  void multiply_blocks(const Eigen::VectorXd& x, Eigen::VectorXd& y) const
  {
    require_assembled_blocks();
    y.resize(m_n);
    const std::size_t s2 = std::size_t(m_size) * std::size_t(m_size);
    for_each_block([&](std::size_t g, Eigen::Index b, int s) {
      y.segment(b, s) = Eigen::Map<const Eigen::MatrixXd>(m_block.data() + g * s2, s, s) * x.segment(b, s);
    });
  }

  /// x ↦ B⁻¹ x with the anchor-free blocks, one column.
  void solve_blocks(const Eigen::VectorXd& x, Eigen::VectorXd& y) const
  {
    y.resize(m_n);
    apply_base(x, y, 1., false);
  }

private:
  struct Column
  {
    std::vector<float> inverse; // the blocks of this slot that differ from the base
    std::vector<std::size_t> offset; // where block g is in `inverse` (when own[g])
    std::vector<char> own;
    bool ready = false;
  };

  std::size_t groups() const { return std::size_t((m_n + m_size - 1) / m_size); }

  void require_assembled_blocks() const
  {
    if (!has_assembled_blocks())
      throw std::logic_error("Block_jacobi_smoother: the assembled blocks were discarded");
  }

  // body(g, b, s) for every block g (rows [b, b + s)), in parallel chunks.
  template <class Body>
  void for_each_block(const Body& body) const
  {
    for_each_chunk(groups(), 64, m_parallel, [&](std::size_t g0, std::size_t g1) {
      for (std::size_t g = g0; g < g1; ++g) body(g, Eigen::Index(g) * m_size, block_rows(g));
    });
  }
  int block_rows(std::size_t g) const
  {
    return int(std::min<Eigen::Index>(m_size, m_n - Eigen::Index(g) * m_size));
  }

  const float* inverse(int slot, std::size_t g) const
  {
    const Column& col = m_column[slot];
    const std::size_t s2 = std::size_t(m_size) * std::size_t(m_size);
    if (col.ready && col.own[g]) return col.inverse.data() + col.offset[g];
    return m_inverse.data() + g * s2;
  }

  // (LᵀL)_GG of block g: entry (i, j) = Σ_r L_ri L_rj, from column j of L and the
  // rows r it meets (their entries in the column range of G; the row arrays are
  // sorted by column).  Column-major, s x s.
  void assemble(const SpMat& L, const int* row_ptr, const int* row_idx, const double* row_val,
                std::size_t g)
  {
    const std::size_t s2 = std::size_t(m_size) * std::size_t(m_size);
    const int b = int(Eigen::Index(g) * m_size), s = block_rows(g);
    double* B = m_block.data() + g * s2;
    for (int j = b; j < b + s; ++j)
      for (SpMat::InnerIterator it(L, j); it; ++it) {
        const int r = int(it.row());
        const int* end = row_idx + row_ptr[r + 1];
        for (const int* p = std::lower_bound(row_idx + row_ptr[r], end, b); p != end && *p < b + s; ++p)
          B[std::size_t(*p - b) + std::size_t(j - b) * std::size_t(s)] += row_val[p - row_idx] * it.value();
      }
  }

  // Inverse of the s x s column-major SPD matrix A (not modified) into X by Cholesky;
  // if A is not positive definite, X = the inverse of its diagonal (0 where it is not
  // positive).
  static bool invert(const double* A, double* X, int s)
  {
    Eigen::Map<const Eigen::MatrixXd> M(A, s, s);
    Eigen::Map<Eigen::MatrixXd> Y(X, s, s);
    Eigen::LLT<Eigen::MatrixXd> llt(M);
    if (llt.info() == Eigen::Success) {
      Y = llt.solve(Eigen::MatrixXd::Identity(s, s));
      const Eigen::MatrixXd Yt = Y.transpose();
      Y = 0.5 * (Y + Yt); // exactly symmetric: the V-cycle applies it before and after
      if (Y.allFinite()) return true;
    }
    Y.setZero();
    for (int i = 0; i < s; ++i) Y(i, i) = (M(i, i) > 0.) ? 1. / M(i, i) : 0.;
    return false;
  }

  // The inverse of block g reduced to its free points (anchor rows and columns zero),
  // with d added on the free diagonal, into X; B: work space; both of s² entries.
  void reduced_inverse(std::size_t g, const std::vector<char>& is_anchor, const Eigen::VectorXd& d,
                       std::vector<double>& B, std::vector<double>& X) const
  {
    const std::size_t s2 = std::size_t(m_size) * std::size_t(m_size);
    const Eigen::Index b = Eigen::Index(g) * m_size;
    const int s = block_rows(g);
    std::copy(m_block.begin() + std::ptrdiff_t(g * s2), m_block.begin() + std::ptrdiff_t(g * s2 + std::size_t(s) * std::size_t(s)), B.begin());
    for (int u = 0; u < s; ++u) {
      const Eigen::Index i = b + u;
      if (is_anchor[std::size_t(i)]) { // decoupled unit row and column
        for (int v = 0; v < s; ++v) B[std::size_t(u + v * s)] = B[std::size_t(v + u * s)] = 0.;
        B[std::size_t(u + u * s)] = 1.;
      } else if (d.size() == m_n) {
        B[std::size_t(u + u * s)] += d[i];
      }
    }
    invert(B.data(), X.data(), s);
    for (int u = 0; u < s; ++u)
      if (is_anchor[std::size_t(b + u)])
        for (int v = 0; v < s; ++v) X[std::size_t(u + v * s)] = X[std::size_t(v + u * s)] = 0.;
  }

  // block_times() for all r columns of the rows [b, b + s) of the row-major blocks x, y.
  static void block_times_columns(const float* M, const double* x, double* y, Eigen::Index b, int s,
                                  Eigen::Index r, double omega, bool add)
  {
    switch (r) {
    case 1:
      block_times<1>(M, x + b, y + b, s, 1, omega, add);
      return;
    case 2:
      block_times<2>(M, x + b * 2, y + b * 2, s, 2, omega, add);
      return;
    case 3:
      block_times<3>(M, x + b * 3, y + b * 3, s, 3, omega, add);
      return;
    default:
      for (Eigen::Index c = 0; c < r; ++c)
        block_times<1>(M, x + b * r + c, y + b * r + c, s, int(r), omega, add);
    }
  }

  Eigen::Index m_n = 0;
  int m_size = 24;
  bool m_parallel = true;
  bool m_built = false;
  std::vector<double> m_block; // (LᵀL)_GG per block, column-major, s² apart
  std::vector<float> m_inverse; // their inverses, in single precision: the smoother
    // need not be exact, and the products read half the bytes
  Column m_column[2];
};

/// \endcond

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_BLOCK_JACOBI_SMOOTHER_H
