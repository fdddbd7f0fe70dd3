// SPDX-License-Identifier: GPL-3.0-or-later
//
// Empirical mode decomposition of a signal on a point set: extrema over the
// k-neighbourhood, envelopes (Eq. 9 and 18-19), mean envelopes (average or the
// shock filter of Eq. 20-22), Algorithm 1 (sifting, Eq. 10) and Algorithm 2.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_DECOMPOSITION_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_DECOMPOSITION_H

#include <CGAL/Point_set_EMD_3/exceptions.h>
#include <CGAL/Point_set_EMD_3/parameters.h>
#include <CGAL/Point_set_EMD_3/internal/blas_threads.h>
#include <CGAL/Point_set_EMD_3/internal/concurrency.h>
#include <CGAL/Point_set_EMD_3/internal/decomposition_settings.h>
#include <CGAL/Point_set_EMD_3/internal/envelope_solver.h>
#include <CGAL/Point_set_EMD_3/internal/trace.h>
#include <CGAL/Point_set_EMD_3/internal/point_cloud.h>

#include <Eigen/Core>
#include <Eigen/Sparse>

#include <algorithm>
#include <cmath>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// Local maxima and minima of `s` over the k-neighbourhood (Section 3.2).
/// Ties are broken by index: values are compared as the pairs (s_i, -i), a strict
/// total order, so a plateau yields one maximum and one minimum per neighbourhood
/// instead of making all its points both.
inline void find_extrema(const Neighborhood& nb, const Eigen::VectorXd& s,
                         std::vector<std::size_t>& maxima, std::vector<std::size_t>& minima)
{
  maxima.clear();
  minima.clear();
  const std::size_t n = nb.size();
  for (std::size_t i = 0; i < n; ++i) {
    bool is_max = true, is_min = true;
    const Neighbor_index* nbr = nb.neighbors(i);
    for (std::size_t a = 0; a < nb.k && (is_max || is_min); ++a) {
      const std::size_t j = nbr[a];
      const bool greater = s[Eigen::Index(i)] > s[Eigen::Index(j)] ||
        (s[Eigen::Index(i)] == s[Eigen::Index(j)] && i < j);
      if (greater)
        is_min = false;
      else
        is_max = false;
    }
    if (is_max)
      maxima.push_back(i);
    if (is_min)
      minima.push_back(i);
  }
}

/// Γ of Eq. 21.
inline double shock_gamma(double x, double gamma)
{
  return 0.5 * (1.0 + std::tanh(gamma * (x - 0.5)));
}

/// Mean envelope by the shock filter (Eq. 20). `sign` is sign(n·δ) taken on an
/// over-smoothed signal, `D` the structure measure in [0, 1] as prepared by
/// `shock_structure_measure()` (rescaling D to its 99th percentile instead made the
/// mean envelope follow u or l on noisy faces, where D is small but not 0, and
/// biased the residue).
///
/// Orientation: with outward normals our signal is negative on convex features
/// (f = -(κ1 + κ2)), where the signal has a downward spike that only the lower
/// envelope follows. Keeping a feature in the mean envelope (and so in the
/// residue) therefore needs m -> l where sign < 0 and m -> u where sign > 0. Eq. 22
/// states the opposite assignment for the paper's sign, i.e. the paper's sign(n·δ)
/// is opposite to ours; we implement the feature-preserving assignment,
///   m = Γ((1 + sign·D)/2) u + (1 - Γ((1 + sign·D)/2)) l,
/// which is Eq. 20 with the paper's sign(n·δ) = -sign(f).
inline Eigen::VectorXd shock_filter_mean(const Eigen::VectorXd& upper, const Eigen::VectorXd& lower,
                                         const std::vector<double>& sign,
                                         const std::vector<double>& D, double gamma)
{
  Eigen::VectorXd m(upper.size());
  for (Eigen::Index i = 0; i < upper.size(); ++i) {
    const double w = shock_gamma(0.5 * (1.0 + sign[std::size_t(i)] * D[std::size_t(i)]), gamma);
    m[i] = w * upper[i] + (1.0 - w) * lower[i];
  }
  return m;
}

/// `passes` rounds of averaging `values` over each point and its k neighbours.
inline std::vector<double> neighborhood_average(const Neighborhood& nb, std::vector<double> values,
                                                std::size_t passes)
{
  std::vector<double> next(values.size());
  for (std::size_t it = 0; it < passes; ++it) {
    for (std::size_t i = 0; i < values.size(); ++i) {
      double sum = values[i];
      const Neighbor_index* nbr = nb.neighbors(i);
      for (std::size_t a = 0; a < nb.k; ++a)
        sum += values[nbr[a]];
      next[i] = sum / double(nb.k + 1);
    }
    values.swap(next);
  }
  return values;
}

