// SPDX-License-Identifier: GPL-3.0-or-later
//
// Foundation functions under change of scale and origin, and of the order of the
// points (bitwise the same results), on bad input, with
// both orders of named parameters, and under cancellation through `callback`;
// every public function on clouds with exact and near duplicates; and a
// randomized test: every public function on a few hundred small awkward clouds
// must finish with finite output, or raise a package exception with the input
// bitwise unchanged; and two denoisings at once in two threads of one program.

#include "EMD_test_util.h"

#include <CGAL/compute_laplacian_signal.h>
#include <CGAL/compute_structure_measure.h>
#include <CGAL/emd_detect_feature_points.h>
#include <CGAL/emd_enhance_point_set.h>
#include <CGAL/emd_smooth_point_set.h>
#include <CGAL/emd_smooth_point_set_in_tiles.h>
#include <CGAL/Point_set_EMD_3/Point_set_mode_decomposition.h>
#include <CGAL/point_set_laplacian_matrix.h>

#include <algorithm>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <thread>

using namespace EMD_test;
namespace EMD = CGAL::Point_set_EMD_3;

static const unsigned int k = 12;

struct Measures
{
  std::vector<double> D, f;
};

static Measures measures(Indexed_cloud& c)
{
  Measures m{std::vector<double>(c.size()), std::vector<double>(c.size())};
  CGAL::compute_structure_measure<CGAL::Sequential_tag>(c.indices, k,
                                                        EMD::parameters::structure_measure_map(CGAL::make_property_map(m.D)).point_map(c.point_map()));
  CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(c.indices, k,
                                                       EMD::parameters::signal_map(CGAL::make_property_map(m.f)).point_map(c.point_map()));
  return m;
}

static void test_invariance()
{
  std::cout << "Scale and translation invariance" << std::endl;
  const std::vector<Point_with_normal> pwn = noisy_cube(1.0, 0.04, 0.01, 21);
  Indexed_cloud a(pwn), b(pwn);
  const double s = 1000.0;
  for (Point& p : b.points)
    p = Point(s * p.x() + 5e6, s * p.y() + 5e6, s * p.z());
  const Measures ma = measures(a), mb = measures(b);
  check(max_abs_difference(ma.D, mb.D) < 1e-6, "D unchanged (max abs diff, D in [0,1])",
        max_abs_difference(ma.D, mb.D));
  // f has the dimension 1/length: f·h is scale-free, i.e. f_b = f_a / s.
  std::vector<double> fb_rescaled = mb.f;
  for (double& x : fb_rescaled)
    x *= s;
  const double rel = max_abs_difference(ma.f, fb_rescaled) / max_abs(ma.f);
  check(rel < 1e-6, "normalised signal unchanged (max diff / max |f|)", rel);
}

// Points sampled without noise: every noise estimate reads zero (or rounding), and the
// feature-aware operator's scales then come from a floor relative to the spacing
// (internal::noise_floor()). Without it the denoising moved such points off the surface
// (RMS 0.1 h on this cube) by amounts that changed with the scale of the cloud.
static void test_noise_free()
{
  std::cout << "Points without noise" << std::endl;
  Random rng(3);
  std::vector<Point_with_normal> pwn;
  for (int i = 0; i < 6000; ++i) { // uniform on the faces of the unit cube
    double c[3] = {rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5};
    const int face = i % 6;
    c[face / 2] = face % 2 ? 0.5 : -0.5;
    double n[3] = {0, 0, 0};
    n[face / 2] = face % 2 ? 1 : -1;
    pwn.emplace_back(Point(c[0], c[1], c[2]), Vector(n[0], n[1], n[2]));
  }
  const double h = 0.5 * std::sqrt(6.0 / double(pwn.size())); // expected mean spacing
  const double s = 1000.0;
  Indexed_cloud a(pwn), b(pwn);
  for (Point& p : b.points)
    p = Point(s * p.x() + 5e6, s * p.y() - 3e6, s * p.z());
  CGAL::emd_smooth_point_set<CGAL::Parallel_if_available_tag>(a.indices, k, CGAL::parameters::point_map(a.point_map()));
  CGAL::emd_smooth_point_set<CGAL::Parallel_if_available_tag>(b.indices, k, CGAL::parameters::point_map(b.point_map()));
  double sum = 0, moved = 0;
  for (std::size_t i = 0; i < pwn.size(); ++i) {
    const double d = distance_to_cube(a.points[i], 1.0);
    sum += d * d;
    const Point& q = b.points[i];
    const Point back((q.x() - 5e6) / s, (q.y() + 3e6) / s, q.z() / s);
    moved = std::max(moved, std::sqrt(CGAL::squared_distance(back, a.points[i])));
  }
  const double rms = std::sqrt(sum / double(pwn.size()));
  check(rms <= 0.01 * h, "emd_smooth_point_set keeps exact points on the cube (RMS distance / h)", rms / h);
  check(moved <= 0.01 * h, "the same cloud scaled by 1000 and moved: the same output (max difference / h)",
        moved / h);
}

