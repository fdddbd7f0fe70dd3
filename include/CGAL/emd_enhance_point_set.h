// SPDX-License-Identifier: GPL-3.0-or-later
//
// Multi-scale detail enhancement and smoothing of a point set by scaling its
// intrinsic mode functions (Section 5.1, Eq. 23).

#ifndef CGAL_EMD_ENHANCE_POINT_SET_H
#define CGAL_EMD_ENHANCE_POINT_SET_H

#include <CGAL/Point_set_EMD_3/Point_set_mode_decomposition.h>
#include <CGAL/Point_set_EMD_3/internal/named_parameters.h>
#include <CGAL/Point_set_EMD_3/internal/write_points.h>

#include <CGAL/Named_function_parameters.h>
#include <CGAL/boost/graph/named_params_helper.h>

#include <vector>

namespace CGAL {

/**
   \ingroup PkgPointSetEMD3Ref

   Enhances or smooths the details of `points` scale by scale: the signal is
   decomposed into d IMFs (`Point_set_EMD_3::Point_set_mode_decomposition`), the
   edited signal f' = Σ φ_i h_i + r_d of Eq. 23 is formed with the coefficients of
   the `scaling_coefficients` named parameter (φ_i > 1 enhances IMF i, 0 <= φ_i < 1
   smooths it; h_1 holds the finest details), and the points are reconstructed from
   f' (Eq. 11-12). Only the positions change.

   To try several sets of coefficients on one cloud, keep a
   `Point_set_EMD_3::Point_set_mode_decomposition` and call its `synthesize()` and
   `reconstruct()`: the decomposition and the factorisation are then made only once.

   \tparam ConcurrencyTag `CGAL::Sequential_tag` or `CGAL::Parallel_tag`.
   \tparam PointRange a model of `Range`; the value type of its iterator is the key type
           of the property maps.

   \param points the points, relocated in place.
   \param k the number of nearest neighbours (at least 2).
   \param np a sequence of \ref bgl_namedparameters "Named Parameters" among the ones
          listed below (`scaling_coefficients` is required), and every other named
          parameter of `Point_set_EMD_3::Point_set_mode_decomposition::compute()`
          (`normal_map`, `decomposition_algorithm`, `mean_envelope`, `sd_threshold`,
          `max_sifting_iterations`, `min_extrema`, `mu`, `gamma`,
          `sign_smoothing_iterations`, `tau`, `alpha`, `theta`, `solver_tolerance`,
          `feature_aware_laplacian`, `use_given_normals`, `noise_level`), passed on to the
          decomposition with the defaults given there.

   \cgalNamedParamsBegin
     \cgalParamNBegin{scaling_coefficients}
       \cgalParamDescription{the coefficients φ_1 ... φ_d of Eq. 23
                             (`CGAL::Point_set_EMD_3::parameters::scaling_coefficients()`)}
       \cgalParamType{`std::vector<double>`, not empty, every value finite}
       \cgalParamDefault{none: this parameter is required}
       \cgalParamExtra{Coefficients missing for extracted IMFs count as 1; coefficients beyond
                       the IMFs extracted are ignored.}
     \cgalParamNEnd

     \cgalParamNBegin{number_of_imfs}
       \cgalParamDescription{the number d of IMFs to extract
                             (`CGAL::Point_set_EMD_3::parameters::number_of_imfs()`)}
       \cgalParamType{a whole number in [1, 1000]}
       \cgalParamDefault{the number of coefficients in `scaling_coefficients`}
     \cgalParamNEnd

     \cgalParamNBegin{point_map}
       \cgalParamDescription{a property map associating points to the elements of the point range `points`}
       \cgalParamType{a model of `ReadWritePropertyMap` whose key type is the value type of the
                      iterator of `PointRange` and whose value type is a point type with `x()`,
                      `y()` and `z()` and a constructor from three `double`, for example a CGAL
                      kernel's `Point_3`}
       \cgalParamDefault{`CGAL::Identity_property_map` of the value type of `PointRange`}
     \cgalParamNEnd

     \cgalParamNBegin{callback}
       \cgalParamDescription{a mechanism to get feedback on the advancement of the algorithm
                             while it's running and to interrupt it if needed}
       \cgalParamType{an instance of `std::function<bool(double)>`}
       \cgalParamDefault{unused}
       \cgalParamExtra{It is called, from the calling thread, with the advancement in [0, 1]
                       (the decomposition takes the first 80 %). If it returns `false`, the
                       function stops and returns `false`, and the points are unchanged.}
     \cgalParamNEnd
   \cgalNamedParamsEnd

   \return `true` on completion, `false` if the callback cancelled; then the points are
           unchanged.
   \throw Point_set_EMD_3::Invalid_input before anything is written, as the decomposition
          does, and for an empty or non-finite set of coefficients.
   \throw Point_set_EMD_3::Numerical_failure if a solver of the decomposition or of the
          reconstruction fails or a reconstructed position is not finite; the points are
          then unchanged.
*/
template <typename ConcurrencyTag, typename PointRange,
          typename NamedParameters = parameters::Default_named_parameters>
bool emd_enhance_point_set(PointRange& points, unsigned int k,
                           const NamedParameters& np = parameters::default_values())
{
  CGAL_POINT_SET_EMD_3_CHECK_CONCURRENCY_TAG(ConcurrencyTag);
  namespace EMD = Point_set_EMD_3;
  typedef Point_set_processing_3_np_helper<PointRange, NamedParameters> NP_helper;
  static_assert(!CGAL::parameters::is_default_parameter<NamedParameters,
                                                        EMD::internal_np::scaling_coefficients_t>::value,
                "emd_enhance_point_set(): the named parameter scaling_coefficients "
                "(CGAL::Point_set_EMD_3::parameters::scaling_coefficients(std::vector<double>)) "
                "is required");
  const std::vector<double> phi =
    CGAL::parameters::get_parameter(np, EMD::internal_np::scaling_coefficients);
  if (phi.empty())
    throw EMD::Invalid_input("scaling_coefficients is empty");
  for (double x : phi)
    if (!std::isfinite(x))
      throw EMD::Invalid_input("a scaling coefficient is not finite");
  const auto point_map = NP_helper::get_point_map(points, np);

  // The decomposition reports the first 80 % of the progress, the reconstruction the rest.
  const std::function<bool(double)> callback = EMD::internal::callback_parameter(np);
  std::function<bool(double)> scaled;
  if (callback)
    scaled = [&callback](double x) { return callback(0.8 * x); };
  const std::size_t d = EMD::internal::count_parameter(
    np, EMD::internal_np::number_of_imfs, "number_of_imfs", phi.size(), 1, 1000);
  EMD::Point_set_mode_decomposition<ConcurrencyTag> decomposition;
  if (!decomposition.compute(points, k, EMD::parameters::number_of_imfs(d, np).callback(scaled)))
    return false;
  const std::vector<Eigen::Vector3d> positions =
    decomposition.reconstruct(decomposition.synthesize(phi));
  if (callback && !callback(1.0))
    return false;
  EMD::internal::write_positions(points, point_map, positions);
  return true;
}

} // namespace CGAL

#endif // CGAL_EMD_ENHANCE_POINT_SET_H
