// SPDX-License-Identifier: GPL-3.0-or-later
//
// The decomposition of the Laplacian signal of a point set into intrinsic mode
// functions (Sections 3-4 of the paper), kept for queries, re-synthesis (Eq. 23)
// and reconstruction of point positions (Eq. 11-12).

#ifndef CGAL_POINT_SET_EMD_3_POINT_SET_MODE_DECOMPOSITION_H
#define CGAL_POINT_SET_EMD_3_POINT_SET_MODE_DECOMPOSITION_H

#include <CGAL/Point_set_EMD_3/exceptions.h>
#include <CGAL/Point_set_EMD_3/parameters.h>
#include <CGAL/Point_set_EMD_3/internal/concurrency.h>
#include <CGAL/Point_set_EMD_3/internal/decomposition.h>
#include <CGAL/Point_set_EMD_3/internal/decomposition_settings.h>
#include <CGAL/Point_set_EMD_3/internal/envelope_solver.h>
#include <CGAL/Point_set_EMD_3/internal/feature_operator.h>
#include <CGAL/Point_set_EMD_3/internal/feature_snapping.h>
#include <CGAL/Point_set_EMD_3/internal/huge_pages.h>
#include <CGAL/Point_set_EMD_3/internal/local_geometry.h>
#include <CGAL/Point_set_EMD_3/internal/named_parameters.h>
#include <CGAL/Point_set_EMD_3/internal/normals.h>
#include <CGAL/Point_set_EMD_3/internal/operators.h>
#include <CGAL/Point_set_EMD_3/internal/reconstruction_solver.h>
#include <CGAL/Point_set_EMD_3/internal/sparse_types.h>
#include <CGAL/Point_set_EMD_3/internal/trace.h>

#include <CGAL/Named_function_parameters.h>
#include <CGAL/number_type_config.h>
#include <CGAL/boost/graph/named_params_helper.h>
#include <CGAL/tags.h>

#include <Eigen/Core>
#include <Eigen/Sparse>

#include <functional>
#include <memory>
#include <sstream>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {

/**
   \ingroup PkgPointSetEMD3Ref

   The empirical mode decomposition of the Laplacian signal f (Eq. 2) of a point
   set into d intrinsic mode functions h_1 ... h_d and a residue r_d, with
   f = Σ h_i + r_d to round-off (Eq. 5).

   `compute()` runs, on a copy of the points:
   - the structure measure D (Eq. 13-16, `CGAL::compute_structure_measure()`),
   - the isotropic Laplacian L (Eq. 4, 8, `CGAL::point_set_laplacian_matrix()`) and
     the signal f = n · L P (Eq. 2-3, `CGAL::compute_laplacian_signal()`),
   - Algorithm 1 (`Decomposition_algorithm::MESH_FREE_EMD`): envelopes by hard-anchor
     biharmonic interpolation with L (Eq. 9), mean envelope (u + l) / 2, sifting until
     SD (Eq. 10) falls below `sd_threshold`; or Algorithm 2
     (`Decomposition_algorithm::FEATURE_PRESERVING_EMD`, the default): envelopes with the
     feature-aware Laplacian (Eq. 17) and the weighted form of Eq. 18-19, mean envelope by
     the shock filter (Eq. 20-22), no sifting. The shock filter uses D averaged twice
     over each point and its k neighbours, minus its noise floor (1.5 times the median
     of the averaged D, at most 0.9), rescaled to [0, 1] and clamped at 0: a departure
     from Eq. 20, which uses D of Eq. 16 directly.

   Extrema are taken over the k-neighbourhood with ties broken by index, so a plateau
   never makes a point both a maximum and a minimum. Decomposition stops early, with
   fewer than d IMFs, when a level has fewer than `min_extrema` extrema or no maximum or
   no minimum.

   Eq. 18 as printed, ||L f||² + μ² Σ_{p_j ∈ N(p_i)} |g(p_i) - f(p_j)|² with the hard
   anchors of Eq. 19, mixes g and f. We implement the weighted least-squares envelope
   ||L g||² + (μ s)² Σ_{i ∈ Λ} Σ_{j ∈ N(i), j ∉ Λ} (g_j - f_i)² subject to g_i = f_i on
   the anchors Λ: each anchor's value is also pulled, with weight μ, onto its
   k-neighbours (it "extends" the extremum, as Zang et al. 2015 do), and the scale
   s = mean |L_ii| makes μ independent of the unit of length.

   `reconstruct()` solves Eq. 11-12 for new positions from an edited signal f',
   min ||L P' - diag(f') N||² + (τ s)² ||P' - P||², with the same L and normals N as the
   signal, as a displacement P' = P + U from the points (exact under translation).
   (LᵀL + (τ s)² I) U = Lᵀ(diag(f') N - L P) is solved by conjugate gradients with a
   preconditioner built once, at the first call: for τ >= about 0.07 (the default 0.1)
   the exact inverses of the system on patches of 24 points, and for τ >= about 0.24
   (e.g. the 0.25 and 0.5 of `emd_smooth_point_set()`) Jacobi alone: the shift then keeps the
   system well conditioned and no coarse space is worth its set-up; below 0.07 a
   two-level preconditioner. (The choice compares τ² with the mean diagonal of LᵀL,
   measured at about 1.2 (mean |L_ii|)² on noisy scans, hence the approximate values.)
   The solve runs to a relative residual of 1e-8 (measured relative to the exact
   factorised solve: 2e-7 to 2.5e-7 with the one-level preconditioners, 2e-8 to 9e-8
   with the two-level one), each call starting from the previous solution. A user who
   will try many coefficients φ (Eq. 23) calls `prepare_resynthesis()` once: the
   system is then factorised and every reconstruction is a pair of triangular solves,
   without a new decomposition or factorisation. If the iterations do not converge,
   the system is factorised once and solved exactly. One object must not reconstruct
   from several threads at once.

   \tparam ConcurrencyTag `CGAL::Sequential_tag` or `CGAL::Parallel_tag`.
*/
template <typename ConcurrencyTag = CGAL::Sequential_tag>
class Point_set_mode_decomposition
{
  CGAL_POINT_SET_EMD_3_CHECK_CONCURRENCY_TAG(ConcurrencyTag);

public:
  typedef Eigen::Vector3d Vector;

