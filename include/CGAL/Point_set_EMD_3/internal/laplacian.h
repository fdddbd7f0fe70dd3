// SPDX-License-Identifier: GPL-3.0-or-later
//
// The point-set Laplacian of Section 3.2 (Eq. 4 and 8) and its feature-aware
// variant of Section 4.2.1 (Eq. 17).
//
// Row i of L:  L_ij = W_ij for the k neighbours j of i,  L_ii = -sum_j W_ij
// (Eq. 8 writes L_ii = w_ii A_i - sum_j w_ij A_j; with the sum over j != i, as
// here, every row sums to zero and L annihilates constants), so that (L f)_i = sum_j W_ij (f_j - f_i) approximates the Laplace-Beltrami
// operator (L applied to x^2 + y^2 on a plane gives 4, L z on the unit sphere -2z).
//
// W_ij starts as the paper's weight, the Gaussian of Eq. 4 (times the structure
// term of Eq. 17 for the feature-aware operator) times the area weight A_j of
// Eq. 8. With only k neighbours and irregular sampling, such a sum is a poor
// quadrature: its first moment does not vanish and its second moment is not
// isotropic, so L neither annihilates linear functions nor converges. We apply
// the smallest multiplicative correction W_ij = ω_ij (1 + c_i · φ(t_ij)), with
// t_ij the tangent-plane coordinates of p_j - p_i and φ = (u, v, u², uv, v²),
// that makes row i exact for every polynomial of degree <= 2 in the tangent
// plane. Being multiplicative, it keeps the Gaussian and feature-aware shape of
// the weights (a neighbour that Eq. 17 suppresses stays suppressed). Where the
// exact correction would make a weight negative it is scaled back towards the
// uncorrected weights, which stay non-negative.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_LAPLACIAN_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_LAPLACIAN_H

#include <CGAL/Point_set_EMD_3/internal/concurrency.h>
#include <CGAL/Point_set_EMD_3/internal/feature_normals.h>
#include <CGAL/Point_set_EMD_3/internal/huge_pages.h>
#include <CGAL/Point_set_EMD_3/internal/local_geometry.h>
#include <CGAL/Point_set_EMD_3/internal/point_cloud.h>
#include <CGAL/assertions.h>
#include <CGAL/number_type_config.h>

#include <Eigen/Core>
#include <Eigen/Dense>
#include <Eigen/Sparse>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

typedef Eigen::Vector2d Vec2;

/// Tangent-plane coordinates of p_j - p_i in the frame of i.
inline Vec2 tangent_coordinates(const Local_frame& frame, const Vec3& offset)
{
  return Vec2(frame.tangent1.dot(offset), frame.tangent2.dot(offset));
}

/// Area of the Voronoi cell of the origin among the 2-D sites `t` (clipped by the
/// square of half-side `half_size`): the polygon is clipped by the bisector
/// half-plane {x : x·t <= |t|²/2} of every site.
inline double tangent_voronoi_area(const std::vector<Vec2>& t, double half_size)
{
  std::vector<Vec2> poly = {Vec2(-half_size, -half_size), Vec2(half_size, -half_size),
                            Vec2(half_size, half_size), Vec2(-half_size, half_size)};
  std::vector<Vec2> clipped;
  for (const Vec2& s : t) {
    const double c = 0.5 * s.squaredNorm();
    if (!(c > 0))
      continue; // a duplicate of the point: no bisector
    clipped.clear();
    for (std::size_t a = 0; a < poly.size(); ++a) {
      const Vec2& p = poly[a];
      const Vec2& q = poly[(a + 1) % poly.size()];
      const double fp = p.dot(s) - c, fq = q.dot(s) - c;
      if (fp <= 0)
        clipped.push_back(p);
      if ((fp < 0 && fq > 0) || (fp > 0 && fq < 0))
        clipped.push_back(p + (fp / (fp - fq)) * (q - p));
    }
    poly.swap(clipped);
    if (poly.size() < 3)
      return 0;
  }
  double area = 0;
  for (std::size_t a = 0; a < poly.size(); ++a) {
    const Vec2& p = poly[a];
    const Vec2& q = poly[(a + 1) % poly.size()];
    area += p.x() * q.y() - p.y() * q.x();
  }
  return 0.5 * std::abs(area);
}

/// Voronoi weight A_i of Eq. 8: the area of the cell of p_i in its tangent plane
/// among its neighbours (Belkin et al. 2009, Luo et al. 2009). The cell of a
/// boundary point is unbounded; it is clipped at half the neighbourhood radius.
inline double voronoi_area_at(const Local_points& cloud, const Neighborhood& nb,
                              const std::vector<Local_frame>& frames, std::size_t i)
{
  std::vector<Vec2> t(nb.k);
  const Neighbor_index* nbr = nb.neighbors(i);
  for (std::size_t a = 0; a < nb.k; ++a)
    t[a] = tangent_coordinates(frames[i], cloud.local[nbr[a]] - cloud.local[i]);
  const double radius = std::sqrt(nb.squared_distances(i)[nb.k - 1]);
  return tangent_voronoi_area(t, 0.5 * radius);
}

