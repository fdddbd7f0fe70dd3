// SPDX-License-Identifier: GPL-3.0-or-later
//
// Foundation functions under change of scale and origin, on bad input, with
// both orders of named parameters, and under cancellation through `callback`.

#include "EMD_test_util.h"

#include <CGAL/compute_laplacian_signal.h>
#include <CGAL/compute_structure_measure.h>
#include <CGAL/point_set_laplacian_matrix.h>

#include <cstring>
#include <limits>

using namespace EMD_test;
namespace EMD = CGAL::Point_set_EMD_3;

static const unsigned int k = 12;

struct Measures { std::vector<double> D, f; };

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
  }, out);
  expect_invalid((what + ": compute_laplacian_signal").c_str(), [&] {
    CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(c.indices, kk,
      EMD::parameters::signal_map(CGAL::make_property_map(out)).point_map(c.point_map()));
  }, out);
  expect_invalid((what + ": point_set_laplacian_matrix").c_str(), [&] {
    CGAL::point_set_laplacian_matrix<CGAL::Sequential_tag>(c.indices, kk,
      CGAL::parameters::point_map(c.point_map()));
  }, out);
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
    expect_invalid("alpha = -1", [&] {
      CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(c.indices, k,
        EMD::parameters::alpha(-1.0, EMD::parameters::signal_map(CGAL::make_property_map(out))
                                       .point_map(c.point_map())));
    }, out);
    expect_invalid("theta = 0", [&] {
      CGAL::compute_structure_measure<CGAL::Sequential_tag>(c.indices, k,
        EMD::parameters::structure_measure_map(CGAL::make_property_map(out),
          EMD::parameters::theta(0.0).point_map(c.point_map())));
    }, out);
  }
  {
    Indexed_cloud c = good;
    c.normals[3] = Vector(0, 0, 0);
    std::vector<double> out(c.size(), -7.0);
    expect_invalid("a zero normal in normal_map", [&] {
      CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(c.indices, k,
        EMD::parameters::signal_map(CGAL::make_property_map(out))
          .point_map(c.point_map()).normal_map(c.normal_map()));
    }, out);
  }
  {
    Indexed_cloud c = good;
    std::vector<double> bad_D(c.size(), 0.2), out(c.size(), -7.0);
    bad_D[5] = 1.5;
    expect_invalid("structure measure outside [0, 1]", [&] {
      CGAL::point_set_laplacian_matrix<CGAL::Sequential_tag>(c.indices, k,
        EMD::parameters::structure_measure_map(CGAL::make_property_map(bad_D)).point_map(c.point_map()));
    }, out);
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
      EMD::parameters::theta(theta, CGAL::parameters::point_map(c.point_map())
        .callback(std::function<bool(double)>([](double) { return true; })))));
  // A CGAL chain continuing from a package parameter.
  CGAL::compute_structure_measure<CGAL::Sequential_tag>(c.indices, k,
    EMD::parameters::structure_measure_map(CGAL::make_property_map(d2))
      .point_map(c.point_map()).geom_traits(Kernel()));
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
      .point_map(c.point_map()).callback(stop_at_second));
  bool untouched = std::all_of(out.begin(), out.end(), [](double x) { return x == -7.0; });
  check(!done && untouched && calls == 2, "compute_structure_measure returns false, writes nothing");
  calls = 0;
  const bool done_f = CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(c.indices, k,
    EMD::parameters::signal_map(CGAL::make_property_map(out)).point_map(c.point_map())
      .callback(stop_at_second));
  untouched = std::all_of(out.begin(), out.end(), [](double x) { return x == -7.0; });
  check(!done_f && untouched, "compute_laplacian_signal returns false, writes nothing");
  calls = 0;
  const auto L = CGAL::point_set_laplacian_matrix<CGAL::Sequential_tag>(c.indices, k,
    CGAL::parameters::point_map(c.point_map()).callback(stop_at_second));
  check(L.rows() == 0, "point_set_laplacian_matrix returns an empty matrix");
  // A callback that never cancels sees a monotone progress ending at 1.
  reported.clear();
  CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(c.indices, k,
    EMD::parameters::signal_map(CGAL::make_property_map(out)).point_map(c.point_map())
      .callback(std::function<bool(double)>([&](double p) { reported.push_back(p); return true; })));
  check(std::is_sorted(reported.begin(), reported.end()) && !reported.empty() &&
        reported.back() == 1.0, "progress is monotone and reaches 1", double(reported.size()));
}

int main()
{
  test_invariance();
  test_bad_input();
  test_named_parameter_orders();
  test_cancellation();
  return finish("test_robustness");
}