  Point_set_mode_decomposition() = default;

  /**
     Decomposes the signal of `points` (which are not modified). The object changes
     only when the decomposition completes: if the callback cancels or an exception is
     thrown, it keeps the decomposition it had.

     With `feature_aware_laplacian` = `true` (Algorithm 2 only), the signal and the
     reconstruction use, instead of the operator of the paper, one that cuts across
     sharp edges and thin sheets: normals that do not average across edges (estimated
     over max(k, 60) neighbours, oriented like the user's `normal_map` if given, or taken as
     given with `use_given_normals` = `true`; without a `normal_map`, oriented by a spanning
     tree, then, where two layers of points lie a few σ apart, away from the other layer:
     see `sheet_sides()`), D (Eq. 13-16) voted with them, the
     Laplacian of Eq. 8 times a factor that cuts neighbours of another normal and
     neighbours more than 2σ off the point's tangent plane (σ: `noise_level`), and a
     reconstruction along the normals only, L U = (f' - f) N, followed by a projection
     of points left on the wrong side of a neighbouring face. The envelopes keep L_D of
     Eq. 17. Each departure and the number behind it: the user manual, "Choices the
     paper leaves open", and benchmark/README.md, "Denoising quality
     (`denoising_quality`)".

     \tparam PointRange a model of `ConstRange`; the value type of its iterator is the
             key type of the property maps.

     \param points the input points.
     \param k the number of nearest neighbours (at least 2).
     \param np an optional sequence of \ref bgl_namedparameters "Named Parameters" among
            the ones listed below.

     \cgalNamedParamsBegin
       \cgalParamNBegin{point_map}
         \cgalParamDescription{a property map associating points to the elements of the point range `points`}
         \cgalParamType{a model of `ReadablePropertyMap` whose key type is the value type of the
                        iterator of `PointRange` and whose value type is a point type with `x()`,
                        `y()` and `z()`, for example a CGAL kernel's `Point_3`}
         \cgalParamDefault{`CGAL::Identity_property_map` of the value type of `PointRange`}
         \cgalParamExtra{The coordinates are converted to `double`; no geometric traits class is
                         used (a `geom_traits` parameter is not read).}
       \cgalParamNEnd

       \cgalParamNBegin{normal_map}
         \cgalParamDescription{a property map associating oriented normals to the elements of
                               `points`: the normals n of the signal f = n · δ (Eq. 2) and of
                               the reconstruction}
         \cgalParamType{a model of `ReadablePropertyMap` whose key type is the value type of the
                        iterator of `PointRange` and whose value type is a vector type with `x()`,
                        `y()` and `z()`, for example a CGAL kernel's `Vector_3`}
         \cgalParamDefault{estimated as `CGAL::jet_estimate_normals()` followed by
                           `CGAL::mst_orient_normals()` with the same `k` compute them (see
                           `CGAL::compute_laplacian_signal()`)}
         \cgalParamExtra{The normals need not be unit vectors; a zero or non-finite one is an
                         `Invalid_input`. With the feature-aware operator (`feature_aware_laplacian`)
                         they only orient the normals that the operator estimates, unless
                         `use_given_normals` is `true`.}
       \cgalParamNEnd

       \cgalParamNBegin{callback}
         \cgalParamDescription{a mechanism to get feedback on the advancement of the algorithm
                               while it's running and to interrupt it if needed}
         \cgalParamType{an instance of `std::function<bool(double)>`}
         \cgalParamDefault{unused}
         \cgalParamExtra{It is called, from the calling thread, with the advancement in [0, 1],
                         which never decreases. If it returns `false`, the computation stops,
                         `compute()` returns `false` and the object is unchanged.}
       \cgalParamNEnd

       \cgalParamNBegin{number_of_imfs}
         \cgalParamDescription{the number d of IMFs to extract
                               (`CGAL::Point_set_EMD_3::parameters::number_of_imfs()`)}
         \cgalParamType{a whole number in [1, 1000]}
         \cgalParamDefault{`3`}
         \cgalParamExtra{Fewer are extracted when a level has fewer than `min_extrema` extrema, or
                         no maximum or no minimum: see `number_of_imfs()`.}
       \cgalParamNEnd

       \cgalParamNBegin{decomposition_algorithm}
         \cgalParamDescription{Algorithm 1 or Algorithm 2 of the paper
                               (`CGAL::Point_set_EMD_3::parameters::decomposition_algorithm()`)}
         \cgalParamType{`CGAL::Point_set_EMD_3::Decomposition_algorithm`}
         \cgalParamDefault{`Decomposition_algorithm::FEATURE_PRESERVING_EMD` (Algorithm 2)}
       \cgalParamNEnd

       \cgalParamNBegin{mean_envelope}
         \cgalParamDescription{how the mean envelope is formed from the upper and lower envelopes
                               (`CGAL::Point_set_EMD_3::parameters::mean_envelope()`)}
         \cgalParamType{`CGAL::Point_set_EMD_3::Mean_envelope`}
         \cgalParamDefault{`Mean_envelope::SHOCK_FILTER` with Algorithm 2,
                           `Mean_envelope::AVERAGE` with Algorithm 1}
       \cgalParamNEnd

       \cgalParamNBegin{sd_threshold}
         \cgalParamDescription{the sifting of an IMF stops when SD (Eq. 10) falls below this value
                               (`CGAL::Point_set_EMD_3::parameters::sd_threshold()`)}
         \cgalParamType{`double`, finite and positive}
         \cgalParamDefault{`0.2`}
         \cgalParamExtra{Algorithm 1 only (Algorithm 2 does not sift).}
       \cgalParamNEnd

       \cgalParamNBegin{max_sifting_iterations}
         \cgalParamDescription{the largest number of sifting iterations per IMF
                               (`CGAL::Point_set_EMD_3::parameters::max_sifting_iterations()`)}
         \cgalParamType{a whole number in [1, 1000]}
         \cgalParamDefault{`10`}
         \cgalParamExtra{Algorithm 1 only.}
       \cgalParamNEnd

       \cgalParamNBegin{min_extrema}
         \cgalParamDescription{the decomposition stops when a level has fewer extrema (maxima and
                               minima together) than this
                               (`CGAL::Point_set_EMD_3::parameters::min_extrema()`)}
         \cgalParamType{a whole number, at least 2}
         \cgalParamDefault{`4`}
       \cgalParamNEnd

       \cgalParamNBegin{mu}
         \cgalParamDescription{the weight μ of Eq. 18, relative to the mean |L_ii| of the
                               signal's Laplacian, so that it does not depend on the unit of
                               length (`CGAL::Point_set_EMD_3::parameters::mu()`)}
         \cgalParamType{`double`, finite and non-negative}
         \cgalParamDefault{`0.1`}
         \cgalParamExtra{Algorithm 2 only: the envelopes of Algorithm 1 (Eq. 9) have hard
                         anchors alone.}
       \cgalParamNEnd

       \cgalParamNBegin{gamma}
         \cgalParamDescription{the sharpness γ of the shock filter (Eq. 21)
                               (`CGAL::Point_set_EMD_3::parameters::gamma()`)}
         \cgalParamType{`double`, finite and positive}
         \cgalParamDefault{`6`}
         \cgalParamExtra{Used only with `Mean_envelope::SHOCK_FILTER`.}
       \cgalParamNEnd

       \cgalParamNBegin{sign_smoothing_iterations}
         \cgalParamDescription{the number of passes of neighbourhood averaging of f before
                               sign(n·δ) is taken in Eq. 20
                               (`CGAL::Point_set_EMD_3::parameters::sign_smoothing_iterations()`)}
         \cgalParamType{a whole number in [0, 1000]}
         \cgalParamDefault{`10`}
         \cgalParamExtra{Used only with `Mean_envelope::SHOCK_FILTER`.}
       \cgalParamNEnd

       \cgalParamNBegin{tau}
         \cgalParamDescription{the weight τ of Eq. 11, used by `reconstruct()`, relative to the
                               mean |L_ii| of the signal's Laplacian
                               (`CGAL::Point_set_EMD_3::parameters::tau()`)}
         \cgalParamType{`double`, finite and positive}
         \cgalParamDefault{`0.1`}
         \cgalParamExtra{The paper's 0.01 refers to its own, unnormalised L: with ours, 0.01 lets
                         the points drift by about 2 h at low frequency on a noisy cube, 0.1 by
                         0.6 h.}
       \cgalParamNEnd

       \cgalParamNBegin{alpha}
         \cgalParamDescription{α of Eq. 4, a squared length, as for
                               `CGAL::point_set_laplacian_matrix()`
                               (`CGAL::Point_set_EMD_3::parameters::alpha()`)}
         \cgalParamType{`double`, finite and positive}
         \cgalParamDefault{r² / 8, with r the mean distance of the points to their k-th
                           nearest neighbour}
       \cgalParamNEnd

       \cgalParamNBegin{theta}
         \cgalParamDescription{the width θ of the Gaussian of Eq. 14, a length, as for
                               `CGAL::compute_structure_measure()`
                               (`CGAL::Point_set_EMD_3::parameters::theta()`)}
         \cgalParamType{`double`, finite and positive}
         \cgalParamDefault{2 h, with h the mean nearest-neighbour distance of the points}
       \cgalParamNEnd

       \cgalParamNBegin{solver_tolerance}
         \cgalParamDescription{the relative residual to which the iterative envelope solves
                               (Eq. 9, Eq. 18-19) are run
                               (`CGAL::Point_set_EMD_3::parameters::solver_tolerance()`)}
         \cgalParamType{`double`, finite and positive}
         \cgalParamDefault{`1e-6`}
         \cgalParamExtra{Measured against the exact direct solve, the default gives a relative
                         2-norm difference of about 1e-6 to 1.5e-5 (documented bound 1e-4,
                         tested); 1e-8 gives about 1e-8 and costs about 30 % more envelope
                         iterations. The envelope errors of one level enter the signal of the
                         next: against solves to 1e-10, on a cloud of 16805 points with 10 IMFs,
                         the default gave IMFs within a relative 2-norm difference of 7e-6 (the
                         first) to 4.6e-4, the residue within 1.9e-5 and the points
                         reconstructed from it within 3.4e-5 h; 1e-5 gave up to 1.3e-2, 9.6e-4
                         and 2.8e-3 h, and 1e-4 changed the late IMFs completely
                         (benchmark/README.md, "2026-12-16, 94548c5: the reconstruction
                         preconditioned by block Jacobi alone").}
       \cgalParamNEnd

       \cgalParamNBegin{feature_aware_laplacian}
         \cgalParamDescription{if `true`, the signal and the reconstruction use the feature-aware
                               operator described above
                               (`CGAL::Point_set_EMD_3::parameters::feature_aware_laplacian()`)}
         \cgalParamType{Boolean}
         \cgalParamDefault{`false` (`CGAL::emd_smooth_point_set()` passes `true`)}
         \cgalParamExtra{Algorithm 2 only: ignored with Algorithm 1.}
       \cgalParamNEnd

       \cgalParamNBegin{use_given_normals}
         \cgalParamDescription{if `true`, the feature-aware operator uses the normals of
                               `normal_map` as they are instead of estimating their directions
                               (`CGAL::Point_set_EMD_3::parameters::use_given_normals()`)}
         \cgalParamType{Boolean}
         \cgalParamDefault{`false`}
         \cgalParamExtra{Used only with the feature-aware operator and a `normal_map`.}
       \cgalParamNEnd

       \cgalParamNBegin{noise_level}
         \cgalParamDescription{σ of the feature-aware operator's offset gate, a length: the noise
                               of the points about their surface
                               (`CGAL::Point_set_EMD_3::parameters::noise_level()`)}
         \cgalParamType{`double`, finite and positive}
         \cgalParamDefault{estimated from the points (the noise about each point's own sheet;
                           the value used is returned by `noise_level()`)}
         \cgalParamExtra{Used only with the feature-aware operator. Values below 0.003 times the
                         mean spacing count as that, the floor of the estimates.}
       \cgalParamNEnd

       \cgalParamNBegin{normal_filter_angle}
         \cgalParamDescription{the angular scale of the filter of the feature-aware normals, in
                               degrees: a neighbour whose normal lies this far from the point's
                               keeps the weight exp(-1/2) (`CGAL::Point_set_EMD_3::parameters::normal_filter_angle()`)}
         \cgalParamType{`double`, in [0, 90]; 0 is the default}
         \cgalParamDefault{0: from the scatter of the normals (the median angle between neighbours'
                           normals): 20° below 4°, 25° below 5°, 30° above (a sharper filter keeps
                           the faces of shallow edges apart; under heavy noise it keeps the noise);
                           the value used is returned by `normal_filter_angle()`}
         \cgalParamExtra{Used only with the feature-aware operator, when it estimates normals.
                         `CGAL::emd_smooth_point_set()` passes the first pass's, at most 25°, to
                         the later passes, whose smoother points understate the noise.}
       \cgalParamNEnd

       \cgalParamNBegin{sheet_sides}
         \cgalParamDescription{the sides of thin sheets found by an earlier decomposition of the
                               same points, its `sheet_sides()`, used instead of finding them
                               again (`CGAL::Point_set_EMD_3::parameters::sheet_sides()`)}
         \cgalParamType{`const std::vector<Eigen::Vector3d>*`, one vector per point, or empty
                        (no sides), or null (find them); another size is an `Invalid_input`}
         \cgalParamDefault{found from the points}
         \cgalParamExtra{Used only with the feature-aware operator and without a `normal_map`.
                         `CGAL::emd_smooth_point_set()` passes the first pass's to the later
                         passes, whose smoother points would no longer show both sides apart.}
       \cgalParamNEnd
     \cgalNamedParamsEnd

     \return `true` on completion, `false` if the callback cancelled.
     \throw Invalid_input as the foundation functions (`CGAL::compute_structure_measure()`,
            `CGAL::point_set_laplacian_matrix()`, `CGAL::compute_laplacian_signal()`), and for
            a named parameter outside the range given above.
     \throw Numerical_failure if an envelope solve fails (a non-finite value appears).
  */
  template <typename PointRange,
            typename NamedParameters = CGAL::parameters::Default_named_parameters>
  bool compute(const PointRange& points, unsigned int k,
               const NamedParameters& np = CGAL::parameters::default_values())
  {
    namespace EMD = Point_set_EMD_3;
    using CGAL::parameters::choose_parameter;
    using CGAL::parameters::get_parameter;
    typedef Point_set_processing_3_np_helper<PointRange, NamedParameters> NP_helper;

    internal::Decomposition_settings s = internal::read_decomposition_settings(np);
    const double alpha = internal::optional_positive_parameter(np, EMD::internal_np::alpha, "alpha");
    const double theta = internal::optional_positive_parameter(np, EMD::internal_np::theta, "theta");
    const double tau = choose_parameter(get_parameter(np, EMD::internal_np::tau), 0.1);
    internal::check_positive_parameter(tau, "tau");

    internal::Local_points cloud = internal::read_points(points, NP_helper::get_const_point_map(points, np));
    internal::check_point_set(cloud, k);
    std::vector<Vector> given = internal::given_normals(points, np);

    internal::Progress progress(internal::callback_parameter(np));
    const bool feature_aware = s.algorithm == Decomposition_algorithm::FEATURE_PRESERVING_EMD;
    const bool feature_operator = feature_aware && s.feature_aware_laplacian;
    auto geometry = std::make_shared<internal::Local_geometry>();
    // the feature-aware normals' larger neighbourhoods, found in the same search
    std::shared_ptr<internal::Neighborhood> feature_neighborhood;
    if (feature_operator)
      feature_neighborhood = std::make_shared<internal::Neighborhood>();
    if (!internal::build_local_geometry<ConcurrencyTag>(std::move(cloud), k, *geometry, progress, 0.0, 0.1,
                                                        feature_neighborhood.get(),
                                                        internal::feature_neighborhood_size(k)))
      return false;
    const bool user_normals = !given.empty();
    // coincident points count once, with their first copy's normal
    std::vector<Vector> normals =
      internal::signal_normals<ConcurrencyTag>(geometry->coincident.compact(std::move(given)), *geometry);
    internal::Feature_operator_inputs feature_inputs; // the normals' filter, the sheet sides, the gate's σ
    progress.enter_stage(0.1, 0.15);
    if (feature_operator &&
        !internal::feature_operator_inputs<ConcurrencyTag>(
          *geometry, *feature_neighborhood, normals, user_normals, s,
          choose_parameter(get_parameter(np, EMD::internal_np::sheet_sides), static_cast<const std::vector<Vector>*>(nullptr)),
          std::size_t(std::distance(points.begin(), points.end())), progress, feature_inputs))
      return false;
    // the reconstruction's snapping needs the wide neighbourhoods of edge points only
    std::shared_ptr<const internal::Snapping_neighborhood> snapping;
    if (feature_operator)
      snapping = std::make_shared<const internal::Snapping_neighborhood>(
        internal::snapping_neighborhood(*feature_neighborhood, normals));
    feature_neighborhood.reset();
    if (!progress.report(1.0))
      return false;
    std::vector<double> D;
    progress.enter_stage(0.15, 0.2);
    if (feature_operator) {
      // Eq. 13-16 voted with the feature-aware normals
      D = internal::structure_measure_with_normals<ConcurrencyTag>(
        geometry->neighborhood, normals, theta > 0 ? theta : internal::default_theta(geometry->spacing));
      if (!progress.report(1.0))
        return false;
    } else if (!internal::structure_measure<ConcurrencyTag>(*geometry, theta, D, progress))
      return false;
    internal::Sp_row_matrix L;
    std::vector<double> areas; // shared by the isotropic and the feature-aware Laplacian
    internal::Feature_weights normal_factor;
    if (feature_operator) {
      normal_factor.normals = &normals;
      normal_factor.offset_gate = 2.0 * feature_inputs.gate_sigma; // internal/feature_operator.h
      normal_factor.offset_scale = feature_inputs.gate_sigma;
    }
    if (!internal::laplacian<ConcurrencyTag>(*geometry, alpha, {}, L, progress, 0.2, 0.3, &areas,
                                             feature_operator ? &normal_factor : nullptr))
      return false;
    std::vector<double> f = internal::laplacian_signal(*geometry, L, normals);

    Eigen::SparseMatrix<double> L_envelope;
    if (feature_aware) {
      internal::Sp_row_matrix LD;
      if (!internal::laplacian<ConcurrencyTag>(*geometry, alpha, D, LD, progress, 0.3, 0.4, &areas))
        return false;
      internal::convert_storage_order(LD, L_envelope);
    } else {
      internal::convert_storage_order(L, L_envelope);
    }
    // the frames and distances served the operators only: not kept through the solves
    std::vector<internal::Local_frame>().swap(geometry->frames);
    std::vector<double>().swap(geometry->neighborhood.squared_distance);
    const std::vector<double> sign =
      s.mean == Mean_envelope::SHOCK_FILTER
      ? internal::smoothed_sign(geometry->neighborhood, f, s.sign_smoothing_iterations)
      : std::vector<double>();
    const double scale = mean_abs_diagonal(L);
    internal::Decomposition_result result;
    const std::vector<double> D_shock =
      s.mean == Mean_envelope::SHOCK_FILTER
      ? internal::shock_structure_measure(geometry->neighborhood, D)
      : std::vector<double>();
    if (!internal::decompose_signal<ConcurrencyTag>(geometry->neighborhood, geometry->cloud.local, std::move(L_envelope), f, D_shock, sign, s, scale,
                                                    result, progress, 0.4, 1.0))
      return false;

    // Commit: only now does the object change.
    m_geometry = geometry;
    m_L.swap(L); // not an assignment: Eigen 3.4's SparseMatrix would copy
    m_normals = std::move(normals);
    m_sheet_sides = std::move(feature_inputs.sheet_sides);
    m_signal = std::move(f);
    m_structure_measure = std::move(D);
    // what the accessors return, one value per input point
    m_input_normals = geometry->coincident.any() ? geometry->coincident.expand(m_normals) : std::vector<Vector>();
    m_input_sheet_sides = geometry->coincident.any() && !m_sheet_sides.empty() ? geometry->coincident.expand(m_sheet_sides) : std::vector<Vector>();
    m_input_signal = geometry->coincident.any() ? geometry->coincident.expand(m_signal) : std::vector<double>();
    m_input_structure_measure =
      geometry->coincident.any() ? geometry->coincident.expand(m_structure_measure) : std::vector<double>();
    m_result = std::move(result);
    m_tau = tau * scale;
    m_feature_operator = feature_operator;
    m_snapping = std::move(snapping);
    m_noise = feature_inputs.gate_sigma;
    m_normal_filter_angle = feature_inputs.filter_angle;
    m_reconstruction.reset();
    m_last_displacement.resize(0, 3);
    return true;
  }

