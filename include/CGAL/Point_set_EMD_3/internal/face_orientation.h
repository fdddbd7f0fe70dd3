// SPDX-License-Identifier: GPL-3.0-or-later
//
// Orientation of whole faces by their positions, a step of `feature_aware_normals()`.
// A spanning tree orients each face consistently, but where it steps across an edge
// whose normals turn by more than 90° (a thin part's sharp end: the wedge's 30° apex)
// it turns the far face inward. Here the points are grouped into faces, the large
// faces are oriented against each other by the positions of their points near their
// common edges, and the other points are oriented from them again (measurements:
// benchmark/README.md, "Orienting whole faces by their positions (fourteenth session)").

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_FACE_ORIENTATION_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_FACE_ORIENTATION_H

#include <CGAL/Point_set_EMD_3/internal/point_cloud.h>

#include <CGAL/number_type_config.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <queue>
#include <unordered_map>
#include <utility>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// The settings of `orient_faces_by_positions()`, as measured.
struct Face_orientation_settings
{
  std::size_t neighbors = 12;    ///< nearest neighbours that grow the faces and give the evidence
  double edge_angle = 15;        ///< degrees, at most, between a joining point's normal and its neighbour's
  double mean_angle = 25;        ///< degrees, at most, between a joining point's normal and the face's mean
  double offset_noise = 2.5;     ///< a joining point's offsets: at most this many σ̂ ...
  double offset_spacing = 1.0;   ///< ... or this many nearest-neighbour distances, whichever is larger
  std::size_t plane_points = 10; ///< from this size on, the offset from the face's plane counts too
  std::size_t large_face = 200;  ///< points of a face whose orientation is decided by the evidence
  std::size_t min_pairs = 10;    ///< neighbour pairs across two large faces for any evidence
  double min_z = 8;              ///< both mean offsets above this many standard errors for the evidence to count (4 reversed half the octahedron at σ = 2 h)
  double min_offset = 0.3;       ///< both mean offsets above this many nearest-neighbour distances ...
  double parallel_angle = 60;    ///< ... or, between faces whose lines lie within this many degrees,
  double parallel_offset = 2;    ///< this many times a joining point's offset bound
  double perpendicular = 0.2;    ///< a flip does not count between faces whose mean normals' |cos| is below this (the prism's caps and sides read flipped at σ = 3 h)
};

