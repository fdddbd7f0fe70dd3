// SPDX-License-Identifier: GPL-3.0-or-later
//
// Feature-preserving denoising of a point cloud by empirical mode decomposition.
//
//   emd_denoise_point_set [input.{xyz,ply,off}] [output.ply] [k]
//
// Without an input file, a built-in noisy cube (sharp edges and corners, Gaussian
// noise of half the spacing) is used. The points are denoised with
// CGAL::emd_smooth_point_set (its defaults). The output PLY holds the denoised
// points and, per point, the scalar properties of the decomposition of the INPUT:
// signal, imf_1 ... imf_3, residue and structure_measure (CloudCompare and MeshLab
// show them as scalar fields).

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Point_set_3.h>
#include <CGAL/Point_set_3/IO.h>
#include <CGAL/tags.h>
#include <CGAL/Point_set_EMD_3/Point_set_mode_decomposition.h>
#include <CGAL/emd_smooth_point_set.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <random>
#include <string>

typedef CGAL::Exact_predicates_inexact_constructions_kernel Kernel;
typedef Kernel::Point_3 Point;
typedef CGAL::Point_set_3<Point> Point_set;
namespace EMD = CGAL::Point_set_EMD_3;

typedef CGAL::Parallel_if_available_tag Concurrency_tag;

// The surface of the cube [-1, 1]^3 on a grid of spacing 2/n, with noise.
static Point_set noisy_cube(int n, double noise_fraction)
{
  Point_set points;
  const double h = 2.0 / n;
  std::mt19937_64 rng(42);
  std::normal_distribution<double> noise(0.0, noise_fraction * h);
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      for (int l = 0; l <= n; ++l)
        if (i == 0 || i == n || j == 0 || j == n || l == 0 || l == n)
          points.insert(Point(-1 + h * i + noise(rng), -1 + h * j + noise(rng),
                              -1 + h * l + noise(rng)));
  return points;
}

int main(int argc, char** argv)
{
  const std::string input = argc > 1 ? argv[1] : "";
  const std::string output = argc > 2 ? argv[2] : "emd_denoised.ply";
  const unsigned int k = argc > 3 ? unsigned(std::atoi(argv[3])) : 15;

  Point_set points;
  if (input.empty()) {
    points = noisy_cube(40, 0.5);
    std::cout << "Built-in noisy cube: " << points.size() << " points" << std::endl;
  } else if (!CGAL::IO::read_point_set(input, points)) {
    std::cerr << "Error: cannot read " << input << std::endl;
    return EXIT_FAILURE;
  } else {
    std::cout << input << ": " << points.size() << " points" << std::endl;
  }

  const auto start = std::chrono::steady_clock::now();
  int last_percent = -1;
  const std::function<bool(double)> progress = [&](double p) {
    const int percent = int(100 * p);
    if (percent / 10 != last_percent / 10)
      std::cout << "  " << percent << " %" << std::endl;
    last_percent = percent;
    return true;
  };

  EMD::Point_set_mode_decomposition<Concurrency_tag> decomposition;
  try {
    // The decomposition of the input, for inspection.
    if (points.has_normal_map()) // use the input's normals, when it has some
      decomposition.compute(points, k, EMD::parameters::number_of_imfs(3, CGAL::parameters::point_map(points.point_map()).normal_map(points.normal_map())));
    else
      decomposition.compute(points, k,
                            EMD::parameters::number_of_imfs(3, CGAL::parameters::point_map(points.point_map())));
    const std::vector<double> residue = decomposition.residue();

    // Per-point scalar properties, then the new positions.
    auto add = [&](const std::string& name, const std::vector<double>& values) {
      // A property of that name may have come with the input: pick a free name.
      std::string unique = name;
      const std::vector<std::string> existing = points.properties();
      while (std::find(existing.begin(), existing.end(), unique) != existing.end())
        unique += "_emd";
      auto map = points.add_property_map<double>(unique, 0.0).first;
      std::size_t i = 0;
      for (auto it = points.begin(); it != points.end(); ++it)
        map[*it] = values[i++];
    };
    add("signal", decomposition.signal());
    for (std::size_t i = 0; i < decomposition.number_of_imfs(); ++i)
      add("imf_" + std::to_string(i + 1), decomposition.imf(i));
    add("residue", residue);
    add("structure_measure", decomposition.structure_measure());
    // The denoising: reconstruction from the residue (Eq. 11-12), with the defaults.
    std::cout << "Denoising" << std::endl;
    const bool done = points.has_normal_map()
      ? CGAL::emd_smooth_point_set<Concurrency_tag>(points, k,
                                                    CGAL::parameters::point_map(points.point_map()).normal_map(points.normal_map()).callback(progress))
      : CGAL::emd_smooth_point_set<Concurrency_tag>(points, k,
                                                    CGAL::parameters::point_map(points.point_map()).callback(progress));
    if (!done)
      return EXIT_FAILURE;
    if (points.has_normal_map()) // the input's normals no longer fit the moved points
      points.remove_normal_map();
  } catch (const std::exception& e) {
    std::cerr << "Error: " << e.what() << std::endl;
    return EXIT_FAILURE;
  }
  const double seconds =
    std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << decomposition.number_of_imfs() << " IMFs, spacing h = " << decomposition.spacing()
            << ", " << seconds << " s" << std::endl;

  if (!CGAL::IO::write_PLY(output, points, CGAL::parameters::stream_precision(17))) {
    std::cerr << "Error: cannot write " << output << std::endl;
    return EXIT_FAILURE;
  }
  std::cout << "Wrote " << output << std::endl;
  return EXIT_SUCCESS;
}
