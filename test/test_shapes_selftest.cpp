// SPDX-License-Identifier: GPL-3.0-or-later
//
// Self-test of the synthetic shapes of EMD_test_shapes.h and EMD_test_cad_shapes.h:
// samples lie on their surface, normals are unit and outward, the distance functions
// are right at hand-computed points, and the noise has the requested standard deviation.

#include "EMD_test_cad_shapes.h"
#include "EMD_test_shapes.h"

#include <cmath>
#include <cstdio>
#include <functional>
#include <set>
#include <string>
#include <tuple>
#include <vector>

using namespace EMD_test;

namespace {

int failures = 0;

void check(bool ok, const std::string& what)
{
  if (!ok) {
    ++failures;
    std::printf("FAILED: %s\n", what.c_str());
  }
}

void check_near(double value, double expected, double tolerance, const std::string& what)
{
  const bool ok = std::abs(value - expected) <= tolerance;
  std::printf("%s %s: %.15g (expected %.15g, tolerance %.3g)\n", ok ? "ok    " : "FAILED",
              what.c_str(), value, expected, tolerance);
  if (!ok)
    ++failures;
}

typedef std::function<double(const Point&)> Distance;

// Clean samples: on the surface, unit normals, outward normals (p·n > 0 for the
// convex shapes centred at the origin), no duplicate points.
void check_sample(const std::string& name, const std::vector<Point_with_normal>& pts,
                  const Distance& distance, bool convex_about_origin)
{
  check(!pts.empty(), name + ": not empty");
  double max_distance = 0.0, max_unit_error = 0.0, min_outward = 1e300;
  for (const Point_with_normal& pwn : pts) {
    max_distance = std::max(max_distance, distance(pwn.first));
    max_unit_error = std::max(max_unit_error, std::abs(length(pwn.second) - 1.0));
    if (convex_about_origin)
      min_outward = std::min(min_outward, (pwn.first - CGAL::ORIGIN) * pwn.second);
  }
  std::printf("%s: %zu points\n", name.c_str(), pts.size());
  check_near(max_distance, 0.0, 1e-12, name + ": max distance of the clean sample to its surface");
  check_near(max_unit_error, 0.0, 1e-12, name + ": max | |n| - 1 |");
  if (convex_about_origin)
    check(min_outward > 0.0, name + ": p.n > 0 for every point (outward normals)");

  std::set<std::tuple<double, double, double>> unique;
  for (const Point_with_normal& pwn : pts)
    unique.insert(std::make_tuple(pwn.first.x(), pwn.first.y(), pwn.first.z()));
  check(unique.size() == pts.size(), name + ": no duplicate points");
}

void test_random()
{
  Random a(42), b(42), c(43);
  bool same = true, different = false;
  for (int i = 0; i < 100; ++i) {
    const double x = a.gaussian(), y = b.gaussian(), z = c.gaussian();
    same = same && (x == y);
    different = different || (x != z);
  }
  check(same, "Random: same seed, same sequence");
  check(different, "Random: different seeds, different sequences");

  Random r(7);
  double mean = 0.0, var = 0.0, umin = 1.0, umax = 0.0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double g = r.gaussian();
    mean += g;
    var += g * g;
    const double u = r.uniform();
    umin = std::min(umin, u);
    umax = std::max(umax, u);
  }
  mean /= n;
  var = var / n - mean * mean;
  check_near(mean, 0.0, 0.02, "Random: gaussian mean");
  check_near(var, 1.0, 0.02, "Random: gaussian variance");
  check(umin >= 0.0 && umax < 1.0, "Random: uniform in [0,1)");
}