// The points are processed in a spatial order of their own (internal/coincident_points.h,
// spatial_order()), so the order of the input cannot change the results: a shuffled
// cloud gives bitwise the shuffled results. (Except where points share a Morton cell,
// closer than 2^-21 of the extent, and keep their input order; and near duplicates keep
// their first copy. This cloud has neither.)
static void test_input_order()
{
  std::cout << "Input order" << std::endl;
  const std::vector<Point_with_normal> pwn = noisy_cube(1.0, 0.03, 0.01, 5);
  const std::size_t n = pwn.size();
  std::vector<std::size_t> shuffle(n); // shuffled[i] = pwn[shuffle[i]]
  std::iota(shuffle.begin(), shuffle.end(), std::size_t(0));
  std::shuffle(shuffle.begin(), shuffle.end(), std::mt19937(11));
  std::vector<Point_with_normal> shuffled;
  for (std::size_t j : shuffle)
    shuffled.push_back(pwn[j]);
  Indexed_cloud a(pwn), b(shuffled);
  // the feature-aware denoising, three passes, in parallel
  CGAL::emd_smooth_point_set<CGAL::Parallel_if_available_tag>(a.indices, k, CGAL::parameters::point_map(a.point_map()));
  CGAL::emd_smooth_point_set<CGAL::Parallel_if_available_tag>(b.indices, k, CGAL::parameters::point_map(b.point_map()));
  std::size_t differ = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      const double x = b.points[i][c], y = a.points[shuffle[i]][c];
      differ += std::memcmp(&x, &y, sizeof(double)) != 0;
    }
  check(differ == 0, "emd_smooth_point_set of the shuffled cloud: the shuffled output, bitwise (coordinates differing)",
        double(differ));
  Indexed_cloud c(pwn), d(shuffled);
  const Measures mc = measures(c), md = measures(d);
  std::size_t D_differ = 0, f_differ = 0;
  for (std::size_t i = 0; i < n; ++i) {
    D_differ += std::memcmp(&md.D[i], &mc.D[shuffle[i]], sizeof(double)) != 0;
    f_differ += std::memcmp(&md.f[i], &mc.f[shuffle[i]], sizeof(double)) != 0;
  }
  check(D_differ == 0 && f_differ == 0, "structure measure and signal of the shuffled cloud, bitwise (values differing)",
        double(D_differ + f_differ));
  const Eigen::SparseMatrix<double> Lc = CGAL::point_set_laplacian_matrix<CGAL::Sequential_tag>(
    c.indices, k, CGAL::parameters::point_map(c.point_map()));
  const Eigen::SparseMatrix<double> Ld = CGAL::point_set_laplacian_matrix<CGAL::Sequential_tag>(
    d.indices, k, CGAL::parameters::point_map(d.point_map()));
  std::size_t L_differ = std::size_t(std::abs(Lc.nonZeros() - Ld.nonZeros()));
  for (Eigen::Index col = 0; col < Ld.outerSize(); ++col)
    for (Eigen::SparseMatrix<double>::InnerIterator it(Ld, col); it; ++it) {
      const double x = it.value(), y = Lc.coeff(Eigen::Index(shuffle[std::size_t(it.row())]),
                                                 Eigen::Index(shuffle[std::size_t(it.col())]));
      L_differ += std::memcmp(&x, &y, sizeof(double)) != 0;
    }
  check(L_differ == 0, "Laplacian matrix of the shuffled cloud: the shuffled matrix, bitwise (entries differing)",
        double(L_differ));
}

