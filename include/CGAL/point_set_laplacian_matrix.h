// SPDX-License-Identifier: GPL-3.0-or-later
//
// The point-set Laplacian of Section 3.2 (Eq. 4, 8) and its feature-aware
// variant (Eq. 17), as a sparse matrix.

#ifndef CGAL_POINT_SET_LAPLACIAN_MATRIX_H
#define CGAL_POINT_SET_LAPLACIAN_MATRIX_H

#include <CGAL/Point_set_EMD_3/exceptions.h>
#include <CGAL/Point_set_EMD_3/parameters.h>
#include <CGAL/Point_set_EMD_3/internal/named_parameters.h>
#include <CGAL/Point_set_EMD_3/internal/operators.h>

#include <CGAL/Named_function_parameters.h>
#include <CGAL/boost/graph/named_params_helper.h>

#include <Eigen/Sparse>

#include <cmath>
#include <functional>
#include <sstream>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// Reads D through the user's structure measure map, checking its range.
template <typename PointRange, typename DMap>
std::vector<double> read_structure_measure(const PointRange& points, DMap d_map)
{
  std::vector<double> D;
  D.reserve(points.size());
  std::size_t index = 0;
  for (const auto& item : points) {
    const double d = double(get(d_map, item));
    if (!(std::isfinite(d) && d >= 0.0 && d <= 1.0)) {
      std::ostringstream os;
      os << "the structure measure of point " << index << " is " << d
         << ", outside [0, 1]";
      throw Invalid_input(os.str());
    }
    D.push_back(d);
    ++index;
  }
  return D;
}

} // namespace internal
} // namespace Point_set_EMD_3

/**
   \ingroup PkgPointSetEMD3Ref

   Returns the point-set Laplacian L of Section 3.2: an n × n sparse matrix
   (n = number of points, rows and columns in the order of `points`) with
   L_ij = W_ij for the `k` nearest neighbours j of i and L_ii = -Σ_j W_ij, so that
   (L f)_i = Σ_j W_ij (f_j - f_i) approximates the Laplace-Beltrami operator
   (sign convention of analysis: L applied to x² + y² on a plane is 4, L z on the
   unit sphere is -2z).

   W_ij is the Gaussian weight of Eq. 4, w_ij = exp(-|p_i - p_j|² / (4α)) / (4πα²),
   times the Voronoi weight A_j of Eq. 8 (the area of the Voronoi cell of p_j in
   its tangent plane among its neighbours) and, when a structure measure is given,
   times exp(-|D_i - D_j|² / (2β_i²)) with β_i the standard deviation of D over
   the neighbourhood of i (Eq. 17; where β_i = 0 the factor is 1). Each row is then
   corrected by the smallest multiplicative factor 1 + c_i·(u, v, u², uv, v²) of
   the tangent-plane coordinates (u, v) of p_j - p_i that makes it exact on
   polynomials of degree 2: a k-neighbour Gaussian sum alone does not annihilate
   linear functions on irregular samples and does not converge. The overall factor
   1/(4πα²) therefore cancels; α only shapes the weights.

   \tparam ConcurrencyTag `CGAL::Sequential_tag` or `CGAL::Parallel_tag`.
   \tparam PointRange a model of `ConstRange`; the value type of its iterator is the key
           type of the property maps.

   \param points the input points; they are not modified.
   \param k the number of nearest neighbours (at least 2).
   \param np an optional sequence of \ref bgl_namedparameters "Named Parameters" among the
          ones listed below.

   \cgalNamedParamsBegin
     \cgalParamNBegin{alpha}
       \cgalParamDescription{α of Eq. 4, a squared length (`CGAL::Point_set_EMD_3::parameters::alpha()`)}
       \cgalParamType{`double`, finite and positive}
       \cgalParamDefault{r² / 8, with r the mean distance of the points to their k-th nearest
                         neighbour, so that the Gaussian falls to e⁻² at the edge of the
                         neighbourhood}
     \cgalParamNEnd
     \cgalParamNBegin{structure_measure_map}
       \cgalParamDescription{if given, D is read from it (values in [0, 1], for example from
                             `compute_structure_measure()`) and the feature-aware weights of
                             Eq. 17 are used}
       \cgalParamType{a model of `ReadablePropertyMap` whose key type is the value type of the
                      iterator of `PointRange` and whose value type is `double`}
       \cgalParamDefault{none: the isotropic Laplacian of Eq. 4 and 8}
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
                       If it returns `false`, the function stops and returns an empty (0 × 0)
                       matrix.}
     \cgalParamNEnd
   \cgalNamedParamsEnd

   \return L, or an empty (0 × 0) matrix if the callback cancelled.
   \throw CGAL::Point_set_EMD_3::Invalid_input as `compute_structure_measure()`, and for
          a non-positive α or a structure measure outside [0, 1].
*/
template <typename ConcurrencyTag, typename PointRange,
          typename NamedParameters = parameters::Default_named_parameters>
Eigen::SparseMatrix<double>
point_set_laplacian_matrix(const PointRange& points, unsigned int k,
                           const NamedParameters& np = parameters::default_values())
{
  CGAL_POINT_SET_EMD_3_CHECK_CONCURRENCY_TAG(ConcurrencyTag);
  namespace EMD = Point_set_EMD_3;
  typedef Point_set_processing_3_np_helper<PointRange, NamedParameters> NP_helper;

  const auto point_map = NP_helper::get_const_point_map(points, np);
  const double alpha = EMD::internal::optional_positive_parameter(np, EMD::internal_np::alpha, "alpha");

  EMD::internal::Local_points cloud = EMD::internal::read_points(points, point_map);
  std::vector<double> D;
  if constexpr (!parameters::is_default_parameter<NamedParameters,
                                                  EMD::internal_np::structure_measure_map_t>::value)
    D = EMD::internal::read_structure_measure(
      points, parameters::get_parameter(np, EMD::internal_np::structure_measure_map));

  EMD::internal::Progress progress(EMD::internal::callback_parameter(np));
  EMD::internal::Local_geometry geometry;
  EMD::internal::Sp_row_matrix L;
  if (!EMD::internal::build_local_geometry<ConcurrencyTag>(std::move(cloud), k, geometry,
                                                           progress, 0.0, 0.6))
    return Eigen::SparseMatrix<double>();
  if (!EMD::internal::laplacian<ConcurrencyTag>(geometry, alpha, geometry.coincident.compact(std::move(D)), L,
                                                progress, 0.6, 1.0))
    return Eigen::SparseMatrix<double>();
  return EMD::internal::expand_coincident(geometry.coincident, L);
}

} // namespace CGAL

#endif // CGAL_POINT_SET_LAPLACIAN_MATRIX_H
