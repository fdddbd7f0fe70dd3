// SPDX-License-Identifier: GPL-3.0-or-later
//
// Exception types of the Point_set_EMD_3 package.

#ifndef CGAL_POINT_SET_EMD_3_EXCEPTIONS_H
#define CGAL_POINT_SET_EMD_3_EXCEPTIONS_H

#include <stdexcept>
#include <string>

namespace CGAL {
namespace Point_set_EMD_3 {

/// \ingroup PkgPointSetEMD3Ref
/// Thrown by every function of the package when its input cannot be processed
/// (empty range, too few points, non-finite coordinates, degenerate point sets,
/// out-of-range parameters). It is always thrown before anything the caller owns
/// is written: points and property maps are left exactly as they were.
class Invalid_input : public std::invalid_argument
{
public:
  explicit Invalid_input(const std::string& what)
    : std::invalid_argument("Point_set_EMD_3: " + what)
  {}
};

/// \ingroup PkgPointSetEMD3Ref
/// Thrown when a numerical step fails (for example a sparse factorisation that does
/// not succeed). As for `Invalid_input`, nothing the caller owns has been written.
class Numerical_failure : public std::runtime_error
{
public:
  explicit Numerical_failure(const std::string& what)
    : std::runtime_error("Point_set_EMD_3: " + what)
  {}
};

} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_EXCEPTIONS_H
