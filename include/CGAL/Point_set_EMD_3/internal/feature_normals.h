// SPDX-License-Identifier: GPL-3.0-or-later
//
// Normals that do not average across sharp edges, and the noise level they are
// judged against, for the feature-aware operator of the denoising (see
// `Point_set_mode_decomposition`, `feature_aware_laplacian`). Measurements behind
// each step: benchmark/README.md, "Denoising quality (`denoising_quality`)", "What was
// built, and what was tried".

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_FEATURE_NORMALS_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_FEATURE_NORMALS_H

#include <CGAL/Point_set_EMD_3/internal/concurrency.h>
#include <CGAL/Point_set_EMD_3/internal/crease_normals.h>
#include <CGAL/Point_set_EMD_3/internal/face_orientation.h>
#include <CGAL/Point_set_EMD_3/internal/gaussian_weights.h>
#include <CGAL/Point_set_EMD_3/internal/local_geometry.h>
#include <CGAL/Point_set_EMD_3/internal/point_cloud.h>

#include <CGAL/number_type_config.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// The least-squares plane of a point and its k neighbours.
struct Plane_fit
{
  Vec3 centroid = Vec3::Zero(); ///< relative to the point itself
  Vec3 normal = Vec3::UnitZ();
  double residual = 0; ///< mean squared distance of the points to the plane
};

inline Plane_fit fit_plane(const Local_points& cloud, const Neighborhood& nb, std::size_t i,
                           std::size_t m = 0)
{
  const std::size_t k = m > 0 ? std::min(m, nb.k) : nb.k; // the m nearest (0: all)
  Plane_fit fit;
  const Eigen::Matrix3d cov = neighborhood_covariance(cloud, nb, i, k, fit.centroid);
  if (!(cov.trace() > 0))
    return fit; // all neighbours coincide with the point
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  fit.normal = eig.eigenvectors().col(0);
  fit.residual = std::max(0.0, eig.eigenvalues()(0)) / double(k + 1);
  return fit;
}

/// The level of a point's own sheet among the offsets `off` of its neighbours
/// (the point itself at 0): the mode found by five steps of mean shift from 0 with
/// a Gaussian kernel of the given bandwidth. Shared by `sheet_noise()` and the
/// offset gate of the Laplacian.
inline double sheet_level(const std::vector<double>& off, double bandwidth)
{
  const double inv = 1.0 / (2.0 * bandwidth * bandwidth);
  double level = 0;
  for (int it = 0; it < 5; ++it) {
    double sw = std::exp(-level * level * inv), so = 0; // the point itself, at 0
    for (double o : off) {
      const double w = std::exp(-(o - level) * (o - level) * inv);
      sw += w;
      so += w * o;
    }
    if (!(sw > 0))
      break;
    level = so / sw;
  }
  return level;
}

/// The noise level σ̂ of a point set: the median over the points of the RMS
/// distance of each point and its 5 nearest neighbours to their plane, corrected
/// for the degrees of freedom of the fit. So few neighbours lie on one side of a
/// sheet as thin as 3 h, where the k-neighbourhoods take in both and read far more
/// than the noise (measurements: benchmark/README.md, "What was built, and what was
/// tried").
template <typename ConcurrencyTag>
double plane_fit_noise(const Local_points& cloud, const Neighborhood& nb)
{
  const std::size_t m = std::min<std::size_t>(5, nb.k);
  std::vector<double> r(cloud.size());
  for_each_index<ConcurrencyTag>(0, cloud.size(), [&](std::size_t i) { r[i] = fit_plane(cloud, nb, i, m).residual; });
  if (r.empty() || m < 3)
    return 0;
  std::nth_element(r.begin(), r.begin() + std::ptrdiff_t(r.size() / 2), r.end());
  // The mean residual is σ² ν / (m + 1) with ν = m - 2 degrees of freedom, and
  // the median of a χ²_ν is about ν (1 - 2 / (9 ν))³ (Wilson-Hilferty).
  const double nu = double(m) - 2.0;
  const double median_ratio = std::pow(1.0 - 2.0 / (9.0 * nu), 3.0);
  return std::sqrt(r[r.size() / 2] * (double(m) + 1.0) / (nu * median_ratio));
}