  /// Number of IMFs d actually extracted (at most `number_of_imfs`).
  std::size_t number_of_imfs() const { return m_result.imfs.size(); }
  /// Number of points (each copy of a coincident point counts).
  std::size_t size() const { return m_geometry ? m_geometry->coincident.input_size(m_signal.size()) : 0; }
  /// IMF h_{i+1}, i in [0, number_of_imfs()), one value per point in input order.
  /// Throws `Invalid_input` if i is not smaller than `number_of_imfs()`.
  std::vector<double> imf(std::size_t i) const
  {
    if (i >= number_of_imfs())
      throw Invalid_input("imf(i): i is not smaller than number_of_imfs()");
    return coincident().expand(to_std(m_result.imfs[i]));
  }
  /// The residue r_d.
  std::vector<double> residue() const { return coincident().expand(to_std(m_result.residue)); }
  /// The decomposed signal f (Eq. 2).
  const std::vector<double>& signal() const { return coincident().any() ? m_input_signal : m_signal; }
  /// The structure measure D (Eq. 16, in [0, 1]).
  const std::vector<double>& structure_measure() const
  {
    return coincident().any() ? m_input_structure_measure : m_structure_measure;
  }
  /// The unit normals used for the signal and the reconstruction.
  const std::vector<Vector>& normals() const { return coincident().any() ? m_input_normals : m_normals; }
  /// Sifting iterations per IMF (1 for Algorithm 2).
  const std::vector<std::size_t>& sifting_iterations() const { return m_result.sifting_iterations; }
  /// The σ of the feature-aware operator's offset gate: the user's `noise_level` (at
  /// least 0.003 times the mean spacing), or the noise of the points about their own
  /// sheet, estimated (the RMS offset, along a point's normal, of its neighbours of like
  /// normal from the level of its sheet, trimmed at 3σ and iterated to a fixed point);
  /// 0 when the operator is off.
  double noise_level() const { return m_noise; }
  /// The angular scale, in degrees, of the filter of the feature-aware normals: the
  /// user's `normal_filter_angle`, or the one chosen from the normals' scatter; 0 when
  /// the operator did not estimate normals (it is off, or `use_given_normals`).
  double normal_filter_angle() const { return m_normal_filter_angle; }

