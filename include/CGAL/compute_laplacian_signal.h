// SPDX-License-Identifier: GPL-3.0-or-later
//
// The Laplacian signal f = n · δ of a point set (Section 3.2, Eq. 2-3).

#ifndef CGAL_COMPUTE_LAPLACIAN_SIGNAL_H
#define CGAL_COMPUTE_LAPLACIAN_SIGNAL_H

#include <CGAL/Point_set_EMD_3/exceptions.h>
#include <CGAL/Point_set_EMD_3/parameters.h>
#include <CGAL/Point_set_EMD_3/internal/named_parameters.h>
#include <CGAL/Point_set_EMD_3/internal/normals.h>
#include <CGAL/Point_set_EMD_3/internal/operators.h>

#include <CGAL/Named_function_parameters.h>
#include <CGAL/boost/graph/named_params_helper.h>

#include <functional>
#include <vector>

namespace CGAL {

/**
   \ingroup PkgPointSetEMD3Ref

   Computes the signal f_i = n_i · δ_i of Eq. 2, with δ = L P the Laplacian
   coordinates of Eq. 3 (L from `point_set_laplacian_matrix()`, isotropic), and
   writes it through the `signal_map` named parameter.

   Sign convention: since L approximates the Laplace-Beltrami operator, δ_i is the
   mean-curvature vector -(κ1 + κ2) n_i, and f_i = -(κ1 + κ2) with respect to the
   normals used: f is negative where the surface bulges towards its normals (a
   sphere of radius R with outward normals has f = -2/R), positive in concave
   regions, and 0 on planes. f has the dimension of an inverse length; f · h, with
   h the mean spacing, is invariant under scaling.

   The normals are read from `normal_map` when it is given. Otherwise they are
   estimated as `CGAL::jet_estimate_normals()` followed by `CGAL::mst_orient_normals()`
   with the same `k` compute them (a degree-2 jet fit over each point and its `k`
   neighbours; a minimum spanning tree of the neighbour graph weighted by
   1 - |n_i · n_j|, grown from the highest point, oriented upwards: closed surfaces
   get outward normals), but over the neighbourhoods the function computes anyway and
   with an array-based spanning tree, which is faster than the two CGAL calls
   (measurements: benchmark/README.md, "Normals of compute_laplacian_signal()").

   \tparam ConcurrencyTag `CGAL::Sequential_tag` or `CGAL::Parallel_tag`.
   \tparam PointRange a model of `ConstRange`; the value type of its iterator is the key
           type of the property maps.

   \param points the input points; they are not modified.
   \param k the number of nearest neighbours (at least 2).
   \param np a sequence of \ref bgl_namedparameters "Named Parameters" among the ones listed
          below (`signal_map` is required).

   \cgalNamedParamsBegin
     \cgalParamNBegin{signal_map}
       \cgalParamDescription{the output: a property map receiving f of every point
                             (`CGAL::Point_set_EMD_3::parameters::signal_map()`)}
       \cgalParamType{a model of `WritablePropertyMap` whose key type is the value type of the
                      iterator of `PointRange` and whose value type is `double`}
       \cgalParamDefault{none: this parameter is required}
     \cgalParamNEnd
     \cgalParamNBegin{normal_map}
       \cgalParamDescription{a property map associating oriented normals to the elements of
                             `points`; they need not be unit vectors}
       \cgalParamType{a model of `ReadablePropertyMap` whose key type is the value type of the
                      iterator of `PointRange` and whose value type is a vector type with `x()`,
                      `y()` and `z()`, for example a CGAL kernel's `Vector_3`}
       \cgalParamDefault{estimated and oriented as described above}
     \cgalParamNEnd
     \cgalParamNBegin{alpha}
       \cgalParamDescription{α of Eq. 4, a squared length, as for `point_set_laplacian_matrix()`
                             (`CGAL::Point_set_EMD_3::parameters::alpha()`)}
       \cgalParamType{`double`, finite and positive}
       \cgalParamDefault{r² / 8, with r the mean distance of the points to their k-th nearest
                         neighbour}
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
   \throw CGAL::Point_set_EMD_3::Invalid_input as `point_set_laplacian_matrix()`, and for a
          zero or non-finite normal.
   \throw CGAL::Point_set_EMD_3::Numerical_failure if a value of the signal is not finite.
*/
template <typename ConcurrencyTag, typename PointRange,
          typename NamedParameters = parameters::Default_named_parameters>
bool compute_laplacian_signal(const PointRange& points, unsigned int k,
                              const NamedParameters& np = parameters::default_values())
{
  CGAL_POINT_SET_EMD_3_CHECK_CONCURRENCY_TAG(ConcurrencyTag);
  namespace EMD = Point_set_EMD_3;
  typedef Point_set_processing_3_np_helper<PointRange, NamedParameters> NP_helper;

  static_assert(!parameters::is_default_parameter<NamedParameters,
                                                  EMD::internal_np::signal_map_t>::value,
                "compute_laplacian_signal(): the named parameter signal_map "
                "(CGAL::Point_set_EMD_3::parameters::signal_map(map)) is required");

  const auto point_map = NP_helper::get_const_point_map(points, np);
  auto f_map = parameters::get_parameter(np, EMD::internal_np::signal_map);
  const double alpha = EMD::internal::optional_positive_parameter(np, EMD::internal_np::alpha, "alpha");

  EMD::internal::Local_points cloud = EMD::internal::read_points(points, point_map);
  EMD::internal::check_point_set(cloud, k);
  std::vector<EMD::internal::Vec3> given = EMD::internal::given_normals(points, np);

  EMD::internal::Progress progress(EMD::internal::callback_parameter(np));
  EMD::internal::Local_geometry geometry;
  EMD::internal::Sp_row_matrix L;
  if (!EMD::internal::build_local_geometry<ConcurrencyTag>(std::move(cloud), k, geometry,
                                                           progress, 0.0, 0.5))
    return false;
  // coincident points count once, with their first copy's normal
  const std::vector<EMD::internal::Vec3> normals =
    EMD::internal::signal_normals<ConcurrencyTag>(geometry.coincident.compact(std::move(given)), geometry);
  if (!EMD::internal::laplacian<ConcurrencyTag>(geometry, alpha, {}, L, progress, 0.5, 1.0))
    return false;
  const std::vector<double> f =
    geometry.coincident.expand(EMD::internal::laplacian_signal(geometry, L, normals));

  std::size_t i = 0;
  for (const auto& item : points)
    put(f_map, item, f[i++]);
  return true;
}

} // namespace CGAL

#endif // CGAL_COMPUTE_LAPLACIAN_SIGNAL_H