static bool all_finite(const std::vector<double>& v)
{
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

static bool finite_point(const Point& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }

static bool all_finite(const std::vector<Point>& v) { return std::all_of(v.begin(), v.end(), finite_point); }

// Runs `call` and reports whether it threw Invalid_input (printing its message).
template <typename Call>
static bool throws_invalid(Call call)
{
  try {
    call();
  } catch (const EMD::Invalid_input& e) {
    std::cout << "    (" << e.what() << ")" << std::endl;
    return true;
  }
  return false;
}

// Valid values at the edges of double precision, and values outside an enum, found by
// a fuzzing run: each once gave a NaN, a wrong rejection or no error at all.
static void test_extreme_values()
{
  std::cout << "Extreme but valid values, and enums out of range" << std::endl;
  const Indexed_cloud sphere(sample_sphere(300, 1.0));
  {
    // a noise level of 1e-300: the offset gate's exponent overflowed and the signal was NaN
    Indexed_cloud c = sphere;
    EMD::Point_set_mode_decomposition<CGAL::Sequential_tag> d;
    d.compute(c.indices, k, EMD::parameters::noise_level(1e-300, EMD::parameters::feature_aware_laplacian(true, CGAL::parameters::point_map(c.point_map()))));
    check(all_finite(d.signal()) && d.noise_level() > 0, "  noise_level = 1e-300: a finite signal, the floor of the estimates used",
          d.noise_level());
    std::vector<Point> out = c.points;
    const bool done = CGAL::emd_smooth_point_set<CGAL::Sequential_tag>(out, k, EMD::parameters::noise_level(1e-300));
    check(done && all_finite(out), "  emd_smooth_point_set with noise_level = 1e-300: finite output");
  }
  {
    // coefficients whose sum overflows are the caller's error (a noisy sphere: IMFs of
    // order 1, so that 1.7e308 times their sum overflows)
    std::vector<Point_with_normal> pwn = sample_sphere(300, 1.0);
    add_gaussian_noise(pwn, 0.01, 3);
    Indexed_cloud c(pwn);
    EMD::Point_set_mode_decomposition<CGAL::Sequential_tag> d;
    d.compute(c.indices, k, CGAL::parameters::point_map(c.point_map()));
    const std::vector<double> phi(d.number_of_imfs(), 1.7e308);
    std::vector<double> sum = d.residue();
    for (std::size_t i = 0; i < d.number_of_imfs(); ++i) {
      const std::vector<double> h = d.imf(i);
      for (std::size_t p = 0; p < sum.size(); ++p)
        sum[p] += phi[i] * h[p];
    }
    check(!all_finite(sum), "  (the sum of these coefficients' IMFs overflows)");
    check(throws_invalid([&] { d.synthesize(phi); }), "  synthesize() with coefficients whose sum overflows: Invalid_input");
  }
  {
    // normals of any finite nonzero length are valid, however long or short
    Indexed_cloud unit = sphere, tiny = sphere, huge = sphere;
    for (std::size_t i = 0; i < unit.size(); ++i) {
      tiny.normals[i] = 1e-170 * unit.normals[i];
      huge.normals[i] = 1e300 * unit.normals[i];
    }
    std::vector<double> fu(unit.size()), ft(unit.size()), fh(unit.size());
    CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(unit.indices, k, EMD::parameters::signal_map(CGAL::make_property_map(fu)).point_map(unit.point_map()).normal_map(unit.normal_map()));
    bool ok = true;
    try {
      CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(tiny.indices, k, EMD::parameters::signal_map(CGAL::make_property_map(ft)).point_map(tiny.point_map()).normal_map(tiny.normal_map()));
      CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(huge.indices, k, EMD::parameters::signal_map(CGAL::make_property_map(fh)).point_map(huge.point_map()).normal_map(huge.normal_map()));
    } catch (const std::exception& e) {
      std::cout << "    (" << e.what() << ")" << std::endl;
      ok = false;
    }
    const double scale = max_abs(fu);
    check(ok && max_abs_difference(fu, ft) <= 1e-12 * scale && max_abs_difference(fu, fh) <= 1e-12 * scale,
          "  normals of length 1e-170 and 1e300: the signal of unit normals (max difference / max |f|)",
          ok ? std::max(max_abs_difference(fu, ft), max_abs_difference(fu, fh)) / scale : -1.0);
  }
  {
    Indexed_cloud c = sphere;
    std::vector<Eigen::Vector3d> sides(c.size(), Eigen::Vector3d::Zero());
    sides[7] = Eigen::Vector3d(std::numeric_limits<double>::quiet_NaN(), 0, 1);
    EMD::Point_set_mode_decomposition<CGAL::Sequential_tag> d;
    check(throws_invalid([&] {
            d.compute(c.indices, k, EMD::parameters::sheet_sides(&sides, EMD::parameters::feature_aware_laplacian(true, CGAL::parameters::point_map(c.point_map()))));
          }),
          "  sheet_sides with a NaN vector: Invalid_input");
    check(throws_invalid([&] {
            d.compute(c.indices, k, EMD::parameters::decomposition_algorithm(EMD::Decomposition_algorithm(7), CGAL::parameters::point_map(c.point_map())));
          }),
          "  decomposition_algorithm out of the enum: Invalid_input");
    check(throws_invalid([&] {
            d.compute(c.indices, k, EMD::parameters::mean_envelope(EMD::Mean_envelope(7), CGAL::parameters::point_map(c.point_map())));
          }),
          "  mean_envelope out of the enum: Invalid_input");
  }
  {
    // tiles of a cloud whose every point has an exact copy: the spacing counts each once
    std::vector<Point> pts;
    for (const auto& p : sample_sphere(1100, 1.0)) {
      pts.push_back(p.first);
      pts.push_back(p.first);
    }
    bool ok = true;
    try {
      CGAL::emd_smooth_point_set_in_tiles<CGAL::Sequential_tag>(pts, k, EMD::parameters::tile_size(1000));
    } catch (const std::exception& e) {
      std::cout << "    (" << e.what() << ")" << std::endl;
      ok = false;
    }
    bool copies_agree = true;
    for (std::size_t i = 0; i + 1 < pts.size(); i += 2)
      copies_agree = copies_agree && pts[i] == pts[i + 1];
    check(ok && all_finite(pts) && copies_agree, "  tiles of a cloud of exact pairs: finite output, each pair's copies alike");
  }
}

// Runs `call`, expects Invalid_input, and checks that `sentinel` was not written.
template <typename Call>
static void expect_invalid(const char* what, Call call, const std::vector<double>& out)
{
  bool thrown = false;
  std::string message;
  try {
    call();
  } catch (const EMD::Invalid_input& e) {
    thrown = true;
    message = e.what();
  }
  bool untouched = true;
  for (double x : out)
    untouched = untouched && x == -7.0;
  std::cout << "    (" << message << ")" << std::endl;
  check(thrown && untouched, what);
}

// The three functions on one cloud, each expected to throw before writing.
static void expect_all_invalid(const std::string& what, Indexed_cloud c, unsigned int kk)
{
  std::vector<double> out(c.size(), -7.0);
  const auto before = c.points;
  expect_invalid((what + ": compute_structure_measure").c_str(), [&] {
    CGAL::compute_structure_measure<CGAL::Sequential_tag>(c.indices, kk,
                                                          EMD::parameters::structure_measure_map(CGAL::make_property_map(out)).point_map(c.point_map()));
  },
                 out);
  expect_invalid((what + ": compute_laplacian_signal").c_str(), [&] {
    CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(c.indices, kk,
                                                         EMD::parameters::signal_map(CGAL::make_property_map(out)).point_map(c.point_map()));
  },
                 out);
  expect_invalid((what + ": point_set_laplacian_matrix").c_str(), [&] {
    CGAL::point_set_laplacian_matrix<CGAL::Sequential_tag>(c.indices, kk,
                                                           CGAL::parameters::point_map(c.point_map()));
  },
                 out);
  // Bitwise comparison: a NaN coordinate must stay the same NaN.
  bool same = before.size() == c.points.size();
  for (std::size_t i = 0; same && i < before.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      const double x = before[i][a], y = c.points[i][a];
      same = same && std::memcmp(&x, &y, sizeof(double)) == 0;
    }
  check(same, (what + ": points unchanged").c_str());
}

static Indexed_cloud cloud_of(const std::vector<Point>& pts)
{
  std::vector<Point_with_normal> pwn;
  for (const Point& p : pts)
    pwn.emplace_back(p, Vector(0, 0, 1));
  return Indexed_cloud(pwn);
}

static void test_bad_input()
{
  std::cout << "Bad input raises Invalid_input before anything is written" << std::endl;
  const Indexed_cloud good(sample_sphere(200, 1.0));
  expect_all_invalid("empty range", cloud_of({}), k);
  expect_all_invalid("k + 1 > number of points", cloud_of(std::vector<Point>(good.points.begin(), good.points.begin() + 10)), k);
  expect_all_invalid("k < 2", good, 1);
  {
    Indexed_cloud c = good;
    c.points[17] = Point(0.1, std::numeric_limits<double>::quiet_NaN(), 0.3);
    expect_all_invalid("NaN coordinate", c, k);
    c.points[17] = Point(std::numeric_limits<double>::infinity(), 0, 0);
    expect_all_invalid("infinite coordinate", c, k);
  }
  expect_all_invalid("all points identical", cloud_of(std::vector<Point>(50, Point(1, 2, 3))), k);
  {
    std::vector<Point> line;
    for (int i = 0; i < 50; ++i)
      line.emplace_back(0.1 * i, 0.2 * i, -0.05 * i);
    expect_all_invalid("collinear points", cloud_of(line), k);
  }
  {
    Indexed_cloud c = good;
    std::vector<double> out(c.size(), -7.0);
    expect_invalid(
      "alpha = -1", [&] {
        CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(c.indices, k,
                                                             EMD::parameters::alpha(-1.0, EMD::parameters::signal_map(CGAL::make_property_map(out)).point_map(c.point_map())));
      },
      out);
    expect_invalid(
      "theta = 0", [&] {
        CGAL::compute_structure_measure<CGAL::Sequential_tag>(c.indices, k,
                                                              EMD::parameters::structure_measure_map(CGAL::make_property_map(out),
                                                                                                     EMD::parameters::theta(0.0).point_map(c.point_map())));
      },
      out);
  }
  {
    Indexed_cloud c = good;
    c.normals[3] = Vector(0, 0, 0);
    std::vector<double> out(c.size(), -7.0);
    expect_invalid(
      "a zero normal in normal_map", [&] {
        CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(c.indices, k,
                                                             EMD::parameters::signal_map(CGAL::make_property_map(out))
                                                               .point_map(c.point_map())
                                                               .normal_map(c.normal_map()));
      },
      out);
  }
  {
    Indexed_cloud c = good;
    std::vector<double> bad_D(c.size(), 0.2), out(c.size(), -7.0);
    bad_D[5] = 1.5;
    expect_invalid(
      "structure measure outside [0, 1]", [&] {
        CGAL::point_set_laplacian_matrix<CGAL::Sequential_tag>(c.indices, k,
                                                               EMD::parameters::structure_measure_map(CGAL::make_property_map(bad_D)).point_map(c.point_map()));
      },
      out);
  }
  // Coplanar input is valid: Eq. 16 is defined and D = 0 everywhere (documented).
  Indexed_cloud plane(sample_plane_grid(20, 20, 0.1, 0.5, 2));
  std::vector<double> D(plane.size(), -7.0);
  CGAL::compute_structure_measure<CGAL::Sequential_tag>(plane.indices, k,
                                                        EMD::parameters::structure_measure_map(CGAL::make_property_map(D)).point_map(plane.point_map()));
  check(max_abs(D) < 1e-9, "coplanar points: D = 0 everywhere", max_abs(D));
}

static void test_named_parameter_orders()
{
  std::cout << "Package and CGAL named parameters, in either order" << std::endl;
  Indexed_cloud c(sample_cube(1.0, 0.05));
  std::vector<double> d1(c.size()), d2(c.size()), d3(c.size()), ddef(c.size());
  const double theta = 0.2;
  // A package parameter wrapping a CGAL chain.
  CGAL::compute_structure_measure<CGAL::Sequential_tag>(c.indices, k,
                                                        EMD::parameters::structure_measure_map(CGAL::make_property_map(d1),
                                                                                               EMD::parameters::theta(theta, CGAL::parameters::point_map(c.point_map()).callback(std::function<bool(double)>([](double) { return true; })))));
  // A CGAL chain continuing from a package parameter.
  CGAL::compute_structure_measure<CGAL::Sequential_tag>(c.indices, k,
                                                        EMD::parameters::structure_measure_map(CGAL::make_property_map(d2))
                                                          .point_map(c.point_map())
                                                          .geom_traits(Kernel()));
  CGAL::compute_structure_measure<CGAL::Sequential_tag>(c.indices, k,
                                                        EMD::parameters::theta(theta, EMD::parameters::structure_measure_map(CGAL::make_property_map(d3)))
                                                          .point_map(c.point_map()));
  CGAL::compute_structure_measure<CGAL::Sequential_tag>(c.indices, k,
                                                        EMD::parameters::structure_measure_map(CGAL::make_property_map(ddef)).point_map(c.point_map()));
  check(max_abs_difference(d1, d3) == 0, "theta read the same in both orders",
        max_abs_difference(d1, d3));
  check(max_abs_difference(d2, ddef) == 0, "a chain with geom_traits gives the default result");
  check(max_abs_difference(d1, ddef) > 1e-3, "theta = 0.2 differs from the default (it is read)",
        max_abs_difference(d1, ddef));
}

static void test_cancellation()
{
  std::cout << "Cancellation through callback leaves the outputs unchanged" << std::endl;
  Indexed_cloud c(sample_sphere(20000, 1.0));
  std::vector<double> out(c.size(), -7.0);
  int calls = 0;
  std::vector<double> reported;
  const std::function<bool(double)> stop_at_second = [&](double p) {
    reported.push_back(p);
    return ++calls < 2;
  };
  const bool done = CGAL::compute_structure_measure<CGAL::Sequential_tag>(c.indices, k,
                                                                          EMD::parameters::structure_measure_map(CGAL::make_property_map(out))
                                                                            .point_map(c.point_map())
                                                                            .callback(stop_at_second));
  bool untouched = std::all_of(out.begin(), out.end(), [](double x) { return x == -7.0; });
  check(!done && untouched && calls == 2, "compute_structure_measure returns false, writes nothing");
  calls = 0;
  const bool done_f = CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(c.indices, k,
                                                                           EMD::parameters::signal_map(CGAL::make_property_map(out)).point_map(c.point_map()).callback(stop_at_second));
  untouched = std::all_of(out.begin(), out.end(), [](double x) { return x == -7.0; });
  check(!done_f && untouched, "compute_laplacian_signal returns false, writes nothing");
  calls = 0;
  const auto L = CGAL::point_set_laplacian_matrix<CGAL::Sequential_tag>(c.indices, k,
                                                                        CGAL::parameters::point_map(c.point_map()).callback(stop_at_second));
  check(L.rows() == 0, "point_set_laplacian_matrix returns an empty matrix");
  // A callback that never cancels sees a monotone progress ending at 1.
  reported.clear();
  CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(c.indices, k,
                                                       EMD::parameters::signal_map(CGAL::make_property_map(out)).point_map(c.point_map()).callback(std::function<bool(double)>([&](double p) { reported.push_back(p); return true; })));
  check(std::is_sorted(reported.begin(), reported.end()) && !reported.empty() &&
          reported.back() == 1.0,
        "progress is monotone and reaches 1", double(reported.size()));
}

static double max_distance(const Point& a, const Point& b) { return std::sqrt(CGAL::squared_distance(a, b)); }

/// A sphere of 3000 points in which point 0 has 200 more copies, exact or moved by
/// 1e-12 h: every copy ends where point 0 ends without them, the other points as
/// they end without them, and nothing is NaN. Too few distinct points for k: a
/// clear error.
static void test_coincident_points()
{
  std::cout << "Coincident points count once" << std::endl;
  const std::vector<Point_with_normal> sphere = sample_sphere(3000, 1.0);
  const double h = mean_nearest_neighbor_distance(sphere);
  const std::size_t n = sphere.size(), copies = 200;
  Indexed_cloud alone(sphere);
  CGAL::emd_smooth_point_set<CGAL::Sequential_tag>(alone.indices, k, CGAL::parameters::point_map(alone.point_map()));
  std::vector<double> D_alone(n), f_alone(n);
  {
    Indexed_cloud c(sphere);
    CGAL::compute_structure_measure<CGAL::Sequential_tag>(c.indices, k,
                                                          EMD::parameters::structure_measure_map(CGAL::make_property_map(D_alone)).point_map(c.point_map()));
    CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(c.indices, k,
                                                         EMD::parameters::signal_map(CGAL::make_property_map(f_alone)).point_map(c.point_map()));
  }
  for (double jitter : {0.0, 1e-12}) {
    const std::string what = jitter > 0 ? "near duplicates (1e-12 h)" : "exact duplicates";
    std::vector<Point_with_normal> pwn = sphere;
    const Point& p0 = sphere[0].first;
    for (std::size_t c = 0; c < copies; ++c) {
      const double e = jitter * h * double(c % 7);
      pwn.emplace_back(Point(p0.x() + e, p0.y() - e, p0.z() + 0.5 * e), sphere[0].second);
    }
    Indexed_cloud dup(pwn);
    bool ok = true;
    double worst = 0;
    try {
      CGAL::emd_smooth_point_set<CGAL::Sequential_tag>(dup.indices, k, CGAL::parameters::point_map(dup.point_map()));
      for (std::size_t i = 0; i < dup.size(); ++i) {
        const Point& p = dup.points[i];
        ok = ok && std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z());
        worst = std::max(worst, max_distance(p, alone.points[i < n ? i : 0]));
      }
    } catch (const std::exception& e) {
      std::cout << "  exception: " << e.what() << std::endl;
      ok = false;
    }
    check(ok && worst <= 1e-9 * h, "  " + what + ": emd_smooth_point_set as without the copies (max distance / h)",
          worst / h);
    dup = Indexed_cloud(pwn); // the input again, not the smoothed points
    std::vector<double> D(dup.size()), f(dup.size());
    double dD = 0, df = 0;
    ok = true;
    try {
      std::vector<double> reported; // the neighbourhoods are found twice with near duplicates
      CGAL::compute_structure_measure<CGAL::Sequential_tag>(dup.indices, k,
                                                            EMD::parameters::structure_measure_map(CGAL::make_property_map(D)).point_map(dup.point_map()).callback(std::function<bool(double)>([&](double x) { reported.push_back(x); return true; })));
      check(std::is_sorted(reported.begin(), reported.end()), "  " + what + ": progress is monotone");
      CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(dup.indices, k,
                                                           EMD::parameters::signal_map(CGAL::make_property_map(f)).point_map(dup.point_map()));
      for (std::size_t i = 0; i < dup.size(); ++i) {
        ok = ok && std::isfinite(D[i]) && std::isfinite(f[i]);
        dD = std::max(dD, std::abs(D[i] - D_alone[i < n ? i : 0]));
        df = std::max(df, std::abs(f[i] - f_alone[i < n ? i : 0]));
      }
    } catch (const std::exception& e) {
      std::cout << "  exception: " << e.what() << std::endl;
      ok = false;
    }
    check(ok && dD <= 1e-9, "  " + what + ": structure measure as without the copies (max difference)", dD);
    check(ok && df <= 1e-9 * (max_abs(f_alone) + 1e-300), "  " + what + ": signal as without the copies (max difference)", df);
    ok = true;
    try {
      const Eigen::SparseMatrix<double> L = CGAL::point_set_laplacian_matrix<CGAL::Sequential_tag>(
        dup.indices, k, CGAL::parameters::point_map(dup.point_map()));
      ok = L.rows() == Eigen::Index(dup.size()) && L.cols() == Eigen::Index(dup.size());
      for (Eigen::Index c = 0; c < L.outerSize(); ++c)
        for (Eigen::SparseMatrix<double>::InnerIterator it(L, c); it; ++it)
          ok = ok && std::isfinite(it.value());
      std::vector<std::size_t> features;
      CGAL::emd_detect_feature_points<CGAL::Sequential_tag>(dup.indices, k, std::back_inserter(features),
                                                            CGAL::parameters::point_map(dup.point_map()));
      for (std::size_t i : features)
        ok = ok && i < dup.size();
    } catch (const std::exception& e) {
      std::cout << "  exception: " << e.what() << std::endl;
      ok = false;
    }
    check(ok, "  " + what + ": Laplacian matrix (n x n, finite) and feature points");
  }
  // 300 points but only 10 distinct: fewer than k + 1
  std::vector<Point> few;
  for (int c = 0; c < 30; ++c)
    for (std::size_t i = 0; i < 10; ++i)
      few.push_back(sphere[i].first);
  expect_all_invalid("10 distinct points among 300", cloud_of(few), k);
}

