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
#include <CGAL/property_map.h>

#include <Eigen/Core>

#include <algorithm>
#include <functional>
#include <type_traits>
#include <vector>

namespace CGAL {

/**
   \ingroup PkgPointSetEMD3Ref

   Smooths `points` in place, preserving sharp features: the Laplacian signal is
   decomposed (`Point_set_EMD_3::Point_set_mode_decomposition`, by default with the
   feature-preserving Algorithm 2 and `number_of_imfs` = 3) and the points are
   reconstructed from the residue alone (Eq. 11-12 with f' = r_d, i.e. φ = 0 in
   Eq. 23), as the paper does for denoising (Section 5.3). Like
   `CGAL::jet_smooth_point_set()`, only the positions change.

   Defaults that depart from the paper's, for denoising (measured with
   `benchmark/denoising_quality` on eight shapes with exact distances, Gaussian
   noise σ = 0.5-3 h, k = 15-30, against CGAL's jet, bilateral and WLOP smoothing
   and MeshLab's RIMLS; benchmark/README.md, "Denoising quality (`denoising_quality`)"):
   - `feature_aware_laplacian` = `true` with Algorithm 2: the signal and the
     reconstruction use an operator that cuts across sharp edges and thin sheets,
     with normals that do not average across edges (see
     `Point_set_EMD_3::Point_set_mode_decomposition::compute()` and the user
     manual). Without it the RMS error within 2 h of the edges was 0.6-0.9 h at
     σ = 0.5 h, worse than jet smoothing's 0.29 h; with it 0.15-0.2 h on the cube.
   - `tau` (Eq. 11) = 0.25 (0.5 without the feature-aware operator) instead of
     the decomposition's 0.1 (both relative to the mean |L_ii|). The residue of an
     EMD of a noisy signal is not the low-pass part of the signal: the mean
     envelopes leak noise into low frequencies, and Eq. 11 maps a signal error at
     the eigenvalue λ of L to a displacement λ / (λ² + (τ s)²), which peaks at
     λ = τ s with gain 1 / (2 τ s); with τ = 0.1 the leaked low-frequency residue
     error moved the points more than the noise did. With the feature-aware
     operator, 0.5 → 0.25 lowered the edge error most; 0.15 was worse near edges.
   - the whole denoising (normals, D, L, decomposition, reconstruction) is run
     `number_of_passes` times, each pass on the output of the previous one, as many
     point-set filters are iterated: 3, or 4 under heavy noise, where the noise σ
     (`noise_level`, given or estimated on the first pass) is at least 0.95 times the
     mean spacing of the points as the first pass finds it (σ ≥ 2 h or so). A fourth
     pass lowered the octahedron's error at σ = 2 h, k = 30 from 0.60 h to 0.53 h
     (benchmark/README.md, "Heavy noise: a fourth pass"); σ ≤ 1 h reads σ ≤ 0.83 times the spacing,
     and keeps 3 passes.
   - `noise_level` (σ of the offset gate that keeps the far side of a thin sheet
     out of the operator): estimated on the first pass and kept for the later
     ones, whose points are smoother but whose sheets are as far apart.
   - `normal_filter_angle` (the angular scale of the feature-aware normals' filter):
     chosen on the first pass from the scatter of its normals (20°, 25° or 30°) and
     passed to the later ones at most 25°: their smoother points would read as less
     noisy than the input is. On the fillet part's 45° chamfer at σ = 1 h, k = 30,
     the edge band went from 0.323 h (25°) to 0.253 h (20°).
   - `gamma` (Eq. 21) = 3 instead of 6: with noise of the order of the spacing the
     lower envelope followed at a convex edge (Eq. 22) lies on the noise minima, so a
     sharper shock pushes edge points outwards by a fraction of σ.
   The user's `normal_map`, if given, orients the normals of every pass; the
   feature-aware operator estimates their directions itself unless
   `use_given_normals` is `true`. Oriented normals matter on parts a few spacings
   thick: without them both sides of such a sheet are oriented alike and only the
   offset gate keeps them apart, which it cannot once σ approaches a third of the
   thickness (a 3 h plate at σ = h: 1.25 h RMS without normals, 0.30 h with jet
   normals oriented by the true side, as a scanner's viewpoints orient them;
   jet smoothing 0.78 h; benchmark/README.md, "Oriented normals and thin sheets (3256c4e)").

   \tparam ConcurrencyTag `CGAL::Sequential_tag` or `CGAL::Parallel_tag`.
   \tparam PointRange a model of `Range`; the value type of its iterator is the key type
           of the property maps.

   \param points the points, relocated in place.
   \param k the number of nearest neighbours (at least 2).
   \param np an optional sequence of \ref bgl_namedparameters "Named Parameters" among the
          ones listed below, and every other named parameter of
          `Point_set_EMD_3::Point_set_mode_decomposition::compute()`, passed on to the
          decomposition of every pass with the defaults given there: `mean_envelope`,
          `sd_threshold`, `max_sifting_iterations`, `min_extrema`, `mu`,
          `sign_smoothing_iterations`, `solver_tolerance`, `use_given_normals`, `alpha` and
          `theta` (when not given, α and θ are derived anew from the points of each pass).

   \cgalNamedParamsBegin
     \cgalParamNBegin{point_map}
       \cgalParamDescription{a property map associating points to the elements of the point range `points`}
       \cgalParamType{a model of `ReadWritePropertyMap` whose key type is the value type of the
                      iterator of `PointRange` and whose value type is a point type with `x()`,
                      `y()` and `z()` and a constructor from three `double`, for example a CGAL
                      kernel's `Point_3`}
       \cgalParamDefault{`CGAL::Identity_property_map` of the value type of `PointRange`}
       \cgalParamExtra{The points are read once and written once, at the end.}
     \cgalParamNEnd

     \cgalParamNBegin{normal_map}
       \cgalParamDescription{a property map associating oriented normals to the elements of
                             `points`; they are read once and serve every pass}
       \cgalParamType{a model of `ReadablePropertyMap` whose key type is the value type of the
                      iterator of `PointRange` and whose value type is a vector type with `x()`,
                      `y()` and `z()`, for example a CGAL kernel's `Vector_3`}
       \cgalParamDefault{estimated and oriented on every pass from that pass's points, as in
                         `Point_set_EMD_3::Point_set_mode_decomposition::compute()`}
       \cgalParamExtra{With the feature-aware operator they only orient the normals it
                       estimates, unless `use_given_normals` is `true`; without it they are
                       used as they are on every pass.}
     \cgalParamNEnd

     \cgalParamNBegin{callback}
       \cgalParamDescription{a mechanism to get feedback on the advancement of the algorithm
                             while it's running and to interrupt it if needed}
       \cgalParamType{an instance of `std::function<bool(double)>`}
       \cgalParamDefault{unused}
       \cgalParamExtra{It is called, from the calling thread, with the advancement in [0, 1]
                       over all the passes. If it returns `false`, the function stops and
                       returns `false`, and the points are unchanged.}
     \cgalParamNEnd

     \cgalParamNBegin{number_of_passes}
       \cgalParamDescription{the number of times the whole denoising is run, each pass on the
                             output of the previous one
                             (`CGAL::Point_set_EMD_3::parameters::number_of_passes()`)}
       \cgalParamType{a whole number in [1, 100]}
       \cgalParamDefault{`3`, or `4` where the noise (`noise_level`, given or estimated on the
                         first pass) is 0.95 times the mean spacing of the points or more (with
                         the feature-aware operator)}
     \cgalParamNEnd

     \cgalParamNBegin{number_of_imfs}
       \cgalParamDescription{the number d of IMFs of each decomposition; the points are
                             reconstructed from the residue r_d
                             (`CGAL::Point_set_EMD_3::parameters::number_of_imfs()`)}
       \cgalParamType{a whole number in [1, 1000]}
       \cgalParamDefault{`3`}
     \cgalParamNEnd

     \cgalParamNBegin{decomposition_algorithm}
       \cgalParamDescription{Algorithm 1 or Algorithm 2 of the paper
                             (`CGAL::Point_set_EMD_3::parameters::decomposition_algorithm()`)}
       \cgalParamType{`CGAL::Point_set_EMD_3::Decomposition_algorithm`}
       \cgalParamDefault{`Decomposition_algorithm::FEATURE_PRESERVING_EMD` (Algorithm 2)}
     \cgalParamNEnd

     \cgalParamNBegin{feature_aware_laplacian}
       \cgalParamDescription{if `true`, the signal and the reconstruction use the feature-aware
                             operator of `Point_set_EMD_3::Point_set_mode_decomposition::compute()`
                             (`CGAL::Point_set_EMD_3::parameters::feature_aware_laplacian()`)}
       \cgalParamType{Boolean}
       \cgalParamDefault{`true` (`false` in `Point_set_EMD_3::Point_set_mode_decomposition::compute()`)}
       \cgalParamExtra{Algorithm 2 only: with Algorithm 1 the operator is off whatever the value.}
     \cgalParamNEnd

     \cgalParamNBegin{tau}
       \cgalParamDescription{the weight τ of Eq. 11, relative to the mean |L_ii| of the signal's
                             Laplacian (`CGAL::Point_set_EMD_3::parameters::tau()`)}
       \cgalParamType{`double`, finite and positive}
       \cgalParamDefault{`0.25` with the feature-aware operator (Algorithm 2 and
                         `feature_aware_laplacian` = `true`, the defaults); `0.5` without it
                         (Algorithm 1, or Algorithm 2 with `feature_aware_laplacian` = `false`)}
     \cgalParamNEnd

     \cgalParamNBegin{gamma}
       \cgalParamDescription{the sharpness γ of the shock filter (Eq. 21)
                             (`CGAL::Point_set_EMD_3::parameters::gamma()`)}
       \cgalParamType{`double`, finite and positive}
       \cgalParamDefault{`3` (`6` in `Point_set_EMD_3::Point_set_mode_decomposition::compute()`)}
       \cgalParamExtra{Used only with `Point_set_EMD_3::Mean_envelope::SHOCK_FILTER`, the default
                       mean envelope of Algorithm 2.}
     \cgalParamNEnd

     \cgalParamNBegin{noise_level}
       \cgalParamDescription{σ of the feature-aware operator's offset gate, a length
                             (`CGAL::Point_set_EMD_3::parameters::noise_level()`)}
       \cgalParamType{`double`, finite and positive}
       \cgalParamDefault{estimated on the first pass as
                         `Point_set_EMD_3::Point_set_mode_decomposition::compute()` estimates it
                         (see `Point_set_EMD_3::Point_set_mode_decomposition::noise_level()`),
                         and kept for the later passes}
       \cgalParamExtra{Used only with the feature-aware operator. Values below 0.003 times the
                       mean spacing count as that, the floor of the estimates.}
     \cgalParamNEnd

     \cgalParamNBegin{normal_filter_angle}
       \cgalParamDescription{the angular scale, in degrees, of the filter of the feature-aware
                             normals (`CGAL::Point_set_EMD_3::parameters::normal_filter_angle()`)}
       \cgalParamType{`double`, in [0, 90]}
       \cgalParamDefault{0: chosen on the first pass from the scatter of its normals, as
                         `Point_set_EMD_3::Point_set_mode_decomposition::compute()` chooses it,
                         and at most 25° on the later passes}
       \cgalParamExtra{Used only with the feature-aware operator, when it estimates normals.}
     \cgalParamNEnd
   \cgalNamedParamsEnd

   \return `true` on completion, `false` if the callback cancelled; then the points are
           unchanged.
   \throw Point_set_EMD_3::Invalid_input before anything is written, as the
          decomposition does (also for a named parameter outside the range given above).
   \throw Point_set_EMD_3::Numerical_failure if a solver of the decomposition or of the
          reconstruction fails or a reconstructed position is not finite. On either
          exception the points are unchanged.
*/
template <typename ConcurrencyTag, typename PointRange,
          typename NamedParameters = parameters::Default_named_parameters>
bool emd_smooth_point_set(PointRange& points, unsigned int k,
                          const NamedParameters& np = parameters::default_values())
{
  CGAL_POINT_SET_EMD_3_CHECK_CONCURRENCY_TAG(ConcurrencyTag);
  namespace EMD = Point_set_EMD_3;
  using CGAL::parameters::choose_parameter;
  using CGAL::parameters::get_parameter;
  using CGAL::parameters::is_default_parameter;
  typedef Point_set_processing_3_np_helper<PointRange, NamedParameters> NP_helper;
  typedef typename NP_helper::Point_map Point_map;
  typedef typename boost::property_traits<Point_map>::value_type Point;
  const Point_map point_map = NP_helper::get_point_map(points, np);
  std::size_t passes = EMD::internal::count_parameter(
    np, EMD::internal_np::number_of_passes, "number_of_passes", 3, 1, 100);
  constexpr bool passes_given = !is_default_parameter<NamedParameters, EMD::internal_np::number_of_passes_t>::value;
  const std::size_t planned_passes = passes;

  // Every pass works on a copy; the user's points are written once, at the end.
  std::vector<Point> current;
  current.reserve(points.size());
  for (const auto& item : points)
    current.push_back(get(point_map, item));
  std::vector<std::size_t> indices(current.size());
  for (std::size_t i = 0; i < indices.size(); ++i)
    indices[i] = i;

  const std::function<bool(double)> callback =
    choose_parameter(get_parameter(np, CGAL::internal_np::callback), std::function<bool(double)>());
  const std::size_t imfs = EMD::internal::count_parameter(
    np, EMD::internal_np::number_of_imfs, "number_of_imfs", 3, 1, 1000);
  const bool algorithm_2 = choose_parameter(get_parameter(np, EMD::internal_np::decomposition_algorithm),
                                            EMD::Decomposition_algorithm::FEATURE_PRESERVING_EMD) ==
    EMD::Decomposition_algorithm::FEATURE_PRESERVING_EMD;
  const bool feature_operator =
    algorithm_2 && choose_parameter(get_parameter(np, EMD::internal_np::feature_aware_laplacian), true);
  const double tau = choose_parameter(get_parameter(np, EMD::internal_np::tau), feature_operator ? 0.25 : 0.5);
  const double gamma = choose_parameter(get_parameter(np, EMD::internal_np::gamma), 3.0);
  // σ of the offset gate: the user's, or the first pass's estimate, kept for the
  // later passes (their points are smoother, but the sheets as far apart).
  double noise = EMD::internal::optional_positive_parameter(np, EMD::internal_np::noise_level, "noise_level");

  // The copy's point map, a callback scaled to the pass and the defaults above are
  // put in front of the user's chain, so that they are found first; every other
  // parameter is the user's.
  auto copy_map = CGAL::make_property_map(current);
  const CGAL::Named_function_parameters<decltype(copy_map), CGAL::internal_np::point_t, NamedParameters>
    with_copy(copy_map, np);

  // The sides of thin sheets found by the first pass, for the later ones.
  std::vector<Eigen::Vector3d> sheet_sides;
  // The normals' filter: the user's angle, else the first pass's choice from the
  // scatter of its normals, at most 25° on the later passes (see above).
  double filter_angle = choose_parameter(get_parameter(np, EMD::internal_np::normal_filter_angle), 0.0);
  const bool filter_angle_given = filter_angle > 0;
  auto run_passes = [&](const auto& base_np) {
    for (std::size_t pass = 0; pass < passes; ++pass) {
      // The decomposition reports the first 80 % of a pass, the reconstruction the rest.
      // The advancement over the passes: the first takes 1 / planned_passes, the later
      // ones share the rest (the heavy-noise pass is decided after the first).
      auto advancement = [&, pass](double x) {
        const double first = 1.0 / double(planned_passes);
        return pass == 0 ? x * first : first + (1.0 - first) * (double(pass - 1) + x) / double(passes - 1);
      };
      std::function<bool(double)> pass_callback;
      if (callback)
        pass_callback = [&callback, advancement](double x) { return callback(advancement(0.8 * x)); };
      EMD::Point_set_mode_decomposition<ConcurrencyTag> decomposition;
      const auto pass_np = EMD::parameters::number_of_imfs(imfs, EMD::parameters::tau(tau, EMD::parameters::feature_aware_laplacian(feature_operator, EMD::parameters::gamma(gamma, base_np.callback(pass_callback)))));
      const auto sides_np = EMD::parameters::sheet_sides(
        pass == 0 ? nullptr : &sheet_sides, EMD::parameters::normal_filter_angle(filter_angle, pass_np));
      const bool done = noise > 0 ? decomposition.compute(indices, k, EMD::parameters::noise_level(noise, sides_np))
                                  : decomposition.compute(indices, k, sides_np);
      if (!done)
        return false;
      if (!(noise > 0))
        noise = decomposition.noise_level();
      if (pass == 0) {
        sheet_sides = decomposition.sheet_sides();
        if (!filter_angle_given)
          filter_angle = std::min(decomposition.normal_filter_angle(), 25.0);
        // heavy noise: a fourth pass (see above)
        if (!passes_given && feature_operator && decomposition.noise_level() >= 0.95 * decomposition.spacing())
          passes = 4;
      }
      const std::vector<Eigen::Vector3d> p = decomposition.reconstruct(decomposition.residue());
      for (std::size_t i = 0; i < p.size(); ++i) {
        if (!p[i].allFinite())
          throw EMD::Numerical_failure("a reconstructed position is not finite");
        current[i] = Point(p[i].x(), p[i].y(), p[i].z());
      }
      if (callback && !callback(advancement(1.0)))
        return false;
    }
    return true;
  };

  bool done = false;
  if constexpr (!is_default_parameter<NamedParameters, CGAL::internal_np::normal_t>::value) {
    // The user's normals, read once, keyed like the copy.
    const auto user_normals = get_parameter(np, CGAL::internal_np::normal_map);
    typedef typename boost::property_traits<std::remove_cv_t<std::remove_reference_t<decltype(user_normals)>>>::value_type Normal;
    std::vector<Normal> normals;
    normals.reserve(current.size());
    for (const auto& item : points)
      normals.push_back(get(user_normals, item));
    done = run_passes(with_copy.normal_map(CGAL::make_property_map(normals)));
  } else {
    done = run_passes(with_copy);
  }
  if (!done)
    return false;
  std::size_t i = 0;
  for (auto& item : points)
    put(point_map, item, current[i++]);
  return true;
}

} // namespace CGAL

#endif // CGAL_EMD_SMOOTH_POINT_SET_H
