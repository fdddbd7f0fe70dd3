# SPDX-License-Identifier: GPL-3.0-or-later

# Solver study for the envelope / reconstruction systems (owner: solver study).
add_executable(solver_study solver_study.cpp)
target_link_libraries(solver_study PRIVATE CGAL::Point_set_EMD_3)
if(POINT_SET_EMD_3_SOLVER_STUDY_NATIVE)
  target_compile_options(solver_study PRIVATE -march=native)
endif()
