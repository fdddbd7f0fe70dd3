// SPDX-License-Identifier: GPL-3.0-or-later
//
// Must NOT compile: Parallel_tag without TBB. The test that compiles it expects
// the package's static_assert message, not an obscure error deep inside CGAL.

#undef CGAL_LINKED_WITH_TBB
#include <CGAL/Simple_cartesian.h>
#include <CGAL/compute_structure_measure.h>

#include <vector>

int main()
{
  typedef CGAL::Simple_cartesian<double>::Point_3 Point;
  std::vector<Point> points(20, Point(0, 0, 0));
  std::vector<std::size_t> indices(20);
  std::vector<double> D(20);
  CGAL::compute_structure_measure<CGAL::Parallel_tag>(indices, 10,
                                                      CGAL::Point_set_EMD_3::parameters::structure_measure_map(CGAL::make_property_map(D))
                                                        .point_map(CGAL::make_property_map(points)));
  return 0;
}
