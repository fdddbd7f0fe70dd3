# SPDX-License-Identifier: GPL-3.0-or-later
# Installs a configured Point_set_EMD_3 build tree into a temporary prefix, then
# configures, builds and runs test/consumer against that prefix alone.
#   cmake -DBUILD_DIR=<configured build tree> -DSOURCE_DIR=<repository> -P install_consumer.cmake
# Optional: -DWORK_DIR=<scratch directory> (default <BUILD_DIR>/install_consumer).
cmake_minimum_required(VERSION 3.16)

foreach(var BUILD_DIR SOURCE_DIR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "install_consumer.cmake: pass -D${var}=...")
  endif()
endforeach()
if(NOT EXISTS "${BUILD_DIR}/CMakeCache.txt")
  message(FATAL_ERROR "install_consumer.cmake: ${BUILD_DIR} is not a configured build tree")
endif()
if(NOT DEFINED WORK_DIR)
  set(WORK_DIR "${BUILD_DIR}/install_consumer")
endif()
set(prefix "${WORK_DIR}/prefix")
set(consumer_build "${WORK_DIR}/build")
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")

# Build the consumer with the compiler, generator and build type of the package build.
load_cache("${BUILD_DIR}" READ_WITH_PREFIX PKG_
  CMAKE_GENERATOR CMAKE_CXX_COMPILER CMAKE_BUILD_TYPE)

function(run_step name)
  message(STATUS "install_consumer: ${name}: ${ARGN}")
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE result)
  if(NOT result EQUAL 0)
    message(FATAL_ERROR "install_consumer: ${name} failed (${result})")
  endif()
endfunction()

run_step(install "${CMAKE_COMMAND}" --install "${BUILD_DIR}" --prefix "${prefix}")
if(NOT EXISTS "${prefix}/include/CGAL/Point_set_EMD_3/version.h")
  message(FATAL_ERROR "install_consumer: the headers were not installed under ${prefix}/include")
endif()

set(configure_args
  -S "${SOURCE_DIR}/test/consumer" -B "${consumer_build}"
  -G "${PKG_CMAKE_GENERATOR}"
  "-DCMAKE_PREFIX_PATH=${prefix}"
  "-DEXPECTED_PREFIX=${prefix}"
  # the package must be found through CMAKE_PREFIX_PATH, not through a registry
  -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF)
if(PKG_CMAKE_CXX_COMPILER)
  list(APPEND configure_args "-DCMAKE_CXX_COMPILER=${PKG_CMAKE_CXX_COMPILER}")
endif()
if(PKG_CMAKE_BUILD_TYPE)
  list(APPEND configure_args "-DCMAKE_BUILD_TYPE=${PKG_CMAKE_BUILD_TYPE}")
endif()
run_step(configure "${CMAKE_COMMAND}" ${configure_args})
run_step(build "${CMAKE_COMMAND}" --build "${consumer_build}")

find_program(consumer_exe consumer PATHS "${consumer_build}" "${consumer_build}/Release"
  "${consumer_build}/Debug" NO_DEFAULT_PATH)
if(NOT consumer_exe)
  message(FATAL_ERROR "install_consumer: the consumer executable was not built")
endif()
run_step(run "${consumer_exe}")
message(STATUS "install_consumer: passed")