void test_plane()
{
  const double h = 0.1;
  std::vector<Point_with_normal> grid = sample_plane_grid(20, 30, h);
  check(grid.size() == 600, "plane: 20 x 30 points");
  check_sample(
    "plane", grid, [](const Point& p) { return distance_to_plane_z0(p); }, false);
  double cx = 0.0, cy = 0.0;
  bool up = true;
  for (const Point_with_normal& pwn : grid) {
    cx += pwn.first.x();
    cy += pwn.first.y();
    up = up && pwn.second == Vector(0, 0, 1);
  }
  check(up, "plane: normals are +z");
  check_near(cx / double(grid.size()), 0.0, 1e-12, "plane: centred in x");
  check_near(cy / double(grid.size()), 0.0, 1e-12, "plane: centred in y");
  check_near(mean_nearest_neighbor_distance(grid), h, 1e-12, "plane: mean NN distance = spacing");

  std::vector<Point_with_normal> jittered = sample_plane_grid(20, 30, h, 0.5, 3);
  double max_shift = 0.0;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    max_shift = std::max(max_shift, std::abs(jittered[i].first.x() - grid[i].first.x()));
    max_shift = std::max(max_shift, std::abs(jittered[i].first.y() - grid[i].first.y()));
  }
  check(max_shift > 0.2 * h && max_shift <= 0.25 * h, "plane: jitter 0.5 moves x, y by at most spacing/4");
  check_sample(
    "plane (jittered)", jittered, [](const Point& p) { return distance_to_plane_z0(p); }, false);
  check(sample_plane_grid(20, 30, h, 0.5, 3) == jittered, "plane: jitter is deterministic");

  check_near(distance_to_plane_z0(Point(1, 2, -3)), 3.0, 0.0, "distance_to_plane_z0(1,2,-3)");
}

void test_sphere()
{
  const double R = 2.0;
  std::vector<Point_with_normal> s = sample_sphere(2000, R);
  check(s.size() == 2000, "sphere: 2000 points");
  check_sample(
    "sphere", s, [R](const Point& p) { return distance_to_sphere(p, R); }, true);
  double max_angle = 0.0;
  for (const Point_with_normal& pwn : s)
    max_angle = std::max(max_angle, angle_degrees(pwn.first - CGAL::ORIGIN, pwn.second));
  check_near(max_angle, 0.0, 1e-5, "sphere: normal parallel to p (degrees)");
  // Quasi-uniform: mean NN distance close to that of a hexagonal packing of the area.
  const double hex = std::sqrt(2.0 * 4.0 * pi * R * R / (std::sqrt(3.0) * 2000.0));
  const double nn = mean_nearest_neighbor_distance(s);
  check(nn > 0.8 * hex && nn < 1.1 * hex, "sphere: mean NN distance close to a hexagonal packing");
  std::printf("sphere: mean NN %.6g, hexagonal packing %.6g\n", nn, hex);

  check_near(distance_to_sphere(Point(0, 0, 0), R), 2.0, 1e-15, "distance_to_sphere(origin)");
  check_near(distance_to_sphere(Point(3, 0, 0), R), 1.0, 1e-15, "distance_to_sphere(3,0,0)");
  check_near(distance_to_sphere(Point(1, 1, 1), R), 2.0 - std::sqrt(3.0), 1e-15, "distance_to_sphere(1,1,1)");
}

