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
/// out-of-range parameters), and by the queries of a `Point_set_mode_decomposition`
/// made before `Point_set_mode_decomposition::compute()` or with an out-of-range
/// argument. It is always thrown before anything the caller owns is written: points
/// and property maps are left exactly as they were.
class Invalid_input : public std::invalid_argument
{
public:
  explicit Invalid_input(const std::string& what)
    : std::invalid_argument("Point_set_EMD_3: " + what)
  {}
};

/// \ingroup PkgPointSetEMD3Ref
/// Thrown when a numerical step fails on an input that was accepted: a solver
/// failed (the reconstruction system of Eq. 12 could not be set up or factorised,
/// or its iterations did not converge and the exact factorisation that replaces them
/// failed too), or a non-finite value appeared (in the signal of Eq. 2-3, in an
/// envelope of Eq. 9 or 18-19, or in a reconstructed position). Thrown by
/// `Point_set_mode_decomposition::compute()` (signal, envelopes),
/// `Point_set_mode_decomposition::reconstruct()`,
/// `Point_set_mode_decomposition::prepare_resynthesis()`,
/// `CGAL::compute_laplacian_signal()` (signal),
/// `CGAL::emd_decompose_point_set()`, `CGAL::emd_detect_feature_points()`,
/// `CGAL::emd_smooth_point_set()` and `CGAL::emd_enhance_point_set()`; not by
/// `CGAL::compute_structure_measure()` or `CGAL::point_set_laplacian_matrix()`. As
/// for `Invalid_input`, nothing the caller
/// owns has been written: points and property maps are left as they were, and a
/// `Point_set_mode_decomposition` keeps the decomposition it had.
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