  /// The sides of thin sheets, one per input point: where the point sees the other
  /// side of a sheet a few spacings thick close along its normal, its normal
  /// pointing away from it; elsewhere zero. Empty unless the feature-aware operator
  /// estimated the normals (no `normal_map`). `CGAL::emd_smooth_point_set()` passes
  /// the first pass's to the later ones (`sheet_sides`).
  const std::vector<Vector>& sheet_sides() const { return coincident().any() ? m_input_sheet_sides : m_sheet_sides; }
  /// The mean nearest-neighbour distance h of the points.
  double spacing() const { return m_geometry ? m_geometry->spacing : 0.0; }
  /// The k nearest neighbours of point i. Throws `Invalid_input` if the decomposition
  /// has not been computed or i is not the index of a point.
  std::vector<std::size_t> neighbors(std::size_t i) const
  {
    check_computed();
    if (i >= size())
      throw Invalid_input("neighbors(i): i is not the index of a point");
    // a copy of a coincident point has the neighbours of its point, each given by
    // its first copy
    const auto& nb = m_geometry->neighborhood;
    const std::size_t u = coincident().distinct(i);
    std::vector<std::size_t> out(nb.neighbors(u), nb.neighbors(u) + nb.k);
    for (std::size_t& j : out)
      j = coincident().input(j);
    return out;
  }

