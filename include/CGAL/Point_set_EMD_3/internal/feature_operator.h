// SPDX-License-Identifier: GPL-3.0-or-later
//
// The inputs of the denoising's feature-aware operator that `Point_set_mode_decomposition`
// computes before its Laplacian: the normals that do not blend across edges, the sides
// of thin sheets, and the σ of the offset gate (see `compute()` and the user manual,
// departures 1, 2 and 5).

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_FEATURE_OPERATOR_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_FEATURE_OPERATOR_H

#include <CGAL/Point_set_EMD_3/internal/decomposition_settings.h>
#include <CGAL/Point_set_EMD_3/internal/feature_normals.h>
#include <CGAL/Point_set_EMD_3/internal/local_geometry.h>
#include <CGAL/Point_set_EMD_3/internal/sheet_orientation.h>

#include <algorithm>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

struct Feature_operator_inputs
{
  std::vector<Vec3> sheet_sides; ///< empty with the user's normals
  double filter_angle = 0; ///< degrees; 0 when the user's normals are used as they are
  double gate_sigma = 0; ///< σ of the offset gate
};

/// Replaces `normals` (the signal's, oriented like the user's normals if given) by
/// the feature-aware ones over `feature_nb`, unless `s.use_given_normals` and
/// `user_normals`; finds the sheet sides without the user's normals, or takes
/// `earlier_sides` (an earlier pass's, over `input_size` points); and estimates the
/// gate's σ unless `s.noise_level` gives it, into `out`. Releases `feature_nb`'s
/// distances. Reports to `progress` after each step; returns false if cancelled.
template <typename ConcurrencyTag>
bool feature_operator_inputs(const Local_geometry& geometry, Neighborhood& feature_nb, std::vector<Vec3>& normals,
                             bool user_normals, const Decomposition_settings& s,
                             const std::vector<Vec3>* earlier_sides, std::size_t input_size, Progress& progress,
                             Feature_operator_inputs& out)
{
  // The normals that do not blend across edges, over larger neighbourhoods
  // (internal/feature_normals.h), oriented like the user's normals if given:
  // their orientation, which a scanner knows, is what a spanning tree gets
  // wrong on thin sheets (benchmark/README.md, "Oriented normals and thin sheets
  // (3256c4e)").
  const double least_noise = noise_floor(geometry.spacing);
  const double noise = (std::max)(plane_fit_noise<ConcurrencyTag>(geometry.cloud, geometry.neighborhood), least_noise);
  std::vector<double>().swap(feature_nb.squared_distance); // only the indices are used
  if (!user_normals || !s.use_given_normals)
    normals = feature_aware_normals<ConcurrencyTag>(geometry.cloud, feature_nb, normals, noise,
                                                    s.normal_filter_angle, &out.filter_angle, !user_normals);
  if (!progress.report(0.6))
    return false;
  // Thin sheets: the spanning tree orients both sides alike, so the sides are
  // found (internal/sheet_orientation.h) or taken from an earlier pass.
  if (!user_normals)
    out.sheet_sides = sheet_sides_of_pass<ConcurrencyTag>(geometry.cloud, feature_nb, geometry.coincident, normals,
                                                          earlier_sides, input_size, noise, least_noise);
  if (!progress.report(0.8))
    return false;
  // The offset gate that keeps the far side of a thin sheet out of the rows,
  // at 2σ from the point's sheet with scale σ (internal/laplacian.h): it mends
  // the thin plate under light noise and leaves the other shapes nearly as they
  // were (measurements: benchmark/README.md, "Choices the paper leaves open" and
  // "What was built, and what was tried"). σ is the noise about the sheet
  // (sheet_noise()) unless the user gives `noise_level`.
  // Floored at noise_floor() like the estimates: a σ of 1e-160 spacings made the
  // gate's exponent overflow.
  out.gate_sigma = s.noise_level > 0
                       ? (std::max)(s.noise_level, least_noise)
                       : (std::max)(sheet_noise<ConcurrencyTag>(geometry.cloud, feature_nb, normals, noise), least_noise);
  return progress.report(0.9); // compute() reports the stage's end
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_FEATURE_OPERATOR_H
