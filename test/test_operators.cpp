// SPDX-License-Identifier: GPL-3.0-or-later
//
// Foundation operators against ground truth and against CGAL: the Laplacian
// (Eq. 4, 8) on planes and spheres at two densities, the structure measure
// (Eq. 13-16) on planes and cubes, the sign of the signal (Eq. 2) on bumps, the
// estimated normals against CGAL::jet_estimate_normals, Sequential_tag
// against Parallel_tag, two internal shortcuts against what they replace
// (the k nearest neighbours taken from a wider search; exp of the Gaussian weights),
// and the orientation of whole faces by positions against the true normals.

#include "EMD_test_cad_shapes.h"
#include "EMD_test_util.h"

#include <CGAL/Point_set_EMD_3/internal/face_orientation.h>
#include <CGAL/Point_set_EMD_3/internal/feature_normals.h>
#include <CGAL/Point_set_EMD_3/internal/normals.h>
#include <CGAL/Point_set_EMD_3/internal/gaussian_weights.h>
#include <CGAL/Point_set_EMD_3/internal/point_cloud.h>
#include <CGAL/compute_laplacian_signal.h>
#include <CGAL/compute_structure_measure.h>
#include <CGAL/jet_estimate_normals.h>
#include <CGAL/mst_orient_normals.h>
#include <CGAL/point_set_laplacian_matrix.h>

using namespace EMD_test;
namespace EMD = CGAL::Point_set_EMD_3;

static const unsigned int k = 15;

struct Plane_errors
{
  double quadratic, linear, smooth_rms;
};

// L(x² + y²) = 4, L(linear) = 0 and L(sin x cos y) = -2 sin x cos y at interior points.
static Plane_errors plane_errors(double spacing)
{
  const int n = int(std::round(2.0 / spacing));
  Indexed_cloud c(sample_plane_grid(n, n, spacing, 0.6, 7));
  const Eigen::SparseMatrix<double> L =
    CGAL::point_set_laplacian_matrix<CGAL::Sequential_tag>(c.indices, k,
                                                           CGAL::parameters::point_map(c.point_map()));
  Eigen::VectorXd q(c.size()), lin(c.size()), s(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double x = c.points[i].x(), y = c.points[i].y();
    q[i] = x * x + y * y;
    lin[i] = 3 * x - 2 * y + 1;
    s[i] = std::sin(3 * x) * std::cos(2 * y);
  }
  const Eigen::VectorXd Lq = L * q, Ll = L * lin, Ls = L * s;
  Plane_errors e{0, 0, 0};
  std::size_t m = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double x = c.points[i].x(), y = c.points[i].y();
    if (std::abs(x) > 0.7 || std::abs(y) > 0.7)
      continue;
    e.quadratic = std::max(e.quadratic, std::abs(Lq[i] - 4.0));
    e.linear = std::max(e.linear, std::abs(Ll[i]));
    const double d = Ls[i] + 13.0 * s[i]; // Δ sin(3x)cos(2y) = -13 sin(3x)cos(2y)
    e.smooth_rms += d * d;
    ++m;
  }
  e.smooth_rms = std::sqrt(e.smooth_rms / double(m));
  return e;
}

static double sphere_rms_error(std::size_t n)
{
  Indexed_cloud c(sample_sphere(n, 1.0));
  const Eigen::SparseMatrix<double> L =
    CGAL::point_set_laplacian_matrix<CGAL::Sequential_tag>(c.indices, k,
                                                           CGAL::parameters::point_map(c.point_map()));
  Eigen::VectorXd z(c.size());
  for (std::size_t i = 0; i < c.size(); ++i)
    z[i] = c.points[i].z();
  const Eigen::VectorXd Lz = L * z;
  double e = 0;
  for (std::size_t i = 0; i < c.size(); ++i)
    e += (Lz[i] + 2 * z[i]) * (Lz[i] + 2 * z[i]);
  return std::sqrt(e / double(c.size()));
}