template <typename ConcurrencyTag>
bool compute_voronoi_areas(const Local_points& cloud, const Neighborhood& nb,
                           const std::vector<Local_frame>& frames, std::vector<double>& A,
                           Progress& progress)
{
  A.assign(cloud.size(), 0.0);
  return for_each_index_with_progress<ConcurrencyTag>(
    cloud.size(), [&](std::size_t i) {
      A[i] = voronoi_area_at(cloud, nb, frames, i);
    },
    progress);
}

/// β of Eq. 17 at point i: the standard deviation of D over i and its neighbours.
inline double local_structure_deviation(const Neighborhood& nb, const std::vector<double>& D,
                                        std::size_t i)
{
  const Neighbor_index* nbr = nb.neighbors(i);
  double mean = D[i];
  for (std::size_t a = 0; a < nb.k; ++a)
    mean += D[nbr[a]];
  mean /= double(nb.k + 1);
  double var = (D[i] - mean) * (D[i] - mean);
  for (std::size_t a = 0; a < nb.k; ++a)
    var += (D[nbr[a]] - mean) * (D[nbr[a]] - mean);
  return std::sqrt(var / double(nb.k + 1));
}

/// Solves for the multiplicative correction of the weights `w` that gives the
/// moments `target` of the features `phi` (Σ_j w_j (1 + c·φ_j) φ_j = target), and
/// returns the largest s in [0, 1] for which every factor 1 + s c·φ_j stays >= 0
/// (0 if the neighbourhood cannot carry the correction). Writes s c into `sc`.
template <int M>
double moment_correction(const std::vector<Eigen::Matrix<double, M, 1>>& phi,
                         const std::vector<double>& w,
                         const Eigen::Matrix<double, M, 1>& target,
                         Eigen::Matrix<double, M, 1>& sc)
{
  typedef Eigen::Matrix<double, M, 1> VecM;
  typedef Eigen::Matrix<double, M, M> MatM;
  MatM G = MatM::Zero();
  VecM m = VecM::Zero();
  for (std::size_t a = 0; a < w.size(); ++a) {
    G.noalias() += w[a] * phi[a] * phi[a].transpose();
    m += w[a] * phi[a];
  }
  sc.setZero();
  Eigen::LDLT<MatM> ldlt(G);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive())
    return 0.0;
  const VecM c = ldlt.solve(target - m);
  // Reject an ill-posed correction (e.g. neighbours on a line in the tangent plane).
  if (!c.allFinite() || (G * c - (target - m)).norm() > 1e-6 * (target.norm() + m.norm()))
    return 0.0;
  double s = 1.0;
  for (std::size_t a = 0; a < w.size(); ++a) {
    const double g = c.dot(phi[a]);
    if (g < -1.0)
      s = std::min(s, -1.0 / g);
  }
  sc = s * c;
  return s;
}

/// Moment correction (see the file comment): rescales `w` in place so that, in
/// tangent coordinates, Σ_j w_j (u, v, u², uv, v²) = (0, 0, 2, 0, 2): the row is
/// exact on every quadratic. If that would need a negative weight, the weaker
/// correction Σ_j w_j (u, v, u² + v²) = (0, 0, 4) (exact on linear functions and
/// on x² + y²) is tried; whichever is kept is scaled back just enough to keep
/// every weight non-negative.
inline void correct_moments(const std::vector<Vec2>& t, std::vector<double>& w)
{
  const std::size_t k = t.size();
  // Normalise the trace: Σ_j w_j |t_j|² = 4 (exact for x² + y²).
  double second = 0, wsum = 0;
  for (std::size_t a = 0; a < k; ++a) {
    second += w[a] * t[a].squaredNorm();
    wsum += w[a];
  }
  if (!(second > 0) || !std::isfinite(4.0 / second)) { // no extent, or subnormal weights
    std::fill(w.begin(), w.end(), 0.0);
    return;
  }
  // Conditioning: tangent coordinates in units of the weighted RMS radius r.
  const double r = std::sqrt(second / wsum);
  for (double& x : w)
    x *= 4.0 / second;

  typedef Eigen::Matrix<double, 5, 1> Vec5;
  std::vector<Vec5> phi5(k);
  for (std::size_t a = 0; a < k; ++a) {
    const double u = t[a].x() / r, v = t[a].y() / r;
    phi5[a] << u, v, u * u, u * v, v * v;
  }
  const double q = 2.0 / (r * r);
  Vec5 target5;
  target5 << 0, 0, q, 0, q;
  Vec5 c5;
  if (moment_correction<5>(phi5, w, target5, c5) == 1.0) {
    for (std::size_t a = 0; a < k; ++a)
      w[a] *= std::max(0.0, 1.0 + c5.dot(phi5[a]));
    return;
  }
  typedef Eigen::Matrix<double, 3, 1> Vec3c;
  std::vector<Vec3c> phi3(k);
  for (std::size_t a = 0; a < k; ++a)
    phi3[a] << phi5[a](0), phi5[a](1), phi5[a](2) + phi5[a](4);
  const Vec3c target3(0, 0, 2 * q);
  Vec3c c3;
  moment_correction<3>(phi3, w, target3, c3);
  for (std::size_t a = 0; a < k; ++a)
    w[a] *= std::max(0.0, 1.0 + c3.dot(phi3[a]));
}

