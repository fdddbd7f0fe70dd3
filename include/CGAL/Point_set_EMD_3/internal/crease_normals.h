// SPDX-License-Identifier: GPL-3.0-or-later
//
// Crease normals: where a point's neighbourhood holds two faces, the point takes the
// normal of the face it lies on, and the normals' filter is kept from averaging in
// the other one. A step of `feature_aware_normals()`; measurements behind it:
// benchmark/README.md, "Crease normals (twelfth session)".

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_CREASE_NORMALS_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_CREASE_NORMALS_H

#include <CGAL/Point_set_EMD_3/internal/concurrency.h>
#include <CGAL/Point_set_EMD_3/internal/point_cloud.h>

#include <CGAL/number_type_config.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// The tests that make a neighbourhood a crease (see `crease_normals()`).
struct Crease_settings
{
  double separation_ratio = 8;  ///< the groups' centres this many pooled deviations apart
  double min_angle = 10;        ///< degrees between the groups' normals, at least (unoriented)
  double min_opening = 80;      ///< degrees between the two faces, at least, seen along their line
  double face_ratio = 6;        ///< sine of the faces' angle over the RMS sine of their points' normals
  std::size_t face_points = 15; ///< nearest points of each group that give its plane
  std::size_t min_group = 5;    ///< the smaller group's least size
};

