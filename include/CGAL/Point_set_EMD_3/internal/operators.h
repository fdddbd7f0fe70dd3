// SPDX-License-Identifier: GPL-3.0-or-later
//
// The operators of the paper on the package's working copy of a point set,
// shared by the public functions: neighbourhoods, frames, structure measure,
// Laplacian and signal. Everything here works on copies; nothing the caller owns
// is touched.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_OPERATORS_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_OPERATORS_H

#include <CGAL/Point_set_EMD_3/exceptions.h>
#include <CGAL/Point_set_EMD_3/internal/coincident_points.h>
#include <CGAL/Point_set_EMD_3/internal/concurrency.h>
#include <CGAL/Point_set_EMD_3/internal/laplacian.h>
#include <CGAL/Point_set_EMD_3/internal/local_geometry.h>
#include <CGAL/Point_set_EMD_3/internal/point_cloud.h>
#include <CGAL/Point_set_EMD_3/internal/sparse_types.h>

#include <Eigen/Sparse>

#include <cmath>
#include <sstream>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// Throws `Invalid_input` if merging coincident points left fewer than k + 1.
inline void check_distinct_points(const Local_points& distinct, const Coincident_points& map, unsigned int k)
{
  if (distinct.size() < std::size_t(k) + 1) {
    std::ostringstream os;
    os << "only " << distinct.size() << " distinct points among " << map.input_size(distinct.size())
       << " for k = " << k << " neighbours: at least k + 1 = " << (std::size_t(k) + 1)
       << " are needed (coincident points count once)";
    throw Invalid_input(os.str());
  }
}

/// Validates `cloud` (throws `Invalid_input`), merges its coincident points, puts
/// the distinct ones in spatial order and computes their local geometry. If `wide` is given, it
/// receives the min(`wide_k`, n - 1) nearest neighbours of the distinct points,
/// and the k nearest are taken from them: one search instead of two (measurements:
/// benchmark/README.md, "Gaussian weights and the neighbour search").
/// Returns false if cancelled.
template <typename ConcurrencyTag>
bool build_local_geometry(Local_points cloud, unsigned int k, Local_geometry& g,
                          Progress& progress, double from = 0.0, double to = 1.0,
                          Neighborhood* wide = nullptr, std::size_t wide_k = 0)
{
  check_point_set(cloud, k);
  g.coincident = merge_exact_duplicates(cloud);
  check_distinct_points(cloud, g.coincident, k);
  g.coincident.then(spatial_order(cloud));
  g.cloud = std::move(cloud);
  progress.enter_stage(from, from + 0.7 * (to - from));
  const auto neighborhoods = [&]() {
    if (wide == nullptr)
      return compute_neighborhood<ConcurrencyTag>(g.cloud, k, g.neighborhood, progress);
    const std::size_t kw = std::min(std::max<std::size_t>(wide_k, k), g.cloud.size() - 1);
    if (!compute_neighborhood<ConcurrencyTag>(g.cloud, unsigned(kw), *wide, progress))
      return false;
    nearest_neighbors_of(*wide, k, g.neighborhood);
    return true;
  };
  if (!neighborhoods())
    return false;
  g.spacing = mean_spacing(g.neighborhood);
  // Points closer than 1e-9 h are merged too, and the neighbourhoods found again.
  const Coincident_points near = merge_near_duplicates(g.cloud, g.neighborhood, 1e-9 * g.spacing, g.coincident);
  if (near.any()) {
    g.coincident.then(near);
    check_distinct_points(g.cloud, g.coincident, k);
    if (!neighborhoods())
      return false;
    g.spacing = mean_spacing(g.neighborhood);
  }
  g.neighborhood_radius = mean_neighborhood_radius(g.neighborhood);
  if (!(g.neighborhood_radius > 0))
    throw Invalid_input("every point coincides with its k nearest neighbours: "
                        "no spacing to derive the defaults from");
  if (!(g.spacing > 0)) // every point has an exact duplicate
    g.spacing = g.neighborhood_radius / std::sqrt(double(k));
  progress.enter_stage(from + 0.7 * (to - from), to);
  return compute_principal_frames<ConcurrencyTag>(g.cloud, g.neighborhood, g.frames, progress);
}

/// Structure measure D (Eq. 13-16); θ <= 0 selects the default.
template <typename ConcurrencyTag>
bool structure_measure(const Local_geometry& g, double theta, std::vector<double>& D,
                       Progress& progress)
{
  if (theta <= 0)
    theta = default_theta(g.spacing);
  return compute_structure_measure_values<ConcurrencyTag>(g.cloud, g.neighborhood, g.frames,
                                                          theta, D, progress);
}

/// Laplacian (Eq. 8; Eq. 17 when `D` is not empty; with the normal factor of the
/// feature-aware operator when `normal_factor` is given); α <= 0 selects the default.
template <typename ConcurrencyTag>
bool laplacian(const Local_geometry& g, double alpha, const std::vector<double>& D,
               Sp_row_matrix& L, Progress& progress, double from = 0.0, double to = 1.0,
               std::vector<double>* area_cache = nullptr, const Feature_weights* normal_factor = nullptr)
{
  if (alpha <= 0)
    alpha = default_alpha(g.neighborhood_radius);
  // The Voronoi weights A_i (Eq. 8) do not depend on D: a caller that builds both
  // Laplacians passes `area_cache` so that they are computed once.
  std::vector<double> local_areas;
  std::vector<double>& A = area_cache ? *area_cache : local_areas;
  progress.enter_stage(from, 0.5 * (from + to));
  if (A.size() != g.size() &&
      !compute_voronoi_areas<ConcurrencyTag>(g.cloud, g.neighborhood, g.frames, A, progress))
    return false;
  progress.enter_stage(0.5 * (from + to), to);
  return assemble_laplacian<ConcurrencyTag>(g.cloud, g.neighborhood, g.frames, A, D, alpha, L,
                                            progress, normal_factor);
}

/// Signal f_i = n_i · δ_i (Eq. 2) with δ = L P (Eq. 3). Throws `Numerical_failure` if a
/// value is not finite.
inline std::vector<double> laplacian_signal(const Local_geometry& g, const Sp_row_matrix& L,
                                            const std::vector<Vec3>& normals)
{
  const std::vector<Vec3> delta = laplacian_coordinates(g.cloud, L);
  std::vector<double> f(g.size());
  for (std::size_t i = 0; i < g.size(); ++i) {
    f[i] = normals[i].dot(delta[i]);
    if (!std::isfinite(f[i]))
      throw Numerical_failure("the signal of Eq. 2-3 is not finite");
  }
  return f;
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_OPERATORS_H