void test_cube()
{
  const double side = 2.0, spacing = 0.1;
  const int n = 20;
  std::vector<Point_with_normal> c = sample_cube(side, spacing);
  check(c.size() == std::size_t((n + 1) * (n + 1) * (n + 1) - (n - 1) * (n - 1) * (n - 1)),
        "cube: (n+1)^3 - (n-1)^3 points");
  check_sample(
    "cube", c, [side](const Point& p) { return distance_to_cube(p, side); }, true);
  check_near(cube_grid_spacing(side, spacing), 0.1, 1e-15, "cube_grid_spacing(2, 0.1)");
  check_near(cube_grid_spacing(1.0, 0.3), 1.0 / 3.0, 1e-15, "cube_grid_spacing(1, 0.3)");
  check_near(mean_nearest_neighbor_distance(c), 0.1, 1e-12, "cube: mean NN distance = spacing");

  std::size_t faces = 0, edges = 0, corners = 0, on_edges = 0, wrong_normals = 0;
  for (const Point_with_normal& pwn : c) {
    const Vector& v = pwn.second;
    const int nonzero = (v.x() != 0) + (v.y() != 0) + (v.z() != 0);
    if (nonzero == 1) ++faces;
    if (nonzero == 2) ++edges;
    if (nonzero == 3) ++corners;
    if (distance_to_cube_edges(pwn.first, side) < 1e-12) ++on_edges;
    // expected normal: sum of the normals of the faces the point lies on
    const Point& p = pwn.first;
    const Vector expected = normalized(Vector(std::abs(p.x()) == 1 ? p.x() : 0,
                                              std::abs(p.y()) == 1 ? p.y() : 0,
                                              std::abs(p.z()) == 1 ? p.z() : 0));
    if (length(expected - v) > 1e-15) ++wrong_normals;
  }
  check(faces == std::size_t(6 * (n - 1) * (n - 1)), "cube: face points");
  check(edges == std::size_t(12 * (n - 1)), "cube: edge points (normal (1,1,0)/sqrt2)");
  check(corners == 8, "cube: 8 corners (normal (1,1,1)/sqrt3)");
  check(on_edges == edges + corners, "cube: edges and corners are sampled");
  check(wrong_normals == 0, "cube: every normal is the normalised sum of its face normals");

  const double r2 = std::sqrt(2.0), r3 = std::sqrt(3.0);
  check_near(distance_to_cube(Point(0, 0, 0), side), 1.0, 0.0, "distance_to_cube(origin)");
  check_near(distance_to_cube(Point(0.5, 0.2, 0.1), side), 0.5, 1e-15, "distance_to_cube(0.5,0.2,0.1)");
  check_near(distance_to_cube(Point(0.9, 0, 0), side), 0.1, 1e-15, "distance_to_cube(0.9,0,0)");
  check_near(distance_to_cube(Point(2, 0, 0), side), 1.0, 0.0, "distance_to_cube(2,0,0)");
  check_near(distance_to_cube(Point(2, 2, 0), side), r2, 1e-15, "distance_to_cube(2,2,0)");
  check_near(distance_to_cube(Point(2, -2, 2), side), r3, 1e-15, "distance_to_cube(2,-2,2)");
  check_near(distance_to_cube(Point(1.5, 0.5, 0), side), 0.5, 0.0, "distance_to_cube(1.5,0.5,0)");
  check_near(distance_to_cube(Point(1, 1, 1), side), 0.0, 0.0, "distance_to_cube(corner)");

  check_near(distance_to_cube_edges(Point(0, 0, 0), side), r2, 1e-15, "distance_to_cube_edges(origin)");
  check_near(distance_to_cube_edges(Point(0, 0, 1), side), 1.0, 0.0, "distance_to_cube_edges(face centre)");
  check_near(distance_to_cube_edges(Point(1, -1, 0), side), 0.0, 0.0, "distance_to_cube_edges(on edge)");
  check_near(distance_to_cube_edges(Point(0.3, -1, 0.9), side), 0.1, 1e-15, "distance_to_cube_edges(near edge)");
  check_near(distance_to_cube_edges(Point(2, 2, 0), side), r2, 1e-15, "distance_to_cube_edges(2,2,0)");
  check_near(distance_to_cube_edges(Point(2, 0, 0), side), r2, 1e-15, "distance_to_cube_edges(2,0,0)");
  check_near(distance_to_cube_edges(Point(-2, 2, 2), side), r3, 1e-15, "distance_to_cube_edges(-2,2,2)");
}

void test_cylinder()
{
  const double radius = 1.0, height = 2.0, spacing = 0.05;
  std::vector<Point_with_normal> c = sample_capped_cylinder(radius, height, spacing);
  check_sample(
    "capped cylinder", c,
    [=](const Point& p) { return distance_to_capped_cylinder(p, radius, height); }, true);
  const double nn = mean_nearest_neighbor_distance(c);
  std::printf("capped cylinder: mean NN %.6g for spacing %.6g\n", nn, spacing);
  check(nn > 0.8 * spacing && nn < 1.05 * spacing, "capped cylinder: mean NN distance close to the spacing");

  const std::size_t n_theta = std::size_t(std::lround(2 * pi * radius / spacing));
  std::size_t on_rims = 0, wrong_normals = 0;
  for (const Point_with_normal& pwn : c) {
    const Point& p = pwn.first;
    const double rho = std::sqrt(p.x() * p.x() + p.y() * p.y());
    const bool on_cap = std::abs(p.z()) == 0.5 * height;
    const bool on_side = std::abs(rho - radius) < 1e-12;
    Vector expected(on_side ? p.x() / rho : 0, on_side ? p.y() / rho : 0, on_cap ? p.z() : 0);
    expected = normalized(expected);
    if (length(expected - pwn.second) > 1e-12) ++wrong_normals;
    if (distance_to_cylinder_rims(p, radius, height) < 1e-12) ++on_rims;
  }
  check(on_rims == 2 * n_theta, "capped cylinder: both rims are sampled");
  check(wrong_normals == 0, "capped cylinder: normals (side, caps, rims = normalised sum)");

  const double r2 = std::sqrt(2.0);
  check_near(distance_to_capped_cylinder(Point(0, 0, 0), radius, height), 1.0, 0.0, "distance_to_capped_cylinder(origin)");
  check_near(distance_to_capped_cylinder(Point(0.5, 0, 0), radius, height), 0.5, 0.0, "distance_to_capped_cylinder(0.5,0,0)");
  check_near(distance_to_capped_cylinder(Point(0, 0.1, 0.8), radius, height), 0.2, 1e-15, "distance_to_capped_cylinder(0,0.1,0.8)");
  check_near(distance_to_capped_cylinder(Point(0, 2, 0), radius, height), 1.0, 0.0, "distance_to_capped_cylinder(0,2,0)");
  check_near(distance_to_capped_cylinder(Point(2, 0, -2), radius, height), r2, 1e-15, "distance_to_capped_cylinder(2,0,-2)");
  check_near(distance_to_capped_cylinder(Point(0.5, 0, 3), radius, height), 2.0, 0.0, "distance_to_capped_cylinder(0.5,0,3)");
  check_near(distance_to_capped_cylinder(Point(0.6, 0.8, 1), radius, height), 0.0, 1e-15, "distance_to_capped_cylinder(rim)");

  check_near(distance_to_cylinder_rims(Point(0, 0, 0), radius, height), r2, 1e-15, "distance_to_cylinder_rims(origin)");
  check_near(distance_to_cylinder_rims(Point(0, 0, 1), radius, height), 1.0, 0.0, "distance_to_cylinder_rims(cap centre)");
  check_near(distance_to_cylinder_rims(Point(1, 0, 0), radius, height), 1.0, 0.0, "distance_to_cylinder_rims(side middle)");
  check_near(distance_to_cylinder_rims(Point(0, 2, -1), radius, height), 1.0, 0.0, "distance_to_cylinder_rims(0,2,-1)");
  check_near(distance_to_cylinder_rims(Point(0.6, -0.8, 1), radius, height), 0.0, 1e-15, "distance_to_cylinder_rims(on rim)");
}

