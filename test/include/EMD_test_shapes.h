// SPDX-License-Identifier: GPL-3.0-or-later
//
// Synthetic point clouds with exact ground truth, for the Point_set_EMD_3 tests.
//
// Every generator returns points ON the exact surface together with the exact
// outward unit normal. Points on sharp edges and corners carry the normalised
// average of the normals of the faces that meet there. The distance functions
// return the exact unsigned Euclidean distance to the surface (or to its sharp
// features), valid inside and outside the solid.
//
// Everything is deterministic: the random generator is std::mt19937_64 (whose
// output sequence is fixed by the C++ standard) and the uniform and Gaussian
// variates are derived from it here, not by the std:: distributions, whose
// algorithms differ between standard libraries.

#ifndef EMD_TEST_SHAPES_H
#define EMD_TEST_SHAPES_H

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Search_traits_3.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

namespace EMD_test {

typedef CGAL::Exact_predicates_inexact_constructions_kernel Kernel;
typedef Kernel::FT FT;
typedef Kernel::Point_3 Point;
typedef Kernel::Vector_3 Vector;
typedef std::pair<Point, Vector> Point_with_normal;

const double pi = 3.14159265358979323846;

// ---------------------------------------------------------------------------
// Random numbers

/// Deterministic random source: the same seed gives the same numbers on every
/// platform and standard library.
class Random
{
public:
  explicit Random(std::uint64_t seed = 1) : m_engine(seed) {}

  /// Uniform in [0, 1), 53 random bits.
  double uniform()
  {
    return double(m_engine() >> 11) * (1.0 / 9007199254740992.0); // 2^-53
  }

  /// Uniform in [a, b).
  double uniform(double a, double b) { return a + (b - a) * uniform(); }

  /// Standard normal variate (Box–Muller; the second value of each pair is kept
  /// for the next call).
  double gaussian()
  {
    if (m_has_spare) {
      m_has_spare = false;
      return m_spare;
    }
    const double u1 = 1.0 - uniform(); // in (0, 1]: log(u1) is finite
    const double u2 = uniform();
    const double radius = std::sqrt(-2.0 * std::log(u1));
    const double angle = 2.0 * pi * u2;
    m_spare = radius * std::sin(angle);
    m_has_spare = true;
    return radius * std::cos(angle);
  }

  /// Normal variate with the given standard deviation.
  double gaussian(double sigma) { return sigma * gaussian(); }

