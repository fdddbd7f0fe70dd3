// SPDX-License-Identifier: GPL-3.0-or-later
//
// The decomposition (Algorithms 1 and 2), re-synthesis (Eq. 23), reconstruction
// (Eq. 11-12) and emd_smooth_point_set, against exact identities and ground truth
// (the denoising quality against CGAL::jet_smooth_point_set is in test_denoising).

#include "EMD_test_util.h"

#include <CGAL/Point_set_EMD_3/Point_set_mode_decomposition.h>
#include <CGAL/compute_laplacian_signal.h>
#include <CGAL/emd_decompose_point_set.h>
#include <CGAL/emd_smooth_point_set.h>

using namespace EMD_test;
namespace EMD = CGAL::Point_set_EMD_3;

static const unsigned int k = 15;
typedef EMD::Point_set_mode_decomposition<CGAL::Sequential_tag> Decomposition;

static std::vector<Point> to_points(const std::vector<Eigen::Vector3d>& v)
{
  std::vector<Point> out;
  for (const auto& p : v)
    out.emplace_back(p.x(), p.y(), p.z());
  return out;
}

static double rms_move(const std::vector<Point>& a, const std::vector<Point>& b)
{
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    s += CGAL::squared_distance(a[i], b[i]);
  return std::sqrt(s / double(a.size()));
}

static void test_exactness_and_reconstruction()
{
  std::cout << "Eq. 5 exactness and reconstruction with f' = f" << std::endl;
  const double side = 2.0, h = cube_grid_spacing(side, 0.05);
  Indexed_cloud c(noisy_cube(side, 0.05, 0.5 * h, 9));
  for (auto algorithm : {EMD::Decomposition_algorithm::MESH_FREE_EMD,
                         EMD::Decomposition_algorithm::FEATURE_PRESERVING_EMD}) {
    const bool fp = algorithm == EMD::Decomposition_algorithm::FEATURE_PRESERVING_EMD;
    Decomposition d;
    d.compute(c.indices, k, EMD::parameters::decomposition_algorithm(algorithm, EMD::parameters::number_of_imfs(4, CGAL::parameters::point_map(c.point_map()))));
    check(d.number_of_imfs() == 4, fp ? "Alg. 2: 4 IMFs extracted" : "Alg. 1: 4 IMFs extracted",
          double(d.number_of_imfs()));
    std::vector<double> sum = d.residue();
    for (std::size_t i = 0; i < d.number_of_imfs(); ++i) {
      const std::vector<double> h_i = d.imf(i);
      for (std::size_t j = 0; j < sum.size(); ++j)
        sum[j] += h_i[j];
    }
    const double err = max_abs_difference(sum, d.signal()) / max_abs(d.signal());
    check(err < 1e-12, fp ? "Alg. 2: sum of IMFs + residue = f (rel.)" : "Alg. 1: sum of IMFs + residue = f (rel.)", err);
    if (!fp) {
      bool sifted = false;
      for (std::size_t it : d.sifting_iterations())
        sifted = sifted || it > 1;
      check(sifted, "Alg. 1 sifts (more than one iteration for some IMF)");
    } else {
      const std::vector<Point> same = to_points(d.reconstruct(d.signal()));
      const double move = rms_move(same, c.points) / h;
      check(move < 0.15, "f' = f: RMS displacement < 0.15 h on a noisy cube", move);
      std::vector<double> ones(d.number_of_imfs(), 1.0);
      const double synth = max_abs_difference(d.synthesize(ones), d.signal()) / max_abs(d.signal());
      check(synth < 1e-12, "Eq. 23 with all φ = 1 gives f back", synth);
    }
  }
  Indexed_cloud sphere(sample_sphere(5000, 1.0));
  Decomposition d = CGAL::emd_decompose_point_set<CGAL::Sequential_tag>(sphere.indices, k,
                                                                        CGAL::parameters::point_map(sphere.point_map()));
  Decomposition same;
  same.compute(sphere.indices, k, CGAL::parameters::point_map(sphere.point_map()));
  check(d.number_of_imfs() == same.number_of_imfs() &&
          max_abs_difference(d.residue(), same.residue()) == 0,
        "one-shot emd_decompose_point_set == Point_set_mode_decomposition::compute");
  const double move = rms_move(to_points(d.reconstruct(d.signal())), sphere.points) / d.spacing();
  check(move < 0.05, "f' = f: RMS displacement < 0.05 h on a clean sphere", move);
}

