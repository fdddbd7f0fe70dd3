// SPDX-License-Identifier: GPL-3.0-or-later
//
// Named parameters of the Point_set_EMD_3 package.
//
// CGAL 5.5 has no way to add member functions to its parameter chains from
// outside, so package parameters are free functions that build a
// `CGAL::Named_function_parameters` node. Each one takes an optional base chain:
//
//   namespace EMD = CGAL::Point_set_EMD_3;
//   // a package parameter wrapping a CGAL chain ...
//   EMD::parameters::alpha(0.5, CGAL::parameters::point_map(pm).normal_map(nm));
//   // ... or a CGAL chain continuing from a package parameter
//   EMD::parameters::alpha(0.5).point_map(pm).normal_map(nm);
//   // package parameters nest
//   EMD::parameters::theta(2.0, EMD::parameters::alpha(0.5).point_map(pm));
//
// CGAL's own functions ignore the package tags they do not know, so the same
// object can be passed to `CGAL::jet_smooth_point_set` as well.

#ifndef CGAL_POINT_SET_EMD_3_PARAMETERS_H
#define CGAL_POINT_SET_EMD_3_PARAMETERS_H

#include <CGAL/Named_function_parameters.h>

namespace CGAL {
namespace Point_set_EMD_3 {

/// \ingroup PkgPointSetEMD3Ref
/// The decomposition algorithms of the paper.
enum class Decomposition_algorithm
{
  /// Algorithm 1: isotropic Laplacian (Eq. 4, 8), hard-anchor biharmonic envelopes
  /// (Eq. 9), average mean envelope, sifting with the SD stop of Eq. 10.
  MESH_FREE_EMD,
  /// Algorithm 2: feature-aware Laplacian (Eq. 17), weighted envelopes (Eq. 18-19),
  /// shock-filter mean envelope (Eq. 20-22), no sifting.
  FEATURE_PRESERVING_EMD
};

/// \ingroup PkgPointSetEMD3Ref
/// How the mean envelope is formed from the upper and lower envelopes.
enum class Mean_envelope
{
  AVERAGE, ///< (u + l) / 2 (Algorithm 1, step 6)
  SHOCK_FILTER ///< Eq. 20-22
};

/// Tag types. They live in their own namespace: the functions that make them, in
/// `parameters`, carry the same names without the `_t`.
namespace internal_np {
#define CGAL_EMD_TAG(NAME) enum NAME##_t{NAME};
CGAL_EMD_TAG(alpha)
CGAL_EMD_TAG(theta)
CGAL_EMD_TAG(structure_measure_map)
CGAL_EMD_TAG(signal_map)
CGAL_EMD_TAG(number_of_imfs)
CGAL_EMD_TAG(decomposition_algorithm)
CGAL_EMD_TAG(mean_envelope)
CGAL_EMD_TAG(sd_threshold)
CGAL_EMD_TAG(max_sifting_iterations)
CGAL_EMD_TAG(min_extrema)
CGAL_EMD_TAG(mu)
CGAL_EMD_TAG(gamma)
CGAL_EMD_TAG(tau)
CGAL_EMD_TAG(sign_smoothing_iterations)
CGAL_EMD_TAG(scaling_coefficients)
CGAL_EMD_TAG(feature_threshold)
CGAL_EMD_TAG(solver_tolerance)
CGAL_EMD_TAG(number_of_passes)
CGAL_EMD_TAG(feature_aware_laplacian)
CGAL_EMD_TAG(noise_level)
CGAL_EMD_TAG(use_given_normals)
CGAL_EMD_TAG(min_structure_measure)
CGAL_EMD_TAG(tile_size)
CGAL_EMD_TAG(halo_width)
CGAL_EMD_TAG(sheet_sides)
CGAL_EMD_TAG(normal_filter_angle)
#undef CGAL_EMD_TAG
} // namespace internal_np

/// \ingroup PkgPointSetEMD3Ref
/// The package's named parameters. Each `NAME(value)` starts a chain that CGAL's
/// parameters can continue; `NAME(value, base)` adds to any chain `base`.
namespace parameters {

#define CGAL_EMD_PARAMETER(NAME)                                                                        \
  template <typename K>                                                                                 \
  CGAL::Named_function_parameters<K, internal_np::NAME##_t>                                             \
  NAME(const K& value)                                                                                  \
  {                                                                                                     \
    return CGAL::Named_function_parameters<K, internal_np::NAME##_t>(value);                            \
  }                                                                                                     \
  template <typename K, typename T, typename Tag, typename Base>                                        \
  CGAL::Named_function_parameters<K, internal_np::NAME##_t,                                             \
                                  CGAL::Named_function_parameters<T, Tag, Base>>                        \
  NAME(const K& value, const CGAL::Named_function_parameters<T, Tag, Base>& base)                       \
  {                                                                                                     \
    return CGAL::Named_function_parameters<K, internal_np::NAME##_t,                                    \
                                           CGAL::Named_function_parameters<T, Tag, Base>>(value, base); \
  }

/// \name Package named parameters
/// Each function `NAME(value)` starts a chain; `NAME(value, base)` adds to `base`,
/// which may be any CGAL chain (`CGAL::parameters::point_map(pm)`) or another
/// package parameter. See the user manual, section "Named parameters". Which
/// functions read a parameter, its type, range and default: the named-parameter
/// table of each function (all the decomposition's parameters in that of
/// `CGAL::Point_set_EMD_3::Point_set_mode_decomposition::compute()`).
/// @{
CGAL_EMD_PARAMETER(alpha) ///< Gaussian width α of Eq. 4 (squared length)
CGAL_EMD_PARAMETER(theta) ///< Gaussian width θ of Eq. 14 (length)
CGAL_EMD_PARAMETER(structure_measure_map) ///< property map of D (Eq. 16)
CGAL_EMD_PARAMETER(signal_map) ///< property map of the signal f (Eq. 2)
CGAL_EMD_PARAMETER(number_of_imfs) ///< number of IMFs d
CGAL_EMD_PARAMETER(decomposition_algorithm) ///< `Decomposition_algorithm`
CGAL_EMD_PARAMETER(mean_envelope) ///< `Mean_envelope`
CGAL_EMD_PARAMETER(sd_threshold) ///< SD stop of Eq. 10
CGAL_EMD_PARAMETER(max_sifting_iterations) ///< cap on the sifting loop of Algorithm 1
CGAL_EMD_PARAMETER(min_extrema) ///< stop when fewer extrema remain
CGAL_EMD_PARAMETER(mu) ///< weight μ of Eq. 18 (scale-free)
CGAL_EMD_PARAMETER(gamma) ///< sharpness γ of Eq. 21
CGAL_EMD_PARAMETER(tau) ///< weight τ of Eq. 11 (scale-free)
CGAL_EMD_PARAMETER(sign_smoothing_iterations) ///< over-smoothing for sign(n·δ) in Eq. 20
CGAL_EMD_PARAMETER(scaling_coefficients) ///< φ_i of Eq. 23
CGAL_EMD_PARAMETER(feature_threshold) ///< t of Section 5.2
CGAL_EMD_PARAMETER(solver_tolerance) ///< tolerance of the iterative envelope solves
CGAL_EMD_PARAMETER(number_of_passes) ///< passes of `CGAL::emd_smooth_point_set()`
CGAL_EMD_PARAMETER(feature_aware_laplacian) ///< Algorithm 2: edge-cutting signal and reconstruction (`bool`)
CGAL_EMD_PARAMETER(noise_level) ///< σ of the input's noise, a length (default: estimated)
CGAL_EMD_PARAMETER(use_given_normals) ///< feature-aware operator: the `normal_map` as given, not only its orientation (`bool`)
CGAL_EMD_PARAMETER(min_structure_measure) ///< feature points: least structure measure D (Eq. 16), in [0, 1]
CGAL_EMD_PARAMETER(tile_size) ///< `CGAL::emd_smooth_point_set_in_tiles()`: most own points of a tile
CGAL_EMD_PARAMETER(halo_width) ///< `CGAL::emd_smooth_point_set_in_tiles()`: reach of a tile around its cell, a length
CGAL_EMD_PARAMETER(normal_filter_angle) ///< feature-aware operator: the angular scale of the normals' filter, in degrees (default 0: from the normals' scatter)
CGAL_EMD_PARAMETER(sheet_sides) ///< the sides of thin sheets found by an earlier decomposition (`const std::vector<Eigen::Vector3d>*`, see `Point_set_mode_decomposition::sheet_sides()`)
/// @}
#undef CGAL_EMD_PARAMETER

} // namespace parameters
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_PARAMETERS_H
