// SPDX-License-Identifier: GPL-3.0-or-later
//
// Feature-preserving smoothing / denoising of a point set by empirical mode
// decomposition (Section 5.3 of the paper).

#ifndef CGAL_EMD_SMOOTH_POINT_SET_H
#define CGAL_EMD_SMOOTH_POINT_SET_H

#include <CGAL/Point_set_EMD_3/Point_set_mode_decomposition.h>
#include <CGAL/Point_set_EMD_3/internal/write_points.h>

#include <CGAL/Named_function_parameters.h>
#include <CGAL/boost/graph/named_params_helper.h>

namespace CGAL {

/**
   \ingroup PkgPointSetEMD3Ref

   Smooths `points` in place, preserving sharp features: the Laplacian signal is
   decomposed (`Point_set_EMD_3::Point_set_mode_decomposition`, by default with the
   feature-preserving Algorithm 2 and `number_of_imfs` = 3) and the points are
   reconstructed from the residue alone (Eq. 11-12 with f' = r_d, i.e. φ = 0 in
   Eq. 23), as the paper does for denoising (Section 5.3). The paper uses one IMF
   for its 5 %-noise models (Fig. 13-14); at noise of half the spacing three levels
   remove more of it (measured on a noisy cube: RMS distance 0.39 h with 3 levels,
   0.56 h with 1). Like
   `CGAL::jet_smooth_point_set()`, only the positions change.

   \tparam ConcurrencyTag `CGAL::Sequential_tag` or `CGAL::Parallel_tag`.
   \tparam PointRange a model of `Range`; its value type is the key type of the maps.

   \param points the points, relocated in place.
   \param k the number of nearest neighbours (at least 2).
   \param np named parameters: those of
          `Point_set_EMD_3::Point_set_mode_decomposition::compute()`
          (`point_map`, which must be writable here, `normal_map`, `callback`,
          `number_of_imfs` = 3 by default, `decomposition_algorithm`, `mu`, `gamma`,
          `tau`, `alpha`, `theta`, ...).

   \return `true` on completion, `false` if the callback cancelled; then the points are
           unchanged.
   \throw Point_set_EMD_3::Invalid_input before anything is written, as the
          decomposition does; on any exception the points are unchanged.
*/
template <typename ConcurrencyTag, typename PointRange,
          typename NamedParameters = parameters::Default_named_parameters>
bool emd_smooth_point_set(PointRange& points, unsigned int k,
                          const NamedParameters& np = parameters::default_values())
{
  CGAL_POINT_SET_EMD_3_CHECK_CONCURRENCY_TAG(ConcurrencyTag);
  namespace EMD = Point_set_EMD_3;
  typedef Point_set_processing_3_np_helper<PointRange, NamedParameters> NP_helper;
  const auto point_map = NP_helper::get_point_map(points, np);

  EMD::Point_set_mode_decomposition<ConcurrencyTag> decomposition;
  const bool defaults_to_one_imf =
    CGAL::parameters::is_default_parameter<NamedParameters, EMD::internal_np::number_of_imfs_t>::value;
  const bool done = defaults_to_one_imf
    ? decomposition.compute(points, k, EMD::parameters::number_of_imfs(3, np))
    : decomposition.compute(points, k, np);
  if (!done)
    return false;
  const std::vector<double> residue = decomposition.residue();
  EMD::internal::write_positions(points, point_map, decomposition.reconstruct(residue));
  return true;
}

} // namespace CGAL

#endif // CGAL_EMD_SMOOTH_POINT_SET_H
