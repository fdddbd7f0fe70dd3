// SPDX-License-Identifier: GPL-3.0-or-later
//
// The settings of a decomposition and their reading from the named parameters of
// `Point_set_mode_decomposition::compute()`, with the defaults and checks documented there.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_DECOMPOSITION_SETTINGS_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_DECOMPOSITION_SETTINGS_H

#include <CGAL/Point_set_EMD_3/exceptions.h>
#include <CGAL/Point_set_EMD_3/parameters.h>
#include <CGAL/Point_set_EMD_3/internal/named_parameters.h>

#include <CGAL/Named_function_parameters.h>

#include <cmath>
#include <cstddef>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// Settings of a decomposition, all scale-free (see `Point_set_mode_decomposition`).
struct Decomposition_settings
{
  Decomposition_algorithm algorithm = Decomposition_algorithm::FEATURE_PRESERVING_EMD;
  Mean_envelope mean = Mean_envelope::SHOCK_FILTER;
  std::size_t number_of_imfs = 3;
  double sd_threshold = 0.2;
  std::size_t max_sifting_iterations = 10;
  std::size_t min_extrema = 4;
  double mu = 0.1;
  double gamma = 6.0;
  std::size_t sign_smoothing_iterations = 10;
  double solver_tolerance = 1e-6;
  bool feature_aware_laplacian = false; ///< the feature-aware operator of the denoising
  double noise_level = 0; ///< σ of the offset gate, a length; 0: estimated
  bool use_given_normals = false; ///< feature-aware operator: the user's normals as given
  double normal_filter_angle = 0; ///< feature-aware normals' filter, degrees; 0: from the scatter
};

/// The settings of `compute()`'s named parameters; throws `Invalid_input` on a bad value.
template <typename NamedParameters>
Decomposition_settings read_decomposition_settings(const NamedParameters& np)
{
  using CGAL::parameters::choose_parameter;
  using CGAL::parameters::get_parameter;
  Decomposition_settings s;
  s.algorithm = choose_parameter(get_parameter(np, internal_np::decomposition_algorithm),
                                 Decomposition_algorithm::FEATURE_PRESERVING_EMD);
  if (s.algorithm != Decomposition_algorithm::MESH_FREE_EMD && s.algorithm != Decomposition_algorithm::FEATURE_PRESERVING_EMD)
    throw Invalid_input("decomposition_algorithm is not a value of Decomposition_algorithm");
  const bool fp = s.algorithm == Decomposition_algorithm::FEATURE_PRESERVING_EMD;
  s.mean = choose_parameter(get_parameter(np, internal_np::mean_envelope),
                            fp ? Mean_envelope::SHOCK_FILTER : Mean_envelope::AVERAGE);
  if (s.mean != Mean_envelope::AVERAGE && s.mean != Mean_envelope::SHOCK_FILTER)
    throw Invalid_input("mean_envelope is not a value of Mean_envelope");
  s.number_of_imfs = count_parameter(np, internal_np::number_of_imfs, "number_of_imfs", 3, 1, 1000);
  s.sd_threshold = choose_parameter(get_parameter(np, internal_np::sd_threshold), 0.2);
  s.max_sifting_iterations = count_parameter(
    np, internal_np::max_sifting_iterations, "max_sifting_iterations", 10, 1, 1000);
  s.min_extrema = count_parameter(np, internal_np::min_extrema, "min_extrema", 4, 2, std::size_t(1) << 40);
  s.mu = choose_parameter(get_parameter(np, internal_np::mu), 0.1);
  s.gamma = choose_parameter(get_parameter(np, internal_np::gamma), 6.0);
  s.sign_smoothing_iterations = count_parameter(
    np, internal_np::sign_smoothing_iterations, "sign_smoothing_iterations", 10, 0, 1000);
  s.solver_tolerance = choose_parameter(get_parameter(np, internal_np::solver_tolerance), 1e-6);
  s.feature_aware_laplacian = choose_parameter(get_parameter(np, internal_np::feature_aware_laplacian), false);
  s.noise_level = optional_positive_parameter(np, internal_np::noise_level, "noise_level");
  s.use_given_normals = choose_parameter(get_parameter(np, internal_np::use_given_normals), false);
  s.normal_filter_angle = double(choose_parameter(get_parameter(np, internal_np::normal_filter_angle), 0.0));
  if (!(s.normal_filter_angle >= 0 && s.normal_filter_angle <= 90))
    throw Invalid_input("normal_filter_angle must be an angle in degrees in [0, 90] (0: from the normals' scatter)");
  if (!(s.sd_threshold > 0 && std::isfinite(s.sd_threshold)))
    throw Invalid_input("sd_threshold must be finite and positive");
  if (!(s.mu >= 0 && std::isfinite(s.mu)))
    throw Invalid_input("mu must be finite and non-negative");
  check_positive_parameter(s.gamma, "gamma");
  check_positive_parameter(s.solver_tolerance, "solver_tolerance");
  return s;
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_DECOMPOSITION_SETTINGS_H
