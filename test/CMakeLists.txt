# SPDX-License-Identifier: GPL-3.0-or-later
# One executable per concern; each is a small main() program, as CGAL's tests are.
# Assertions stay on in every build type: the tests use their own check macros,
# and NDEBUG is removed so that no assert() is compiled out.

function(point_set_emd_3_add_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE CGAL::Point_set_EMD_3)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_compile_options(${name} PRIVATE -UNDEBUG)
  if(POINT_SET_EMD_3_SANITIZE)
    target_compile_options(${name} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                                           -fno-sanitize-recover=undefined)
    target_link_options(${name} PRIVATE -fsanitize=address,undefined)
  endif()
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 1200)
endfunction()

# --- test support
point_set_emd_3_add_test(test_shapes_selftest)

# --- foundation: the Laplacian, the signal, the structure measure, bad input
point_set_emd_3_add_test(test_operators)
point_set_emd_3_add_test(test_robustness)
# Parallel_tag without TBB stops at the package's static_assert with a clear message.
add_test(NAME parallel_tag_without_tbb_is_rejected
  COMMAND ${CMAKE_CXX_COMPILER} -std=c++17 -fsyntax-only -UCGAL_LINKED_WITH_TBB
          -I${PROJECT_SOURCE_DIR}/include -I${EIGEN3_INCLUDE_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/parallel_without_tbb.cpp)
set_tests_properties(parallel_tag_without_tbb_is_rejected PROPERTIES
  PASS_REGULAR_EXPRESSION "Point_set_EMD_3: CGAL::Parallel_tag needs TBB")

# --- the decomposition, the applications and the denoising quality
point_set_emd_3_add_test(test_decomposition)
point_set_emd_3_add_test(test_applications)
point_set_emd_3_add_test(test_denoising)
point_set_emd_3_add_test(test_solvers)
point_set_emd_3_add_test(test_solver_kernels)
# --- install / find_package consumer test
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.cmake)
set_tests_properties(install_consumer PROPERTIES TIMEOUT 600)
