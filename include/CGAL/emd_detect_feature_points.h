// SPDX-License-Identifier: GPL-3.0-or-later
//
// Feature points of a point set from the extrema of its intrinsic mode functions
// (Section 5.2).

#ifndef CGAL_EMD_DETECT_FEATURE_POINTS_H
#define CGAL_EMD_DETECT_FEATURE_POINTS_H

#include <CGAL/Point_set_EMD_3/Point_set_mode_decomposition.h>
#include <CGAL/Point_set_EMD_3/internal/named_parameters.h>

#include <CGAL/Named_function_parameters.h>

#include <cmath>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// For every point, in how many IMFs it is a local maximum or minimum over its k
/// nearest neighbours (ties broken by index, as in the decomposition).
template <typename Decomposition>
std::vector<std::size_t> extremum_counts(const Decomposition& decomposition)
{
  const std::size_t n = decomposition.size();
  std::vector<std::size_t> count(n, 0);
  std::vector<std::vector<std::size_t>> neighbors(n);
  for (std::size_t i = 0; i < n; ++i)
    neighbors[i] = decomposition.neighbors(i);
  for (std::size_t level = 0; level < decomposition.number_of_imfs(); ++level) {
    const std::vector<double> h = decomposition.imf(level);
    for (std::size_t i = 0; i < n; ++i) {
      bool is_max = true, is_min = true;
      for (std::size_t j : neighbors[i]) {
        const bool greater = h[i] > h[j] || (h[i] == h[j] && i < j);
        (greater ? is_min : is_max) = false;
      }
      if (is_max || is_min)
        ++count[i];
    }
  }
  return count;
}

} // namespace internal
} // namespace Point_set_EMD_3

/**
   \ingroup PkgPointSetEMD3Ref

   Detects feature points (Section 5.2): the signal is decomposed into d IMFs
   (`number_of_imfs`, default 10) and a point is a feature point when it is a local
   extremum (maximum or minimum over its k nearest neighbours) of at least t of them
   (`feature_threshold`, default 4) and its structure measure D (Eq. 16) is at least
   `min_structure_measure` (default 0.05; 0 turns the test off). On smooth surfaces
   the extrema of the IMFs recur by chance: without the D test the defaults found 14,
   107 and 8 points on a sphere of 3000 points at σ = 0, 0.3 h and h, and 4, 213 and
   19 on a torus of 6285; with it 0, 0 and 7, and 0, 0 and 19. The points found on a
   cube have D ≥ 0.1 (D is about 0.13 on right-angled edges), those on the sphere and
   torus at σ ≤ 0.3 h D ≤ 0.025; at σ = h the noise raises D everywhere. The paper uses t = 8 of 10; with the IMFs of
   Algorithm 2 (no sifting), extrema shift by a neighbour or two from one level to
   the next, and on a cube with noise of 0.1 h no point is an extremum of more than 7
   of 10 IMFs, while the 37 points that are extrema of 4 or more all lie within 2 h
   of an edge (the 1025 points with a count of 1 are mostly noise). If the decomposition stops early with d' < d
   IMFs (too few extrema left), the threshold becomes ceil(t d' / d).

   The indices (positions in `points`, from 0) of the feature points are written to
   `output` in increasing order.

   \tparam ConcurrencyTag `CGAL::Sequential_tag` or `CGAL::Parallel_tag`.
   \tparam PointRange a model of `ConstRange`.
   \tparam OutputIterator an output iterator accepting `std::size_t`.

   \param points the input points; they are not modified.
   \param k the number of nearest neighbours (at least 2).
   \param output receives the indices of the feature points.
   \param np an optional sequence of \ref bgl_namedparameters "Named Parameters" among the
          ones listed below, and every other named parameter of
          `Point_set_EMD_3::Point_set_mode_decomposition::compute()`, passed on to the
          decomposition with the defaults given there: `normal_map`,
          `decomposition_algorithm`, `mean_envelope`, `sd_threshold`,
          `max_sifting_iterations`, `min_extrema`, `mu`, `gamma`,
          `sign_smoothing_iterations`, `alpha`, `theta`, `solver_tolerance`,
          `feature_aware_laplacian`, `use_given_normals`, `noise_level` and `tau` (checked,
          but without effect: nothing is reconstructed).

   \cgalNamedParamsBegin
     \cgalParamNBegin{number_of_imfs}
       \cgalParamDescription{the number d of IMFs to extract
                             (`CGAL::Point_set_EMD_3::parameters::number_of_imfs()`)}
       \cgalParamType{a whole number in [1, 1000]}
       \cgalParamDefault{`10` (`3` in `Point_set_EMD_3::Point_set_mode_decomposition::compute()`)}
     \cgalParamNEnd

     \cgalParamNBegin{feature_threshold}
       \cgalParamDescription{the number t of IMFs of which a point must be an extremum
                             (`CGAL::Point_set_EMD_3::parameters::feature_threshold()`)}
       \cgalParamType{a whole number in [1, d]}
       \cgalParamDefault{`4`, or d if d < 4}
       \cgalParamExtra{If the decomposition stops early with d' < d IMFs, the threshold becomes
                       ceil(t d' / d).}
     \cgalParamNEnd

     \cgalParamNBegin{min_structure_measure}
       \cgalParamDescription{the least structure measure D (Eq. 16) of a feature point, D as
                             `Point_set_EMD_3::Point_set_mode_decomposition::structure_measure()`
                             returns it (`CGAL::Point_set_EMD_3::parameters::min_structure_measure()`)}
       \cgalParamType{`double` in [0, 1]}
       \cgalParamDefault{`0.05`}
       \cgalParamExtra{0 turns the test off.}
     \cgalParamNEnd

     \cgalParamNBegin{point_map}
       \cgalParamDescription{a property map associating points to the elements of the point range `points`}
       \cgalParamType{a model of `ReadablePropertyMap` whose key type is the value type of the
                      iterator of `PointRange` and whose value type is a point type with `x()`,
                      `y()` and `z()`, for example a CGAL kernel's `Point_3`}
       \cgalParamDefault{`CGAL::Identity_property_map` of the value type of `PointRange`}
     \cgalParamNEnd

     \cgalParamNBegin{callback}
       \cgalParamDescription{a mechanism to get feedback on the advancement of the algorithm
                             while it's running and to interrupt it if needed}
       \cgalParamType{an instance of `std::function<bool(double)>`}
       \cgalParamDefault{unused}
       \cgalParamExtra{It is called, from the calling thread, with the advancement in [0, 1] of
                       the decomposition. If it returns `false`, the function stops and returns
                       `false`, and nothing is written to `output`.}
     \cgalParamNEnd
   \cgalNamedParamsEnd

   \return `true` on completion, `false` if the callback cancelled (then nothing was
           written to `output`).
   \throw Point_set_EMD_3::Invalid_input as the decomposition, for t = 0 or t > d, and
          for `min_structure_measure` outside [0, 1].
   \throw Point_set_EMD_3::Numerical_failure as the decomposition: if an envelope solve
          fails; nothing is then written to `output`.
*/
template <typename ConcurrencyTag, typename PointRange, typename OutputIterator,
          typename NamedParameters = parameters::Default_named_parameters>
