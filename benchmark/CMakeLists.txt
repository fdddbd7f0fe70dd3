# SPDX-License-Identifier: GPL-3.0-or-later

# Solver study for the envelope / reconstruction systems (owner: solver study).
add_executable(solver_study solver_study.cpp)
target_link_libraries(solver_study PRIVATE CGAL::Point_set_EMD_3)
if(POINT_SET_EMD_3_SOLVER_STUDY_NATIVE)
  target_compile_options(solver_study PRIVATE -march=native)
endif()

# Table 1 of the paper and the scaling study (benchmark/README.md).
add_executable(table1 table1.cpp)
target_link_libraries(table1 PRIVATE CGAL::Point_set_EMD_3)

# Denoising quality against CGAL's smoothers and MeshLab's RIMLS (benchmark/README.md).
add_executable(denoising_quality denoising_quality.cpp)
target_link_libraries(denoising_quality PRIVATE CGAL::Point_set_EMD_3)
target_include_directories(denoising_quality PRIVATE ${PROJECT_SOURCE_DIR}/test/include)

# emd_smooth_point_set_in_tiles() against the untiled denoising; scale (benchmark/README.md, "Tiles").
add_executable(tiles tiles.cpp)
target_link_libraries(tiles PRIVATE CGAL::Point_set_EMD_3)
target_include_directories(tiles PRIVATE ${PROJECT_SOURCE_DIR}/test/include)