static void test_laplacian_consistency()
{
  std::cout << "Laplacian consistency (Eq. 4, 8)" << std::endl;
  const Plane_errors coarse = plane_errors(0.04), fine = plane_errors(0.02);
  // The rows are corrected to be exact on quadratics of the tangent plane, so on a
  // plane the first two are exact up to round-off at both densities.
  check(coarse.quadratic < 1e-8 && fine.quadratic < 1e-8, "plane: max |L(x²+y²) - 4| ~ 0",
        std::max(coarse.quadratic, fine.quadratic));
  check(coarse.linear < 1e-8 && fine.linear < 1e-8, "plane: max |L(3x-2y+1)| ~ 0",
        std::max(coarse.linear, fine.linear));
  // A non-polynomial function: the error is O(h²) and must shrink with density.
  check(coarse.smooth_rms < 0.5, "plane h=0.04: rms |L s - Δs| for s = sin3x cos2y (|Δs| <= 13)",
        coarse.smooth_rms);
  check(fine.smooth_rms < 0.5 * coarse.smooth_rms, "plane: error shrinks from h=0.04 to h=0.02",
        fine.smooth_rms / coarse.smooth_rms);
  const double s1 = sphere_rms_error(4000), s2 = sphere_rms_error(16000);
  check(s1 < 0.02, "unit sphere, 4000 points: rms |Lz + 2z|", s1);
  check(s2 < 0.75 * s1, "unit sphere: error shrinks from 4000 to 16000 points", s2 / s1);
}

static std::vector<double> structure_measure(Indexed_cloud& c)
{
  std::vector<double> D(c.size(), -1.0);
  CGAL::compute_structure_measure<CGAL::Sequential_tag>(c.indices, k,
                                                        EMD::parameters::structure_measure_map(CGAL::make_property_map(D))
                                                          .point_map(c.point_map()));
  return D;
}

static void test_structure_measure()
{
  std::cout << "Structure measure (Eq. 13-16)" << std::endl;
  Indexed_cloud plane(sample_plane_grid(40, 40, 0.05, 0.6, 3));
  const std::vector<double> Dp = structure_measure(plane);
  check(max_abs(Dp) < 1e-6, "plane: max D ~ 0", max_abs(Dp));

  const double side = 2.0, spacing = 0.1;
  Indexed_cloud cube(sample_cube(side, spacing));
  const std::vector<double> D = structure_measure(cube);
  double face = 0, edge = 0, corner = 0, dmin = 1, dmax = 0;
  std::size_t nf = 0, ne = 0, nc = 0;
  for (std::size_t i = 0; i < cube.size(); ++i) {
    const Point& p = cube.points[i];
    dmin = std::min(dmin, D[i]);
    dmax = std::max(dmax, D[i]);
    int on_faces = 0;
    for (int a = 0; a < 3; ++a)
      if (std::abs(std::abs(p[a]) - 0.5 * side) < 1e-9)
        ++on_faces;
    if (on_faces == 3) {
      corner += D[i];
      ++nc;
    } else if (on_faces == 2) {
      edge += D[i];
      ++ne;
    } else if (distance_to_cube_edges(p, side) > 3.5 * spacing) {
      face += D[i];
      ++nf;
    }
  }
  face /= double(nf);
  edge /= double(ne);
  corner /= double(nc);
  check(nc == 8 && ne > 0 && nf > 0, "cube: corners, edges and faces sampled", double(nc));
  check(dmin >= 0 && dmax <= 1, "cube: D in [0, 1]", dmax);
  check(face < 0.01, "cube: mean D on faces (> 3.5 h from edges) ~ 0", face);
  check(edge > 0.05 && edge > 10 * face, "cube: mean D on edges clearly larger", edge);
  check(corner > 1.2 * edge, "cube: mean D at corners largest", corner);
}

