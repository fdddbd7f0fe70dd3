# SPDX-License-Identifier: GPL-3.0-or-later
# The Python module point_set_emd (pybind11 and NumPy from Debian: pybind11-dev,
# python3-numpy; tests: python3-pytest). Debian's interpreter is preferred, as its
# NumPy is the one pybind11 was packaged for.
if(NOT DEFINED PYTHON_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(PYTHON_EXECUTABLE /usr/bin/python3)
endif()
find_package(pybind11 CONFIG REQUIRED)
pybind11_add_module(_point_set_emd MODULE point_set_emd_module.cpp)
target_link_libraries(_point_set_emd PRIVATE CGAL::Point_set_EMD_3)
# The package directory in the build tree: the Python sources next to the module.
set(package_dir ${CMAKE_CURRENT_BINARY_DIR}/point_set_emd)
set_target_properties(_point_set_emd PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${package_dir})
set(python_sources __init__.py dask_smooth.py point_files.py)
foreach(source ${python_sources})
  configure_file(point_set_emd/${source} ${package_dir}/${source} COPYONLY)
endforeach()
# Installed as the package point_set_emd under the prefix, in Debian's layout
# (lib/python3/dist-packages: on sys.path when the prefix is /usr; with another
# prefix, put <prefix>/lib/python3/dist-packages on PYTHONPATH).
set(POINT_SET_EMD_3_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "Where cmake --install puts the Python package point_set_emd, relative to the prefix")
install(TARGETS _point_set_emd LIBRARY DESTINATION ${POINT_SET_EMD_3_PYTHON_INSTALL_DIR}/point_set_emd)
list(TRANSFORM python_sources PREPEND point_set_emd/ OUTPUT_VARIABLE installed_sources)
install(FILES ${installed_sources} DESTINATION ${POINT_SET_EMD_3_PYTHON_INSTALL_DIR}/point_set_emd)
if(BUILD_TESTING)
  add_test(NAME python_point_set_emd
           COMMAND ${PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_point_set_emd PROPERTIES ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}")
endif()
