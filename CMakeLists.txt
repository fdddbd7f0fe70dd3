# SPDX-License-Identifier: GPL-3.0-or-later
cmake_minimum_required(VERSION 3.16)
project(Point_set_EMD_3 VERSION 0.1.0 LANGUAGES CXX)

option(BUILD_TESTING    "Build the test suite"          OFF)
option(BUILD_EXAMPLES   "Build the examples"            ON)
option(BUILD_BENCHMARKS "Build the benchmark programs"  OFF)
option(BUILD_DOC        "Add the doc target (Doxygen)"  OFF)
option(BUILD_PYTHON     "Build the Python module point_set_emd (pybind11)" OFF)
option(POINT_SET_EMD_3_WITH_CHOLMOD "Use SuiteSparse/CHOLMOD when found" ON)
option(POINT_SET_EMD_3_SANITIZE "Build the tests with AddressSanitizer and UBSan" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(Point_set_EMD_3_dependencies)

# ---------------------------------------------------------------------------
# The header-only package target.
add_library(Point_set_EMD_3 INTERFACE)
add_library(CGAL::Point_set_EMD_3 ALIAS Point_set_EMD_3)
target_compile_features(Point_set_EMD_3 INTERFACE cxx_std_17)
target_include_directories(Point_set_EMD_3 INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
point_set_emd_3_link_dependencies(Point_set_EMD_3)

# ---------------------------------------------------------------------------
# Installation, with a CMake package configuration for find_package().
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS Point_set_EMD_3 EXPORT Point_set_EMD_3Targets)
set(POINT_SET_EMD_3_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/Point_set_EMD_3)
install(EXPORT Point_set_EMD_3Targets NAMESPACE CGAL:: DESTINATION ${POINT_SET_EMD_3_CMAKE_DIR})
configure_package_config_file(cmake/Point_set_EMD_3Config.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/Point_set_EMD_3Config.cmake
  INSTALL_DESTINATION ${POINT_SET_EMD_3_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/Point_set_EMD_3ConfigVersion.cmake
  COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
install(FILES
  ${CMAKE_CURRENT_BINARY_DIR}/Point_set_EMD_3Config.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/Point_set_EMD_3ConfigVersion.cmake
  cmake/Point_set_EMD_3_dependencies.cmake
  DESTINATION ${POINT_SET_EMD_3_CMAKE_DIR})

# ---------------------------------------------------------------------------
if(BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(BUILD_TESTING)
  enable_testing()
  add_subdirectory(test)
endif()
if(BUILD_BENCHMARKS)
  add_subdirectory(benchmark)
endif()
if(BUILD_DOC)
  add_subdirectory(doc)
endif()
if(BUILD_PYTHON)
  add_subdirectory(python)
endif()