/// The structure measure as it enters the shock filter (Eq. 20) - a departure
/// from Eq. 20, which uses D of Eq. 16 directly. On noisy input D has a noise
/// floor on smooth regions, which grows with the noise towards the values of D on
/// the edges (measurements: benchmark/README.md, "The structure measure of the shock
/// filter"), and every face point with D > 0 then biases the mean envelope towards
/// u or l according to a sign that is itself noise there: the residue gains
/// low-frequency bumps, which the reconstruction (Eq. 11) turns into
/// displacements. We therefore (1) average D over the k-neighbourhood
/// `smoothing_passes` times (as the sign of Eq. 20 is taken on over-smoothed
/// data), then (2) subtract `floor_factor` times the median of the averaged D (the
/// typical value on the smooth part of the surface), rescale to [0, 1] and clamp
/// at 0: D' = max(0, D̄ - c·med D̄) / (1 - c·med D̄), with c·med D̄ capped at 0.9.
/// Note that our D (Eq. 16 halved, see `structure_measure_at()`) is about 1/2 on a
/// right-angled edge in theory and measured far lower, so (1 ± D')/2 stays near 1/2
/// on edges: the limit of Eq. 22 (m = u or l) is approached only at corners, and
/// the shock filter acts as a mild bias towards the feature side. Everything is relative, so
/// the result is independent of the unit of length. Near the edges of a noisy cube,
/// D' and D give errors within a few per cent of each other (measurements:
/// benchmark/README.md, "The structure measure of the shock filter").
inline std::vector<double> shock_structure_measure(const Neighborhood& nb, const std::vector<double>& D,
                                                   std::size_t smoothing_passes = 2,
                                                   double floor_factor = 1.5)
{
  std::vector<double> s = neighborhood_average(nb, D, smoothing_passes);
  if (s.empty())
    return s;
  std::vector<double> sorted = s;
  std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(sorted.size() / 2), sorted.end());
  const double floor = std::min(0.9, floor_factor * sorted[sorted.size() / 2]);
  for (double& x : s)
    x = std::clamp((x - floor) / (1.0 - floor), 0.0, 1.0);
  return s;
}

/// sign(f) on an over-smoothed copy of f (Section 4.2.2): `iterations` passes of
/// neighbourhood averaging. sign = 0 where the smoothed value is exactly 0 (then
/// Eq. 20 gives the plain average, as Eq. 22 says).
inline std::vector<double> smoothed_sign(const Neighborhood& nb, const std::vector<double>& f,
                                         std::size_t iterations)
{
  std::vector<double> s = neighborhood_average(nb, f, iterations);
  for (double& x : s)
    x = (x > 0) ? 1.0 : (x < 0 ? -1.0 : 0.0);
  return s;
}

/// SD of Eq. 10 between consecutive sifting iterates, as the ratio of sums
/// Σ|s_{i-1} - s_i|² / Σ|s_{i-1}|²: the per-point ratio printed in Eq. 10 is
/// unbounded wherever s_{i-1} crosses zero, which on a point set always happens.
inline double sifting_sd(const Eigen::VectorXd& previous, const Eigen::VectorXd& current)
{
  const double den = previous.squaredNorm();
  if (!(den > 0))
    return 0.0;
  return (previous - current).squaredNorm() / den;
}

/// The result of a decomposition: f = Σ imfs + residue (Eq. 5).
struct Decomposition_result
{
  std::vector<Eigen::VectorXd> imfs;
  Eigen::VectorXd residue;
  std::vector<std::size_t> sifting_iterations;
};