// Signal at the apex of a Gaussian bump z = ±a exp(-r²/w²); the exact value at the
// apex is f = -(κ1 + κ2) = ∓4a/w² with upward normals.
static double apex_signal(bool convex, bool with_normals)
{
  const double a = 0.2, w = 0.5;
  Indexed_cloud c(sample_bump(a, w, 1.5, 0.03, convex));
  std::vector<double> f(c.size(), 0.0);
  if (with_normals)
    CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(c.indices, k,
                                                         EMD::parameters::signal_map(CGAL::make_property_map(f))
                                                           .point_map(c.point_map())
                                                           .normal_map(c.normal_map()));
  else
    CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(c.indices, k,
                                                         EMD::parameters::signal_map(CGAL::make_property_map(f)).point_map(c.point_map()));
  std::size_t apex = 0;
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c.points[i].x() * c.points[i].x() + c.points[i].y() * c.points[i].y() <
        c.points[apex].x() * c.points[apex].x() + c.points[apex].y() * c.points[apex].y())
      apex = i;
  return f[apex];
}

static void test_signal_sign()
{
  std::cout << "Signal sign (Eq. 2): f = -(k1 + k2) with respect to the normals" << std::endl;
  const double exact = 4 * 0.2 / (0.5 * 0.5);
  const double convex = apex_signal(true, true), concave = apex_signal(false, true);
  check(convex < 0 && std::abs(convex + exact) < 0.1 * exact,
        "convex bump, exact normals: f(apex) ~ -4a/w² = -3.2", convex);
  check(concave > 0 && std::abs(concave - exact) < 0.1 * exact,
        "concave bump, exact normals: f(apex) ~ +4a/w² = +3.2", concave);
  const double convex_est = apex_signal(true, false), concave_est = apex_signal(false, false);
  check(convex_est < 0 && std::abs(convex_est + exact) < 0.1 * exact,
        "convex bump, estimated normals: f(apex) < 0", convex_est);
  check(concave_est > 0 && std::abs(concave_est - exact) < 0.1 * exact,
        "concave bump, estimated normals: f(apex) > 0", concave_est);
  Indexed_cloud sphere(sample_sphere(6000, 2.0));
  std::vector<double> f(sphere.size());
  CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(sphere.indices, k,
                                                       EMD::parameters::signal_map(CGAL::make_property_map(f)).point_map(sphere.point_map()));
  double mean = std::accumulate(f.begin(), f.end(), 0.0) / double(f.size());
  check(std::abs(mean + 1.0) < 0.01, "sphere R=2, estimated normals: mean f ~ -2/R = -1", mean);
}

static void test_normals_against_jet()
{
  std::cout << "Estimated normals against CGAL::jet_estimate_normals + mst_orient_normals"
            << std::endl;
  std::vector<Point_with_normal> pwn = sample_torus(1.0, 0.4, 0.04);
  add_gaussian_noise(pwn, 0.004, 11);
  Indexed_cloud c(pwn);
  // What CGAL computes on the same input.
  std::vector<Point_with_normal> cgal = pwn;
  CGAL::jet_estimate_normals<CGAL::Sequential_tag>(cgal, k,
                                                   CGAL::parameters::point_map(CGAL::First_of_pair_property_map<Point_with_normal>())
                                                     .normal_map(CGAL::Second_of_pair_property_map<Point_with_normal>()));
  // mst_orient_normals reorders its range: orient a copy that remembers the index.
  typedef std::tuple<Point, Vector, std::size_t> Item;
  std::vector<Item> items;
  for (std::size_t i = 0; i < cgal.size(); ++i)
    items.emplace_back(cgal[i].first, cgal[i].second, i);
  CGAL::mst_orient_normals(items, k,
                           CGAL::parameters::point_map(CGAL::Nth_of_tuple_property_map<0, Item>())
                             .normal_map(CGAL::Nth_of_tuple_property_map<1, Item>()));
  std::vector<Vector> jet(c.size());
  for (const Item& it : items)
    jet[std::get<2>(it)] = std::get<1>(it);
  double worst_angle = 0;
  for (std::size_t i = 0; i < c.size(); ++i)
    worst_angle = std::max(worst_angle, angle_degrees(jet[i], pwn[i].second));
  check(worst_angle < 30, "CGAL's oriented jet normals are outward on the torus (max angle, deg)",
        worst_angle);

  std::vector<double> f_estimated(c.size()), f_given(c.size());
  CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(c.indices, k,
                                                       EMD::parameters::signal_map(CGAL::make_property_map(f_estimated)).point_map(c.point_map()));
  CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(c.indices, k,
                                                       EMD::parameters::signal_map(CGAL::make_property_map(f_given))
                                                         .point_map(c.point_map())
                                                         .normal_map(CGAL::make_property_map(jet)));
  const double diff = max_abs_difference(f_estimated, f_given) / max_abs(f_given);
  check(diff < 1e-6, "signal without normal_map == signal with CGAL's jet normals (rel.)", diff);
}