/// Crease normals. For each point, the unoriented normals of the point and its
/// neighbours are split in two groups (the orientation of a spanning tree cannot be
/// trusted across a crease: it turns the far side of a thin wedge the same way as the
/// near one). Each normal n is taken to its line's doubled angle in the plane that the
/// normals span, where n and -n coincide, and the split is Otsu's (the one that
/// separates the groups most) along the direction of greatest spread there. The
/// neighbourhood is a crease when the groups' centres lie `separation_ratio` pooled
/// standard deviations apart and their normals at least `min_angle` degrees apart: on
/// a smooth surface the normals spread along an arc (about 3.5 deviations between the
/// halves) or a blob (about 2.7), and the two sides of a thin sheet are parallel.
///
/// Each group's face is the plane of its `face_points` points nearest p_i (their mean
/// normal, through their centroid), bounded by the line where the two planes meet, on
/// the side of its points. The faces' normals must lie `min_angle` apart, each face's
/// points' normals within 1 / `face_ratio` of that angle (in sines), and the faces
/// open by `min_opening` or more seen along the line: a thin wedge, whose far side the
/// sheet sides handle, is left alone. p_i joins the face nearest to it: the distance
/// to a face is that to its plane where the projection of p_i falls on the face, else
/// that to the line (on a tie, the nearer plane). This is the side of the crease p_i
/// lies on, and needs no orientation.
///
/// At a crease point `normals[i]` becomes that face's normal, oriented like the sum of
/// its points' normals, and `other[i]` the other face's; elsewhere `normals[i]` is kept
/// and `other[i]` is zero. Returns the number of crease points. The split is Otsu's
/// threshold (N. Otsu, IEEE Trans. SMC 9(1), 1979); the settings' values are those
/// measured in benchmark/README.md, "Crease normals (twelfth session)".
template <typename ConcurrencyTag>
std::size_t crease_normals(const Local_points& cloud, const Neighborhood& nb, std::vector<Vec3>& normals,
                           std::vector<Vec3>& other, const Crease_settings& settings = Crease_settings())
{
  typedef Eigen::Vector2d Vec2;
  const std::size_t n = normals.size(), k = nb.k, m = k + 1;
  const double cos_min = std::cos(settings.min_angle * CGAL_PI / 180.0);
  const double cos_opening = std::cos(settings.min_opening * CGAL_PI / 180.0);
  std::vector<Vec3> next = normals;
  other.assign(n, Vec3::Zero());
  if (m < 2 * settings.min_group)
    return 0;
  for_each_index<ConcurrencyTag>(0, n, [&](std::size_t i) {
    const Vec3& pi = cloud.local[i];
    const Neighbor_index* nbr = nb.neighbors(i);
    // position a < k: neighbour a; position k: the point itself
    const auto normal_at = [&](std::size_t a) -> const Vec3& { return a == k ? normals[i] : normals[nbr[a]]; };
    Eigen::Matrix3d tensor = Eigen::Matrix3d::Zero();
    for (std::size_t a = 0; a < m; ++a)
      tensor += normal_at(a) * normal_at(a).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(tensor);
    const Vec3 e1 = eig.eigenvectors().col(2), e2 = eig.eigenvectors().col(1);
    // doubled angles in the plane (e1, e2)
    thread_local std::vector<Vec2> w;
    w.resize(m);
    Vec2 mean = Vec2::Zero();
    for (std::size_t a = 0; a < m; ++a) {
      const double x = normal_at(a).dot(e1), y = normal_at(a).dot(e2), r2 = x * x + y * y;
      w[a] = r2 > 0 ? Vec2((x * x - y * y) / r2, 2.0 * x * y / r2) : Vec2::Zero();
      mean += w[a];
    }
    mean /= double(m);
    if (!std::isfinite(mean.x()) || !std::isfinite(mean.y()))
      return;
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (std::size_t a = 0; a < m; ++a)
      cov += (w[a] - mean) * (w[a] - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig2(cov);
    const Vec2 axis = eig2.eigenvectors().col(1);
    thread_local std::vector<std::pair<double, std::size_t>> t;
    t.resize(m);
    for (std::size_t a = 0; a < m; ++a)
      t[a] = {w[a].dot(axis), a};
    std::sort(t.begin(), t.end());
    // Otsu: the split that maximises n_0 n_1 (mean_1 - mean_0)²
    double total = 0;
    for (const auto& x : t)
      total += x.first;
    double below = 0, best = -1;
    std::size_t split = 0;
    for (std::size_t c = 1; c < m; ++c) {
      below += t[c - 1].first;
      if (c < settings.min_group || m - c < settings.min_group)
        continue;
      const double n0 = double(c), n1 = double(m - c);
      const double gap = (total - below) / n1 - below / n0;
      if (n0 * n1 * gap * gap > best) {
        best = n0 * n1 * gap * gap;
        split = c;
      }
    }
    if (split == 0)
      return;
    double mean0 = 0, mean1 = 0, ss = 0;
    for (std::size_t c = 0; c < m; ++c)
      (c < split ? mean0 : mean1) += t[c].first;
    mean0 /= double(split);
    mean1 /= double(m - split);
    for (std::size_t c = 0; c < m; ++c)
      ss += (t[c].first - (c < split ? mean0 : mean1)) * (t[c].first - (c < split ? mean0 : mean1));
    if (!(mean1 - mean0 > settings.separation_ratio * std::sqrt(ss / double(m))))
      return;
    thread_local std::vector<int> group;
    group.assign(m, 0);
    for (std::size_t c = split; c < m; ++c)
      group[t[c].second] = 1;
    // each group's plane from its points nearest p_i: the point itself, then its
    // neighbours in order of distance; each normal turned towards the sum so far
    // (`face`), and their orientations summed as given (`oriented_sum`). `chosen`
    // keeps the positions taken, in this order, for the one-face test below.
    thread_local std::vector<std::size_t> chosen;
    chosen.clear();
    Vec3 face[2] = {Vec3::Zero(), Vec3::Zero()}, centroid[2] = {Vec3::Zero(), Vec3::Zero()};
    Vec3 oriented_sum[2] = {Vec3::Zero(), Vec3::Zero()};
    std::size_t count[2] = {0, 0};
    for (std::size_t r = 0; r < m; ++r) {
      const std::size_t a = r == 0 ? k : r - 1;
      const int g = group[a];
      if (count[g] >= settings.face_points)
        continue;
      const Vec3& v = normal_at(a);
      face[g] += count[g] > 0 && v.dot(face[g]) < 0 ? Vec3(-v) : v;
      oriented_sum[g] += v;
      centroid[g] += a == k ? Vec3::Zero() : Vec3(cloud.local[nbr[a]] - pi);
      ++count[g];
      chosen.push_back(a);
    }
    if (count[0] < 3 || count[1] < 3 || !(face[0].norm() > 0) || !(face[1].norm() > 0))
      return;
    for (int g = 0; g < 2; ++g) {
      face[g].normalize();
      centroid[g] /= double(count[g]);
    }
    const double c01 = face[0].dot(face[1]);
    if (!(std::abs(c01) < cos_min))
      return;
    // each group one face, in 3-D, over the points that gave its plane: the split
    // above sees the normals in the plane they span, where two faces that differ
    // across it (a thin part's two sides beside a third face) look like one
    double spread = 0;
    for (const std::size_t a : chosen) {
      const double c = normal_at(a).dot(face[group[a]]);
      spread += 1.0 - c * c;
    }
    if (!(std::sqrt(1.0 - c01 * c01) > settings.face_ratio * std::sqrt(spread / double(count[0] + count[1]))))
      return;
    // the line where the planes meet: x0 + λ u, x0 the point of both planes nearest p_i
    const Vec3 u = face[0].cross(face[1]).normalized();
    const double d0 = face[0].dot(centroid[0]), d1 = face[1].dot(centroid[1]);
    const double det = 1.0 - c01 * c01;
    const Vec3 x0 = ((d0 - c01 * d1) / det) * face[0] + ((d1 - c01 * d0) / det) * face[1];
    const double to_line = (x0 - x0.dot(u) * u).norm(); // p_i is the origin
    Vec3 across[2]; // in each plane, away from the line towards the face's points
    for (int g = 0; g < 2; ++g) {
      across[g] = u.cross(face[g]);
      if (across[g].dot(centroid[g] - x0) < 0)
        across[g] = -across[g];
    }
    if (!(across[0].dot(across[1]) < cos_opening))
      return; // a thin wedge, not a crease
    double dist[2];
    for (int g = 0; g < 2; ++g) {
      const double d = g == 0 ? d0 : d1;
      const Vec3 projection = d * face[g]; // of p_i onto plane g
      dist[g] = (projection - x0).dot(across[g]) >= 0 ? std::abs(d) : to_line;
    }
    const int own = dist[1] < dist[0] || (dist[1] == dist[0] && std::abs(d1) < std::abs(d0)) ? 1 : 0;
    // oriented like most of the face's points: at a 90° edge n_i may say nothing
    // about the orientation of the other face, which the point may join
    const Vec3& f = face[own];
    const double sign = f.dot(oriented_sum[own]) != 0 ? f.dot(oriented_sum[own]) : f.dot(normals[i]);
    next[i] = sign < 0 ? Vec3(-f) : f;
    other[i] = face[1 - own];
  });
  normals.swap(next);
  // `other` is non-zero exactly at the crease points
  return std::size_t(std::count_if(other.begin(), other.end(), [](const Vec3& o) { return o.squaredNorm() > 0; }));
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_CREASE_NORMALS_H
