# SPDX-License-Identifier: GPL-3.0-or-later
# The Doxygen manual: `make doc` writes it to <build>/doc/html/index.html.
find_package(Doxygen)
if(DOXYGEN_FOUND)
  configure_file(Doxyfile.in ${CMAKE_CURRENT_BINARY_DIR}/Doxyfile @ONLY)
  add_custom_target(doc
    # start afresh: pages of removed headers must not linger
    COMMAND ${CMAKE_COMMAND} -E remove_directory ${CMAKE_CURRENT_BINARY_DIR}/html
    COMMAND Doxygen::doxygen ${CMAKE_CURRENT_BINARY_DIR}/Doxyfile
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    COMMENT "Generating the Point_set_EMD_3 manual in ${CMAKE_CURRENT_BINARY_DIR}/html"
    VERBATIM)
else()
  message(STATUS "Doxygen not found: no 'doc' target")
endif()