static void test_sequential_equals_parallel()
{
  std::cout << "Sequential_tag and Parallel_tag agree" << std::endl;
#ifdef CGAL_LINKED_WITH_TBB
  Indexed_cloud c(noisy_cube(2.0, 0.05, 0.02, 5));
  std::vector<double> Ds(c.size()), Dp(c.size()), fs(c.size()), fp(c.size());
  CGAL::compute_structure_measure<CGAL::Sequential_tag>(c.indices, k,
                                                        EMD::parameters::structure_measure_map(CGAL::make_property_map(Ds)).point_map(c.point_map()));
  CGAL::compute_structure_measure<CGAL::Parallel_tag>(c.indices, k,
                                                      EMD::parameters::structure_measure_map(CGAL::make_property_map(Dp)).point_map(c.point_map()));
  check(max_abs_difference(Ds, Dp) == 0, "structure measure identical", max_abs_difference(Ds, Dp));
  const auto Ls = CGAL::point_set_laplacian_matrix<CGAL::Sequential_tag>(c.indices, k,
                                                                         EMD::parameters::structure_measure_map(CGAL::make_property_map(Ds)).point_map(c.point_map()));
  const auto Lp = CGAL::point_set_laplacian_matrix<CGAL::Parallel_tag>(c.indices, k,
                                                                       EMD::parameters::structure_measure_map(CGAL::make_property_map(Ds)).point_map(c.point_map()));
  const double dl = (Eigen::SparseMatrix<double>(Ls - Lp)).norm();
  check(Ls.nonZeros() == Lp.nonZeros() && dl == 0, "feature-aware Laplacian identical", dl);
  CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(c.indices, k,
                                                       EMD::parameters::signal_map(CGAL::make_property_map(fs)).point_map(c.point_map()));
  CGAL::compute_laplacian_signal<CGAL::Parallel_tag>(c.indices, k,
                                                     EMD::parameters::signal_map(CGAL::make_property_map(fp)).point_map(c.point_map()));
  const double df = max_abs_difference(fs, fp) / max_abs(fs);
  check(df == 0, "signal identical", df);
#else
  check(false, "TBB is not available: Parallel_tag cannot be tested");
#endif
}

