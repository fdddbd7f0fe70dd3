// SPDX-License-Identifier: GPL-3.0-or-later
//
// Small helpers shared by the tests: a check macro that counts failures, and a
// point cloud stored as parallel arrays and addressed through index property
// maps, as CGAL users often do.

#ifndef EMD_TEST_UTIL_H
#define EMD_TEST_UTIL_H

#include "EMD_test_shapes.h"

#include <CGAL/property_map.h>

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <string>
#include <numeric>
#include <vector>

namespace EMD_test {

inline int& failure_count()
{
  static int failures = 0;
  return failures;
}

/// Reports a check with the measured value; returns the condition.
inline bool check(bool condition, const char* what, double measured = std::nan(""))
{
  std::cout << (condition ? "  ok    " : "  FAIL  ") << what;
  if (!std::isnan(measured))
    std::cout << "  [measured " << measured << "]";
  std::cout << std::endl;
  if (!condition)
    ++failure_count();
  return condition;
}

inline bool check(bool condition, const std::string& what, double measured = std::nan(""))
{
  return check(condition, what.c_str(), measured);
}

inline int finish(const char* name)
{
  std::cout << name << ": " << failure_count() << " check(s) failed" << std::endl;
  return failure_count() == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}

/// Points and normals in parallel arrays; the range handed to the package is the
/// vector of indices, and every property map is keyed by index.
struct Indexed_cloud
{
  std::vector<Point> points;
  std::vector<Vector> normals;
  std::vector<std::size_t> indices;

  Indexed_cloud() = default;
  explicit Indexed_cloud(const std::vector<Point_with_normal>& pwn)
  {
    for (const auto& p : pwn) {
      points.push_back(p.first);
      normals.push_back(p.second);
    }
    indices.resize(points.size());
    std::iota(indices.begin(), indices.end(), std::size_t(0));
  }
  std::size_t size() const { return points.size(); }
  auto point_map() { return CGAL::make_property_map(points); }
  auto normal_map() { return CGAL::make_property_map(normals); }
};

inline double max_abs_difference(const std::vector<double>& a, const std::vector<double>& b)
{
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

inline double max_abs(const std::vector<double>& a)
{
  double m = 0;
  for (double x : a)
    m = std::max(m, std::abs(x));
  return m;
}

} // namespace EMD_test

#endif // EMD_TEST_UTIL_H