void test_torus()
{
  const double R = 2.0, r = 0.5, spacing = 0.05;
  std::vector<Point_with_normal> t = sample_torus(R, r, spacing);
  check_sample(
    "torus", t, [=](const Point& p) { return distance_to_torus(p, R, r); }, false);
  // outward: the normal points away from the core circle
  std::size_t wrong = 0;
  for (const Point_with_normal& pwn : t) {
    const Point& p = pwn.first;
    const double rho = std::sqrt(p.x() * p.x() + p.y() * p.y());
    const Point core(R * p.x() / rho, R * p.y() / rho, 0.0);
    if (length((p - core) / r - pwn.second) > 1e-12) ++wrong;
  }
  check(wrong == 0, "torus: normal = (p - nearest core point) / r");
  const double nn = mean_nearest_neighbor_distance(t);
  std::printf("torus: mean NN %.6g for spacing %.6g\n", nn, spacing);
  check(nn > 0.8 * spacing && nn < 1.05 * spacing, "torus: mean NN distance close to the spacing");

  check_near(distance_to_torus(Point(0, 0, 0), R, r), 1.5, 0.0, "distance_to_torus(origin)");
  check_near(distance_to_torus(Point(2, 0, 0), R, r), 0.5, 0.0, "distance_to_torus(tube centre)");
  check_near(distance_to_torus(Point(0, -3, 0), R, r), 0.5, 0.0, "distance_to_torus(0,-3,0)");
  check_near(distance_to_torus(Point(0, 2, 0.5), R, r), 0.0, 0.0, "distance_to_torus(top of tube)");
  check_near(distance_to_torus(Point(0, 0, 1), R, r), std::sqrt(5.0) - 0.5, 1e-15, "distance_to_torus(0,0,1)");
}

