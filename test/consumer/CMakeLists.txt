# SPDX-License-Identifier: GPL-3.0-or-later
# A stand-alone CGAL application that uses an INSTALLED Point_set_EMD_3 through
# find_package(). Built and run by test/install_consumer.cmake; it can also be
# built by hand against any install prefix:
#   cmake -S test/consumer -B /tmp/consumer -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.16)
project(Point_set_EMD_3_consumer LANGUAGES CXX)

find_package(Point_set_EMD_3 REQUIRED)
message(STATUS "Point_set_EMD_3 ${Point_set_EMD_3_VERSION} found in ${Point_set_EMD_3_DIR}")

# When the test script says where the package must come from, make sure it came
# from there (and not from the source tree or another installed copy).
if(DEFINED EXPECTED_PREFIX)
  get_filename_component(expected "${EXPECTED_PREFIX}" REALPATH)
  get_filename_component(found "${Point_set_EMD_3_DIR}" REALPATH)
  string(FIND "${found}/" "${expected}/" position)
  if(NOT position EQUAL 0)
    message(FATAL_ERROR "Point_set_EMD_3 was found in ${found}, not under ${expected}")
  endif()
  get_target_property(include_dirs CGAL::Point_set_EMD_3 INTERFACE_INCLUDE_DIRECTORIES)
  foreach(dir IN LISTS include_dirs)
    get_filename_component(dir "${dir}" REALPATH)
    string(FIND "${dir}/" "${expected}/" position)
    if(NOT position EQUAL 0)
      message(FATAL_ERROR "CGAL::Point_set_EMD_3 uses include directory ${dir}, outside ${expected}")
    endif()
  endforeach()
endif()

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE CGAL::Point_set_EMD_3)
# The version the package configuration reports, to compare with the header's.
target_compile_definitions(consumer PRIVATE
  CONSUMER_EXPECTED_VERSION="${Point_set_EMD_3_VERSION}")
