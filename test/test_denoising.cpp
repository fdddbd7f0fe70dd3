// SPDX-License-Identifier: GPL-3.0-or-later
//
// Feature-preserving denoising (Section 5.3) against CGAL::jet_smooth_point_set
// with the same k, measured against the exact surfaces: RMS point-to-surface
// distance overall and within 2 h of the sharp edges, on a noisy cube and a noisy
// capped cylinder (σ = 0.5 h and 1.0 h) and a noisy sphere; and Algorithm 2
// against Algorithm 1 near the edges.

#include "EMD_test_util.h"

#include <CGAL/emd_smooth_point_set.h>
#include <CGAL/jet_smooth_point_set.h>

#include <functional>

using namespace EMD_test;
namespace EMD = CGAL::Point_set_EMD_3;

static const unsigned int k = 15;
#ifdef CGAL_LINKED_WITH_TBB
typedef CGAL::Parallel_tag Tag;
#else
typedef CGAL::Sequential_tag Tag;
#endif

struct Shape
{
  const char* name;
  std::vector<Point_with_normal> clean;
  std::function<double(const Point&)> surface, features;
};

static void compare(const Shape& shape, double sigma_in_h, bool has_features)
{
  const double h = mean_nearest_neighbor_distance(shape.clean);
  std::vector<Point_with_normal> noisy = shape.clean;
  add_gaussian_noise(noisy, sigma_in_h * h, 13);
  Indexed_cloud jet(noisy), alg2(noisy), alg1(noisy);
  CGAL::jet_smooth_point_set<Tag>(jet.indices, k,
    CGAL::parameters::point_map(jet.point_map()));
  CGAL::emd_smooth_point_set<Tag>(alg2.indices, k,
    CGAL::parameters::point_map(alg2.point_map()));
  const auto report = [&](const std::vector<Point>& p) {
    return rms_distance_report(shape.clean, p, shape.surface, shape.features, 2 * h);
  };
  const Rms_report rn = report(points_of(noisy)), rj = report(jet.points), r2 = report(alg2.points);
  std::cout << "  " << shape.name << ", sigma = " << sigma_in_h << " h (RMS / h, all | band): noisy "
            << rn.all / h << " | " << rn.band / h << "; jet " << rj.all / h << " | " << rj.band / h
            << "; emd " << r2.all / h << " | " << r2.band / h;
  if (!has_features) {
    std::cout << std::endl;
    check(r2.all <= 1.1 * rj.all, "  within 10 % of jet overall (emd / jet)", r2.all / rj.all);
    return;
  }
  CGAL::emd_smooth_point_set<Tag>(alg1.indices, k,
    EMD::parameters::decomposition_algorithm(EMD::Decomposition_algorithm::MESH_FREE_EMD,
                                             CGAL::parameters::point_map(alg1.point_map())));
  const Rms_report r1 = report(alg1.points);
  std::cout << "; Alg. 1 " << r1.all / h << " | " << r1.band / h << std::endl;
  check(r2.band < rj.band, "  beats jet within 2 h of the edges (emd / jet)", r2.band / rj.band);
  check(r2.all <= rj.all, "  no worse than jet overall (emd / jet)", r2.all / rj.all);
  check(r2.band < r1.band, "  Algorithm 2 beats Algorithm 1 near the edges (Alg. 2 / Alg. 1)",
        r2.band / r1.band);
}

int main()
{
  std::cout << "emd_smooth_point_set (defaults) against CGAL::jet_smooth_point_set, k = 15"
            << std::endl;
  const double side = 2.0, radius = 0.6, height = 1.6;
  const Shape cube{"cube", sample_cube(side, 0.05),
                   [=](const Point& p) { return distance_to_cube(p, side); },
                   [=](const Point& p) { return distance_to_cube_edges(p, side); }};
  const Shape cylinder{"capped cylinder", sample_capped_cylinder(radius, height, 0.04),
                       [=](const Point& p) { return distance_to_capped_cylinder(p, radius, height); },
                       [=](const Point& p) { return distance_to_cylinder_rims(p, radius, height); }};
  const Shape sphere{"sphere", sample_sphere(8000, 1.0),
                     [](const Point& p) { return distance_to_sphere(p, 1.0); },
                     [](const Point&) { return 1e9; }};
  for (double sigma : {0.5, 1.0}) {
    compare(cube, sigma, true);
    compare(cylinder, sigma, true);
    compare(sphere, sigma, false);
  }
  return finish("test_denoising");
}