// ---------------------------------------------------------------------------
// Randomized robustness

static bool same_bits(const std::vector<Point>& a, const std::vector<Point>& b)
{
  if (a.size() != b.size())
    return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const double x = a[i][c], y = b[i][c];
      if (std::memcmp(&x, &y, sizeof(double)) != 0)
        return false;
    }
  return true;
}


/// Outcomes of the calls, by kind of cloud.
struct Tally
{
  std::map<std::string, std::map<std::string, int>> count;
  std::vector<std::string> failures;
  std::string current; ///< the cloud being run, for the failure messages
};

/// One call: `run` returns false if its output is not finite or not sensible;
/// on a package exception, `unchanged` must hold.
static void attempt(Tally& t, const std::string& kind, const std::string& what, const std::function<bool()>& run,
                    const std::function<bool()>& unchanged)
{
  std::string outcome;
  try {
    outcome = run() ? "finite" : "FAIL: bad output";
  } catch (const EMD::Invalid_input&) {
    outcome = unchanged() ? "Invalid_input" : "FAIL: input changed";
  } catch (const EMD::Numerical_failure&) {
    outcome = unchanged() ? "Numerical_failure" : "FAIL: input changed";
  } catch (const std::exception& e) {
    outcome = std::string("FAIL: other exception");
    t.failures.push_back(t.current + " / " + what + ": " + e.what());
  }
  if (outcome.compare(0, 4, "FAIL") == 0 && t.failures.size() < 20)
    t.failures.push_back(t.current + " / " + what + ": " + outcome);
  ++t.count[kind][outcome];
}