bool emd_detect_feature_points(const PointRange& points, unsigned int k, OutputIterator output,
                               const NamedParameters& np = parameters::default_values())
{
  CGAL_POINT_SET_EMD_3_CHECK_CONCURRENCY_TAG(ConcurrencyTag);
  namespace EMD = Point_set_EMD_3;
  using CGAL::parameters::choose_parameter;
  using CGAL::parameters::get_parameter;
  const std::size_t d = EMD::internal::count_parameter(
    np, EMD::internal_np::number_of_imfs, "number_of_imfs", 10, 1, 1000);
  const std::size_t t = EMD::internal::count_parameter(
    np, EMD::internal_np::feature_threshold, "feature_threshold", std::min<std::size_t>(4, d), 1, d);
  const double min_D = choose_parameter(get_parameter(np, EMD::internal_np::min_structure_measure), 0.05);
  if (!(min_D >= 0 && min_D <= 1))
    throw EMD::Invalid_input("min_structure_measure must lie in [0, 1]");

  EMD::Point_set_mode_decomposition<ConcurrencyTag> decomposition;
  if (!decomposition.compute(points, k, EMD::parameters::number_of_imfs(d, np)))
    return false;
  const std::size_t extracted = decomposition.number_of_imfs();
  const std::size_t threshold =
    std::max<std::size_t>(1, std::size_t(std::ceil(double(t) * double(extracted) / double(d))));
  const std::vector<std::size_t> count = EMD::internal::extremum_counts(decomposition);
  const std::vector<double>& D = decomposition.structure_measure();
  for (std::size_t i = 0; i < count.size(); ++i)
    if (count[i] >= threshold && D[i] >= min_D)
      *output++ = i;
  return true;
}

} // namespace CGAL

#endif // CGAL_EMD_DETECT_FEATURE_POINTS_H
