// SPDX-License-Identifier: GPL-3.0-or-later
//
// Uses the installed Point_set_EMD_3 package: its headers must be found, its
// version header must agree with the package configuration, a package function
// with package and CGAL named parameters must compile and run, and so must the
// CGAL it pulls in.

#include <CGAL/Point_set_EMD_3/version.h>
#include <CGAL/compute_structure_measure.h>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/compute_average_spacing.h>
#include <CGAL/property_map.h>

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <cstring>
#include <numeric>
#include <vector>

typedef CGAL::Exact_predicates_inexact_constructions_kernel Kernel;
typedef Kernel::Point_3 Point;

int main()
{
  std::printf("Point_set_EMD_3 version %s (%d.%d.%d)\n", CGAL_POINT_SET_EMD_3_VERSION_STR,
              CGAL_POINT_SET_EMD_3_VERSION_MAJOR, CGAL_POINT_SET_EMD_3_VERSION_MINOR,
              CGAL_POINT_SET_EMD_3_VERSION_PATCH);
#ifdef CONSUMER_EXPECTED_VERSION
  if (std::strcmp(CONSUMER_EXPECTED_VERSION, CGAL_POINT_SET_EMD_3_VERSION_STR) != 0) {
    std::printf("FAILED: the package configuration says version %s, version.h says %s\n",
                CONSUMER_EXPECTED_VERSION, CGAL_POINT_SET_EMD_3_VERSION_STR);
    return 1;
  }
#endif

  // A 10 x 10 grid of spacing 0.5 in the plane z = 0; the range holds indices, the
  // points and the output values live in vectors read through property maps.
  std::vector<Point> points;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j)
      points.emplace_back(0.5 * i, 0.5 * j, 0.0);
  std::vector<std::size_t> indices(points.size());
  std::iota(indices.begin(), indices.end(), std::size_t(0));
  auto pmap = CGAL::make_property_map(points);

  // CGAL: CGAL 5.5 averages the distances to the k + 1 = 6 nearest points, the
  // query point itself (distance 0) included. With d = 0.5 sqrt(2): interior points
  // (64): 0 + 4 x 0.5 + d; border points (32): 0 + 3 x 0.5 + 2 d; corners (4):
  // 0 + 2 x 0.5 + d + 2 x 1.
  const double spacing = CGAL::compute_average_spacing<CGAL::Sequential_tag>(
    indices, 5, CGAL::parameters::point_map(pmap));
  const double d = 0.5 * std::sqrt(2.0);
  const double expected = (64 * (2.0 + d) + 32 * (1.5 + 2 * d) + 4 * (3.0 + d)) / 6.0 / 100.0;
  std::printf("average spacing of a 10 x 10 grid of spacing 0.5: %.12f (expected %.12f)\n",
              spacing, expected);
  if (!(std::abs(spacing - expected) < 1e-12)) {
    std::printf("FAILED: unexpected average spacing\n");
    return 1;
  }

  // The package: a package named parameter continued by a CGAL one. The structure
  // measure of a plane is 0 everywhere.
  std::vector<double> D(points.size(), -1.0);
  auto dmap = CGAL::make_property_map(D);
  const bool completed = CGAL::compute_structure_measure<CGAL::Sequential_tag>(
    indices, 10, CGAL::Point_set_EMD_3::parameters::structure_measure_map(dmap).point_map(pmap));
  double max_abs_D = 0.0;
  for (double v : D)
    max_abs_D = std::isfinite(v) ? std::max(max_abs_D, std::abs(v)) : 1e300;
  std::printf("structure measure of a plane: completed %d, max |D| = %.3g\n", int(completed),
              max_abs_D);
  if (!completed || !(max_abs_D < 1e-9)) {
    std::printf("FAILED: the structure measure of a plane should be 0\n");
    return 1;
  }

  std::printf("consumer: ok\n");
  return 0;
}
