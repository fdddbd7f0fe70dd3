// SPDX-License-Identifier: GPL-3.0-or-later
//
// The shortest use of the package: denoise a point file, keeping its sharp edges.
//
//   emd_smooth_point_set_example input.{xyz,ply,off,las} output.{xyz,ply,off}

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/IO/read_points.h>
#include <CGAL/IO/write_points.h>
#include <CGAL/emd_smooth_point_set.h>

#include <iostream>
#include <iterator>
#include <vector>

typedef CGAL::Exact_predicates_inexact_constructions_kernel::Point_3 Point;

int main(int argc, char** argv)
{
  std::vector<Point> points;
  if (argc != 3 || !CGAL::IO::read_points(argv[1], std::back_inserter(points))) {
    std::cerr << "usage: " << argv[0] << " input output (a readable point file)" << std::endl;
    return 1;
  }
  try {
    // k = 15 neighbours; every other parameter derives from the data
    CGAL::emd_smooth_point_set<CGAL::Parallel_if_available_tag>(points, 15);
  } catch (const std::exception& e) { // CGAL::Point_set_EMD_3::Invalid_input, for example
    std::cerr << "Error: " << e.what() << std::endl;
    return 1;
  }
  return CGAL::IO::write_points(argv[2], points, CGAL::parameters::stream_precision(17)) ? 0 : 1;
}