  std::mt19937_64& engine() { return m_engine; }

private:
  std::mt19937_64 m_engine;
  double m_spare = 0.0;
  bool m_has_spare = false;
};

// ---------------------------------------------------------------------------
// Small helpers

inline const Point& point_of(const Point& p) { return p; }
inline const Point& point_of(const Point_with_normal& pwn) { return pwn.first; }

/// The points of a sample, without normals.
inline std::vector<Point> points_of(const std::vector<Point_with_normal>& pwns)
{
  std::vector<Point> result;
  result.reserve(pwns.size());
  for (const Point_with_normal& pwn : pwns)
    result.push_back(pwn.first);
  return result;
}

/// The unit vector of (x, y, z).
inline Vector unit_vector(double x, double y, double z)
{
  const double norm = std::sqrt(x * x + y * y + z * z);
  return Vector(x / norm, y / norm, z / norm);
}

inline Vector normalized(const Vector& v) { return unit_vector(v.x(), v.y(), v.z()); }

inline double length(const Vector& v) { return std::sqrt(v.squared_length()); }

/// Angle between two vectors, in degrees. With `unoriented`, v and -v count as
/// the same direction (the result is then in [0, 90]).
inline double angle_degrees(const Vector& a, const Vector& b, bool unoriented = false)
{
  double c = (a * b) / (length(a) * length(b));
  if (unoriented)
    c = std::abs(c);
  c = std::max(-1.0, std::min(1.0, c));
  return std::acos(c) * 180.0 / pi;
}

/// Number of intervals of length about `spacing` that fit in `length` (at least `minimum`).
inline int number_of_intervals(double length, double spacing, int minimum = 1)
{
  if (!(spacing > 0.0))
    throw std::invalid_argument("EMD_test: spacing must be positive");
  return std::max(minimum, int(std::lround(length / spacing)));
}

/// i-th of the n+1 equally spaced values from a to b; the end values are exact.
inline double grid_value(double a, double b, int i, int n)
{
  if (i == 0)
    return a;
  if (i == n)
    return b;
  return a + (b - a) * (double(i) / double(n));
}

// ---------------------------------------------------------------------------
// Generators

/// Regular nx × ny grid in the plane z = 0, centred at the origin, normal +z.
/// With `jitter_fraction` j > 0, x and y of every point are displaced by
/// independent uniform values in [-j·spacing/2, j·spacing/2) (the points stay in
/// the plane; j = 1 places each point anywhere in its grid cell).
inline std::vector<Point_with_normal>
sample_plane_grid(int nx, int ny, double spacing, double jitter_fraction = 0.0,
                  std::uint64_t seed = 1)
{
  if (nx < 1 || ny < 1)
    throw std::invalid_argument("EMD_test::sample_plane_grid: empty grid");
  Random rng(seed);
  std::vector<Point_with_normal> result;
  result.reserve(std::size_t(nx) * std::size_t(ny));
  const double x0 = -0.5 * spacing * (nx - 1);
  const double y0 = -0.5 * spacing * (ny - 1);
  const double j = jitter_fraction * spacing;
  for (int iy = 0; iy < ny; ++iy)
    for (int ix = 0; ix < nx; ++ix) {
      double x = x0 + ix * spacing;
      double y = y0 + iy * spacing;
      if (jitter_fraction > 0.0) {
        x += j * (rng.uniform() - 0.5);
        y += j * (rng.uniform() - 0.5);
      }
      result.emplace_back(Point(x, y, 0.0), Vector(0.0, 0.0, 1.0));
    }
  return result;
}

/// n quasi-uniform points on the sphere of the given radius centred at the
/// origin (Fibonacci spiral), outward normals.
inline std::vector<Point_with_normal> sample_sphere(std::size_t n, double radius)
{
  std::vector<Point_with_normal> result;
  result.reserve(n);
  const double golden_angle = pi * (3.0 - std::sqrt(5.0));
  for (std::size_t i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * double(i) + 1.0) / double(n);
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden_angle * double(i);
    const Vector u = unit_vector(r * std::cos(phi), r * std::sin(phi), z);
    result.emplace_back(Point(radius * u.x(), radius * u.y(), radius * u.z()), u);
  }
  return result;
}

/// The spacing actually used by `sample_cube(side, spacing)`: side / round(side / spacing).
inline double cube_grid_spacing(double side, double spacing)
{
  return side / number_of_intervals(side, spacing);
}

/// Surface of the axis-aligned cube [-side/2, side/2]^3. Each face is a regular
/// grid whose spacing is `cube_grid_spacing(side, spacing)`; the grid includes the
/// edges and corners, and each point is generated once. Face points have the face
/// normal, edge points (±1, ±1, 0)/√2, corner points (±1, ±1, ±1)/√3.
/// Number of points: (n+1)^3 - (n-1)^3 with n = round(side / spacing).
inline std::vector<Point_with_normal> sample_cube(double side, double spacing)
{
  const int n = number_of_intervals(side, spacing);
  const double h = 0.5 * side;
  std::vector<Point_with_normal> result;
  result.reserve(std::size_t(6 * n * n + 2));
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      for (int k = 0; k <= n; ++k) {
        const int idx[3] = {i, j, k};
        double normal[3] = {0.0, 0.0, 0.0};
        bool on_surface = false;
        for (int a = 0; a < 3; ++a) {
          if (idx[a] == 0) {
            normal[a] = -1.0;
            on_surface = true;
          } else if (idx[a] == n) {
            normal[a] = 1.0;
            on_surface = true;
          }
        }
        if (!on_surface)
          continue; // interior lattice point
        result.emplace_back(Point(grid_value(-h, h, i, n), grid_value(-h, h, j, n),
                                  grid_value(-h, h, k, n)),
                            unit_vector(normal[0], normal[1], normal[2]));
      }
  return result;
}