// The k nearest taken from the 60 nearest are the k nearest of a search for k
// (random points: no ties), and exp_nonpositive() is std::exp within 1e-15 from 0
// to -700, with no NaN out (NaN and -inf give a value in [0, 1e-300]).
static void test_internal_shortcuts()
{
  std::cout << "Internal shortcuts against what they replace" << std::endl;
  namespace I = EMD::internal;
  I::Local_points cloud;
  Random rng(7);
  for (int i = 0; i < 3000; ++i)
    cloud.local.emplace_back(rng.uniform(), rng.uniform(), 0.1 * rng.uniform());
  I::Progress progress;
  I::Neighborhood wide, direct, prefix;
  I::compute_neighborhood<CGAL::Sequential_tag>(cloud, 60, wide, progress);
  I::compute_neighborhood<CGAL::Sequential_tag>(cloud, k, direct, progress);
  I::nearest_neighbors_of(wide, k, prefix);
  check(prefix.k == k && prefix.index == direct.index && prefix.squared_distance == direct.squared_distance,
        "the k nearest of the 60 nearest == the k nearest");

  std::vector<double> x, y;
  for (int a = 0; a <= 70000; ++a)
    x.push_back(-0.01 * a - 1e-3 * rng.uniform());
  x.push_back(0.0);
  x.push_back(-0.0);
  y.resize(x.size());
  double worst = 0;
  for (int build = 0; build < 2; ++build) { // the dispatched build, then the baseline one
    if (build == 0)
      I::exp_nonpositive(x.data(), y.data(), x.size());
    else
      I::exp_nonpositive_body(x.data(), y.data(), x.size());
    for (std::size_t a = 0; a < x.size(); ++a)
      worst = std::max(worst, std::abs(y[a] - std::exp(x[a])) / std::exp(x[a]));
  }
  check(worst < 1e-15 && y[y.size() - 1] == 1.0 && y[y.size() - 2] == 1.0,
        "exp_nonpositive() == std::exp within 1e-15 (relative) on [-700, 0]", worst);
  double odd[3] = {std::nan(""), -std::numeric_limits<double>::infinity(), -1e6};
  I::exp_nonpositive(odd, odd, 3);
  bool tiny = true;
  for (double v : odd)
    tiny = tiny && v >= 0 && v <= 1e-300;
  check(tiny, "exp_nonpositive() of NaN, -inf and -1e6 lies in [0, 1e-300]");
}

// n points sampled on `shape` (seed 77) with their true normals, and the same points
// with Gaussian noise of 0.5 h drawn from `rng`, in local coordinates.
static EMD::internal::Local_points noisy_sample(const EMD_test::cad::Shape& shape, std::size_t n, Random& rng,
                                                std::vector<EMD_test::cad::V3>& p,
                                                std::vector<EMD_test::cad::V3>& truth)
{
  const double h = shape.spacing(n);
  shape.sample(n, 77, p, truth);
  EMD::internal::Local_points cloud;
  for (const EMD_test::cad::V3& q : p)
    cloud.local.emplace_back(q.x() + rng.gaussian(0.5 * h), q.y() + rng.gaussian(0.5 * h), q.z() + rng.gaussian(0.5 * h));
  return cloud;
}

// internal/face_orientation.h on noisy points (σ = 0.5 h) with their true outward
// normals, one face of which is reversed as a spanning tree reverses it: the long face
// of a 30° wedge (whose normals turn by 150° across the apex) and a face of the
// octahedron are turned back (all but at most 1 point in 1000); with no face reversed
// the wedge, the cube and the sphere are left bitwise as they were.
static void test_face_orientation()
{
  std::cout << "Faces oriented by their positions" << std::endl;
  namespace I = EMD::internal;
  namespace cad = EMD_test::cad;
  const std::size_t n = 8000;
  const auto run = [&](const cad::Shape& shape, const std::string& name, bool reverse_one) {
    const double h = shape.spacing(n);
    std::vector<cad::V3> p, truth;
    Random rng(5);
    const I::Local_points cloud = noisy_sample(shape, n, rng, p, truth);
    I::Progress progress;
    I::Neighborhood nb;
    I::compute_neighborhood<CGAL::Sequential_tag>(cloud, 60, nb, progress);
    // the face of the first point, reversed: the points whose true normal is its
    std::vector<I::Vec3> normals(truth.begin(), truth.end());
    std::size_t reversed = 0;
    if (reverse_one)
      for (std::size_t i = 0; i < n; ++i)
        if (truth[i].dot(truth[0]) > 0.999) {
          normals[i] = -normals[i];
          ++reversed;
        }
    const std::vector<I::Vec3> before = normals;
    const std::size_t changed = I::orient_faces_by_positions(cloud, nb, normals, 0.5 * h);
    std::size_t agree = 0;
    for (std::size_t i = 0; i < n; ++i)
      agree += normals[i].dot(truth[i]) > 0;
    const double wrong = double(std::min(agree, n - agree)) / double(n); // up to the global sign
    // a point of a few at the vertices may take its orientation from another face's
    // points (the octahedron: 2 of 8000)
    if (reverse_one)
      check(reversed > 500 && wrong <= 0.001,
            "  " + name + ", one face of " + std::to_string(reversed) + " points reversed: turned back (share wrong)",
            wrong);
    else
      check(changed == 0 && normals == before, "  " + name + ", no face reversed: left as it was");
  };
  run(cad::wedge(), "wedge", true);
  run(cad::octahedron(), "octahedron", true);
  run(cad::wedge(), "wedge", false);
  run(cad::cube(), "cube", false);
  run(cad::sphere(), "sphere", false);
}

