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
   \tparam PointRange a model of `ConstRange`.

   \param points the input points; they are not modified.
   \param k the number of nearest neighbours (at least 2).
   \param np the named parameters of `Point_set_EMD_3::Point_set_mode_decomposition::compute()`.

   \return the decomposition; if the callback cancelled, an empty one (`size()` = 0).
   \throw Point_set_EMD_3::Invalid_input as `compute()`.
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