static void test_enhancement_energy()
{
  std::cout << "Enhancement (Eq. 23): the edited IMF's energy on the reconstructed points" << std::endl;
  Indexed_cloud c(sample_bump(0.1, 0.3, 1.2, 0.03, true));
  std::vector<Point_with_normal> pwn = sample_bump(0.1, 0.3, 1.2, 0.03, true);
  add_gaussian_noise(pwn, 0.005, 4);
  c = Indexed_cloud(pwn);
  Decomposition d;
  d.compute(c.indices, k, EMD::parameters::number_of_imfs(2, CGAL::parameters::point_map(c.point_map())));
  const std::vector<double> h1 = d.imf(0);
  double h1h1 = 0;
  for (double x : h1)
    h1h1 += x * x;
  // Signal of the reconstructed points, projected on h_1, relative to φ_1 = 0.
  auto component = [&](double phi1) {
    std::vector<Point> p = to_points(d.reconstruct(d.synthesize({phi1, 1.0})));
    std::vector<double> f(p.size());
    CGAL::compute_laplacian_signal<CGAL::Sequential_tag>(c.indices, k,
                                                         EMD::parameters::signal_map(CGAL::make_property_map(f))
                                                           .point_map(CGAL::make_property_map(p))
                                                           .normal_map(c.normal_map()));
    double dot = 0;
    for (std::size_t i = 0; i < f.size(); ++i)
      dot += f[i] * h1[i];
    return dot / h1h1;
  };
  const double c0 = component(0.0), c1 = component(1.0), c2 = component(2.0);
  std::cout << "    component of h_1 in the signal of the reconstruction: phi=0 " << c0
            << ", phi=1 " << c1 << ", phi=2 " << c2 << std::endl;
  check(std::abs(c0) < 0.25 * std::abs(c1), "φ1 = 0 removes most of h_1", c0 / c1);
  check(c2 > 1.5 * c1 && c1 > 0, "φ1 = 2 increases h_1 (ratio to φ1 = 1)", c2 / c1);
}

static void test_cancel_and_bad_input()
{
  std::cout << "Cancellation and bad input leave the points unchanged" << std::endl;
  std::vector<Point_with_normal> pwn = sample_sphere(3000, 1.0);
  add_gaussian_noise(pwn, 0.01, 2);
  Indexed_cloud c(pwn);
  const std::vector<Point> before = c.points;
  int calls = 0;
  const bool done = CGAL::emd_smooth_point_set<CGAL::Sequential_tag>(c.indices, k,
                                                                     CGAL::parameters::point_map(c.point_map())
                                                                       .callback(std::function<bool(double)>([&](double) { return ++calls < 5; })));
  check(!done && before == c.points, "cancelled emd_smooth_point_set: false, points unchanged");
  bool thrown = false;
  try {
    CGAL::emd_smooth_point_set<CGAL::Sequential_tag>(c.indices, k,
                                                     EMD::parameters::gamma(-1.0, CGAL::parameters::point_map(c.point_map())));
  } catch (const EMD::Invalid_input& e) {
    thrown = true;
    std::cout << "    (" << e.what() << ")" << std::endl;
  }
  check(thrown && before == c.points, "gamma = -1: Invalid_input, points unchanged");
  thrown = false;
  try {
    CGAL::emd_smooth_point_set<CGAL::Sequential_tag>(c.indices, 1,
                                                     CGAL::parameters::point_map(c.point_map()));
  } catch (const EMD::Invalid_input&) {
    thrown = true;
  }
  check(thrown && before == c.points, "k = 1: Invalid_input, points unchanged");
  // smoothing with one bad parameter value throws Invalid_input and leaves the points
  const auto rejects = [&](const auto& np) {
    bool rejected = false;
    try {
      CGAL::emd_smooth_point_set<CGAL::Sequential_tag>(c.indices, k, np);
    } catch (const EMD::Invalid_input& e) {
      rejected = true;
      std::cout << "    (" << e.what() << ")" << std::endl;
    }
    return rejected && before == c.points;
  };
  const auto pm = CGAL::parameters::point_map(c.point_map());
  for (double bad : {-1.0, 0.0, std::nan("")})
    check(rejects(EMD::parameters::noise_level(bad, pm)), "noise_level <= 0 or NaN: Invalid_input, points unchanged", bad);
  for (double bad : {-1.0, 91.0, std::nan("")})
    check(rejects(EMD::parameters::normal_filter_angle(bad, pm)),
          "normal_filter_angle outside [0, 90] or NaN: Invalid_input, points unchanged", bad);
}