/// Capped cylinder of axis z centred at the origin: the side x²+y² = radius²,
/// |z| <= height/2, and the two discs z = ±height/2. The side is a grid of
/// round(2π·radius/spacing) points per ring and round(height/spacing) intervals
/// along z; the two extreme rings lie on the rims, whose normals are
/// (cos t, sin t, ±1)/√2. Each cap is a set of concentric rings (centre point
/// included) with radial step radius/round(radius/spacing) and about `spacing`
/// between neighbours along each ring. No point is generated twice.
inline std::vector<Point_with_normal>
sample_capped_cylinder(double radius, double height, double spacing)
{
  const int n_theta = number_of_intervals(2.0 * pi * radius, spacing, 3);
  const int n_z = number_of_intervals(height, spacing);
  const int n_r = number_of_intervals(radius, spacing);
  const double h = 0.5 * height;
  const double ring_step = radius / n_r;
  std::vector<Point_with_normal> result;

  // side, rims included
  for (int k = 0; k <= n_z; ++k) {
    const double z = grid_value(-h, h, k, n_z);
    const double nz = (k == 0) ? -1.0 : (k == n_z ? 1.0 : 0.0);
    const double offset = (k % 2 == 0) ? 0.0 : 0.5; // staggered rings
    for (int i = 0; i < n_theta; ++i) {
      const double t = 2.0 * pi * (i + offset) / n_theta;
      const double c = std::cos(t), s = std::sin(t);
      result.emplace_back(Point(radius * c, radius * s, z), unit_vector(c, s, nz));
    }
  }
  // caps, rims excluded
  for (int side = -1; side <= 1; side += 2) {
    const double z = side * h;
    result.emplace_back(Point(0.0, 0.0, z), Vector(0.0, 0.0, double(side)));
    for (int j = 1; j < n_r; ++j) {
      const double rho = ring_step * j;
      const int m = number_of_intervals(2.0 * pi * rho, ring_step, 3);
      const double offset = (j % 2 == 0) ? 0.0 : 0.5;
      for (int i = 0; i < m; ++i) {
        const double t = 2.0 * pi * (i + offset) / m;
        result.emplace_back(Point(rho * std::cos(t), rho * std::sin(t), z),
                            Vector(0.0, 0.0, double(side)));
      }
    }
  }
  return result;
}

/// Torus of axis z centred at the origin, major radius R (centre to tube centre),
/// minor radius r < R. Rings of constant tube angle v, round(2π·r/spacing) of them;
/// each ring has round(2π·(R + r·cos v)/spacing) points, so that the density is
/// roughly uniform. Outward normal (cos v·cos u, cos v·sin u, sin v).
inline std::vector<Point_with_normal> sample_torus(double R, double r, double spacing)
{
  if (!(r > 0.0 && r < R))
    throw std::invalid_argument("EMD_test::sample_torus: need 0 < r < R");
  const int n_v = number_of_intervals(2.0 * pi * r, spacing, 3);
  std::vector<Point_with_normal> result;
  for (int j = 0; j < n_v; ++j) {
    const double v = 2.0 * pi * j / n_v;
    const double cv = std::cos(v), sv = std::sin(v);
    const double rho = R + r * cv;
    const int n_u = number_of_intervals(2.0 * pi * rho, spacing, 3);
    const double offset = (j % 2 == 0) ? 0.0 : 0.5;
    for (int i = 0; i < n_u; ++i) {
      const double u = 2.0 * pi * (i + offset) / n_u;
      const double cu = std::cos(u), su = std::sin(u);
      result.emplace_back(Point(rho * cu, rho * su, r * sv),
                          unit_vector(cv * cu, cv * su, sv));
    }
  }
  return result;
}

/// Height of the bump surface z = ±amplitude·exp(-(x²+y²)/width²) (+ if convex).
inline double bump_height(double x, double y, double amplitude, double width, bool convex)
{
  const double a = convex ? amplitude : -amplitude;
  return a * std::exp(-(x * x + y * y) / (width * width));
}

