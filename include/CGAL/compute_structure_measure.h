// SPDX-License-Identifier: GPL-3.0-or-later
//
// Structure measure of a point set by tensor voting (Section 4.1, Eq. 13-16).

#ifndef CGAL_COMPUTE_STRUCTURE_MEASURE_H
#define CGAL_COMPUTE_STRUCTURE_MEASURE_H

#include <CGAL/Point_set_EMD_3/exceptions.h>
#include <CGAL/Point_set_EMD_3/parameters.h>
#include <CGAL/Point_set_EMD_3/internal/named_parameters.h>
#include <CGAL/Point_set_EMD_3/internal/operators.h>

#include <CGAL/Named_function_parameters.h>
#include <CGAL/boost/graph/named_params_helper.h>

#include <functional>
#include <type_traits>
#include <vector>

namespace CGAL {

/**
   \ingroup PkgPointSetEMD3Ref

   Computes the structure measure D of every point (Section 4.1 of the paper) and
   writes it through the `structure_measure_map` named parameter.

   Every point votes with its principal normal n_j, weighted by the Gaussian
   μ_j = exp(-|p_i - p_j|² / θ²) of Eq. 14, into the tensor
   T_i = Σ_j μ_j n_j n_jᵀ (Eq. 13, over the point and its `k` nearest
   neighbours); with λ1 >= λ2 >= λ3 the eigenvalues of T_i (Eq. 15),
   D = (λ2 + λ3) / (2 λ1) (Eq. 16 scaled to [0, 1]).
   D is 0 on planes, close to 1/2 along right-angled edges and close to 1 at
   corners where three faces meet. On a coplanar point set D is 0 everywhere.

   Eq. 13 as printed votes with the offset tensors (p_i - p_j)(p_i - p_j)ᵀ, whose
   spectrum on a plane is (a, a, 0) and gives D = 1 on flat regions, the opposite
   of what the paper describes; voting with normals, as Park et al. (2012) do,
   gives the behaviour the paper describes.

   \tparam ConcurrencyTag `CGAL::Sequential_tag` or `CGAL::Parallel_tag` (needs TBB);
           both give identical results.
   \tparam PointRange a model of `ConstRange`; the value type of its iterator is the key
           type of the property maps.

   \param points the input points; they are not modified.
   \param k the number of nearest neighbours (at least 2, and at most the number of
          points minus one).
   \param np a sequence of \ref bgl_namedparameters "Named Parameters" among the ones listed
          below (`structure_measure_map` is required).

   \cgalNamedParamsBegin
     \cgalParamNBegin{structure_measure_map}
       \cgalParamDescription{the output: a property map receiving D of every point}
       \cgalParamType{a model of `WritablePropertyMap` whose key type is the value type of the
                      iterator of `PointRange` and whose value type is `double`}
       \cgalParamDefault{none: this parameter is required
                         (`CGAL::Point_set_EMD_3::parameters::structure_measure_map()`)}
     \cgalParamNEnd
     \cgalParamNBegin{theta}
       \cgalParamDescription{the width θ of the Gaussian of Eq. 14, a length
                             (`CGAL::Point_set_EMD_3::parameters::theta()`)}
       \cgalParamType{`double`, finite and positive}
       \cgalParamDefault{2 h, twice the mean nearest-neighbour distance h of the points (the
                         paper uses 1.5 to 3 times); larger values for noisier data}
     \cgalParamNEnd
     \cgalParamNBegin{point_map}
       \cgalParamDescription{a property map associating points to the elements of the point range `points`}
       \cgalParamType{a model of `ReadablePropertyMap` whose key type is the value type of the
                      iterator of `PointRange` and whose value type is a point type with `x()`,
                      `y()` and `z()`, for example a CGAL kernel's `Point_3`}
       \cgalParamDefault{`CGAL::Identity_property_map` of the value type of `PointRange`}
       \cgalParamExtra{The coordinates are converted to `double`; no geometric traits class is
                       used (a `geom_traits` parameter is not read).}
     \cgalParamNEnd
     \cgalParamNBegin{callback}
       \cgalParamDescription{a mechanism to get feedback on the advancement of the algorithm
                             while it's running and to interrupt it if needed}
       \cgalParamType{an instance of `std::function<bool(double)>`}
       \cgalParamDefault{unused}
       \cgalParamExtra{It is called, from the calling thread, with the advancement in [0, 1].
                       If it returns `false`, the function stops and returns `false`; nothing is
                       written.}
     \cgalParamNEnd
   \cgalNamedParamsEnd

   \return `true` on completion, `false` if the callback cancelled; then nothing was written.
   \throw CGAL::Point_set_EMD_3::Invalid_input, before anything is written, for an empty
          range, fewer than k + 1 points, k < 2, a non-finite coordinate, identical or
          collinear points, or a non-positive θ.
*/
template <typename ConcurrencyTag, typename PointRange,
          typename NamedParameters = parameters::Default_named_parameters>
bool compute_structure_measure(const PointRange& points, unsigned int k,
                               const NamedParameters& np = parameters::default_values())
{
  CGAL_POINT_SET_EMD_3_CHECK_CONCURRENCY_TAG(ConcurrencyTag);
  namespace EMD = Point_set_EMD_3;
  typedef Point_set_processing_3_np_helper<PointRange, NamedParameters> NP_helper;

  static_assert(!parameters::is_default_parameter<NamedParameters,
                                                  EMD::internal_np::structure_measure_map_t>::value,
                "compute_structure_measure(): the named parameter structure_measure_map "
                "(CGAL::Point_set_EMD_3::parameters::structure_measure_map(map)) is required");

  const auto point_map = NP_helper::get_const_point_map(points, np);
  auto d_map = parameters::get_parameter(np, EMD::internal_np::structure_measure_map);
  const double theta = EMD::internal::optional_positive_parameter(np, EMD::internal_np::theta, "theta");

  EMD::internal::Progress progress(EMD::internal::callback_parameter(np));
  EMD::internal::Local_geometry geometry;
  if (!EMD::internal::build_local_geometry<ConcurrencyTag>(
        EMD::internal::read_points(points, point_map), k, geometry, progress, 0.0, 0.8))
    return false;
  std::vector<double> D;
  progress.enter_stage(0.8, 1.0);
  if (!EMD::internal::structure_measure<ConcurrencyTag>(geometry, theta, D, progress))
    return false;
  D = geometry.coincident.expand(std::move(D)); // every copy of a point gets its value

  std::size_t i = 0;
  for (const auto& item : points)
    put(d_map, item, D[i++]);
  return true;
}

} // namespace CGAL

#endif // CGAL_COMPUTE_STRUCTURE_MEASURE_H