/// Every public function on `pts` with k and the named parameters `np`.
template <typename NP>
static void run_all(Tally& t, const std::string& kind, const std::vector<Point>& pts, unsigned int kk, const NP& np)
{
  const std::size_t n = pts.size();
  std::vector<std::size_t> idx(n);
  std::iota(idx.begin(), idx.end(), std::size_t(0));
  std::vector<Point> p = pts;
  auto pm = CGAL::make_property_map(p);
  const auto untouched = [&] { return same_bits(p, pts); };
  std::vector<double> out(n, -7.0);
  const auto out_untouched = [&] {
    for (double x : out)
      if (x != -7.0)
        return false;
    return untouched();
  };
  attempt(
    t, kind, "compute_structure_measure", [&] {
      CGAL::compute_structure_measure<CGAL::Sequential_tag>(idx, kk,
                                                            EMD::parameters::structure_measure_map(CGAL::make_property_map(out), np.point_map(pm)));
      for (double x : out)
        if (!(x >= 0 && x <= 1))
          return false;
      return true;
    },
    out_untouched);
  std::fill(out.begin(), out.end(), -7.0);
  attempt(
    t, kind, "compute_laplacian_signal", [&] {
      CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(idx, kk,
                                                           EMD::parameters::signal_map(CGAL::make_property_map(out), np.point_map(pm)));
      return std::all_of(out.begin(), out.end(), [](double x) { return std::isfinite(x); });
    },
    out_untouched);
  attempt(
    t, kind, "point_set_laplacian_matrix", [&] {
      const Eigen::SparseMatrix<double> L =
        CGAL::point_set_laplacian_matrix<CGAL::Sequential_tag>(idx, kk, np.point_map(pm));
      if (L.rows() != Eigen::Index(n))
        return false;
      for (Eigen::Index c = 0; c < L.outerSize(); ++c)
        for (Eigen::SparseMatrix<double>::InnerIterator it(L, c); it; ++it)
          if (!std::isfinite(it.value()))
            return false;
      return true;
    },
    untouched);
  attempt(
    t, kind, "Point_set_mode_decomposition", [&] {
      EMD::Point_set_mode_decomposition<CGAL::Sequential_tag> d;
      d.compute(idx, kk, np.point_map(pm));
      bool ok = d.size() == n && all_finite(d.signal()) && all_finite(d.residue()) && all_finite(d.structure_measure());
      for (std::size_t l = 0; l < d.number_of_imfs(); ++l)
        ok = ok && all_finite(d.imf(l));
      const std::vector<double> g = d.synthesize({2.0, 0.5});
      ok = ok && all_finite(g);
      for (const auto& q : d.reconstruct(g))
        ok = ok && q.allFinite();
      for (std::size_t i = 0; ok && i < n; i += 97)
        for (std::size_t j : d.neighbors(i))
          ok = ok && j < n && j != i;
      return ok;
    },
    untouched);
  attempt(
    t, kind, "emd_smooth_point_set", [&] {
      CGAL::emd_smooth_point_set<CGAL::Sequential_tag>(idx, kk, np.point_map(pm));
      return all_finite(p);
    },
    untouched);
  p = pts;
  attempt(
    t, kind, "emd_enhance_point_set", [&] {
      CGAL::emd_enhance_point_set<CGAL::Sequential_tag>(idx, kk,
                                                        EMD::parameters::scaling_coefficients(std::vector<double>{1.5, 1.2}, np.point_map(pm)));
      return all_finite(p);
    },
    untouched);
  p = pts;
  attempt(
    t, kind, "emd_detect_feature_points", [&] {
      std::vector<std::size_t> f;
      CGAL::emd_detect_feature_points<CGAL::Sequential_tag>(idx, kk, std::back_inserter(f), np.point_map(pm));
      return std::all_of(f.begin(), f.end(), [&](std::size_t i) { return i < n; }) && std::is_sorted(f.begin(), f.end());
    },
    untouched);
}