void test_bump()
{
  const double A = 0.1, w = 1.0, extent = 2.0, spacing = 0.05;
  for (bool convex : {true, false}) {
    const std::string name = convex ? "bump (convex)" : "bump (concave)";
    std::vector<Point_with_normal> b = sample_bump(A, w, extent, spacing, convex);
    check(b.size() == 81 * 81, name + ": 81 x 81 points");
    check_sample(
      name, b, [=](const Point& p) { return distance_to_bump(p, A, w, convex); }, false);
    // the normal is orthogonal to finite-difference tangents, and points up
    double max_dot = 0.0;
    bool up = true;
    const double e = 1e-6;
    for (const Point_with_normal& pwn : b) {
      const double x = pwn.first.x(), y = pwn.first.y();
      const Vector tx(2 * e, 0, bump_height(x + e, y, A, w, convex) - bump_height(x - e, y, A, w, convex));
      const Vector ty(0, 2 * e, bump_height(x, y + e, A, w, convex) - bump_height(x, y - e, A, w, convex));
      max_dot = std::max(max_dot, std::abs(tx * pwn.second) / length(tx));
      max_dot = std::max(max_dot, std::abs(ty * pwn.second) / length(ty));
      up = up && pwn.second.z() > 0;
    }
    check_near(max_dot, 0.0, 1e-8, name + ": normal orthogonal to the tangents");
    check(up, name + ": normals point up");
    const double apex = bump_height(0, 0, A, w, convex);
    check_near(apex, convex ? A : -A, 0.0, name + ": apex height");
  }
  // Above the apex the nearest point is the apex (radius of curvature w^2/(2A) = 5 > 0.1).
  check_near(distance_to_bump(Point(0, 0, 0.2), A, w, true), 0.1, 1e-12, "distance_to_bump(above apex)");
  check_near(distance_to_bump(Point(0, 0, -0.2), A, w, false), 0.1, 1e-12, "distance_to_bump(below concave apex)");
  check_near(distance_to_bump(Point(6, 0, 0.3), A, w, true), 0.3, 1e-12, "distance_to_bump(flat part)");
  // Off-axis: compare with a brute-force minimum over a fine profile sampling.
  const Point q(0.7, 0.4, 0.35);
  const double rho = std::sqrt(0.7 * 0.7 + 0.4 * 0.4);
  double brute = 1e300;
  for (int i = 0; i <= 2000000; ++i) {
    const double t = 3.0 * i / 2000000.0;
    const double dz = bump_height(t, 0, A, w, true) - q.z();
    brute = std::min(brute, (t - rho) * (t - rho) + dz * dz);
  }
  check_near(distance_to_bump(q, A, w, true), std::sqrt(brute), 1e-9, "distance_to_bump(off axis) vs brute force");
}

void test_noise()
{
  const double sigma = 0.01;
  std::vector<Point_with_normal> clean = sample_plane_grid(100, 100, 0.1);
  std::vector<Point_with_normal> noisy = clean;
  add_gaussian_noise(noisy, sigma, 5);
  std::vector<double> displacement, dz;
  bool normals_kept = true;
  for (std::size_t i = 0; i < clean.size(); ++i) {
    displacement.push_back(length(noisy[i].first - clean[i].first));
    dz.push_back(distance_to_plane_z0(noisy[i].first));
    normals_kept = normals_kept && noisy[i].second == clean[i].second;
  }
  check(normals_kept, "noise: normals unchanged");
  check_near(rms(displacement), sigma * std::sqrt(3.0), 0.05 * sigma * std::sqrt(3.0),
             "noise: RMS displacement = sigma sqrt(3) (10^4 points, 5 %)");
  check_near(rms(dz), sigma, 0.05 * sigma, "noise: RMS distance to the plane = sigma (5 %)");

  std::vector<Point_with_normal> again = clean;
  add_gaussian_noise(again, sigma, 5);
  check(again == noisy, "noise: deterministic for a given seed");

  // rms_distance_report on a noisy cube: every point in the band when the band is huge
  const double side = 2.0;
  std::vector<Point_with_normal> cube = sample_cube(side, 0.1);
  std::vector<Point_with_normal> noisy_cube = cube;
  add_gaussian_noise(noisy_cube, 0.2 * 0.1, 9);
  auto to_surface = [side](const Point& p) { return distance_to_cube(p, side); };
  auto to_edges = [side](const Point& p) { return distance_to_cube_edges(p, side); };
  const Rms_report clean_report = rms_distance_report(cube, cube, to_surface, to_edges, 0.2);
  check_near(clean_report.all, 0.0, 1e-12, "rms_distance_report: clean cube");
  const Rms_report everything = rms_distance_report(cube, noisy_cube, to_surface, to_edges, 10.0);
  check(everything.n_band == cube.size(), "rms_distance_report: huge band holds every point");
  check_near(everything.band, everything.all, 1e-15, "rms_distance_report: band = all for a huge band");
  const Rms_report band = rms_distance_report(cube, points_of(noisy_cube), to_surface, to_edges, 0.25);
  std::printf("rms_distance_report: all %.6g (%zu), band %.6g (%zu), off band %.6g\n", band.all,
              band.n_all, band.band, band.n_band, band.off_band);
  // Off the band: face points with both face coordinates in [-0.7, 0.7], 15 x 15 per face.
  check(band.n_band == cube.size() - 6 * 15 * 15, "rms_distance_report: points within 0.25 of the edges");
  check(band.all > 0.0 && band.max_all >= band.all, "rms_distance_report: max >= rms > 0");

  check_near(chamfer_distance(cube, cube), 0.0, 0.0, "chamfer_distance(cube, cube)");
  const std::vector<double> nd = nearest_distances(std::vector<Point>{Point(0, 0, 1.5)}, cube);
  check_near(nd[0], 0.5, 1e-15, "nearest_distances: above the top face centre");
  check_near(rms({3.0, 4.0}), std::sqrt(12.5), 1e-15, "rms({3,4})");
}