/// Exact upward unit normal of the bump surface at (x, y).
inline Vector bump_normal(double x, double y, double amplitude, double width, bool convex)
{
  const double z = bump_height(x, y, amplitude, width, convex);
  const double w2 = width * width;
  const double dzdx = -2.0 * x / w2 * z;
  const double dzdy = -2.0 * y / w2 * z;
  return unit_vector(-dzdx, -dzdy, 1.0);
}

/// Height field z = ±amplitude·exp(-(x²+y²)/width²) (bump up when `convex`) on the
/// grid over [-extent, extent]² with spacing 2·extent/round(2·extent/spacing);
/// exact upward normals.
inline std::vector<Point_with_normal>
sample_bump(double amplitude, double width, double extent, double spacing, bool convex)
{
  const int n = number_of_intervals(2.0 * extent, spacing);
  std::vector<Point_with_normal> result;
  result.reserve(std::size_t(n + 1) * std::size_t(n + 1));
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = grid_value(-extent, extent, i, n);
      const double y = grid_value(-extent, extent, j, n);
      result.emplace_back(Point(x, y, bump_height(x, y, amplitude, width, convex)),
                          bump_normal(x, y, amplitude, width, convex));
    }
  return result;
}

// ---------------------------------------------------------------------------
// Noise

/// Displaces every point by an isotropic 3-D Gaussian of standard deviation
/// `sigma` per coordinate (so the RMS displacement length is sigma·√3). Normals
/// are left unchanged.
inline void add_gaussian_noise(std::vector<Point_with_normal>& points, double sigma,
                               std::uint64_t seed = 1)
{
  Random rng(seed);
  for (Point_with_normal& pwn : points) {
    const double dx = rng.gaussian(sigma);
    const double dy = rng.gaussian(sigma);
    const double dz = rng.gaussian(sigma);
    const Point& p = pwn.first;
    pwn.first = Point(p.x() + dx, p.y() + dy, p.z() + dz);
  }
}

/// `sample_cube(side, spacing)` displaced by `add_gaussian_noise(points, sigma, seed)`:
/// the noisy cube that several test files decompose.
inline std::vector<Point_with_normal> noisy_cube(double side, double spacing, double sigma,
                                                 std::uint64_t seed)
{
  std::vector<Point_with_normal> points = sample_cube(side, spacing);
  add_gaussian_noise(points, sigma, seed);
  return points;
}

// ---------------------------------------------------------------------------
// Exact unsigned distances to the surfaces

inline double distance_to_plane_z0(const Point& p) { return std::abs(p.z()); }

inline double distance_to_sphere(const Point& p, double radius)
{
  return std::abs(std::sqrt(p.x() * p.x() + p.y() * p.y() + p.z() * p.z()) - radius);
}

/// Distance to the surface of the cube [-side/2, side/2]^3.
inline double distance_to_cube(const Point& p, double side)
{
  const double h = 0.5 * side;
  const double q[3] = {std::abs(p.x()) - h, std::abs(p.y()) - h, std::abs(p.z()) - h};
  const double qmax = std::max(q[0], std::max(q[1], q[2]));
  if (qmax <= 0.0)
    return qmax < 0.0 ? -qmax : 0.0; // inside: distance to the nearest face plane (no -0)
  double s = 0.0;
  for (double qi : q)
    if (qi > 0.0)
      s += qi * qi;
  return std::sqrt(s);
}

/// Distance to the surface of the capped cylinder of `sample_capped_cylinder`.
inline double distance_to_capped_cylinder(const Point& p, double radius, double height)
{
  const double dr = std::sqrt(p.x() * p.x() + p.y() * p.y()) - radius;
  const double dz = std::abs(p.z()) - 0.5 * height;
  if (dr <= 0.0 && dz <= 0.0) {
    const double d = std::min(-dr, -dz); // inside: nearest of the side and the caps
    return d > 0.0 ? d : 0.0; // (no -0)
  }
  const double a = std::max(dr, 0.0), b = std::max(dz, 0.0);
  return std::sqrt(a * a + b * b);
}