/// A random base surface: a sphere, a plane patch or a box, with a little noise.
static std::vector<Point> random_base(Random& rng, std::size_t n)
{
  std::vector<Point> p;
  const int shape = int(rng.uniform() * 3);
  for (std::size_t i = 0; i < n; ++i) {
    double x, y, z;
    if (shape == 0) {
      do {
        x = rng.gaussian();
        y = rng.gaussian();
        z = rng.gaussian();
      } while (x * x + y * y + z * z < 1e-6);
      const double r = std::sqrt(x * x + y * y + z * z);
      x /= r;
      y /= r;
      z /= r;
    } else if (shape == 1) {
      x = rng.uniform(-1, 1);
      y = rng.uniform(-1, 1);
      z = 0;
    } else {
      const int face = int(rng.uniform() * 6);
      const double u = rng.uniform(-1, 1), v = rng.uniform(-1, 1), w = face % 2 ? 1.0 : -1.0;
      x = face / 2 == 0 ? w : u;
      y = face / 2 == 1 ? w : (face / 2 == 0 ? u : v);
      z = face / 2 == 2 ? w : v;
    }
    const double s = 0.01 * rng.uniform();
    p.emplace_back(x + rng.gaussian(s), y + rng.gaussian(s), z + rng.gaussian(s));
  }
  return p;
}

