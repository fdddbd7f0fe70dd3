# SPDX-License-Identifier: GPL-3.0-or-later
# Finds what Point_set_EMD_3 needs, both when the package is built and when an
# installed copy is found by find_package(Point_set_EMD_3).
include(CMakeFindDependencyMacro)
find_dependency(CGAL 5.5)
find_dependency(Eigen3 3.3 NO_MODULE)
include(CGAL_Eigen3_support)
find_package(TBB QUIET)
include(CGAL_TBB_support)

if(NOT DEFINED POINT_SET_EMD_3_WITH_CHOLMOD)
  set(POINT_SET_EMD_3_WITH_CHOLMOD ON)
endif()
set(POINT_SET_EMD_3_CHOLMOD_FOUND FALSE)
if(POINT_SET_EMD_3_WITH_CHOLMOD)
  find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
  find_library(CHOLMOD_LIBRARY cholmod)
  find_library(SUITESPARSE_CONFIG_LIBRARY suitesparseconfig)
  if(CHOLMOD_INCLUDE_DIR AND CHOLMOD_LIBRARY AND SUITESPARSE_CONFIG_LIBRARY)
    set(POINT_SET_EMD_3_CHOLMOD_FOUND TRUE)
    if(NOT TARGET Point_set_EMD_3_CHOLMOD)
      # An imported target, so that the exported package target refers to it by name
      # and an installed copy finds CHOLMOD again on the consumer's machine.
      add_library(Point_set_EMD_3_CHOLMOD INTERFACE IMPORTED)
      set_target_properties(Point_set_EMD_3_CHOLMOD PROPERTIES
        INTERFACE_INCLUDE_DIRECTORIES "${CHOLMOD_INCLUDE_DIR}"
        INTERFACE_LINK_LIBRARIES "${CHOLMOD_LIBRARY};${SUITESPARSE_CONFIG_LIBRARY}"
        INTERFACE_COMPILE_DEFINITIONS CGAL_POINT_SET_EMD_3_USE_CHOLMOD)
    endif()
  endif()
endif()

function(point_set_emd_3_link_dependencies target)
  target_link_libraries(${target} INTERFACE CGAL::CGAL CGAL::Eigen3_support)
  # dlsym (internal/blas_threads.h): in libc from glibc 2.34, in libdl before
  if(CMAKE_DL_LIBS)
    target_link_libraries(${target} INTERFACE ${CMAKE_DL_LIBS})
  endif()
  if(TARGET CGAL::TBB_support)
    target_link_libraries(${target} INTERFACE CGAL::TBB_support)
  endif()
  if(POINT_SET_EMD_3_CHOLMOD_FOUND)
    target_link_libraries(${target} INTERFACE Point_set_EMD_3_CHOLMOD)
  endif()
endfunction()