  /// f' = Σ φ_i h_i + r_d (Eq. 23). Missing coefficients count as 1. Throws
  /// `Invalid_input` if the decomposition has not been computed, a coefficient is
  /// not finite, or the coefficients are so large that f' is not finite.
  std::vector<double> synthesize(const std::vector<double>& phi) const
  {
    check_computed();
    for (double x : phi)
      if (!std::isfinite(x))
        throw Invalid_input("a scaling coefficient is not finite");
    Eigen::VectorXd g = m_result.residue;
    for (std::size_t i = 0; i < m_result.imfs.size(); ++i)
      g += (i < phi.size() ? phi[i] : 1.0) * m_result.imfs[i];
    if (!g.allFinite())
      throw Invalid_input("the scaling coefficients are too large: the synthesized signal is not finite");
    return coincident().expand(to_std(g));
  }

  /// New positions (in input order, absolute coordinates) reconstructed from the
  /// edited signal `edited`, f' (Eq. 11-12). Throws `Invalid_input` if the
  /// decomposition has not been computed or `edited` has a non-finite value or the
  /// wrong size, and `Numerical_failure` if the system of Eq. 12 cannot be set up or
  /// solved (the iterations do not converge and the exact factorisation fails) or the
  /// positions are not finite.
  std::vector<Vector> reconstruct(const std::vector<double>& edited)
  {
    check_computed();
    if (edited.size() != size())
      throw Invalid_input("the edited signal has a different number of values than points");
    for (double x : edited)
      if (!std::isfinite(x))
        throw Invalid_input("the edited signal has a non-finite value");
    // coincident points move as their first copy
    const std::vector<double> f_prime = coincident().compact(edited);
    const auto& cloud = m_geometry->cloud;
    const std::size_t n = cloud.size();
    prepare_reconstruction();
    const internal::Trace_timer reconstruction_timer;
    // L P' = diag(f') N with P' = P + U:  L U = diag(f') N - δ,  δ = L P.
    Eigen::MatrixXd rhs(Eigen::Index(n), 3);
    // Feature-aware operator: L U = (f' - f) N, i.e. Eq. 11 with the tangential
    // part of δ kept, so that the points move along their normals only.
    for (std::size_t i = 0; i < n; ++i)
      rhs.row(Eigen::Index(i)) = m_feature_operator ? Vector((f_prime[i] - m_signal[i]) * m_normals[i]).transpose()
                                                    : Vector(f_prime[i] * m_normals[i] - m_delta[i]).transpose();
    Eigen::MatrixXd U;
    if (m_reconstruction->is_factorized()) {
      U = m_reconstruction->solve_factorized(rhs);
    } else {
      // Warm start from the previous displacement.
      U = m_reconstruction->solve(rhs, m_last_displacement.rows() == rhs.rows() ? &m_last_displacement : nullptr);
      internal::trace_solves("reconstruct: %d its, coarse %ld, %.3f s\n", m_reconstruction->last_report().iterations,
                             long(m_reconstruction->coarse_size()), reconstruction_timer.seconds());
      if (!m_reconstruction->last_report().success)
        throw Numerical_failure("the reconstruction (Eq. 12) did not converge");
    }
    if (!U.allFinite())
      throw Numerical_failure("the reconstruction (Eq. 12) produced non-finite positions");
    m_last_displacement = U;
    std::vector<Vector> local(n);
    for (std::size_t i = 0; i < n; ++i)
      local[i] = cloud.local[i] + U.row(Eigen::Index(i)).transpose();
    if (m_feature_operator) // consistency with the faces at sharp edges (internal/feature_snapping.h)
      local = internal::snap_to_neighbor_faces<ConcurrencyTag>(local, m_normals, *m_snapping, 2.5 * spacing());
    for (Vector& p : local)
      p += cloud.origin;
    return coincident().expand(std::move(local));
  }