// The CAD shapes of the denoising benchmark: samples on the surface, normals outward
// (a step inwards is inside the solid, a step outwards is not, away from the edges),
// and the edges' turning angles and convexity where they are known by construction.
void test_cad_shapes()
{
  namespace cad = EMD_test::cad;
  const std::size_t n = 5000;
  const std::vector<cad::Shape> shapes = {cad::cube(), cad::octahedron(), cad::prism(), cad::l_block(),
                                          cad::box_with_boss(), cad::fillet_chamfer_part(),
                                          cad::thin_plate_for(n, 3.0), cad::sphere(), cad::wedge(),
                                          cad::hexagonal_prism(), cad::step_block_for(n, 3.0)};
  for (const cad::Shape& shape : shapes) {
    std::vector<cad::V3> p, nrm;
    shape.sample(n, 11, p, nrm);
    const double h = shape.spacing(n), eps = 0.25 * h;
    double max_distance = 0, max_unit_error = 0, max_step_error = 0;
    std::size_t wrong_side = 0;
    for (std::size_t i = 0; i < n; ++i) {
      max_distance = std::max(max_distance, shape.distance(p[i]));
      max_unit_error = std::max(max_unit_error, std::abs(nrm[i].norm() - 1.0));
      if (!shape.features.empty() && shape.feature_distance(p[i]) < 4 * eps)
        continue; // a step along the normal can leave through the other face
      if (!shape.inside(p[i] - eps * nrm[i]) || shape.inside(p[i] + eps * nrm[i]))
        ++wrong_side;
      max_step_error = std::max(max_step_error, std::abs(shape.distance(p[i] + eps * nrm[i]) - eps));
    }
    check_near(max_distance, 0.0, 1e-12, shape.name + ": max distance of the samples to the surface");
    check_near(max_unit_error, 0.0, 1e-12, shape.name + ": max | |n| - 1 |");
    check_near(max_step_error / eps, 0.0, 1e-9, shape.name + ": distance of a step of 0.25 h outwards, relative error");
    check(wrong_side == 0, shape.name + ": normals point outwards (" + std::to_string(wrong_side) + " do not)");
  }
  auto turns = [](const cad::Shape& s, bool vertical) {
    std::multiset<long> t; // the turning angles of the vertical (or horizontal) edges, in degrees, rounded
    for (const auto& f : s.features)
      if (!f.arc && (std::abs((f.b - f.a).normalized().z()) > 0.5) == vertical)
        t.insert(std::lround(f.turn) * (f.convex ? 1 : -1));
    return t;
  };
  check((turns(cad::wedge(), true) == std::multiset<long>{105, 105, 150}), "wedge: edges turning by 150, 105, 105 degrees");
  check((turns(cad::hexagonal_prism(), true) == std::multiset<long>{60, 60, 60, 60, 60, 60}),
        "hexagonal prism: six edges turning by 60 degrees");
  check((turns(cad::step_block(0.05), true) == std::multiset<long>{-90, 90, 90, 90, 90, 90}),
        "step block: one concave and five convex vertical edges");
  const cad::Shape step = cad::step_block_for(n, 3.0);
  check_near(step.distance(cad::V3(-0.25, 1.0, 0.0)), 0.6 - 3.0 * step.spacing(n), 1e-12,
             "step block: distance above the high side = 1 - 0.4 - 3 h");
}

} // namespace

int main()
{
  test_random();
  test_plane();
  test_sphere();
  test_cube();
  test_cylinder();
  test_torus();
  test_bump();
  test_noise();
  test_cad_shapes();
  if (failures != 0) {
    std::printf("%d check(s) FAILED\n", failures);
    return 1;
  }
  std::printf("all checks passed\n");
  return 0;
}
