// SPDX-License-Identifier: GPL-3.0-or-later
//
// The two sides of a thin sheet, for the feature-aware operator: a spanning tree
// orients both sides of a sheet a few spacings thick alike, so the normal factor
// of the Laplacian cannot cut the far side out of a row. This test finds the
// points that see a second layer of points close along their normal and points
// their normals away from it (benchmark/README.md, "Thin sheets without normals
// (bb138a3)").

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_SHEET_ORIENTATION_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_SHEET_ORIENTATION_H

#include <CGAL/Point_set_EMD_3/exceptions.h>
#include <CGAL/Point_set_EMD_3/internal/coincident_points.h>
#include <CGAL/Point_set_EMD_3/internal/concurrency.h>
#include <CGAL/Point_set_EMD_3/internal/feature_normals.h>
#include <CGAL/Point_set_EMD_3/internal/point_cloud.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// The offsets along n_i of the `count` neighbours of like normal (|n_i·n_j| > 0.9)
/// nearest to point i along its tangent plane.
inline void tangential_offsets(const Local_points& cloud, const Neighborhood& nb, const std::vector<Vec3>& normals,
                               std::size_t i, std::size_t count, std::vector<double>& off)
{
  const Vec3& ni = normals[i];
  thread_local std::vector<std::pair<double, double>> near; // (tangential², offset)
  near.clear();
  for (std::size_t a = 0; a < nb.k; ++a) {
    const std::size_t j = nb.neighbors(i)[a];
    if (std::abs(ni.dot(normals[j])) <= 0.9)
      continue;
    const Vec3 d = cloud.local[j] - cloud.local[i];
    const double o = ni.dot(d);
    near.emplace_back(d.squaredNorm() - o * o, o);
  }
  const std::size_t c = std::min(count, near.size());
  std::partial_sort(near.begin(), near.begin() + std::ptrdiff_t(c), near.end());
  off.clear();
  for (std::size_t a = 0; a < c; ++a)
    off.push_back(near[a].second);
}

/// The noise about a layer, where a second layer may lie on one side: for each
/// point, the RMS deviation from the level of its layer over the side with the
/// smaller one, among its `count` nearest neighbours of like normal along the
/// tangent plane; the median over the points.
template <typename ConcurrencyTag>
double one_sided_noise(const Local_points& cloud, const Neighborhood& nb, const std::vector<Vec3>& normals,
                       double bandwidth, std::size_t count = 16)
{
  const std::size_t n = cloud.size();
  std::vector<double> r(n);
  for_each_index<ConcurrencyTag>(0, n, [&](std::size_t i) {
    thread_local std::vector<double> off;
    tangential_offsets(cloud, nb, normals, i, count, off);
    const double l = sheet_level(off, bandwidth);
    double su = 0, sd = 0, cu = 0, cd = 0;
    for (double o : off) {
      const double d = o - l;
      if (d > 0) { su += d * d; cu += 1; }
      else { sd += d * d; cd += 1; }
    }
    const double u = cu > 0 ? su / cu : 0, dn = cd > 0 ? sd / cd : 0;
    r[i] = std::min(u, dn);
  });
  if (n == 0)
    return 0;
  std::nth_element(r.begin(), r.begin() + std::ptrdiff_t(n / 2), r.end());
  return std::sqrt(r[n / 2]);
}

/// Union-find over point indices, with path halving.
struct Point_components
{
  std::vector<std::size_t> parent;
  explicit Point_components(std::size_t n) : parent(n)
  {
    for (std::size_t i = 0; i < n; ++i)
      parent[i] = i;
  }
  std::size_t find(std::size_t x)
  {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  }
  void join(std::size_t a, std::size_t b)
  {
    a = find(a);
    b = find(b);
    if (a != b)
      parent[a] = b;
  }
};