/// Orients the faces of `normals` (unit, oriented by a spanning tree) by the positions
/// of `cloud`, over the `neighbors` nearest neighbours of `nb`; `noise` is the plane-fit
/// σ̂. Returns the number of normals reversed; 0 leaves `normals` as they were. The
/// offset bound is the larger of `offset_noise` σ̂ and `offset_spacing` times the mean
/// nearest-neighbour distance; a face is large from `large_face` points on.
///
/// 1. Faces, grown in index order: a neighbour joins if its normal lies within
///    `edge_angle` of the point's and `mean_angle` of the face's mean, and within the
///    offset bound of the point's tangent plane and (from `plane_points` on) of the
///    face's plane (its mean normal through its centroid).
/// 2. Evidence across two large faces a and b with `min_pairs` neighbour pairs or more:
///    the mean offset of b's points from a's plane and of a's points from b's plane.
///    Consistent normals make both negative at a convex edge and both positive at a
///    concave one; a flipped face makes their signs differ. Evidence counts when both
///    means exceed `min_z` times their standard errors (a pseudo z-score: a point is
///    counted once per neighbour across, so the pairs are not independent; the
///    threshold was set by measurement) and exceed `min_offset` nearest-neighbour
///    distances (between faces whose lines lie within `parallel_angle`,
///    `parallel_offset` times the offset bound, since there the growth itself drew the
///    border); a flip counts only between faces whose mean normals' |cos| is at least
///    `perpendicular`. Otherwise the pair keeps the tree's orientation. Means per side,
///    from the faces' planes: per-pair products read pieces of one plane as flipped,
///    and offsets from each point's tangent plane read a rounded convex edge as
///    concave from its blended normals (benchmark/README.md, the two sections on
///    orienting faces).
/// 3. A spanning forest of the large faces, counting links first, strongest first (each
///    link's weight the smaller pseudo z-score, at most the square root of its pairs,
///    so that a few pairs cannot outweigh many), then the others at a negligible
///    weight; each component keeps its largest face as it is.
/// 4. If no large face is reversed, nothing changes. Otherwise the large faces are
///    reversed as decided, the other points that their nearest-neighbour lists reach
///    take their orientation from them by a spanning tree over weights 1 - |n_i·n_j|
///    (as in `orient_normals_by_spanning_tree()`, grown from every large face at once;
///    points it does not reach keep theirs), and the whole cloud is reversed if the
///    highest point's normal then points down (the convention of that tree).
inline std::size_t orient_faces_by_positions(const Local_points& cloud, const Neighborhood& nb,
                                             std::vector<Vec3>& normals, double noise,
                                             const Face_orientation_settings& settings = Face_orientation_settings())
{
  const std::size_t n = cloud.size(), kr = (std::min)(nb.k, settings.neighbors);
  if (n < 2 || kr == 0)
    return 0;
  double spacing = 0; // the mean nearest-neighbour distance
  for (std::size_t i = 0; i < n; ++i)
    spacing += (cloud.local[nb.neighbors(i)[0]] - cloud.local[i]).norm();
  spacing /= double(n);
  const double cos_edge = std::cos(settings.edge_angle * CGAL_PI / 180.0);
  const double cos_mean = std::cos(settings.mean_angle * CGAL_PI / 180.0);
  const double max_offset = (std::max)(settings.offset_noise * noise, settings.offset_spacing * spacing);

  // 1. faces
  const std::size_t none = std::size_t(-1);
  std::vector<std::size_t> face(n, none), size, queue;
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (face[seed] != none)
      continue;
    const std::size_t f = size.size();
    Vec3 normal_sum = normals[seed], point_sum = cloud.local[seed];
    face[seed] = f;
    queue.assign(1, seed);
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const std::size_t i = queue[head];
      const Vec3 mean = normal_sum.normalized();
      for (std::size_t a = 0; a < kr; ++a) {
        const std::size_t j = nb.neighbors(i)[a];
        if (face[j] != none || normals[i].dot(normals[j]) < cos_edge || mean.dot(normals[j]) < cos_mean ||
            std::abs(normals[i].dot(cloud.local[j] - cloud.local[i])) > max_offset)
          continue;
        if (queue.size() >= settings.plane_points &&
            std::abs(mean.dot(cloud.local[j] - point_sum / double(queue.size()))) > max_offset)
          continue;
        point_sum += cloud.local[j];
        face[j] = f;
        normal_sum += normals[j];
        queue.push_back(j);
      }
    }
    size.push_back(queue.size());
  }
  std::vector<std::size_t> large_index(size.size(), none), large;
  for (std::size_t f = 0; f < size.size(); ++f)
    if (size[f] >= settings.large_face) {
      large_index[f] = large.size();
      large.push_back(f);
    }
  const std::size_t m = large.size();
  if (m < 2)
    return 0;

  // 2. evidence across pairs of large faces (a < b)
  struct Evidence
  {
    double ab = 0, ab2 = 0, ba = 0, ba2 = 0, count = 0;
  };
  std::vector<Vec3> mean(m, Vec3::Zero()), centroid(m, Vec3::Zero()); // the large faces' planes
  for (std::size_t i = 0; i < n; ++i)
    if (large_index[face[i]] != none) {
      mean[large_index[face[i]]] += normals[i];
      centroid[large_index[face[i]]] += cloud.local[i];
    }
  for (std::size_t f = 0; f < m; ++f) {
    mean[f].normalize();
    centroid[f] /= double(size[large[f]]);
  }
  std::unordered_map<std::uint64_t, Evidence> evidence; // by a m + b; few pairs of faces meet
  const std::uint64_t mm = std::uint64_t(m);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t fi = large_index[face[i]];
    if (fi == none)
      continue;
    for (std::size_t a = 0; a < kr; ++a) {
      const std::size_t j = nb.neighbors(i)[a], fj = large_index[face[j]];
      if (fj == none || fj == fi)
        continue;
      const double oi = mean[fi].dot(cloud.local[j] - centroid[fi]); // j from i's face's plane
      const double oj = mean[fj].dot(cloud.local[i] - centroid[fj]);
      Evidence& e = evidence[std::uint64_t((std::min)(fi, fj)) * mm + std::uint64_t((std::max)(fi, fj))];
      const double ab = fi < fj ? oi : oj, ba = fi < fj ? oj : oi;
      e.ab += ab;
      e.ab2 += ab * ab;
      e.ba += ba;
      e.ba2 += ba * ba;
      e.count += 1;
    }
  }

  // 3. a spanning forest, strongest evidence first
  struct Link
  {
    double weight;
    std::size_t a, b;
    bool reverse;
  };
  const double cos_parallel = std::cos(settings.parallel_angle * CGAL_PI / 180.0);
  std::vector<Link> links;
  for (const auto& entry : evidence) {
    const std::size_t a = std::size_t(entry.first / mm), b = std::size_t(entry.first % mm);
    const Evidence& e = entry.second;
    if (e.count < double(settings.min_pairs))
      continue;
    const double c = e.count, mab = e.ab / c, mba = e.ba / c;
    const double sab = std::sqrt((std::max)(0.0, e.ab2 / c - mab * mab) / c);
    const double sba = std::sqrt((std::max)(0.0, e.ba2 / c - mba * mba) / c);
    const double z = (std::min)(std::abs(mab) / (std::max)(sab, 1e-300), std::abs(mba) / (std::max)(sba, 1e-300));
    const double cos_ab = std::abs(mean[a].dot(mean[b]));
    const double least = cos_ab > cos_parallel ? settings.parallel_offset * max_offset : settings.min_offset * spacing;
    const bool flipped = mab * mba < 0;
    const bool counts = z > settings.min_z && (std::min)(std::abs(mab), std::abs(mba)) > least &&
                        !(flipped && cos_ab < settings.perpendicular);
    links.push_back({counts ? (std::min)(z, std::sqrt(c)) : 1e-9 * c, a, b, counts && flipped});
  }
  std::sort(links.begin(), links.end(), [](const Link& x, const Link& y) {
    return x.weight != y.weight ? x.weight > y.weight : (x.a != y.a ? x.a < y.a : x.b < y.b);
  });
  std::vector<std::size_t> parent(m);
  std::vector<char> parity(m, 0); // reversed relative to the parent
  for (std::size_t f = 0; f < m; ++f)
    parent[f] = f;
  const auto find = [&](std::size_t x, char& p) {
    p = 0;
    for (; parent[x] != x; x = parent[x])
      p ^= parity[x];
    return x;
  };
  for (const Link& l : links) {
    char pa, pb;
    const std::size_t ra = find(l.a, pa), rb = find(l.b, pb);
    if (ra != rb) {
      parent[ra] = rb;
      parity[ra] = char(pa ^ pb ^ (l.reverse ? 1 : 0));
    }
  }
  std::vector<std::size_t> largest(m, none);
  std::vector<char> to_root(m);
  for (std::size_t f = 0; f < m; ++f) {
    const std::size_t r = find(f, to_root[f]);
    if (largest[r] == none || size[large[f]] > size[large[largest[r]]])
      largest[r] = f;
  }
  std::vector<char> reverse(m);
  bool any = false;
  for (std::size_t f = 0; f < m; ++f) {
    char p;
    reverse[f] = char(to_root[f] != to_root[largest[find(f, p)]]);
    any = any || reverse[f];
  }
  if (!any)
    return 0;

  // 4. the large faces as decided, the other points from them
  std::size_t reversed = 0;
  std::vector<char> done(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t f = large_index[face[i]];
    if (f == none)
      continue;
    if (reverse[f]) {
      normals[i] = -normals[i];
      ++reversed;
    }
    done[i] = 1;
  }
  typedef std::pair<float, std::pair<std::size_t, std::size_t>> Step; // weight, (from, to)
  std::priority_queue<Step, std::vector<Step>, std::greater<Step>> steps;
  const auto push_steps = [&](std::size_t i) {
    for (std::size_t a = 0; a < kr; ++a) {
      const std::size_t j = nb.neighbors(i)[a];
      if (!done[j])
        steps.push({float(1.0 - std::abs(normals[i].dot(normals[j]))), {i, j}});
    }
  };
  for (std::size_t i = 0; i < n; ++i)
    if (done[i])
      push_steps(i);
  while (!steps.empty()) {
    const std::size_t i = steps.top().second.first, j = steps.top().second.second;
    steps.pop();
    if (done[j])
      continue;
    done[j] = 1;
    if (normals[i].dot(normals[j]) < 0) {
      normals[j] = -normals[j];
      ++reversed;
    }
    push_steps(j);
  }
  std::size_t top = 0;
  for (std::size_t i = 1; i < n; ++i)
    if (cloud.local[i].z() > cloud.local[top].z())
      top = i;
  if (normals[top].z() < 0) {
    for (Vec3& v : normals)
      v = -v;
    reversed = n - reversed;
  }
  return reversed;
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_FACE_ORIENTATION_H