static void test_randomized()
{
  std::cout << "Randomized robustness: every public function on small awkward clouds" << std::endl;
  const char* kinds[] = {"plain", "duplicates", "collinear/coplanar/isolated", "far clusters, outliers",
                         "extreme scale and offset", "NaN or Inf", "extreme k", "extreme parameters"};
  Tally t;
  const int per_kind = 30;
  for (int kind = 0; kind < 8; ++kind)
    for (int c = 0; c < per_kind; ++c) {
      Random rng(1000003ull * std::uint64_t(kind) + std::uint64_t(c) + 1);
      const std::size_t n = 100 + std::size_t(rng.uniform() * 900);
      std::vector<Point> p = random_base(rng, n);
      unsigned int kk = 8 + unsigned(rng.uniform() * 20);
      const auto pick = [&](std::size_t m) { return std::size_t(rng.uniform() * double(m)) % m; };
      switch (kind) {
      case 1: { // clusters of exact copies, some larger than k, and near copies
        const int clusters = 1 + int(rng.uniform() * 4);
        for (int q = 0; q < clusters; ++q) {
          const Point a = p[pick(p.size())];
          const std::size_t m = 1 + pick(3 * kk);
          const double e = rng.uniform() < 0.5 ? 0.0 : 1e-13;
          for (std::size_t r = 0; r < m; ++r)
            p.emplace_back(a.x() + e * double(r % 3), a.y(), a.z());
        }
        break;
      }
      case 2: { // a collinear or coplanar subset, isolated points
        const Point a = p[pick(p.size())];
        const std::size_t m = 5 + pick(100);
        const bool line = rng.uniform() < 0.5;
        for (std::size_t r = 0; r < m; ++r)
          p.emplace_back(a.x() + 0.01 * double(r), a.y() + (line ? 0.0 : 0.05 * rng.uniform()), a.z() + 0.5);
        for (int r = 0; r < 3; ++r)
          p.emplace_back(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5));
        break;
      }
      case 3: { // a far copy of the cloud, and outliers
        const double far = std::pow(10.0, rng.uniform(1, 6));
        const std::size_t m = p.size() / 2;
        for (std::size_t r = 0; r < m; ++r)
          p.emplace_back(p[r].x() + far, p[r].y(), p[r].z());
        for (int r = 0; r < 5; ++r)
          p.emplace_back(rng.uniform(-1, 1) * far, rng.uniform(-1, 1) * far, rng.uniform(-1, 1) * far);
        break;
      }
      case 4: { // scale 1e-6..1e6 and georeferenced offsets
        const double s = std::pow(10.0, rng.uniform(-6, 6)), o = std::pow(10.0, rng.uniform(0, 7));
        for (Point& q : p)
          q = Point(s * q.x() + o, s * q.y() - o, s * q.z() + 0.5 * o);
        break;
      }
      case 5: { // a NaN or an infinity
        const double bad = rng.uniform() < 0.5 ? std::numeric_limits<double>::quiet_NaN()
                                               : std::numeric_limits<double>::infinity();
        Point& q = p[pick(p.size())];
        q = Point(q.x(), bad, q.z());
        break;
      }
      case 6: { // k from 2 to beyond n
        const std::size_t choices[] = {2, 3, p.size() / 2, p.size() - 2, p.size() - 1, p.size(), p.size() + 5};
        kk = unsigned(choices[pick(7)]);
        break;
      }
      default:
        break;
      }
      const std::string name = kinds[kind];
      t.current = name + " #" + std::to_string(c) + " (" + std::to_string(p.size()) + " points, k = " + std::to_string(kk) + ")";
      if (kind != 7) {
        run_all(t, name, p, kk, CGAL::parameters::default_values());
        continue;
      }
      // extreme, and some invalid, parameter values
      const double big[] = {0.0, 1e-12, 1e-3, 1.0, 1e3, 1e12, -1.0, std::numeric_limits<double>::quiet_NaN()};
      const auto value = [&] { return big[pick(8)]; };
      const std::size_t imfs = 1 + pick(15), passes = 1 + pick(4);
      const auto np = EMD::parameters::number_of_imfs(imfs, EMD::parameters::tau(value(), EMD::parameters::mu(value(), EMD::parameters::gamma(value(), EMD::parameters::number_of_passes(passes)))));
      switch (pick(3)) {
      case 0:
        run_all(t, name, p, kk, np);
        break;
      case 1:
        run_all(t, name, p, kk, EMD::parameters::alpha(value(), EMD::parameters::theta(value(), np)));
        break;
      default:
        run_all(t, name, p, kk, EMD::parameters::decomposition_algorithm(EMD::Decomposition_algorithm::MESH_FREE_EMD, EMD::parameters::max_sifting_iterations(1 + pick(20), np)));
      }
    }
  // the summary table
  std::cout << "  | kind of cloud | clouds | calls | finite | Invalid_input | Numerical_failure | failed |\n"
            << "  |---|---|---|---|---|---|---|\n";
  int failed = 0;
  for (const char* kind : kinds) {
    const auto& m = t.count[kind];
    int calls = 0, bad = 0;
    for (const auto& [outcome, c] : m) {
      calls += c;
      if (outcome.compare(0, 4, "FAIL") == 0)
        bad += c;
    }
    const auto get = [&](const char* o) { auto it = m.find(o); return it == m.end() ? 0 : it->second; };
    std::cout << "  | " << kind << " | " << per_kind << " | " << calls << " | " << get("finite") << " | "
              << get("Invalid_input") << " | " << get("Numerical_failure") << " | " << bad << " |\n";
    failed += bad;
  }
  for (const std::string& f : t.failures)
    std::cout << "    " << f << "\n";
  check(failed == 0, "every call finished with finite output or a package exception, input unchanged",
        double(failed));
}