/// Distance to the torus of `sample_torus`.
inline double distance_to_torus(const Point& p, double R, double r)
{
  const double rho = std::sqrt(p.x() * p.x() + p.y() * p.y());
  return std::abs(std::sqrt((rho - R) * (rho - R) + p.z() * p.z()) - r);
}

/// Distance to the bump surface of `sample_bump` (assumed to extend beyond the
/// sampled square). The surface is rotationally symmetric, so the nearest point
/// lies in the meridian half-plane of p; the distance to the profile curve
/// t -> (t, bump(t)), t >= 0, is minimised numerically (dense search within the
/// vertical distance, then golden-section refinement): accurate to about 1e-9
/// relative to the vertical distance, and exactly 0 for points of the surface.
inline double distance_to_bump(const Point& p, double amplitude, double width, bool convex)
{
  const double rho = std::sqrt(p.x() * p.x() + p.y() * p.y());
  const double z = p.z();
  auto d2 = [&](double t) {
    const double dz = bump_height(t, 0.0, amplitude, width, convex) - z;
    return (t - rho) * (t - rho) + dz * dz;
  };
  const double vertical = std::abs(bump_height(rho, 0.0, amplitude, width, convex) - z);
  if (vertical == 0.0)
    return 0.0;
  const double lo = std::max(0.0, rho - vertical), hi = rho + vertical;
  const int samples = 256;
  const double step = (hi - lo) / samples;
  double best_t = rho, best = d2(rho);
  for (int i = 0; i <= samples; ++i) {
    const double t = lo + step * i;
    const double v = d2(t);
    if (v < best) {
      best = v;
      best_t = t;
    }
  }
  double a = std::max(lo, best_t - step), b = std::min(hi, best_t + step);
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - g * (b - a), d = a + g * (b - a);
  double fc = d2(c), fd = d2(d);
  for (int it = 0; it < 100 && (b - a) > 1e-15 * (1.0 + std::abs(b)); ++it) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - g * (b - a);
      fc = d2(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + g * (b - a);
      fd = d2(d);
    }
  }
  best = std::min(best, std::min(fc, fd));
  return std::sqrt(best);
}

// ---------------------------------------------------------------------------
// Exact distances to the sharp features

/// Distance to the union of the 12 edges of the cube [-side/2, side/2]^3.
inline double distance_to_cube_edges(const Point& p, double side)
{
  const double h = 0.5 * side;
  // By symmetry, the nearest of the four edges parallel to an axis is the one on
  // the side of p in the two other coordinates.
  const double a[3] = {std::abs(p.x()), std::abs(p.y()), std::abs(p.z())};
  double best = std::numeric_limits<double>::infinity();
  for (int axis = 0; axis < 3; ++axis) {
    const double along = std::max(a[axis] - h, 0.0);
    const double u = a[(axis + 1) % 3] - h;
    const double v = a[(axis + 2) % 3] - h;
    best = std::min(best, std::sqrt(along * along + u * u + v * v));
  }
  return best;
}

/// Distance to the two rim circles (radius `radius`, z = ±height/2) of the capped cylinder.
inline double distance_to_cylinder_rims(const Point& p, double radius, double height)
{
  const double dr = std::sqrt(p.x() * p.x() + p.y() * p.y()) - radius;
  const double dz = std::abs(p.z()) - 0.5 * height;
  return std::sqrt(dr * dr + dz * dz);
}

// ---------------------------------------------------------------------------
// Metrics

/// Root mean square of the values (0 for an empty vector).
inline double rms(const std::vector<double>& values)
{
  if (values.empty())
    return 0.0;
  double s = 0.0;
  for (double v : values)
    s += v * v;
  return std::sqrt(s / double(values.size()));
}

/// Result of `rms_distance_report`.
struct Rms_report
{
  double all = 0.0; ///< RMS distance to the surface over all points
  double band = 0.0; ///< same, over the points of the feature band (0 if none)
  double off_band = 0.0; ///< same, over the points outside the band (0 if none)
  double max_all = 0.0; ///< largest distance over all points
  std::size_t n_all = 0;
  std::size_t n_band = 0;
};