// The same step inside feature_aware_normals(), from normals as the package gets them:
// the 30° wedge's true normals with random signs, oriented by the spanning tree over
// 15 neighbours (which steps across the apex, whose normals turn by 150°, and turns a
// long face inward), at σ = 0.5 h. Far from the apex (8 h or more) the points' normals
// must agree with the true outward ones (up to the global sign) with the step, and the
// tree's must not (else the case tests nothing).
static void test_face_orientation_in_feature_normals()
{
  std::cout << "Faces oriented by their positions, within the feature-aware normals" << std::endl;
  namespace I = EMD::internal;
  namespace cad = EMD_test::cad;
  const std::size_t n = 8000;
  const cad::Shape shape = cad::wedge();
  const double h = shape.spacing(n);
  std::vector<cad::V3> p, truth;
  Random rng(11);
  const I::Local_points cloud = noisy_sample(shape, n, rng, p, truth);
  I::Progress progress;
  I::Neighborhood nb15, nb60;
  I::compute_neighborhood<CGAL::Sequential_tag>(cloud, 15, nb15, progress);
  I::compute_neighborhood<CGAL::Sequential_tag>(cloud, I::feature_neighborhood_size(15), nb60, progress);
  std::vector<I::Vec3> oriented(truth.begin(), truth.end());
  for (I::Vec3& v : oriented)
    if (rng.uniform() < 0.5)
      v = -v;
  I::orient_normals_by_spanning_tree(cloud, nb15, oriented);
  // the apex line: the extrusion's axis through the triangle's 30° corner
  const double half = CGAL_PI / 12;
  const I::Vec3 apex(-2.0 / 3.0 * std::cos(half), 0, 0);
  const auto wrong_far = [&](const std::vector<I::Vec3>& normals) {
    std::size_t far = 0, agree = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double dx = p[i].x() - apex.x(), dy = p[i].y() - apex.y();
      if (std::sqrt(dx * dx + dy * dy) < 8 * h)
        continue;
      ++far;
      agree += normals[i].dot(truth[i]) > 0;
    }
    return double(std::min(agree, far - agree)) / double(far);
  };
  const double noise = 0.5 * h;
  const std::vector<I::Vec3> tree = I::feature_aware_normals<CGAL::Sequential_tag>(cloud, nb60, oriented, noise, 0, nullptr, false);
  const std::vector<I::Vec3> faces = I::feature_aware_normals<CGAL::Sequential_tag>(cloud, nb60, oriented, noise, 0, nullptr, true);
  check(wrong_far(tree) > 0.2, "  the tree alone: a long face reversed (share wrong 8 h or more from the apex)", wrong_far(tree));
  check(wrong_far(faces) < 0.05, "  with the face step: turned back (share wrong 8 h or more from the apex)", wrong_far(faces));
}

int main()
{
  test_laplacian_consistency();
  test_structure_measure();
  test_signal_sign();
  test_normals_against_jet();
  test_sequential_equals_parallel();
  test_internal_shortcuts();
  test_face_orientation();
  test_face_orientation_in_feature_normals();
  return finish("test_operators");
}