/// The normal factor of the feature-aware operator (a departure from Eq. 17): a
/// neighbour whose normal differs from the point's, the other face of a sharp
/// edge, gets the factor exp(-((1 - n_i·n_j) / s)²), s = `normal_scale` (0.05 cuts
/// at about 18°). It is applied after the moment correction, relative to the
/// row's largest factor, so that a row keeps the weights of its own face and does
/// not renormalise them: a renormalised row amplifies the noise of its few
/// remaining neighbours (benchmark/README.md, "Denoising quality (`denoising_quality`)",
/// "What was built, and what was tried").
struct Feature_weights
{
  const std::vector<Vec3>* normals = nullptr; ///< oriented unit normals; none: no factor
  double normal_scale = 0.05;
  /// The offset gate, for thin sheets: a neighbour whose offset o from the point's
  /// sheet exceeds `offset_gate` (see `apply_offset_gate()`; measured along the
  /// bisector of both normals, which a sphere or a cylinder does not offset) gets
  /// the further factor exp(-(|o| - gate)² / (2 `offset_scale`²)). 0: no gate.
  double offset_gate = 0, offset_scale = 0;
};

/// The offset gate of row i, added to the log factors `lg`. The offsets are taken
/// along the bisector of both normals and relative to the level of the point's own
/// sheet: the mode of the offsets of the neighbours of like normal, found by mean
/// shift from the point's own offset (0) with bandwidth 1.5 σ. Relative to the
/// point itself, its own noise would cut the neighbours on the far side of it from
/// the surface (under heavy noise such a gate did worse than none); relative to the
/// median, the far sheet, which can hold most of the neighbours of a point of a
/// thin sheet, would set the level (measurements: benchmark/README.md, "What was
/// built, and what was tried").
inline void apply_offset_gate(const Local_points& cloud, const Neighborhood& nb, const std::vector<Vec3>& N,
                              const Feature_weights& fw, std::size_t i, std::vector<double>& lg)
{
  const std::size_t k = nb.k;
  const Neighbor_index* nbr = nb.neighbors(i);
  thread_local std::vector<double> off, like_off;
  off.assign(k, 0.0);
  like_off.clear();
  thread_local std::vector<char> valid;
  valid.assign(k, 0);
  for (std::size_t a = 0; a < k; ++a) {
    const Vec3 b = N[i] + N[nbr[a]];
    const double len = b.norm();
    if (len > 1e-6) { // opposite normals are cut by the normal factor already
      off[a] = b.dot(cloud.local[nbr[a]] - cloud.local[i]) / len;
      valid[a] = 1;
      if (N[i].dot(N[nbr[a]]) > 0.9)
        like_off.push_back(off[a]);
    }
  }
  const double level = sheet_level(like_off, 1.5 * fw.offset_scale);
  for (std::size_t a = 0; a < k; ++a)
    if (valid[a]) {
      const double excess = std::max(0.0, std::abs(off[a] - level) - fw.offset_gate) / fw.offset_scale;
      lg[a] -= 0.5 * excess * excess;
    }
}

