// SPDX-License-Identifier: GPL-3.0-or-later
//
// Per-point local geometry: principal-component tangent frames, and the
// tensor-voting structure measure of Section 4.1 (Eq. 13-16).

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_LOCAL_GEOMETRY_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_LOCAL_GEOMETRY_H

#include <CGAL/Point_set_EMD_3/internal/coincident_points.h>
#include <CGAL/Point_set_EMD_3/internal/concurrency.h>
#include <CGAL/Point_set_EMD_3/internal/huge_pages.h>
#include <CGAL/Point_set_EMD_3/internal/point_cloud.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// Orthonormal frame of a point: `normal` (unoriented) and two tangent axes.
struct Local_frame
{
  Vec3 normal = Vec3::UnitZ();
  Vec3 tangent1 = Vec3::UnitX();
  Vec3 tangent2 = Vec3::UnitY();
};

/// Scatter matrix of point i and its m nearest neighbours (m = 0: all k) about
/// their centroid, which is returned relative to p_i.
inline Eigen::Matrix3d neighborhood_covariance(const Local_points& cloud, const Neighborhood& nb,
                                               std::size_t i, std::size_t m, Vec3& centroid)
{
  const Neighbor_index* nbr = nb.neighbors(i);
  const std::size_t k = m > 0 ? std::min(m, nb.k) : nb.k;
  const Vec3& pi = cloud.local[i];
  centroid = Vec3::Zero(); // relative to p_i
  for (std::size_t a = 0; a < k; ++a)
    centroid += cloud.local[nbr[a]] - pi;
  centroid /= double(k + 1);
  Eigen::Matrix3d cov = (centroid * centroid.transpose()); // the point itself, at 0
  for (std::size_t a = 0; a < k; ++a) {
    const Vec3 d = cloud.local[nbr[a]] - pi - centroid;
    cov += d * d.transpose();
  }
  return cov;
}

/// Principal-component frame of a point and its k neighbours (covariance about
/// their centroid; the normal is the axis of least variance).
inline Local_frame principal_frame(const Local_points& cloud, const Neighborhood& nb,
                                   std::size_t i)
{
  Vec3 centroid;
  const Eigen::Matrix3d cov = neighborhood_covariance(cloud, nb, i, 0, centroid);
  Local_frame frame;
  if (!(cov.trace() > 0))
    return frame; // all neighbours coincide with the point: any frame will do
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  frame.normal = eig.eigenvectors().col(0);
  frame.tangent1 = eig.eigenvectors().col(2);
  frame.tangent2 = frame.normal.cross(frame.tangent1);
  return frame;
}

template <typename ConcurrencyTag>
bool compute_principal_frames(const Local_points& cloud, const Neighborhood& nb,
                              std::vector<Local_frame>& frames, Progress& progress)
{
  assign_on_huge_pages(frames, cloud.size(), Local_frame());
  return for_each_index_with_progress<ConcurrencyTag>(
    cloud.size(), [&](std::size_t i) {
      frames[i] = principal_frame(cloud, nb, i);
    },
    progress);
}

/// Structure measure of point i (Section 4.1).
///
/// Eq. 13 votes with Gaussian weights μ_j (Eq. 14) over the neighbourhood. Voting
/// with the offset tensors (p_i - p_j)(p_i - p_j)^T as printed gives eigenvalues
/// (a, a, 0) on a plane, hence D = 1 on flat regions, contrary to the paper's own
/// description and to Park et al. (2012), from which Eq. 16 is taken; the latter
/// vote with normals. We therefore accumulate stick votes of the neighbours'
/// principal normals, T_i = sum_j μ_j n_j n_j^T (the point itself included, with
/// μ = 1, so that λ1 >= 1/3 and Eq. 16 is always defined), decompose T_i as in
/// Eq. 15 and return D = (λ2 + λ3) / (2 λ1), Eq. 16 scaled to [0, 1]:
/// 0 on a plane, 1/2 on a right-angled edge, 1 at a corner where three faces meet.
template <typename NormalOf>
double structure_measure_voted(const Neighborhood& nb, const NormalOf& normal_of, std::size_t i,
                               double theta)
{
  Eigen::Matrix3d T = normal_of(i) * normal_of(i).transpose();
  const Neighbor_index* nbr = nb.neighbors(i);
  const double* d2 = nb.squared_distances(i);
  for (std::size_t a = 0; a < nb.k; ++a) {
    const double mu = std::exp(-(d2[a] / theta) / theta); // Eq. 14
    const Vec3& n = normal_of(nbr[a]);
    T.noalias() += mu * (n * n.transpose()); // Eq. 13
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(T, Eigen::EigenvaluesOnly); // Eq. 15
  const Vec3 l = eig.eigenvalues().cwiseMax(0.0); // ascending: l(2) = λ1
  const double D = (l(1) + l(0)) / (2.0 * l(2)); // Eq. 16, in [0, 1]
  return std::isfinite(D) ? std::clamp(D, 0.0, 1.0) : 0.0;
}

inline double structure_measure_at(const Local_points&, const Neighborhood& nb,
                                   const std::vector<Local_frame>& frames, std::size_t i,
                                   double theta)
{
  return structure_measure_voted(
    nb, [&](std::size_t j) -> const Vec3& { return frames[j].normal; }, i, theta);
}

/// The structure measure of every point voted with the given unit normals instead
/// of the principal ones (the feature-aware normals of the denoising, which do not
/// blend across an edge: D then reaches about 1/2 on right-angled edges).
template <typename ConcurrencyTag>
std::vector<double> structure_measure_with_normals(const Neighborhood& nb, const std::vector<Vec3>& normals,
                                                   double theta)
{
  std::vector<double> D(normals.size(), 0.0);
  for_each_index<ConcurrencyTag>(0, normals.size(), [&](std::size_t i) {
    D[i] = structure_measure_voted(
      nb, [&](std::size_t j) -> const Vec3& { return normals[j]; }, i, theta);
  });
  return D;
}

template <typename ConcurrencyTag>
bool compute_structure_measure_values(const Local_points& cloud, const Neighborhood& nb,
                                      const std::vector<Local_frame>& frames, double theta,
                                      std::vector<double>& D, Progress& progress)
{
  D.assign(cloud.size(), 0.0);
  return for_each_index_with_progress<ConcurrencyTag>(
    cloud.size(), [&](std::size_t i) {
      D[i] = structure_measure_at(cloud, nb, frames, i, theta);
    },
    progress);
}

/// Default θ of Eq. 14: twice the mean nearest-neighbour distance (the paper
/// recommends 1.5 to 3 times).
inline double default_theta(double spacing) { return 2.0 * spacing; }

/// Neighbourhoods, frames and scales of a point set.
struct Local_geometry
{
  Local_points cloud; ///< the distinct points (internal/coincident_points.h)
  Coincident_points coincident; ///< input points -> distinct points
  Neighborhood neighborhood;
  std::vector<Local_frame> frames;
  double spacing = 0; ///< mean nearest-neighbour distance h
  double neighborhood_radius = 0; ///< mean distance to the k-th neighbour

  std::size_t size() const { return cloud.size(); }
};

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_LOCAL_GEOMETRY_H