// The noise level of the feature-aware operator against the σ of the noise added to
// a plane: within 10 % up to σ = h; at σ = 3 h, where neighbours chosen by their
// distance in 3-D share the point's offset and every local estimate lies low, at
// least 0.6 σ (documented at internal::sheet_noise()). And the user's value, when
// given, is the one used.
static void test_noise_level()
{
  std::cout << "Noise level of the feature-aware operator against the added noise" << std::endl;
  const double spacing = 0.02;
  for (double sigma_in_h : {0.25, 1.0, 3.0}) {
    std::vector<Point_with_normal> pwn = sample_plane_grid(90, 90, spacing, 1.0, 5);
    add_gaussian_noise(pwn, sigma_in_h * spacing, 9);
    Indexed_cloud c(pwn);
    EMD::Point_set_mode_decomposition<CGAL::Sequential_tag> d;
    d.compute(c.indices, k, EMD::parameters::feature_aware_laplacian(true, CGAL::parameters::point_map(c.point_map())));
    const double ratio = d.noise_level() / (sigma_in_h * spacing);
    const bool ok = sigma_in_h <= 1.0 ? std::abs(ratio - 1.0) < 0.1 : ratio >= 0.6 && ratio < 1.1;
    check(ok, "  sigma = " + std::to_string(sigma_in_h) + " h: estimate / sigma", ratio);
  }
  std::vector<Point_with_normal> pwn = sample_plane_grid(40, 40, spacing, 1.0, 5);
  add_gaussian_noise(pwn, 0.01, 9);
  Indexed_cloud c(pwn);
  EMD::Point_set_mode_decomposition<CGAL::Sequential_tag> d;
  d.compute(c.indices, k, EMD::parameters::noise_level(0.0123, EMD::parameters::feature_aware_laplacian(true, CGAL::parameters::point_map(c.point_map()))));
  check(d.noise_level() == 0.0123, "  the user's noise_level is the one used");
}

// The angle of the feature-aware normals' filter: the tier of the normals' scatter
// (internal::default_normal_filter_angle()) on a noisy plane, 20° at σ = 0.25 h and
// 30° at σ = 3 h; the user's when given; none with Algorithm 1.
static void test_normal_filter_angle()
{
  std::cout << "Angle of the feature-aware normals' filter" << std::endl;
  const double spacing = 0.02;
  for (double sigma_in_h : {0.25, 3.0}) {
    std::vector<Point_with_normal> pwn = sample_plane_grid(60, 60, spacing, 1.0, 5);
    add_gaussian_noise(pwn, sigma_in_h * spacing, 9);
    Indexed_cloud c(pwn);
    EMD::Point_set_mode_decomposition<CGAL::Sequential_tag> d;
    d.compute(c.indices, k, EMD::parameters::feature_aware_laplacian(true, CGAL::parameters::point_map(c.point_map())));
    const double expected = sigma_in_h < 1 ? 20.0 : 30.0;
    check(d.normal_filter_angle() == expected, "  sigma = " + std::to_string(sigma_in_h) + " h: angle (degrees)",
          d.normal_filter_angle());
    EMD::Point_set_mode_decomposition<CGAL::Sequential_tag> given;
    given.compute(c.indices, k, EMD::parameters::normal_filter_angle(12.5, EMD::parameters::feature_aware_laplacian(true, CGAL::parameters::point_map(c.point_map()))));
    check(given.normal_filter_angle() == 12.5, "  the user's angle is the one used", given.normal_filter_angle());
    EMD::Point_set_mode_decomposition<CGAL::Sequential_tag> alg1;
    alg1.compute(c.indices, k, EMD::parameters::decomposition_algorithm(EMD::Decomposition_algorithm::MESH_FREE_EMD, CGAL::parameters::point_map(c.point_map())));
    check(alg1.normal_filter_angle() == 0, "  Algorithm 1: no filter (0)", alg1.normal_filter_angle());
  }
}

int main()
{
  test_exactness_and_reconstruction();
  test_enhancement_energy();
  test_cancel_and_bad_input();
  test_noise_level();
  test_normal_filter_angle();
  return finish("test_decomposition");
}