/// The least noise level the feature-aware operator works with: 0.003 h, h the mean
/// spacing. On points sampled without noise the estimates read zero or rounding, and
/// the scales taken from them (the offsets of the normals' filter and votes, the sheet
/// test's gap, the offset gate) followed rounding, not the points: an exact cube came
/// out 0.13 h off its faces, by amounts that changed with the cloud's scale. On the
/// benchmark's noisy clouds it binds only where the residual noise of a third pass is
/// that small (σ = 0.25 h, k = 30); floors of 0.02-0.05 h improved σ ≤ 0.5 h but
/// blurred a 150° edge (measurements: benchmark/README.md, "Points without noise: a
/// floor under the noise estimates (ninth session)").
inline double noise_floor(double spacing)
{
  return 0.003 * spacing;
}

/// Shifted neighbourhoods: point i takes the normal of the plane of N(j) ∪ {j},
/// over j ∈ {i} ∪ N(i), that minimises the plane's residual plus the squared
/// distance of p_i to it. A neighbourhood that straddles an edge fits badly, so a
/// point near an edge takes the plane of a neighbourhood on its own side. Each
/// normal is oriented like `oriented[i]`.
template <typename ConcurrencyTag>
std::vector<Vec3> shifted_neighborhood_normals(const Local_points& cloud, const Neighborhood& nb,
                                               const std::vector<Vec3>& oriented)
{
  const std::size_t n = cloud.size(), k = nb.k;
  std::vector<Plane_fit> fits(n);
  for_each_index<ConcurrencyTag>(0, n, [&](std::size_t i) { fits[i] = fit_plane(cloud, nb, i); });
  std::vector<Vec3> normals(n);
  for_each_index<ConcurrencyTag>(0, n, [&](std::size_t i) {
    const Vec3& pi = cloud.local[i];
    const auto cost = [&](std::size_t j) {
      const double d = fits[j].normal.dot(pi - cloud.local[j] - fits[j].centroid);
      return fits[j].residual + d * d;
    };
    std::size_t best = i;
    double best_cost = cost(i);
    for (std::size_t a = 0; a < k; ++a) {
      const std::size_t j = nb.neighbors(i)[a];
      const double c = cost(j);
      if (c < best_cost) {
        best_cost = c;
        best = j;
      }
    }
    const Vec3& m = fits[best].normal;
    normals[i] = m.dot(oriented[i]) < 0 ? Vec3(-m) : m;
  });
  return normals;
}

/// `iterations` passes of normal filtering over the neighbourhoods:
/// n_i <- normalise(Σ_j w_ij n_j), j over i and its neighbours, with
/// w_ij = exp(-((1 - n_i·n_j) / (1 - cos `angle`))² / 2) exp(-(n_j·(p_i - p_j))² / (2 s²)),
/// s = `offset_scale`: a neighbour counts if its normal is close to n_i and its
/// tangent plane passes near p_i, so the other side of an edge does not. At a
/// crease point (`other_face` given and `(*other_face)[i]` not zero: `crease_normals()`) the
/// neighbours whose normal is nearer the other face's than n_i are left out: the
/// weights above still give a neighbour 30° off 0.085 at 20°, and over the filter's
/// passes the faces of a shallow crease blended.
template <typename ConcurrencyTag>
void filter_normals(const Local_points& cloud, const Neighborhood& nb, std::vector<Vec3>& normals,
                    double angle, double offset_scale, std::size_t iterations,
                    const std::vector<Vec3>* other_face = nullptr)
{
  const std::size_t n = normals.size(), k = nb.k;
  const double s = 1.0 - std::cos(angle);
  const double inv = 1.0 / (2.0 * s * s);
  const double inv_o = 1.0 / (2.0 * offset_scale * offset_scale);
  std::vector<Vec3> next(n);
  for (std::size_t it = 0; it < iterations; ++it) {
    for_each_index<ConcurrencyTag>(0, n, [&](std::size_t i) {
      thread_local std::vector<double> w;
      w.resize(k);
      for (std::size_t a = 0; a < k; ++a) {
        const std::size_t j = nb.neighbors(i)[a];
        const Vec3& m = normals[j];
        const double e = 1.0 - normals[i].dot(m);
        const double o = m.dot(cloud.local[i] - cloud.local[j]);
        w[a] = -e * e * inv - o * o * inv_o;
      }
      exp_nonpositive(w.data(), w.data(), k);
      if (other_face && (*other_face)[i].squaredNorm() > 0) {
        const Vec3& o = (*other_face)[i];
        for (std::size_t a = 0; a < k; ++a) {
          const Vec3& m = normals[nb.neighbors(i)[a]];
          if (std::abs(m.dot(o)) > std::abs(m.dot(normals[i])))
            w[a] = 0;
        }
      }
      Vec3 sum = normals[i];
      for (std::size_t a = 0; a < k; ++a)
        sum += w[a] * normals[nb.neighbors(i)[a]];
      const double len = sum.norm();
      next[i] = len > 0 ? Vec3(sum / len) : normals[i];
    });
    normals.swap(next);
  }
}

