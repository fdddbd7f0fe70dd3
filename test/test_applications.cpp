// SPDX-License-Identifier: GPL-3.0-or-later
//
// The applications of Section 5: feature points (5.2) and enhancement (5.1,
// Eq. 23), against the ground truth of synthetic shapes.

#include "EMD_test_util.h"

#include <CGAL/emd_detect_feature_points.h>
#include <CGAL/emd_enhance_point_set.h>

#include <iterator>

using namespace EMD_test;
namespace EMD = CGAL::Point_set_EMD_3;

static const unsigned int k = 15;

static void test_feature_points()
{
  std::cout << "Feature points (Section 5.2, defaults d = 10, t = 4) on a noisy cube" << std::endl;
  const double side = 2.0, h = cube_grid_spacing(side, 0.05);
  Indexed_cloud c(noisy_cube(side, 0.05, 0.1 * h, 17));
  std::vector<std::size_t> features;
  CGAL::emd_detect_feature_points<CGAL::Sequential_tag>(c.indices, k, std::back_inserter(features),
                                                        CGAL::parameters::point_map(c.point_map()));
  std::size_t near_edges = 0, corners_found = 0;
  for (std::size_t i : features)
    if (distance_to_cube_edges(c.points[i], side) < 2 * h)
      ++near_edges;
  // Each corner of the cube: is a feature point within 3 h?
  for (int corner = 0; corner < 8; ++corner) {
    const Point q((corner & 1 ? 1 : -1) * side / 2, (corner & 2 ? 1 : -1) * side / 2,
                  (corner & 4 ? 1 : -1) * side / 2);
    for (std::size_t i : features)
      if (CGAL::squared_distance(c.points[i], q) < 9 * h * h) {
        ++corners_found;
        break;
      }
  }
  const double fraction = features.empty() ? 0.0 : double(near_edges) / double(features.size());
  // Points within 3 h of an edge are a small part of the cube's surface.
  std::size_t band = 0;
  for (const Point& p : c.points)
    if (distance_to_cube_edges(p, side) < 2 * h)
      ++band;
  std::cout << "    " << features.size() << " feature points; band within 2 h of the edges holds "
            << 100.0 * double(band) / double(c.size()) << " % of all points" << std::endl;
  check(features.size() >= 8 && features.size() < c.size() / 10, "a few feature points found",
        double(features.size()));
  check(fraction > 0.8, "feature points lie within 2 h of the edges and corners (fraction)", fraction);
  check(corners_found >= 6, "feature points at (nearly) every corner", double(corners_found));

  // d < 4 without feature_threshold: t = d, the points of an explicit t = d
  std::vector<std::size_t> by_default, explicit_t;
  CGAL::emd_detect_feature_points<CGAL::Sequential_tag>(
    c.indices, k, std::back_inserter(by_default),
    EMD::parameters::number_of_imfs(3, CGAL::parameters::point_map(c.point_map())));
  CGAL::emd_detect_feature_points<CGAL::Sequential_tag>(
    c.indices, k, std::back_inserter(explicit_t),
    EMD::parameters::number_of_imfs(3, EMD::parameters::feature_threshold(3, CGAL::parameters::point_map(c.point_map()))));
  check(!by_default.empty() && by_default == explicit_t,
        "number_of_imfs = 3 without feature_threshold: t = 3 (feature points)", double(by_default.size()));
}

/// Smooth shapes have no feature points: a sphere and a torus, clean and with
/// noise of 0.3 h, give (nearly) none with the defaults.
static void test_no_feature_points_on_smooth_shapes()
{
  std::cout << "Feature points (defaults) on smooth shapes" << std::endl;
  const std::vector<std::pair<const char*, std::vector<Point_with_normal>>> shapes = {
    {"sphere", sample_sphere(3000, 1.0)}, {"torus", sample_torus(1.0, 0.4, 0.05)}};
  for (const auto& [name, clean] : shapes)
    for (double sigma : {0.0, 0.3}) {
      std::vector<Point_with_normal> pwn = clean;
      if (sigma > 0)
        add_gaussian_noise(pwn, sigma * mean_nearest_neighbor_distance(pwn), 9);
      Indexed_cloud c(pwn);
      std::vector<std::size_t> features;
      CGAL::emd_detect_feature_points<CGAL::Sequential_tag>(c.indices, k, std::back_inserter(features),
                                                            CGAL::parameters::point_map(c.point_map()));
      check(features.size() <= 2, std::string("  ") + name + ", sigma = " + std::to_string(sigma).substr(0, 3) + " h, " + std::to_string(c.size()) + " points: at most 2 feature points", double(features.size()));
    }
}

static void test_enhancement()
{
  std::cout << "emd_enhance_point_set (Eq. 23) on a noisy sphere" << std::endl;
  std::vector<Point_with_normal> pwn = sample_sphere(8000, 1.0);
  const double h = mean_nearest_neighbor_distance(pwn);
  add_gaussian_noise(pwn, 0.3 * h, 5);
  auto rms_to_sphere = [&](const std::vector<Point>& p) {
    std::vector<double> d;
    for (const Point& q : p)
      d.push_back(distance_to_sphere(q, 1.0));
    return rms(d) / h;
  };
  Indexed_cloud base(pwn);
  const double noisy = rms_to_sphere(base.points);
  auto enhanced = [&](std::vector<double> phi) {
    Indexed_cloud c(pwn);
    CGAL::emd_enhance_point_set<CGAL::Sequential_tag>(c.indices, k,
                                                      EMD::parameters::scaling_coefficients(phi, CGAL::parameters::point_map(c.point_map())));
    return rms_to_sphere(c.points);
  };
  const double keep = enhanced({1.0, 1.0}), remove = enhanced({0.0, 0.0}),
               boost = enhanced({2.0, 1.0});
  std::cout << "    RMS distance to the sphere / h: noisy " << noisy << ", phi=(1,1) " << keep
            << ", phi=(0,0) " << remove << ", phi=(2,1) " << boost << std::endl;
  check(std::abs(keep - noisy) < 0.2 * noisy, "φ = 1 keeps the roughness", keep / noisy);
  check(remove < 0.8 * keep, "φ = 0 removes the roughness of the IMFs", remove / keep);
  check(boost > 1.2 * keep, "φ1 = 2 increases it", boost / keep);
  bool thrown = false;
  Indexed_cloud c(pwn);
  try {
    CGAL::emd_enhance_point_set<CGAL::Sequential_tag>(c.indices, k,
                                                      EMD::parameters::scaling_coefficients(std::vector<double>{std::nan(""), 1.0},
                                                                                            CGAL::parameters::point_map(c.point_map())));
  } catch (const EMD::Invalid_input&) {
    thrown = true;
  }
  check(thrown && c.points == base.points, "NaN coefficient: Invalid_input, points unchanged");
  int calls = 0;
  const bool done = CGAL::emd_enhance_point_set<CGAL::Sequential_tag>(c.indices, k,
                                                                      EMD::parameters::scaling_coefficients(std::vector<double>{2.0, 1.0},
                                                                                                            CGAL::parameters::point_map(c.point_map())
                                                                                                              .callback(std::function<bool(double)>([&](double) { return ++calls < 3; }))));
  check(!done && c.points == base.points, "cancelled emd_enhance_point_set: false, points unchanged");
}

int main()
{
  test_feature_points();
  test_no_feature_points_on_smooth_shapes();
  test_enhancement();
  return finish("test_applications");
}
