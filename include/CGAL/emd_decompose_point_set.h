// SPDX-License-Identifier: GPL-3.0-or-later
//
// One-shot empirical mode decomposition of the Laplacian signal of a point set
// (Algorithms 1 and 2 of the paper).

#ifndef CGAL_EMD_DECOMPOSE_POINT_SET_H
#define CGAL_EMD_DECOMPOSE_POINT_SET_H

#include <CGAL/Point_set_EMD_3/Point_set_mode_decomposition.h>

#include <CGAL/Named_function_parameters.h>

namespace CGAL {

/**
   \ingroup PkgPointSetEMD3Ref

   Decomposes the Laplacian signal f of `points` (Eq. 2) into IMFs and a residue,
   f = Σ h_i + r_d (Eq. 5), and returns the decomposition, which can then be queried
   (`imf()`, `residue()`, `number_of_imfs()`), re-synthesised with new coefficients
   (`synthesize()`, Eq. 23) and turned back into points (`reconstruct()`, Eq. 11-12)
   with a single factorisation. Equivalent to constructing a
   `Point_set_EMD_3::Point_set_mode_decomposition` and calling its `compute()`.

   \tparam ConcurrencyTag `CGAL::Sequential_tag` or `CGAL::Parallel_tag`.
   \tparam PointRange a model of `ConstRange`; the value type of its iterator is the key
           type of the property maps.

   \param points the input points; they are not modified.
   \param k the number of nearest neighbours (at least 2).
   \param np an optional sequence of \ref bgl_namedparameters "Named Parameters": those
          listed below and every other named parameter of
          `Point_set_EMD_3::Point_set_mode_decomposition::compute()`, which this function
          passes on unchanged, with the defaults given there: `number_of_imfs`,
          `decomposition_algorithm`, `mean_envelope`, `sd_threshold`,
          `max_sifting_iterations`, `min_extrema`, `mu`, `gamma`,
          `sign_smoothing_iterations`, `tau` (kept for `reconstruct()`), `alpha`, `theta`,
          `solver_tolerance`, `feature_aware_laplacian`, `use_given_normals` and
          `noise_level`.

   \cgalNamedParamsBegin
     \cgalParamNBegin{point_map}
       \cgalParamDescription{a property map associating points to the elements of the point range `points`}
       \cgalParamType{a model of `ReadablePropertyMap` whose key type is the value type of the
                      iterator of `PointRange` and whose value type is a point type with `x()`,
                      `y()` and `z()`, for example a CGAL kernel's `Point_3`}
       \cgalParamDefault{`CGAL::Identity_property_map` of the value type of `PointRange`}
     \cgalParamNEnd

     \cgalParamNBegin{normal_map}
       \cgalParamDescription{a property map associating oriented normals to the elements of
                             `points`, as for `Point_set_EMD_3::Point_set_mode_decomposition::compute()`}
       \cgalParamType{a model of `ReadablePropertyMap` whose key type is the value type of the
                      iterator of `PointRange` and whose value type is a vector type with `x()`,
                      `y()` and `z()`, for example a CGAL kernel's `Vector_3`}
       \cgalParamDefault{estimated and oriented as in
                         `Point_set_EMD_3::Point_set_mode_decomposition::compute()`}
     \cgalParamNEnd

     \cgalParamNBegin{callback}
       \cgalParamDescription{a mechanism to get feedback on the advancement of the algorithm
                             while it's running and to interrupt it if needed}
       \cgalParamType{an instance of `std::function<bool(double)>`}
       \cgalParamDefault{unused}
       \cgalParamExtra{It is called, from the calling thread, with the advancement in [0, 1].
                       If it returns `false`, the function stops and returns an empty
                       decomposition.}
     \cgalParamNEnd
   \cgalNamedParamsEnd

   \return the decomposition; if the callback cancelled, an empty one (`size()` = 0).
   \throw Point_set_EMD_3::Invalid_input as `compute()`.
   \throw Point_set_EMD_3::Numerical_failure as `compute()`: if an envelope solve fails.
*/
template <typename ConcurrencyTag, typename PointRange,
          typename NamedParameters = parameters::Default_named_parameters>
Point_set_EMD_3::Point_set_mode_decomposition<ConcurrencyTag>
emd_decompose_point_set(const PointRange& points, unsigned int k,
                        const NamedParameters& np = parameters::default_values())
{
  Point_set_EMD_3::Point_set_mode_decomposition<ConcurrencyTag> decomposition;
  decomposition.compute(points, k, np);
  return decomposition;
}

} // namespace CGAL

#endif // CGAL_EMD_DECOMPOSE_POINT_SET_H