/// One round of face votes. The neighbours of point i whose normals lie farther
/// than `angle` from n_i are grouped greedily into faces (normals within `angle` of
/// the group's first one, unoriented). Each neighbour votes for its face with
/// exp(-o² / (2 s²)), o the offset of p_i from the neighbour's tangent plane and
/// s = `offset_scale`, plus 0.02; the point's own face gets the votes of the
/// neighbours that share its normal. The point takes the mean normal of the face
/// with the most votes: it joins the face whose planes pass through it. Filtering
/// alone cannot do this, because it ignores the normals of the other face. The
/// crease points of `crease_normals()` (`(*other_face)[i]` not zero) have chosen their
/// face already and keep their normal.
template <typename ConcurrencyTag>
void face_vote_normals(const Local_points& cloud, const Neighborhood& nb, std::vector<Vec3>& normals,
                       double angle, double offset_scale, const std::vector<Vec3>* other_face = nullptr)
{
  const std::size_t n = normals.size(), k = nb.k;
  const double c = std::cos(angle);
  const double inv = 1.0 / (2.0 * offset_scale * offset_scale);
  std::vector<Vec3> next = normals;
  for_each_index<ConcurrencyTag>(0, n, [&](std::size_t i) {
    if (other_face && (*other_face)[i].squaredNorm() > 0)
      return;
    const Vec3& ni = normals[i];
    const Vec3& pi = cloud.local[i];
    thread_local std::vector<double> votes;
    votes.resize(k);
    for (std::size_t a = 0; a < k; ++a) {
      const std::size_t j = nb.neighbors(i)[a];
      const double o = normals[j].dot(pi - cloud.local[j]);
      votes[a] = -o * o * inv;
    }
    exp_nonpositive(votes.data(), votes.data(), k);
    // The floor lets the majority win where no plane passes near p_i (a point far
    // off the surface), instead of the point keeping whatever normal it had.
    for (double& v : votes)
      v += 0.02;
    double own = 0;
    thread_local std::vector<std::size_t> other; // positions among the neighbours
    thread_local std::vector<char> taken;
    other.clear();
    for (std::size_t a = 0; a < k; ++a) {
      if (std::abs(ni.dot(normals[nb.neighbors(i)[a]])) > c)
        own += votes[a];
      else
        other.push_back(a);
    }
    taken.assign(other.size(), 0);
    double best = own;
    for (std::size_t a = 0; a < other.size(); ++a) {
      if (taken[a])
        continue;
      const Vec3& seed = normals[nb.neighbors(i)[other[a]]];
      double support = 0;
      Vec3 sum = Vec3::Zero();
      for (std::size_t b = a; b < other.size(); ++b) {
        const Vec3& m = normals[nb.neighbors(i)[other[b]]];
        if (taken[b] || std::abs(seed.dot(m)) <= c)
          continue;
        taken[b] = 1;
        const double w = votes[other[b]];
        support += w;
        sum += (seed.dot(m) < 0 ? -w : w) * m;
      }
      if (support > best && sum.norm() > 0) {
        best = support;
        const Vec3 m = sum.normalized();
        next[i] = m.dot(ni) < 0 ? Vec3(-m) : m;
      }
    }
  });
  normals.swap(next);
}

