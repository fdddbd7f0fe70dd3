// SPDX-License-Identifier: GPL-3.0-or-later
//
// The last step of the feature-aware reconstruction: reconstructed points are made
// consistent with the faces that meet at a sharp edge. Near a convex edge the solid
// lies below both faces, near a concave one below either; a point left on the
// wrong side of a neighbouring face (beyond the edge, or nearer to the other face
// than to its own) is projected onto that face's plane.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_FEATURE_SNAPPING_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_FEATURE_SNAPPING_H

#include <CGAL/Point_set_EMD_3/internal/concurrency.h>
#include <CGAL/Point_set_EMD_3/internal/point_cloud.h>

#include <Eigen/Core>

#include <cmath>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// The snapping's constants: a neighbour belongs to another face when its normal
/// differs from the point's by more than `snapping_angle`, and a face counts with
/// at least `snapping_min_group` such neighbours.
constexpr double snapping_angle_degrees = 30.0;
constexpr std::size_t snapping_min_group = 6;

/// cos(snapping angle), computed in one place so that the row filter and the
/// snapping compare against the same value.
inline double snapping_cos()
{
  return std::cos(snapping_angle_degrees * CGAL_PI / 180.0);
}

/// A neighbour with normal product `d` (with cos(snapping angle) `c`) on another
/// face: neither on the point's own face nor on the far side of a thin sheet.
inline bool on_other_face(double d, double c)
{
  return !(d > c) && !(d < -0.5);
}

/// The rows of the neighbourhoods the snapping can use: those of the points with at
/// least `snapping_min_group` neighbours on other faces (normals more than the
/// snapping angle away, and not nearly opposite). Every other point keeps its
/// position in `snap_to_neighbor_faces()`, so only these rows are kept; away from
/// edges that is most points, and the lists are the largest arrays alive in the
/// envelope solves.
struct Snapping_neighborhood
{
  std::vector<Neighbor_index> point; ///< the point of each kept row
  Neighborhood rows; ///< the kept rows, in the order of `point`
};

inline Snapping_neighborhood snapping_neighborhood(const Neighborhood& nb, const std::vector<Vec3>& normals)
{
  const double c = snapping_cos();
  Snapping_neighborhood out;
  out.rows.k = nb.k;
  for (std::size_t i = 0; i < nb.size(); ++i) {
    std::size_t others = 0;
    for (std::size_t a = 0; a < nb.k; ++a) {
      const double d = normals[i].dot(normals[nb.neighbors(i)[a]]);
      others += on_other_face(d, c) ? 1 : 0;
    }
    if (others < snapping_min_group)
      continue;
    out.point.push_back(Neighbor_index(i));
    out.rows.index.insert(out.rows.index.end(), nb.neighbors(i), nb.neighbors(i) + nb.k);
  }
  out.point.shrink_to_fit();
  out.rows.index.shrink_to_fit();
  return out;
}

/// Face consistency of the points `points` (with their oriented normals) over the
/// neighbourhoods `snb`. The neighbours whose normals differ from point i's by more
/// than the snapping angle are grouped greedily into other faces (normals within
/// that angle of the group's first; nearly opposite normals, the other side of a
/// thin sheet, are left out). A group of at least `snapping_min_group` points
/// defines a plane: its mean normal m, at the mean offset of its points. The edge is
/// convex if the group lies below i's tangent plane on average. With v the signed
/// distance of p_i to the group's plane and v_own the mean offset of p_i from its
/// own face's points along n_i, p_i is moved by -v m when
/// - convex: v > 0 (outside the other face), or v_own < 0 and v > v_own (inside
///   both, nearer to the other face);
/// - concave: v < 0, or v_own > 0 and v < v_own;
/// and |v| <= `max_move` (a move longer than that is not a correction of noise).
template <typename ConcurrencyTag>
std::vector<Vec3> snap_to_neighbor_faces(const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                                         const Snapping_neighborhood& snb, double max_move)
{
  const std::size_t k = snb.rows.k, min_group = snapping_min_group;
  const double c = snapping_cos();
  std::vector<Vec3> out = points;
  for_each_index<ConcurrencyTag>(0, snb.point.size(), [&](std::size_t row) {
    const std::size_t i = snb.point[row];
    const Neighbor_index* nbr = snb.rows.neighbors(row);
    const Vec3& ni = normals[i];
    const Vec3& pi = points[i];
    struct Group
    {
      Vec3 first, normal_sum;
      std::vector<std::size_t> members;
    };
    thread_local std::vector<Group> groups;
    groups.clear();
    double v_own = 0;
    std::size_t own = 0;
    for (std::size_t a = 0; a < k; ++a) {
      const std::size_t j = nbr[a];
      const double d = ni.dot(normals[j]);
      if (d > c) {
        v_own += ni.dot(pi - points[j]);
        ++own;
        continue;
      }
      if (!on_other_face(d, c))
        continue;
      Group* g = nullptr;
      for (Group& h : groups)
        if (h.first.dot(normals[j]) > c) {
          g = &h;
          break;
        }
      if (!g) {
        groups.push_back(Group{normals[j], Vec3::Zero(), {}});
        g = &groups.back();
      }
      g->members.push_back(j);
      g->normal_sum += normals[j];
    }
    if (own > 0)
      v_own /= double(own);
    Vec3 p = pi;
    for (const Group& g : groups) {
      if (g.members.size() < min_group)
        continue;
      const Vec3 m = g.normal_sum.normalized();
      double v = 0, below = 0;
      for (std::size_t j : g.members) {
        v += m.dot(p - points[j]);
        below += ni.dot(points[j] - pi);
      }
      v /= double(g.members.size());
      if (!(std::abs(v) <= max_move))
        continue;
      const bool convex = below < 0;
      const bool wrong_side = convex ? v > 0 : v < 0;
      const bool nearer = own >= min_group && (convex ? (v_own < 0 && v > v_own) : (v_own > 0 && v < v_own));
      if (wrong_side || nearer)
        p -= v * m;
    }
    out[i] = p;
  });
  return out;
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_FEATURE_SNAPPING_H
