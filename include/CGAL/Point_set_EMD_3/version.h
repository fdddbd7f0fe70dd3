// SPDX-License-Identifier: GPL-3.0-or-later
//
// Version of the Point_set_EMD_3 package. Keep in step with project(VERSION ...)
// in the top-level CMakeLists.txt: the install/consumer test compares the two.

#ifndef CGAL_POINT_SET_EMD_3_VERSION_H
#define CGAL_POINT_SET_EMD_3_VERSION_H

/// \file version.h
/// Version of the Point_set_EMD_3 package, as macros.

/// Major version number.
#define CGAL_POINT_SET_EMD_3_VERSION_MAJOR 0
/// Minor version number.
#define CGAL_POINT_SET_EMD_3_VERSION_MINOR 1
/// Patch version number.
#define CGAL_POINT_SET_EMD_3_VERSION_PATCH 0
/// The version as a string, "MAJOR.MINOR.PATCH".
#define CGAL_POINT_SET_EMD_3_VERSION_STR "0.1.0"
/// The version as one number, MAJOR * 10000 + MINOR * 100 + PATCH, for `#if` tests.
#define CGAL_POINT_SET_EMD_3_VERSION_NR \
  (CGAL_POINT_SET_EMD_3_VERSION_MAJOR * 10000 + CGAL_POINT_SET_EMD_3_VERSION_MINOR * 100 + CGAL_POINT_SET_EMD_3_VERSION_PATCH)

#endif // CGAL_POINT_SET_EMD_3_VERSION_H