/// Runs Algorithm 1 or 2. `L_envelope` is the Laplacian of the envelopes (the
/// isotropic one for Algorithm 1, the feature-aware one of Eq. 17 for Algorithm 2); it is
/// released once the solver has its copies, to lower the peak memory.
/// `mu_scale` turns the scale-free μ into the weight of Eq. 18 (the mean |L_ii|).
/// Returns false if cancelled. OpenBLAS runs with one thread meanwhile
/// (`Single_threaded_blas_scope`, see blas_threads.h).
template <typename ConcurrencyTag>
bool decompose_signal(const Neighborhood& nb, const std::vector<Vec3>& points,
                      Eigen::SparseMatrix<double>&& L_envelope,
                      const std::vector<double>& f, const std::vector<double>& D,
                      const std::vector<double>& sign, const Decomposition_settings& settings,
                      double mu_scale, Decomposition_result& result, Progress& progress,
                      double from, double to)
{
  const Single_threaded_blas_scope one_blas_thread; // the coarse factorisations and solves are small and run in pairs
  Envelope_solver_options options;
  options.tolerance = settings.solver_tolerance;
  options.parallel = is_parallel<ConcurrencyTag>;
  const Trace_timer construction_timer;
  Envelope_solver solver(L_envelope, nb.index, options, &points);
  trace_solves("coarse size %ld of %ld; solver constructed in %.3f s\n", long(solver.coarse_size()),
               long(L_envelope.rows()), construction_timer.seconds());
  Eigen::SparseMatrix<double>().swap(L_envelope); // the solver has its own copies
  const bool feature_aware = settings.algorithm == Decomposition_algorithm::FEATURE_PRESERVING_EMD;
  const double m = feature_aware ? settings.mu * mu_scale : 0.0;
  const bool shock = settings.mean == Mean_envelope::SHOCK_FILTER;

  const Eigen::Index n = Eigen::Index(f.size());
  Eigen::VectorXd r = Eigen::Map<const Eigen::VectorXd>(f.data(), n);
  result.imfs.clear();
  result.sifting_iterations.clear();
  std::vector<std::size_t> maxima, minima;
  const std::size_t max_sift = feature_aware ? 1 : std::max<std::size_t>(1, settings.max_sifting_iterations);

  for (std::size_t level = 0; level < settings.number_of_imfs; ++level) {
    Eigen::VectorXd s = r;
    std::size_t iterations = 0;
    bool stop = false;
    Eigen::VectorXd upper_guess, lower_guess;
    for (std::size_t it = 0; it < max_sift; ++it) {
      find_extrema(nb, s, maxima, minima);
      if (maxima.size() + minima.size() < settings.min_extrema || maxima.empty() || minima.empty()) {
        stop = (it == 0); // too few extrema: no further IMF can be extracted
        break;
      }
      // Eq. 9 / 18-19: both envelopes, as the two columns of one block solve
      const Trace_timer pair_timer;
      const auto envelopes = solver.interpolate_pair(maxima, minima, s, m,
                                                     upper_guess.size() ? &upper_guess : nullptr,
                                                     lower_guess.size() ? &lower_guess : nullptr);
      const Eigen::VectorXd& upper = envelopes.first;
      const Eigen::VectorXd& lower = envelopes.second;
      trace_solves("level %zu sift %zu: %zu maxima %zu minima | upper %d its %.3f s (setup %.3f s) | lower %d its "
                   "%.3f s (setup %.3f s) | both %.3f s\n",
                   level, it, maxima.size(), minima.size(), solver.last_report().iterations,
                   solver.last_report().iteration_seconds, solver.last_report().setup_seconds,
                   solver.last_second_report().iterations, solver.last_second_report().iteration_seconds,
                   solver.last_second_report().setup_seconds, pair_timer.seconds());
      if (!upper.allFinite() || !lower.allFinite())
        throw Numerical_failure("an envelope solve did not converge");
      upper_guess = upper;
      lower_guess = lower;
      const Eigen::VectorXd mean = shock ? shock_filter_mean(upper, lower, sign, D, settings.gamma)
                                         : Eigen::VectorXd(0.5 * (upper + lower));
      const Eigen::VectorXd next = s - mean; // Alg. 1, step 7
      ++iterations;
      const double sd = sifting_sd(s, next); // Eq. 10
      s = next;
      if (feature_aware || sd < settings.sd_threshold)
        break;
    }
    if (stop)
      break;
    result.imfs.push_back(s); // h_k (Alg. 1 step 9, Alg. 2 step 6)
    result.sifting_iterations.push_back(iterations);
    r -= s; // r_k = r_{k-1} - h_k
    progress.enter_stage(from, to);
    if (!progress.report(double(level + 1) / double(settings.number_of_imfs)))
      return false;
  }
  result.residue = r;
  trace_solves("P products %.3f s, coarse solves %.3f s, nnz(P) %ld\n", solver.two_level().trace_p(),
               solver.two_level().trace_c(), long(solver.two_level().prolongation().nonZeros()));
  progress.enter_stage(from, to);
  return progress.report(1.0); // also when the decomposition stopped early
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_DECOMPOSITION_H