  /// Factorises LᵀL + (τ s)² I (Eq. 12) now, once: every later `reconstruct()` is
  /// then an exact pair of triangular solves, which is what a user exploring many
  /// coefficients φ (Eq. 23) wants (measurements: benchmark/README.md, "Re-synthesis
  /// after prepare_resynthesis()"). Without it, `reconstruct()` iterates, which is
  /// cheaper for one or two reconstructions.
  /// Throws `Invalid_input` if the decomposition has not been computed, and
  /// `Numerical_failure` if the set-up or the factorisation fails.
  void prepare_resynthesis()
  {
    check_computed();
    prepare_reconstruction();
    if (!m_reconstruction->is_factorized() && !m_reconstruction->factorize())
      throw Numerical_failure("the factorisation of the reconstruction system (Eq. 12) failed");
  }

private:
  const internal::Coincident_points& coincident() const
  {
    static const internal::Coincident_points none;
    return m_geometry ? m_geometry->coincident : none;
  }

  void prepare_reconstruction()
  {
    struct Trace_end // the time of the whole function, whichever way it returns
    {
      internal::Trace_timer timer;
      ~Trace_end() { internal::trace_solves("prepare_reconstruction %.3f s\n", timer.seconds()); }
    } trace_end;
    if (!m_reconstruction) {
      internal::Reconstruction_solver_options options;
      options.parallel = internal::is_parallel<ConcurrencyTag>;
      {
        Eigen::SparseMatrix<double> L; // freed once the solver has its own copy
        internal::convert_storage_order(m_L, L);
        m_reconstruction = std::make_unique<internal::Reconstruction_solver>(
          L, m_tau, internal::Reconstruction_mode::Iterative, options, &m_geometry->cloud.local);
      }
      if (m_reconstruction->info() != Eigen::Success) {
        m_reconstruction.reset();
        m_last_displacement.resize(0, 3);
        throw Numerical_failure("the set-up of the reconstruction system (Eq. 12) failed");
      }
      m_delta = internal::laplacian_coordinates(m_geometry->cloud, m_L);
    }
  }