/// Weights W_ij of row i (one per neighbour, in neighbour order).
/// `D` empty: isotropic weights of Eq. 4; otherwise feature-aware, Eq. 17.
inline void laplacian_row_weights(const Local_points& cloud, const Neighborhood& nb,
                                  const std::vector<Local_frame>& frames,
                                  const std::vector<double>& A, const std::vector<double>& D,
                                  double alpha, std::size_t i, std::vector<double>& w,
                                  const Feature_weights* fw = nullptr)
{
  const std::size_t k = nb.k;
  const Neighbor_index* nbr = nb.neighbors(i);
  const double* d2 = nb.squared_distances(i);
  w.resize(k);
  std::vector<Vec2> t(k);
  double beta2 = 0;
  if (!D.empty()) {
    const double beta = local_structure_deviation(nb, D, i);
    beta2 = beta * beta;
  }
  for (std::size_t a = 0; a < k; ++a) {
    const std::size_t j = nbr[a];
    // Eq. 4 without its factor 1 / (4 π α²), and relative to the nearest neighbour
    // (d2[0]): the moment correction cancels any factor common to the row, and these
    // would over- or underflow for extreme coordinate scales and far isolated points.
    double wij = std::exp(-0.25 * ((d2[a] - d2[0]) / alpha)); // Eq. 4
    if (!D.empty() && beta2 > 0) {
      const double dD = D[i] - D[j];
      wij *= std::exp(-dD * dD / (2.0 * beta2)); // Eq. 17
    }
    w[a] = wij * A[j]; // Eq. 8
    t[a] = tangent_coordinates(frames[i], cloud.local[j] - cloud.local[i]);
  }
  correct_moments(t, w);
  if (fw && fw->normals) {
    // in the log domain, relative to the largest factor, so that none underflows
    const std::vector<Vec3>& N = *fw->normals;
    thread_local std::vector<double> lg;
    lg.resize(k);
    double top = -std::numeric_limits<double>::infinity();
    for (std::size_t a = 0; a < k; ++a) {
      const double e = (1.0 - N[i].dot(N[nbr[a]])) / fw->normal_scale;
      lg[a] = -e * e;
    }
    if (fw->offset_scale > 0)
      apply_offset_gate(cloud, nb, N, *fw, i, lg);
    for (std::size_t a = 0; a < k; ++a)
      top = std::max(top, lg[a]);
    for (std::size_t a = 0; a < k; ++a)
      w[a] *= std::exp(lg[a] - top);
  }
}

/// Default α of Eq. 4 (a squared length): the Gaussian falls to e^-2 at the mean
/// distance r_k of the k-th neighbour, 4α = r_k² / 2.
inline double default_alpha(double neighborhood_radius)
{
  return neighborhood_radius * neighborhood_radius / 8.0;
}

/// Assembles L (Eq. 8). `D` empty: isotropic; otherwise feature-aware (Eq. 17).
template <typename ConcurrencyTag>
bool assemble_laplacian(const Local_points& cloud, const Neighborhood& nb,
                        const std::vector<Local_frame>& frames, const std::vector<double>& A,
                        const std::vector<double>& D, double alpha,
                        Eigen::SparseMatrix<double, Eigen::RowMajor>& L, Progress& progress,
                        const Feature_weights* fw = nullptr)
{
  const std::size_t n = cloud.size(), k = nb.k;
  std::vector<double> weights;
  assign_on_huge_pages(weights, n * k, 0.0);
  const bool ok = for_each_index_with_progress<ConcurrencyTag>(
    n, [&](std::size_t i) {
      thread_local std::vector<double> w;
      laplacian_row_weights(cloud, nb, frames, A, D, alpha, i, w, fw);
      std::copy(w.begin(), w.end(), weights.begin() + i * k);
    },
    progress);
  if (!ok)
    return false;

  // Compressed row-major storage filled directly: row i holds its k neighbours and
  // itself, sorted by column.
  allocate_compressed(L, Eigen::Index(n), Eigen::Index(n), Eigen::Index(n * (k + 1)));
  int* row_start = L.outerIndexPtr();
  int* columns = L.innerIndexPtr();
  double* values = L.valuePtr();
  std::vector<std::pair<std::size_t, double>> row(k + 1);
  for (std::size_t i = 0; i < n; ++i) {
    const Neighbor_index* nbr = nb.neighbors(i);
    double diag = 0;
    std::size_t m = 0;
    for (std::size_t a = 0; a < k; ++a) {
      row[m++] = {nbr[a], weights[i * k + a]};
      diag -= weights[i * k + a];
    }
    row[m++] = {i, diag};
    std::sort(row.begin(), row.begin() + m);
    const std::size_t first = i * (k + 1);
    row_start[i] = int(first);
    for (std::size_t a = 0; a < m; ++a) { // neighbour indices are distinct
      CGAL_assertion(a == 0 || row[a - 1].first < row[a].first);
      columns[first + a] = int(row[a].first);
      values[first + a] = row[a].second;
    }
  }
  row_start[n] = int(n * (k + 1));
  return true;
}

/// Laplacian coordinates δ = L P (Eq. 3), computed from offsets p_j - p_i so
/// that a translation of the cloud changes nothing.
inline std::vector<Vec3> laplacian_coordinates(const Local_points& cloud,
                                               const Eigen::SparseMatrix<double, Eigen::RowMajor>& L)
{
  std::vector<Vec3> delta(cloud.size(), Vec3::Zero());
  for (Eigen::Index i = 0; i < L.outerSize(); ++i)
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(L, i); it; ++it)
      if (it.col() != i)
        delta[std::size_t(i)] += it.value() * (cloud.local[std::size_t(it.col())] - cloud.local[std::size_t(i)]);
  return delta;
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_LAPLACIAN_H
