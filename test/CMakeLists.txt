# SPDX-License-Identifier: GPL-3.0-or-later
# One executable per concern; each is a small main() program, as CGAL's tests are.
# Assertions stay on in every build type: the tests use their own check macros,
# and NDEBUG is removed so that no assert() is compiled out.

function(point_set_emd_3_add_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE CGAL::Point_set_EMD_3)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_compile_options(${name} PRIVATE -UNDEBUG)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 1200)
endfunction()

# --- test support
point_set_emd_3_add_test(test_shapes_selftest)

# --- foundation (issue 2)
point_set_emd_3_add_test(test_operators)
point_set_emd_3_add_test(test_robustness)
# --- decomposition and applications (issue 3)
point_set_emd_3_add_test(test_decomposition)
point_set_emd_3_add_test(test_applications)
# --- install / find_package consumer test
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.cmake)
set_tests_properties(install_consumer PROPERTIES TIMEOUT 600)