  static double mean_abs_diagonal(const internal::Sp_row_matrix& L)
  {
    double sum = 0;
    for (Eigen::Index i = 0; i < L.rows(); ++i)
      sum += std::abs(L.coeff(i, i));
    return sum / double(L.rows());
  }

  static std::vector<double> to_std(const Eigen::VectorXd& v)
  {
    return std::vector<double>(v.data(), v.data() + v.size());
  }

  void check_computed() const
  {
    if (!m_geometry)
      throw Invalid_input("the decomposition has not been computed");
  }

  std::shared_ptr<internal::Local_geometry> m_geometry; // without its frames and distances
  internal::Sp_row_matrix m_L;
  // over the distinct points (internal/coincident_points.h) ...
  std::vector<Vector> m_normals;
  std::vector<Vector> m_sheet_sides, m_input_sheet_sides;
  std::vector<double> m_signal;
  std::vector<double> m_structure_measure;
  // ... and over the input points, when some coincide
  std::vector<Vector> m_input_normals;
  std::vector<double> m_input_signal;
  std::vector<double> m_input_structure_measure;
  internal::Decomposition_result m_result;
  double m_tau = 0;
  bool m_feature_operator = false;
  std::shared_ptr<const internal::Snapping_neighborhood> m_snapping; // the rows of edge points
  double m_noise = 0;
  double m_normal_filter_angle = 0;
  std::unique_ptr<internal::Reconstruction_solver> m_reconstruction;
  std::vector<Vector> m_delta;
  Eigen::MatrixXd m_last_displacement;
};

} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_POINT_SET_MODE_DECOMPOSITION_H