#ifdef CGAL_LINKED_WITH_TBB
/// Two emd_smooth_point_set<Parallel_tag> calls and two decompositions running at
/// once in two std::threads give bitwise what each gives alone, and the OpenBLAS
/// thread count ends as it started.
static void test_concurrent_calls()
{
  std::cout << "Concurrent calls from two threads" << std::endl;
  const int blas_before = EMD::internal::openblas_threads();
  std::vector<Point_with_normal> a = sample_sphere(4000, 1.0), b = noisy_cube(2.0, 0.06, 0.01, 5);
  add_gaussian_noise(a, 0.01, 3);
  const auto smooth = [](std::vector<Point> p) {
    CGAL::emd_smooth_point_set<CGAL::Parallel_tag>(p, k);
    return p;
  };
  const auto decompose = [](const std::vector<Point>& p) {
    EMD::Point_set_mode_decomposition<CGAL::Parallel_tag> d;
    d.compute(p, k, EMD::parameters::number_of_imfs(6));
    return d.residue();
  };
  const std::vector<Point> pa = points_of(a), pb = points_of(b);
  const std::vector<Point> alone_a = smooth(pa), alone_b = smooth(pb);
  const std::vector<double> ra = decompose(pa), rb = decompose(pb);
  std::vector<Point> together_a, together_b;
  std::vector<double> ta, tb;
  {
    std::thread t1([&] { together_a = smooth(pa); ta = decompose(pa); });
    std::thread t2([&] { tb = decompose(pb); together_b = smooth(pb); });
    t1.join();
    t2.join();
  }
  const auto same = [](const std::vector<double>& x, const std::vector<double>& y) {
    return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) == 0;
  };
  check(same_bits(together_a, alone_a) && same_bits(together_b, alone_b),
        "  emd_smooth_point_set in two threads: bitwise as alone");
  check(same(ta, ra) && same(tb, rb), "  decompositions in two threads: bitwise as alone");
  check(EMD::internal::openblas_threads() == blas_before, "  the OpenBLAS thread count ends as it started",
        double(EMD::internal::openblas_threads()));
}
#endif

int main()
{
  test_invariance();
  test_noise_free();
  test_input_order();
  test_bad_input();
  test_extreme_values();
  test_named_parameter_orders();
  test_cancellation();
  test_coincident_points();
  test_randomized();
#ifdef CGAL_LINKED_WITH_TBB
  test_concurrent_calls();
#endif
  return finish("test_robustness");
}