/// RMS point-to-surface distance of `processed`, overall and over the points whose
/// CLEAN position (same index in `clean`) lies within distance `band` of the
/// sharp features. `distance_to_surface` and `distance_to_features` are callables
/// `double(const Point&)`. Both ranges hold `Point` or `Point_with_normal`, in the
/// same order and of the same size.
template <typename CleanRange, typename ProcessedRange, typename SurfaceDistance,
          typename FeatureDistance>
Rms_report rms_distance_report(const CleanRange& clean, const ProcessedRange& processed,
                               const SurfaceDistance& distance_to_surface,
                               const FeatureDistance& distance_to_features, double band)
{
  if (clean.size() != processed.size())
    throw std::invalid_argument("EMD_test::rms_distance_report: sizes differ");
  std::vector<double> all, in_band, off_band;
  all.reserve(processed.size());
  auto c = clean.begin();
  for (auto q = processed.begin(); q != processed.end(); ++q, ++c) {
    const double d = distance_to_surface(point_of(*q));
    all.push_back(d);
    if (distance_to_features(point_of(*c)) <= band)
      in_band.push_back(d);
    else
      off_band.push_back(d);
  }
  Rms_report report;
  report.all = rms(all);
  report.band = rms(in_band);
  report.off_band = rms(off_band);
  report.max_all = all.empty() ? 0.0 : *std::max_element(all.begin(), all.end());
  report.n_all = all.size();
  report.n_band = in_band.size();
  return report;
}

// ---------------------------------------------------------------------------
// Nearest neighbours (CGAL kd-tree)

typedef CGAL::Search_traits_3<Kernel> Search_traits;
typedef CGAL::Orthogonal_k_neighbor_search<Search_traits> Neighbor_search;
typedef Neighbor_search::Tree Search_tree;

/// For every point of `queries`, the distance to the nearest point of `reference`.
template <typename QueryRange, typename ReferenceRange>
std::vector<double> nearest_distances(const QueryRange& queries, const ReferenceRange& reference)
{
  std::vector<double> result;
  if (reference.empty())
    throw std::invalid_argument("EMD_test::nearest_distances: empty reference set");
  Search_tree tree;
  for (const auto& r : reference)
    tree.insert(point_of(r));
  tree.build();
  result.reserve(queries.size());
  for (const auto& q : queries) {
    Neighbor_search search(tree, point_of(q), 1);
    result.push_back(std::sqrt(search.begin()->second));
  }
  return result;
}

/// Mean distance from each point to its nearest OTHER point (points at the same
/// position count as distance 0). Needs at least two points.
template <typename PointRange>
double mean_nearest_neighbor_distance(const PointRange& points)
{
  if (points.size() < 2)
    throw std::invalid_argument("EMD_test::mean_nearest_neighbor_distance: fewer than 2 points");
  Search_tree tree;
  for (const auto& p : points)
    tree.insert(point_of(p));
  tree.build();
  double sum = 0.0;
  for (const auto& p : points) {
    // The query point itself is among the two nearest; with duplicates the
    // nearest other point is at distance 0, and so is one of the two.
    Neighbor_search search(tree, point_of(p), 2);
    double d2 = 0.0;
    for (auto it = search.begin(); it != search.end(); ++it)
      d2 = std::max(d2, it->second);
    sum += std::sqrt(d2);
  }
  return sum / double(points.size());
}

/// Symmetric Chamfer distance: the average of the mean nearest distance from a to
/// b and from b to a.
template <typename RangeA, typename RangeB>
double chamfer_distance(const RangeA& a, const RangeB& b)
{
  const std::vector<double> ab = nearest_distances(a, b);
  const std::vector<double> ba = nearest_distances(b, a);
  double sa = 0.0, sb = 0.0;
  for (double d : ab) sa += d;
  for (double d : ba) sb += d;
  return 0.5 * (sa / double(ab.size()) + sb / double(ba.size()));
}

} // namespace EMD_test

#endif // EMD_TEST_SHAPES_H