/// The scatter of unoriented normals: the median over every `stride`-th point of
/// the median angle between its normal and those of its `nearest` nearest
/// neighbours (at most nb.k). A fixed 15, not the decomposition's k, so that the
/// filter's tier does not change with k; one point in 7 is sample enough for a
/// median. It grows with the noise (measurements: benchmark/README.md, "The normal
/// filter and a 45° chamfer (fifth session)").
inline double normal_scatter(const Neighborhood& nb, const std::vector<Vec3>& normals,
                             std::size_t nearest = 15, std::size_t stride = 7)
{
  CGAL_precondition(stride > 0);
  const std::size_t m = std::min<std::size_t>(nearest, nb.k);
  std::vector<double> per_point, e(m);
  for (std::size_t i = 0; i < normals.size(); i += stride) {
    for (std::size_t a = 0; a < m; ++a)
      e[a] = 1.0 - std::abs(normals[i].dot(normals[nb.neighbors(i)[a]]));
    std::nth_element(e.begin(), e.begin() + std::ptrdiff_t(m / 2), e.end());
    per_point.push_back(e[m / 2]);
  }
  if (per_point.empty() || m == 0)
    return 0;
  std::nth_element(per_point.begin(), per_point.begin() + std::ptrdiff_t(per_point.size() / 2), per_point.end());
  return std::acos(std::clamp(1.0 - per_point[per_point.size() / 2], -1.0, 1.0));
}

/// The default angular scale of the normals' filter, in degrees, from the scatter
/// of the shifted-neighbourhood normals (`normal_scatter()`, radians): 20° below 4°,
/// 25° below 5°, 30° (the votes' angle) above. At 30° a neighbour across a 45° edge
/// keeps the weight exp(-2.4) = 0.09 and the filter blends the faces of a 45° chamfer;
/// at σ = 1 h, whose scatter lies just under 4°, 25° still blended them. Under heavy
/// noise the sharper filters lost, hence the tiers (measurements: benchmark/README.md,
/// "The normal filter and a 45° chamfer (fifth session)" and "The normal filter at
/// σ = 1 h: a 20° tier (sixth session, 67dd34f)").
inline double default_normal_filter_angle(double scatter)
{
  const double degree = CGAL_PI / 180.0;
  return scatter < 4.0 * degree ? 20.0 : scatter < 5.0 * degree ? 25.0 : 30.0;
}

/// The normals of the feature-aware operator, over the neighbourhoods `nb` (larger
/// than the decomposition's: see `feature_neighborhood_size()`), starting from the
/// oriented normals `oriented` and judged against the noise level `noise`:
/// shifted neighbourhoods, whole faces oriented by their positions if `orient_faces`
/// (`orient_faces_by_positions()`; for normals a spanning tree oriented, not the
/// user's), crease normals (`crease_normals()`), three passes of filtering, then five
/// rounds of face votes each followed by one pass of filtering. Oriented like
/// `oriented` unless the face step reversed faces (it then re-orients the cloud from
/// them). (Five passes first cost more time; three rounds lost to Algorithm 1 near
/// the edges of test_denoising's capped cylinder; measurements: benchmark/README.md,
/// "What was built, and what was tried" and "Oriented normals and thin sheets
/// (3256c4e)".)
///
/// The filter's angular scale is `filter_angle` degrees, or if that is 0
/// `default_normal_filter_angle()`; the angle used is written to `used_angle`.
template <typename ConcurrencyTag>
std::vector<Vec3> feature_aware_normals(const Local_points& cloud, const Neighborhood& nb,
                                        const std::vector<Vec3>& oriented, double noise,
                                        double filter_angle = 0, double* used_angle = nullptr,
                                        bool orient_faces = false)
{
  const double angle = 30.0 * CGAL_PI / 180.0;
  const double s = noise > 0 ? noise : 1.0; // the caller floors the noise (noise_floor())
  std::vector<Vec3> normals = shifted_neighborhood_normals<ConcurrencyTag>(cloud, nb, oriented);
  if (orient_faces)
    orient_faces_by_positions(cloud, nb, normals, s);
  const double degrees = filter_angle > 0 ? filter_angle : default_normal_filter_angle(normal_scatter(nb, normals));
  if (used_angle)
    *used_angle = degrees;
  const double filter = degrees * CGAL_PI / 180.0;
  std::vector<Vec3> other; // at crease points, the other face's normal
  crease_normals<ConcurrencyTag>(cloud, nb, normals, other);
  filter_normals<ConcurrencyTag>(cloud, nb, normals, filter, 1.5 * s, 3, &other);
  for (int round = 0; round < 5; ++round) {
    face_vote_normals<ConcurrencyTag>(cloud, nb, normals, angle, s, &other);
    filter_normals<ConcurrencyTag>(cloud, nb, normals, filter, 1.5 * s, 1, &other);
  }
  return normals;
}

