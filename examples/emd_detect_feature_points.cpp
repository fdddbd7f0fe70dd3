// SPDX-License-Identifier: GPL-3.0-or-later
//
// Feature points from the extrema of the IMFs (Section 5.2).
//
//   emd_detect_feature_points [input.{xyz,ply,off}] [output.ply] [k]
//
// Without an input, a built-in noisy cube is used. The output PLY holds all the
// points with a per-point scalar property "feature" (1 for feature points).

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Point_set_3.h>
#include <CGAL/Point_set_3/IO.h>
#include <CGAL/tags.h>
#include <CGAL/emd_detect_feature_points.h>

#include <cstdlib>
#include <iostream>
#include <iterator>
#include <random>

typedef CGAL::Exact_predicates_inexact_constructions_kernel Kernel;
typedef Kernel::Point_3 Point;
typedef CGAL::Point_set_3<Point> Point_set;

typedef CGAL::Parallel_if_available_tag Concurrency_tag;

int main(int argc, char** argv)
{
  Point_set points;
  if (argc > 1) {
    if (!CGAL::IO::read_point_set(argv[1], points)) {
      std::cerr << "Error: cannot read " << argv[1] << std::endl;
      return EXIT_FAILURE;
    }
  } else { // the surface of [-1, 1]^3, spacing 0.05, noise 0.1 spacing
    std::mt19937_64 rng(7);
    std::normal_distribution<double> noise(0.0, 0.005);
    const int n = 40;
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n; ++j)
        for (int l = 0; l <= n; ++l)
          if (i == 0 || i == n || j == 0 || j == n || l == 0 || l == n)
            points.insert(Point(-1 + 0.05 * i + noise(rng), -1 + 0.05 * j + noise(rng),
                                -1 + 0.05 * l + noise(rng)));
  }
  const std::string output = argc > 2 ? argv[2] : "emd_features.ply";
  const unsigned int k = argc > 3 ? unsigned(std::atoi(argv[3])) : 15;

  std::vector<std::size_t> features;
  try {
    CGAL::emd_detect_feature_points<Concurrency_tag>(points, k, std::back_inserter(features),
                                                     CGAL::parameters::point_map(points.point_map()));
  } catch (const std::exception& e) {
    std::cerr << "Error: " << e.what() << std::endl;
    return EXIT_FAILURE;
  }
  std::cout << features.size() << " feature points among " << points.size() << std::endl;
  auto flag = points.add_property_map<double>("feature", 0.0).first;
  std::vector<Point_set::Index> index(points.begin(), points.end());
  for (std::size_t i : features)
    flag[index[i]] = 1.0;
  if (!CGAL::IO::write_PLY(output, points, CGAL::parameters::stream_precision(17))) {
    std::cerr << "Error: cannot write " << output << std::endl;
    return EXIT_FAILURE;
  }
  std::cout << "Wrote " << output << std::endl;
  return EXIT_SUCCESS;
}
