// SPDX-License-Identifier: GPL-3.0-or-later
//
// CAD-like test shapes with exact ground truth, shared by the denoising test and
// the denoising-quality benchmark.
//
// A shape is a set of surface patches (planar regions bounded by segments and
// circular arcs, cylindrical patches, a sphere), the curves along which they meet
// at a sharp angle, and an inside predicate of the solid. Every distance below is
// exact: a planar region's distance is that of the in-plane projection when it
// falls inside the region and otherwise that of the boundary curves; a cylindrical
// patch's is the radial distance when the projection falls inside its angular and
// axial range, and otherwise that of its boundary arcs and segments. Points are
// sampled uniformly at random by area with `EMD_test::Random`, so a seed gives the
// same cloud on every platform.

#ifndef EMD_TEST_CAD_SHAPES_H
#define EMD_TEST_CAD_SHAPES_H

#include "EMD_test_shapes.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace EMD_test {
namespace cad {

typedef Eigen::Vector2d V2;
typedef Eigen::Vector3d V3;

const double inf = std::numeric_limits<double>::infinity();

/// Angle t reduced to [a, a + 2π).
inline double angle_from(double t, double a)
{
  double d = std::fmod(t - a, 2.0 * pi);
  if (d < 0)
    d += 2.0 * pi;
  return a + d;
}

inline double segment_distance(const V3& p, const V3& a, const V3& b)
{
  const V3 ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

/// A planar curve: a segment from `a` to `b`, or an arc of centre `c`, radius `r`,
/// from angle `t0` over the signed sweep `dt` (|dt| <= 2π).
struct Curve2
{
  bool arc = false;
  V2 a, b, c;
  double r = 0, t0 = 0, dt = 0;

  static Curve2 segment(const V2& a, const V2& b)
  {
    Curve2 s;
    s.a = a;
    s.b = b;
    return s;
  }
  static Curve2 circle_arc(const V2& c, double r, double t0, double dt)
  {
    Curve2 s;
    s.arc = true;
    s.c = c;
    s.r = r;
    s.t0 = t0;
    s.dt = dt;
    s.a = c + r * V2(std::cos(t0), std::sin(t0));
    s.b = c + r * V2(std::cos(t0 + dt), std::sin(t0 + dt));
    return s;
  }
  /// Start of the angular range and its (positive) length.
  double lo() const { return dt >= 0 ? t0 : t0 + dt; }
  bool covers(double t) const { return angle_from(t, lo()) <= lo() + std::abs(dt); }

  double distance(const V2& p) const
  {
    if (!arc) {
      const V2 ab = b - a;
      const double l2 = ab.squaredNorm();
      const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
      return (p - (a + t * ab)).norm();
    }
    const V2 q = p - c;
    if (q.squaredNorm() > 0 && covers(std::atan2(q.y(), q.x())))
      return std::abs(q.norm() - r);
    return std::min((p - a).norm(), (p - b).norm());
  }

  /// Crossings of the ray from p towards +x (for the even-odd inside test).
  int crossings(const V2& p) const
  {
    if (!arc) {
      if ((a.y() > p.y()) == (b.y() > p.y()))
        return 0;
      const double x = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      return x > p.x() ? 1 : 0;
    }
    const double dy = p.y() - c.y();
    if (std::abs(dy) >= r)
      return 0;
    const double dx = std::sqrt(r * r - dy * dy);
    int count = 0;
    for (double x : {c.x() - dx, c.x() + dx})
      if (x > p.x() && covers(std::atan2(dy, x - c.x())))
        ++count;
    return count;
  }

  /// ∮ (x dy - y dx) / 2 along the curve (Green), for the area of a loop.
  double area_term() const
  {
    if (!arc)
      return 0.5 * (a.x() * b.y() - b.x() * a.y());
    // x = cx + r cos t, y = cy + r sin t:  (x y' - y x') / 2 integrated over t
    const double t1 = t0 + dt;
    return 0.5 * (r * r * dt + c.x() * r * (std::sin(t1) - std::sin(t0)) - c.y() * r * (std::cos(t1) - std::cos(t0)));
  }

  V2 at(double s) const // s in [0, 1]
  {
    if (!arc)
      return a + s * (b - a);
    const double t = t0 + s * dt;
    return c + r * V2(std::cos(t), std::sin(t));
  }
};

typedef std::vector<Curve2> Loop;

/// A region of the plane: the points inside an odd number of its loops.
struct Region2
{
  std::vector<Loop> loops;

  bool inside(const V2& p) const
  {
    int count = 0;
    for (const Loop& loop : loops)
      for (const Curve2& c : loop)
        count += c.crossings(p);
    return count % 2 == 1;
  }
  double boundary_distance(const V2& p) const
  {
    double d = inf;
    for (const Loop& loop : loops)
      for (const Curve2& c : loop)
        d = std::min(d, c.distance(p));
    return d;
  }
  double area() const // loops oriented consistently: outer CCW, holes CW
  {
    double s = 0;
    for (const Loop& loop : loops)
      for (const Curve2& c : loop)
        s += c.area_term();
    return std::abs(s);
  }
  void bounds(V2& lo, V2& hi) const
  {
    lo = V2(inf, inf);
    hi = -lo;
    for (const Loop& loop : loops)
      for (const Curve2& c : loop)
        for (int i = 0; i <= 64; ++i) {
          const V2 q = c.at(i / 64.0);
          lo = lo.cwiseMin(q);
          hi = hi.cwiseMax(q);
        }
    if (!loops.empty()) { // arcs bulge between samples: pad a little
      const V2 pad = 0.01 * (hi - lo);
      lo -= pad;
      hi += pad;
    }
  }
};

/// The loop reversed (a hole, or the mirror image's orientation).
inline Loop reversed(const Loop& loop)
{
  Loop out;
  for (auto it = loop.rbegin(); it != loop.rend(); ++it) {
    if (it->arc)
      out.push_back(Curve2::circle_arc(it->c, it->r, it->t0 + it->dt, -it->dt));
    else
      out.push_back(Curve2::segment(it->b, it->a));
  }
  return out;
}

/// The loop mirrored by y -> -y (orientation reversed as well).
inline Loop mirrored_y(const Loop& loop)
{
  Loop out;
  for (auto it = loop.rbegin(); it != loop.rend(); ++it) {
    if (it->arc)
      out.push_back(Curve2::circle_arc(V2(it->c.x(), -it->c.y()), it->r,
                                       -(it->t0 + it->dt), it->dt));
    else
      out.push_back(Curve2::segment(V2(it->b.x(), -it->b.y()), V2(it->a.x(), -it->a.y())));
  }
  return out;
}

inline Loop polygon(const std::vector<V2>& v)
{
  Loop loop;
  for (std::size_t i = 0; i < v.size(); ++i)
    loop.push_back(Curve2::segment(v[i], v[(i + 1) % v.size()]));
  return loop;
}

inline Loop circle(const V2& c, double r) { return {Curve2::circle_arc(c, r, 0.0, 2.0 * pi)}; }

// ---------------------------------------------------------------------------
// Patches

struct Patch
{
  virtual ~Patch() = default;
  virtual double area() const = 0;
  virtual double distance(const V3& p) const = 0;
  /// Outward unit normal at the patch point closest to p.
  virtual V3 normal_near(const V3& p) const = 0;
  virtual void sample(Random& rng, V3& p, V3& n) const = 0;
};

/// A planar region: the points o + x u + y v with (x, y) in `region`; outward
/// normal u × v.
struct Planar_patch : Patch
{
  V3 o, u, v, n;
  Region2 region;
  double m_area = 0;
  V2 lo, hi;

  Planar_patch(const V3& o_, const V3& u_, const V3& v_, Region2 r)
    : o(o_), u(u_.normalized()), v(v_.normalized()), n(u.cross(v).normalized()), region(std::move(r))
  {
    m_area = region.area();
    region.bounds(lo, hi);
  }
  double area() const override { return m_area; }
  double distance(const V3& p) const override
  {
    const V3 q = p - o;
    const V2 xy(q.dot(u), q.dot(v));
    const double h = q.dot(n);
    if (region.inside(xy))
      return std::abs(h);
    const double d = region.boundary_distance(xy);
    return std::sqrt(h * h + d * d);
  }
  V3 normal_near(const V3&) const override { return n; }
  void sample(Random& rng, V3& p, V3& normal) const override
  {
    for (;;) {
      const V2 xy(rng.uniform(lo.x(), hi.x()), rng.uniform(lo.y(), hi.y()));
      if (region.inside(xy)) {
        p = o + xy.x() * u + xy.y() * v;
        normal = n;
        return;
      }
    }
  }
};

/// A patch of the cylinder of axis (c, a) and radius R: angles [t0, t0 + dt] about
/// the axis (measured from e1 towards a × e1), heights [z0, z1] along a. The
/// outward normal points away from the axis when `convex`, towards it otherwise.
struct Cylinder_patch : Patch
{
  V3 c, a, e1, e2;
  double R, t0, dt, z0, z1;
  bool convex;

  Cylinder_patch(const V3& c_, const V3& a_, const V3& e1_, double R_, double t0_, double dt_,
                 double z0_, double z1_, bool convex_)
    : c(c_), a(a_.normalized()), e1(e1_.normalized()), R(R_), t0(dt_ >= 0 ? t0_ : t0_ + dt_),
      dt(std::abs(dt_)), z0(z0_), z1(z1_), convex(convex_)
  {
    e2 = a.cross(e1);
  }
  bool full() const { return dt >= 2.0 * pi - 1e-12; }
  bool covers(double t) const { return full() || angle_from(t, t0) <= t0 + dt; }
  V3 at(double t, double z) const { return c + z * a + R * (std::cos(t) * e1 + std::sin(t) * e2); }
  double area() const override { return R * dt * (z1 - z0); }

  double distance(const V3& p) const override
  {
    const V3 q = p - c;
    const double z = q.dot(a), x = q.dot(e1), y = q.dot(e2);
    const double rho = std::hypot(x, y);
    const double t = std::atan2(y, x);
    const bool angular = rho > 0 && covers(t);
    if (angular && z >= z0 && z <= z1)
      return std::abs(rho - R);
    double d = inf;
    for (double zz : {z0, z1}) { // boundary arcs
      if (angular)
        d = std::min(d, std::hypot(rho - R, z - zz));
      else if (!full())
        d = std::min({d, (p - at(t0, zz)).norm(), (p - at(t0 + dt, zz)).norm()});
    }
    if (!full()) // boundary segments
      for (double tt : {t0, t0 + dt})
        d = std::min(d, segment_distance(p, at(tt, z0), at(tt, z1)));
    if (rho == 0)
      d = std::min(d, std::hypot(R, z < z0 ? z0 - z : (z > z1 ? z - z1 : 0.0)));
    return d;
  }
  V3 normal_near(const V3& p) const override
  {
    const V3 q = p - c;
    double t = std::atan2(q.dot(e2), q.dot(e1));
    if (!covers(t)) { // the nearer end of the angular range
      const double to_start = std::abs(std::remainder(t - t0, 2.0 * pi));
      const double to_end = std::abs(std::remainder(t - t0 - dt, 2.0 * pi));
      t = to_start < to_end ? t0 : t0 + dt;
    }
    const V3 radial = std::cos(t) * e1 + std::sin(t) * e2;
    return convex ? radial : V3(-radial);
  }
  void sample(Random& rng, V3& p, V3& n) const override
  {
    const double t = t0 + dt * rng.uniform();
    const double z = z0 + (z1 - z0) * rng.uniform();
    p = at(t, z);
    const V3 radial = std::cos(t) * e1 + std::sin(t) * e2;
    n = convex ? radial : V3(-radial);
  }
};

struct Sphere_patch : Patch
{
  V3 c;
  double R;
  Sphere_patch(const V3& c_, double R_) : c(c_), R(R_) {}
  double area() const override { return 4.0 * pi * R * R; }
  double distance(const V3& p) const override { return std::abs((p - c).norm() - R); }
  V3 normal_near(const V3& p) const override
  {
    const V3 q = p - c;
    return q.squaredNorm() > 0 ? V3(q.normalized()) : V3::UnitZ();
  }
  void sample(Random& rng, V3& p, V3& n) const override
  {
    const double z = rng.uniform(-1.0, 1.0), t = rng.uniform(0.0, 2.0 * pi);
    const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
    n = V3(s * std::cos(t), s * std::sin(t), z);
    p = c + R * n;
  }
};

// ---------------------------------------------------------------------------
// Sharp feature curves

/// A curve along which two patches meet at a sharp angle: a segment or a circular
/// arc. `convex` tells whether the solid's angle there is below 180°; `turn` is the
/// angle between the two patches' normals, in degrees.
struct Feature_curve
{
  bool arc = false;
  V3 a, b; // segment
  V3 c, axis, e1, e2; // arc: centre, axis, frame
  double R = 0, t0 = 0, dt = 0;
  bool convex = true;
  double turn = 90;

  static Feature_curve segment(const V3& a, const V3& b, bool convex, double turn)
  {
    Feature_curve f;
    f.a = a;
    f.b = b;
    f.convex = convex;
    f.turn = turn;
    return f;
  }
  static Feature_curve circle_arc(const V3& c, const V3& axis, const V3& e1, double R, double t0,
                                  double dt, bool convex, double turn)
  {
    Feature_curve f;
    f.arc = true;
    f.c = c;
    f.axis = axis.normalized();
    f.e1 = e1.normalized();
    f.e2 = f.axis.cross(f.e1);
    f.R = R;
    f.t0 = dt >= 0 ? t0 : t0 + dt;
    f.dt = std::abs(dt);
    f.convex = convex;
    f.turn = turn;
    return f;
  }
  double distance(const V3& p) const
  {
    if (!arc)
      return segment_distance(p, a, b);
    const V3 q = p - c;
    const double z = q.dot(axis), x = q.dot(e1), y = q.dot(e2);
    const double rho = std::hypot(x, y), t = std::atan2(y, x);
    const bool full = dt >= 2.0 * pi - 1e-12;
    if (rho > 0 && (full || angle_from(t, t0) <= t0 + dt))
      return std::hypot(rho - R, z);
    if (full)
      return std::hypot(R, z);
    const auto end = [&](double tt) { return c + R * (std::cos(tt) * e1 + std::sin(tt) * e2); };
    return std::min((p - end(t0)).norm(), (p - end(t0 + dt)).norm());
  }
  double length() const { return arc ? R * dt : (b - a).norm(); }
};

// ---------------------------------------------------------------------------
// Shapes

struct Shape
{
  std::string name;
  std::vector<std::shared_ptr<Patch>> patches;
  std::vector<Feature_curve> features;
  std::function<bool(const V3&)> inside;

  double area() const
  {
    double s = 0;
    for (const auto& p : patches)
      s += p->area();
    return s;
  }
  /// Exact unsigned distance to the surface; `closest`, if given, receives the
  /// index of the nearest patch.
  double distance(const V3& p, std::size_t* closest = nullptr) const
  {
    double d = inf;
    for (std::size_t i = 0; i < patches.size(); ++i) {
      const double di = patches[i]->distance(p);
      if (di < d) {
        d = di;
        if (closest)
          *closest = i;
      }
    }
    return d;
  }
  /// Signed distance: negative inside the solid.
  double signed_distance(const V3& p) const { return inside(p) ? -distance(p) : distance(p); }
  /// Distance to the nearest sharp feature curve (infinite without any); `nearest`,
  /// if given, receives its index.
  double feature_distance(const V3& p, std::size_t* nearest = nullptr) const
  {
    double d = inf;
    for (std::size_t i = 0; i < features.size(); ++i) {
      const double di = features[i].distance(p);
      if (di < d) {
        d = di;
        if (nearest)
          *nearest = i;
      }
    }
    return d;
  }
  V3 normal_near(const V3& p) const
  {
    std::size_t i = 0;
    distance(p, &i);
    return patches[i]->normal_near(p);
  }
  /// The expected mean nearest-neighbour distance of n points sampled at random
  /// by area: 0.5 sqrt(area / n) (Poisson sampling of a plane).
  double spacing(std::size_t n) const { return 0.5 * std::sqrt(area() / double(n)); }

  /// n points uniformly at random by area, with their exact normals.
  void sample(std::size_t n, std::uint64_t seed, std::vector<V3>& points,
              std::vector<V3>& normals) const
  {
    Random rng(seed);
    std::vector<double> cumulative;
    double s = 0;
    for (const auto& p : patches)
      cumulative.push_back(s += p->area());
    points.resize(n);
    normals.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double x = rng.uniform() * s;
      const std::size_t f = std::size_t(std::upper_bound(cumulative.begin(), cumulative.end(), x) -
                                        cumulative.begin());
      patches[std::min(f, patches.size() - 1)]->sample(rng, points[i], normals[i]);
    }
  }
};

/// A straight prism: the region bounded by the CCW `profile` (segments and arcs)
/// in the plane z = 0, extruded from z0 to z1. Sharp features: the vertical edges
/// at profile corners where the tangent turns, and both rims of the caps. `holes`
/// (CW loops) are cut out of the top cap only (something stands on them).
inline Shape extrusion(const std::string& name, const Loop& profile, double z0, double z1,
                       const std::vector<Loop>& top_holes = {})
{
  Shape s;
  s.name = name;
  const V3 ez = V3::UnitZ();
  for (const Curve2& c : profile) {
    if (c.arc) {
      s.patches.push_back(std::make_shared<Cylinder_patch>(V3(c.c.x(), c.c.y(), 0.0), ez, V3::UnitX(),
                                                           c.r, c.t0, c.dt, z0, z1, c.dt > 0));
    } else {
      const V2 d = c.b - c.a;
      Region2 rect;
      rect.loops.push_back(polygon({V2(0, 0), V2(d.norm(), 0), V2(d.norm(), z1 - z0), V2(0, z1 - z0)}));
      s.patches.push_back(std::make_shared<Planar_patch>(V3(c.a.x(), c.a.y(), z0), V3(d.x(), d.y(), 0.0),
                                                         ez, rect));
    }
  }
  Region2 top, bottom;
  top.loops.push_back(profile);
  for (const Loop& h : top_holes)
    top.loops.push_back(h);
  bottom.loops.push_back(mirrored_y(profile));
  s.patches.push_back(std::make_shared<Planar_patch>(V3(0, 0, z1), V3::UnitX(), V3::UnitY(), top));
  s.patches.push_back(std::make_shared<Planar_patch>(V3(0, 0, z0), V3::UnitX(), -V3::UnitY(), bottom));

  // Vertical edges where the profile's tangent turns.
  const auto tangent = [](const Curve2& c, bool at_end) {
    if (!c.arc)
      return V2((c.b - c.a).normalized());
    const double t = at_end ? c.t0 + c.dt : c.t0;
    const V2 radial(std::cos(t), std::sin(t));
    return V2(c.dt > 0 ? V2(-radial.y(), radial.x()) : V2(radial.y(), -radial.x()));
  };
  for (std::size_t i = 0; i < profile.size(); ++i) {
    const Curve2& in = profile[i];
    const Curve2& out = profile[(i + 1) % profile.size()];
    const V2 t_in = tangent(in, true), t_out = tangent(out, false);
    const double cross = t_in.x() * t_out.y() - t_in.y() * t_out.x();
    const double turn = std::acos(std::clamp(t_in.dot(t_out), -1.0, 1.0)) * 180.0 / pi;
    if (turn < 1.0)
      continue; // tangent-continuous (a fillet)
    const V3 p0(in.b.x(), in.b.y(), z0), p1(in.b.x(), in.b.y(), z1);
    s.features.push_back(Feature_curve::segment(p0, p1, cross > 0, turn));
  }
  // Both rims: every profile curve at z0 and z1 (the top rim along holes too).
  const auto rim = [&](const Curve2& c, double z, bool convex) {
    if (c.arc)
      s.features.push_back(Feature_curve::circle_arc(V3(c.c.x(), c.c.y(), z), ez, V3::UnitX(), c.r,
                                                     c.t0, c.dt, convex, 90));
    else
      s.features.push_back(Feature_curve::segment(V3(c.a.x(), c.a.y(), z), V3(c.b.x(), c.b.y(), z),
                                                  convex, 90));
  };
  for (const Curve2& c : profile) {
    rim(c, z0, true);
    rim(c, z1, true);
  }
  for (const Loop& h : top_holes)
    for (const Curve2& c : h)
      rim(c, z1, false);
  const Region2 region{{profile}};
  s.inside = [region, z0, z1](const V3& p) {
    return p.z() >= z0 && p.z() <= z1 && region.inside(V2(p.x(), p.y()));
  };
  return s;
}

/// Unit cube centred at the origin.
inline Shape cube()
{
  return extrusion("cube", polygon({V2(-0.5, -0.5), V2(0.5, -0.5), V2(0.5, 0.5), V2(-0.5, 0.5)}),
                   -0.5, 0.5);
}

/// Regular octahedron |x| + |y| + |z| = 1: dihedral angle 109.47°, normals 70.5° apart.
inline Shape octahedron()
{
  Shape s;
  s.name = "octahedron";
  const V3 v[6] = {V3(1, 0, 0), V3(-1, 0, 0), V3(0, 1, 0), V3(0, -1, 0), V3(0, 0, 1), V3(0, 0, -1)};
  const double turn = 180.0 - std::acos(-1.0 / 3.0) * 180.0 / pi;
  for (int sx : {0, 1})
    for (int sy : {2, 3})
      for (int sz : {4, 5}) {
        V3 A = v[sx], B = v[sy], C = v[sz];
        if ((B - A).cross(C - A).dot(A + B + C) < 0)
          std::swap(B, C); // counter-clockwise seen from outside
        const V3 u = (B - A).normalized();
        const V3 n = (B - A).cross(C - A).normalized();
        const V3 w = n.cross(u);
        Region2 tri;
        tri.loops.push_back(polygon({V2(0, 0), V2((B - A).dot(u), 0), V2((C - A).dot(u), (C - A).dot(w))}));
        s.patches.push_back(std::make_shared<Planar_patch>(A, u, w, tri));
      }
  for (int i = 0; i < 6; ++i)
    for (int j = i + 1; j < 6; ++j)
      if (v[i].dot(v[j]) == 0) // not opposite: an edge
        s.features.push_back(Feature_curve::segment(v[i], v[j], true, turn));
  s.inside = [](const V3& p) { return std::abs(p.x()) + std::abs(p.y()) + std::abs(p.z()) <= 1.0; };
  return s;
}

/// Prism over a quadrilateral with interior angles 60°, 150°, 60° and 90°: vertical
/// edges where the normals turn by 120°, 30°, 120° and 90°, and 90° rims.
inline Shape prism()
{
  const double c30 = std::cos(pi / 6), s30 = 0.5;
  const V2 A(0, 0), B(1, 0);
  const V2 C = B + 0.5 * V2(c30, s30);
  // D = C + L3 (cos 150°, sin 150°) and A = D + L4 (cos 240°, sin 240°): solve for L3.
  const double L3 = (C.x() - 0.5 * C.y() / c30) / (c30 + 0.5 * 0.5 / c30);
  const V2 D = C + L3 * V2(-c30, s30);
  const V2 centre = 0.25 * (A + B + C + D);
  return extrusion("prism 60/150", polygon({A - centre, B - centre, C - centre, D - centre}), -0.3, 0.3);
}

/// L-shaped block: the L profile in the x-z plane, extruded along y, so that its
/// concave edge runs the whole length.
inline Shape l_block()
{
  // Profile (u, w) = (x, z); extruded along y from -0.6 to 0.6. Built as an
  // extrusion along z of the profile in (x, y) and then rotated: y <- z, z <- -y.
  Shape s = extrusion("L-block", polygon({V2(-0.5, -0.5), V2(0.5, -0.5), V2(0.5, -0.1), V2(-0.1, -0.1), V2(-0.1, 0.5), V2(-0.5, 0.5)}),
                      -0.6, 0.6);
  // Rotation about x by -90°: (x, y, z) -> (x, z, -y).
  Eigen::Matrix3d Rm;
  Rm << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  struct Rotated : Patch
  {
    std::shared_ptr<Patch> base;
    Eigen::Matrix3d R;
    double area() const override { return base->area(); }
    double distance(const V3& p) const override { return base->distance(R.transpose() * p); }
    V3 normal_near(const V3& p) const override { return R * base->normal_near(R.transpose() * p); }
    void sample(Random& rng, V3& p, V3& n) const override
    {
      base->sample(rng, p, n);
      p = R * p;
      n = R * n;
    }
  };
  for (auto& p : s.patches) {
    auto r = std::make_shared<Rotated>();
    r->base = p;
    r->R = Rm;
    p = r;
  }
  for (Feature_curve& f : s.features) {
    f.a = Rm * f.a;
    f.b = Rm * f.b;
    f.c = Rm * f.c;
    f.axis = Rm * f.axis;
    f.e1 = Rm * f.e1;
    f.e2 = Rm * f.e2;
  }
  const auto inside = s.inside;
  s.inside = [inside, Rm](const V3& p) { return inside(Rm.transpose() * p); };
  return s;
}

/// The box [0,2] x [0,1.5] x [0,1] with a cylinder of radius 0.35 and height 0.4
/// standing on the centre of its top face (table1's cloud): a concave circular
/// edge at the foot of the boss, a convex one at its top.
inline Shape box_with_boss()
{
  const V2 centre(1.0, 0.75);
  const double R = 0.35, H = 0.4;
  Shape s = extrusion("box with boss", polygon({V2(0, 0), V2(2, 0), V2(2, 1.5), V2(0, 1.5)}), 0.0, 1.0,
                      {reversed(circle(centre, R))});
  const V3 c(centre.x(), centre.y(), 1.0);
  s.patches.push_back(std::make_shared<Cylinder_patch>(c, V3::UnitZ(), V3::UnitX(), R, 0.0, 2.0 * pi,
                                                       0.0, H, true));
  Region2 disc;
  disc.loops.push_back(circle(centre, R));
  s.patches.push_back(std::make_shared<Planar_patch>(V3(0, 0, 1.0 + H), V3::UnitX(), V3::UnitY(), disc));
  s.features.push_back(Feature_curve::circle_arc(c + H * V3::UnitZ(), V3::UnitZ(), V3::UnitX(), R, 0.0,
                                                 2.0 * pi, true, 90));
  const auto box = s.inside;
  s.inside = [box, centre, R, H](const V3& p) {
    return box(p) || (p.z() >= 1.0 && p.z() <= 1.0 + H && (V2(p.x(), p.y()) - centre).norm() <= R);
  };
  return s;
}

/// A block whose profile (1.2 x 0.8) has one corner rounded by a fillet of radius
/// 0.25 (tangent-continuous, no sharp edge) and one cut by a 45° chamfer of 0.2
/// (two edges where the normals turn by 45°); extruded over 1.0.
inline Shape fillet_chamfer_part()
{
  const double W = 1.2, Hh = 0.8, r = 0.25, c = 0.2;
  Loop p;
  p.push_back(Curve2::segment(V2(0, 0), V2(W, 0)));
  p.push_back(Curve2::segment(V2(W, 0), V2(W, Hh - r)));
  p.push_back(Curve2::circle_arc(V2(W - r, Hh - r), r, 0.0, 0.5 * pi));
  p.push_back(Curve2::segment(V2(W - r, Hh), V2(c, Hh)));
  p.push_back(Curve2::segment(V2(c, Hh), V2(0, Hh - c)));
  p.push_back(Curve2::segment(V2(0, Hh - c), V2(0, 0)));
  for (Curve2& q : p) { // centre the profile
    const V2 off(0.5 * W, 0.5 * Hh);
    q = q.arc ? Curve2::circle_arc(q.c - off, q.r, q.t0, q.dt) : Curve2::segment(q.a - off, q.b - off);
  }
  return extrusion("fillet+chamfer", p, -0.5, 0.5);
}

/// A square plate of side 1 and thickness `thickness`.
inline Shape thin_plate(double thickness)
{
  Shape s = extrusion("thin plate", polygon({V2(-0.5, -0.5), V2(0.5, -0.5), V2(0.5, 0.5), V2(-0.5, 0.5)}),
                      -0.5 * thickness, 0.5 * thickness);
  return s;
}

/// The plate of `thin_plate()` whose thickness is `h_multiple` times the spacing
/// of n points sampled on it (solved by fixed-point iteration).
inline Shape thin_plate_for(std::size_t n, double h_multiple)
{
  double t = 0.02;
  for (int it = 0; it < 20; ++it)
    t = h_multiple * 0.5 * std::sqrt((2.0 + 4.0 * t) / double(n));
  return thin_plate(t);
}

/// A wedge: the isosceles triangle with a 30° apex (base corners of 75°) extruded
/// over 0.6. Its apex edge is acute: the normals of its faces turn by 150°, and by
/// 105° at the base edges.
inline Shape wedge()
{
  const double half = pi / 12; // half the apex angle
  const double L = 1.0;        // length of the two long sides
  const V2 A(0, 0), B(L * std::cos(half), -L * std::sin(half)), C(L * std::cos(half), L * std::sin(half));
  const V2 centre = (A + B + C) / 3.0;
  return extrusion("wedge 30", polygon({A - centre, B - centre, C - centre}), -0.3, 0.3);
}

/// A regular hexagonal prism (circumradius 0.5, height 0.5): vertical edges where
/// the normals turn by 60°.
inline Shape hexagonal_prism()
{
  std::vector<V2> v;
  for (int i = 0; i < 6; ++i)
    v.emplace_back(0.5 * std::cos(i * pi / 3), 0.5 * std::sin(i * pi / 3));
  return extrusion("hexagonal prism", polygon(v), -0.25, 0.25);
}

/// A block (1 x 0.8, extruded over 0.8) whose top side has a step of `step` halfway
/// along: a convex and a concave edge `step` apart, a feature smaller than a
/// neighbourhood.
inline Shape step_block(double step)
{
  return extrusion("step block", polygon({V2(-0.5, -0.4), V2(0.5, -0.4), V2(0.5, 0.4), V2(0.0, 0.4),
                                          V2(0.0, 0.4 + step), V2(-0.5, 0.4 + step)}),
                   -0.4, 0.4);
}

/// The block of `step_block()` whose step is `h_multiple` times the spacing of n
/// points sampled on it (solved by fixed-point iteration).
inline Shape step_block_for(std::size_t n, double h_multiple)
{
  double s = 0.02;
  for (int it = 0; it < 20; ++it)
    s = h_multiple * step_block(s).spacing(n);
  return step_block(s);
}

inline Shape sphere()
{
  Shape s;
  s.name = "sphere";
  s.patches.push_back(std::make_shared<Sphere_patch>(V3::Zero(), 1.0));
  s.inside = [](const V3& p) { return p.norm() <= 1.0; };
  return s;
}

} // namespace cad
} // namespace EMD_test

#endif // EMD_TEST_CAD_SHAPES_H