/// The noise level of the points about their own sheet, for the offset gate: the
/// RMS offset, along n_i, of the neighbours of like normal (n_i·n_j > 0.9) from
/// the level of the point's sheet (the mode of those offsets, by mean shift from
/// the point's own, bandwidth 1.5 σ), trimmed at 3 σ and corrected for the trim;
/// iterated from `sigma0` to a fixed point, over the neighbourhoods `nb` (those of
/// the feature-aware normals). The trim keeps the far side of a thin sheet out;
/// starting from the 5-neighbour estimate, which lies low under heavy noise (a blob
/// of 6 points fits a plane too well), the iteration widens the window. On a noisy
/// plane it reads close to σ up to σ = h and lower under heavy noise, where
/// neighbours chosen by distance in 3-D are biased towards the point's own offset
/// (measurements: benchmark/README.md, "The noise about a sheet").
template <typename ConcurrencyTag>
double sheet_noise(const Local_points& cloud, const Neighborhood& nb, const std::vector<Vec3>& normals,
                   double sigma0)
{
  const std::size_t n = cloud.size(), k = nb.k;
  if (!(sigma0 > 0) || n == 0)
    return sigma0;
  // the standard deviation of a unit Gaussian trimmed at ±3
  const double trimmed = std::sqrt(1.0 - 6.0 * std::exp(-4.5) / std::sqrt(2.0 * CGAL_PI) / 0.99730020393674);
  double sigma = sigma0;
  // a global estimate: every point up to 10000, then a regular subset of them
  const std::size_t stride = std::max<std::size_t>(1, n / 10000), m = (n + stride - 1) / stride;
  std::vector<double> sum(m), count(m);
  for (int it = 0; it < 20; ++it) {
    const double window = 3.0 * sigma;
    for_each_index<ConcurrencyTag>(0, m, [&](std::size_t s_i) {
      const std::size_t i = s_i * stride;
      thread_local std::vector<double> off;
      off.clear();
      for (std::size_t a = 0; a < k; ++a) {
        const std::size_t j = nb.neighbors(i)[a];
        if (normals[i].dot(normals[j]) > 0.9)
          off.push_back(normals[i].dot(cloud.local[j] - cloud.local[i]));
      }
      const double level = sheet_level(off, 1.5 * sigma);
      double s2 = 0, c = 0;
      for (double o : off)
        if (std::abs(o - level) < window) {
          s2 += (o - level) * (o - level);
          c += 1;
        }
      sum[s_i] = s2;
      count[s_i] = c;
    });
    double s2 = 0, c = 0;
    for (std::size_t i = 0; i < m; ++i) {
      s2 += sum[i];
      c += count[i];
    }
    if (!(c > 0))
      break;
    const double next = std::sqrt(s2 / c) / trimmed;
    const bool done = std::abs(next - sigma) <= 0.01 * sigma;
    sigma = next;
    if (done)
      break;
  }
  return sigma;
}

/// Size of the neighbourhoods of `feature_aware_normals()`: 60 points, or k if
/// larger (and at most the other points: `build_local_geometry()` caps it). The
/// votes need many neighbours of each face near an edge; the decomposition's k
/// (15-30) is too few (measurements: benchmark/README.md, "What was built, and what
/// was tried").
inline std::size_t feature_neighborhood_size(std::size_t k)
{
  return std::max<std::size_t>(k, 60);
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_FEATURE_NORMALS_H