/// The sides of the thin sheets: for each point of a region where two layers of
/// points lie a few σ apart along the normal, `normals[i]` or its opposite,
/// pointing away from the other layer; zero elsewhere. `gap` is the offset beyond
/// which a neighbour counts as another layer (1.2 σ̂ in the caller).
///
/// 1. Score: over the 16 neighbours of like normal nearest to point i along its
///    tangent plane, the level of the point's own layer (`sheet_level()`) and
///    (b - a) / (b + a + 3), a and b the numbers more than `gap` above and below it.
///    Averaged twice over the point's own layer (neighbours within `gap` of its level).
/// 2. Decision: where the average exceeds 0.25 in size and the layer it points to
///    agrees (the mean score there, taken along n_i, has the opposite sign and
///    exceeds 0.25 too). A single noisy surface has as many neighbours beyond the
///    gap on either side, and a chance excess is not seen back from the points there.
/// 3. Components of decided points (linked within a layer, sides agreeing) under
///    100 points are dropped: chance decisions under heavy noise come in patches.
/// 4. Growth: an undecided point whose decided neighbours in its layer agree
///    (at least 3, a quarter of the layer, 80 % one way) takes their side.
/// 5. Every point with at least 3 decided neighbours on each side is assigned to
///    the layer on its side of their mid-level (the mean offset of its neighbours
///    of like normal): a point that the noise carried towards the middle belongs
///    to neither layer by its neighbourhood alone.
template <typename ConcurrencyTag>
std::vector<Vec3> detect_sheet_sides(const Local_points& cloud, const Neighborhood& nb, const std::vector<Vec3>& normals,
                                     double gap)
{
  const double threshold = 0.25;
  const std::size_t min_component = 100;
  const std::size_t n = cloud.size(), k = nb.k;
  std::vector<Vec3> sides(n, Vec3::Zero());
  if (n == 0 || k == 0 || !(gap > 0))
    return sides;
  const auto like = [&](std::size_t i, std::size_t j) { return std::abs(normals[i].dot(normals[j])) > 0.9; };
  const auto offset = [&](std::size_t i, std::size_t j) { return normals[i].dot(cloud.local[j] - cloud.local[i]); };

  // 1. scores
  std::vector<double> score(n, 0.0), level(n, 0.0);
  for_each_index<ConcurrencyTag>(0, n, [&](std::size_t i) {
    thread_local std::vector<double> off;
    tangential_offsets(cloud, nb, normals, i, 16, off);
    const double l = sheet_level(off, 0.75 * gap);
    double above = 0, below = 0;
    for (double o : off) {
      if (o - l > gap)
        above += 1;
      else if (o - l < -gap)
        below += 1;
    }
    level[i] = l;
    score[i] = (below - above) / (below + above + 3.0);
  });
  // The sum and count, over the neighbours j of like normal whose offset from the
  // level of point i, times `side`, lies in (lo, hi], of score[j] taken along n_i.
  const auto score_sum = [&](std::size_t i, double side, double lo, double hi, double& count) {
    double sum = 0;
    count = 0;
    for (std::size_t a = 0; a < k; ++a) {
      const std::size_t j = nb.neighbors(i)[a];
      if (!like(i, j))
        continue;
      const double o = side * (offset(i, j) - level[i]);
      if (o > lo && o <= hi) {
        sum += normals[i].dot(normals[j]) > 0 ? score[j] : -score[j];
        count += 1;
      }
    }
    return sum;
  };
  std::vector<double> next(n);
  for (int it = 0; it < 2; ++it) {
    for_each_index<ConcurrencyTag>(0, n, [&](std::size_t i) {
      double count = 0;
      const double sum = score_sum(i, 1.0, std::nextafter(-gap, -std::numeric_limits<double>::infinity()), gap, count);
      next[i] = (score[i] + sum) / (1.0 + count);
    });
    score.swap(next);
  }

  // 2. decisions
  for_each_index<ConcurrencyTag>(0, n, [&](std::size_t i) {
    const double s = score[i];
    if (!(std::abs(s) > threshold))
      return;
    const double side = s > 0 ? 1.0 : -1.0; // the other layer lies towards -side n_i
    double count = 0;
    const double far = score_sum(i, -side, gap, std::numeric_limits<double>::infinity(), count);
    if (count >= 3 && -side * far / count > threshold)
      sides[i] = side * normals[i];
  });
  const auto decided = [&](std::size_t i) { return sides[i].squaredNorm() > 0; };
  const auto in_layer = [&](std::size_t i, std::size_t j) { return std::abs(offset(i, j) - level[i]) <= gap; };

  // 3. small components dropped
  Point_components components(n);
  for (std::size_t i = 0; i < n; ++i)
    if (decided(i))
      for (std::size_t a = 0; a < k; ++a) {
        const std::size_t j = nb.neighbors(i)[a];
        if (sides[j].dot(sides[i]) > 0.9 && in_layer(i, j))
          components.join(i, j);
      }
  std::vector<std::size_t> size(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (decided(i))
      ++size[components.find(i)];
  for (std::size_t i = 0; i < n; ++i)
    if (decided(i) && size[components.find(i)] < min_component)
      sides[i] = Vec3::Zero();

  // 4. growth
  std::vector<Vec3> grown;
  for (int it = 0; it < 10; ++it) {
    grown = sides;
    std::atomic<std::size_t> changed(0);
    for_each_index<ConcurrencyTag>(0, n, [&](std::size_t i) {
      if (decided(i))
        return;
      const Vec3& ni = normals[i];
      double plus = 0, minus = 0, layer = 0;
      for (std::size_t a = 0; a < k; ++a) {
        const std::size_t j = nb.neighbors(i)[a];
        if (!like(i, j) || !in_layer(i, j))
          continue;
        layer += 1;
        const double d = ni.dot(sides[j]);
        if (d > 0)
          plus += 1;
        else if (d < 0)
          minus += 1;
      }
      const double votes = plus + minus;
      if (votes >= 3 && votes >= 0.25 * layer && std::max(plus, minus) >= 0.8 * votes) {
        grown[i] = plus > minus ? ni : Vec3(-ni);
        ++changed;
      }
    });
    sides.swap(grown);
    if (changed == 0)
      break;
  }

  // 5. each point of a two-layer region to the layer on its side of the mid-level
  grown = sides;
  for_each_index<ConcurrencyTag>(0, n, [&](std::size_t i) {
    const Vec3& ni = normals[i];
    double up = 0, down = 0, sum = 0, count = 0;
    for (std::size_t a = 0; a < k; ++a) {
      const std::size_t j = nb.neighbors(i)[a];
      if (!like(i, j))
        continue;
      sum += offset(i, j);
      count += 1;
      const double d = ni.dot(sides[j]);
      if (d > 0)
        up += 1;
      else if (d < 0)
        down += 1;
    }
    if (up >= 3 && down >= 3)
      grown[i] = sum / count < 0 ? ni : Vec3(-ni);
  });
  sides.swap(grown);
  return sides;
}

/// Orients each normal like its sheet side, where one is given and the two are not
/// close to perpendicular; returns how many normals were flipped.
inline std::size_t orient_like_sheet_sides(std::vector<Vec3>& normals, const std::vector<Vec3>& sides)
{
  std::size_t flipped = 0;
  for (std::size_t i = 0; i < normals.size() && i < sides.size(); ++i)
    if (normals[i].dot(sides[i]) < -0.5 * sides[i].norm()) {
      normals[i] = -normals[i];
      ++flipped;
    }
  return flipped;
}

/// The sheet sides of a decomposition without the user's normals, and `normals` oriented
/// along them. `earlier` is an earlier decomposition's `sheet_sides()` over the
/// `input_size` input points (empty: it found none), or null to detect them here;
/// `plane_noise` is `plane_fit_noise()`, and `least_noise` the least noise level
/// (`noise_floor()`).
template <typename ConcurrencyTag>
std::vector<Vec3> sheet_sides_of_pass(const Local_points& cloud, const Neighborhood& nb, const Coincident_points& coincident,
                                      std::vector<Vec3>& normals, const std::vector<Vec3>* earlier,
                                      std::size_t input_size, double plane_noise, double least_noise)
{
  std::vector<Vec3> sides;
  if (earlier) {
    if (!earlier->empty()) {
      if (earlier->size() != input_size)
        throw Invalid_input("sheet_sides must hold one vector per point, or none");
      for (const Vec3& v : *earlier)
        if (!v.allFinite())
          throw Invalid_input("sheet_sides has a vector that is not finite");
      sides = coincident.compact(std::vector<Vec3>(*earlier));
    }
  } else {
    // σ̂ for the gap: the one-sided noise, which the other layer does not widen as
    // it widens sheet_noise() (measurements: benchmark/README.md, "Thin sheets
    // without normals (bb138a3)").
    const double sigma = (std::max)(one_sided_noise<ConcurrencyTag>(cloud, nb, normals, 1.5 * plane_noise), least_noise);
    sides = detect_sheet_sides<ConcurrencyTag>(cloud, nb, normals, 1.2 * sigma);
  }
  orient_like_sheet_sides(normals, sides);
  return sides;
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_SHEET_ORIENTATION_H
