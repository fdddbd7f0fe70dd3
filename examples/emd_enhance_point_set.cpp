// SPDX-License-Identifier: GPL-3.0-or-later
//
// Multi-scale detail editing (Eq. 23): one decomposition, several sets of scaling
// coefficients, each reconstructed with the factorisation made once.
//
//   emd_enhance_point_set [input.{xyz,ply,off}] [k]
//
// Without an input, a built-in sphere with fine ripples is used. Writes
// emd_smoothed.ply (φ = 0, 0, 0), emd_original.ply (φ = 1, 1, 1) and
// emd_enhanced.ply (φ = 2, 1, 1).

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Point_set_3.h>
#include <CGAL/Point_set_3/IO.h>
#include <CGAL/tags.h>
#include <CGAL/Point_set_EMD_3/Point_set_mode_decomposition.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>

typedef CGAL::Exact_predicates_inexact_constructions_kernel Kernel;
typedef Kernel::Point_3 Point;
typedef CGAL::Point_set_3<Point> Point_set;
namespace EMD = CGAL::Point_set_EMD_3;

typedef CGAL::Parallel_if_available_tag Concurrency_tag;

// A unit sphere (Fibonacci spiral) with ripples of amplitude 0.01.
static Point_set rippled_sphere(std::size_t n)
{
  Point_set points;
  const double golden = 3.14159265358979323846 * (3.0 - std::sqrt(5.0));
  for (std::size_t i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (double(i) + 0.5) / double(n), r = std::sqrt(1.0 - z * z);
    const double x = r * std::cos(golden * double(i)), y = r * std::sin(golden * double(i));
    const double s = 1.0 + 0.01 * std::sin(25 * x) * std::sin(25 * y) * std::sin(25 * z);
    points.insert(Point(s * x, s * y, s * z));
  }
  return points;
}

int main(int argc, char** argv)
{
  Point_set points;
  if (argc > 1 && !CGAL::IO::read_point_set(argv[1], points)) {
    std::cerr << "Error: cannot read " << argv[1] << std::endl;
    return EXIT_FAILURE;
  }
  if (argc <= 1)
    points = rippled_sphere(30000);
  const unsigned int k = argc > 2 ? unsigned(std::atoi(argv[2])) : 15;
  std::cout << points.size() << " points, k = " << k << std::endl;

  EMD::Point_set_mode_decomposition<Concurrency_tag> decomposition;
  try {
    auto t0 = std::chrono::steady_clock::now();
    decomposition.compute(points, k, EMD::parameters::number_of_imfs(3, CGAL::parameters::point_map(points.point_map())));
    auto t1 = std::chrono::steady_clock::now();
    std::cout << "decomposition into " << decomposition.number_of_imfs() << " IMFs: "
              << std::chrono::duration<double>(t1 - t0).count() << " s" << std::endl;
    t0 = std::chrono::steady_clock::now();
    decomposition.prepare_resynthesis(); // factorise once for all the edits below
    t1 = std::chrono::steady_clock::now();
    std::cout << "factorisation for re-synthesis: "
              << std::chrono::duration<double>(t1 - t0).count() << " s" << std::endl;
    const std::vector<std::pair<const char*, std::vector<double>>> edits = {
      {"emd_smoothed.ply", {0, 0, 0}}, {"emd_original.ply", {1, 1, 1}}, {"emd_enhanced.ply", {2, 1, 1}}};
    for (const auto& edit : edits) {
      t0 = std::chrono::steady_clock::now();
      const auto positions = decomposition.reconstruct(decomposition.synthesize(edit.second));
      t1 = std::chrono::steady_clock::now();
      Point_set out = points;
      std::size_t i = 0;
      for (Point_set::Index idx : out) { // the positions come in input order
        const auto& p = positions[i++];
        out.point(idx) = Point(p.x(), p.y(), p.z());
      }
      if (!CGAL::IO::write_PLY(edit.first, out, CGAL::parameters::stream_precision(17))) {
        std::cerr << "Error: cannot write " << edit.first << std::endl;
        return EXIT_FAILURE;
      }
      std::cout << edit.first << ": phi = (" << edit.second[0] << ", " << edit.second[1] << ", "
                << edit.second[2] << "), re-synthesis + reconstruction "
                << std::chrono::duration<double>(t1 - t0).count() << " s" << std::endl;
    }
  } catch (const std::exception& e) {
    std::cerr << "Error: " << e.what() << std::endl;
    return EXIT_FAILURE;
  }
  return EXIT_SUCCESS;
}
