// SPDX-License-Identifier: GPL-3.0-or-later
//
// Denoising-quality benchmark: emd_smooth_point_set against CGAL's jet smoothing,
// bilateral smoothing and WLOP, and MeshLab's RIMLS when `meshlabserver` and
// `xvfb-run` are installed, on CAD-like shapes with exact distance functions
// (test/include/EMD_test_cad_shapes.h).
//
//   denoising_quality [--quick] [--shapes cube,prism,...] [--sigmas 0.5,1,2,3]
//                     [--ks 15,24,30] [--seeds 3] [--points 20000]
//                     [--protocol cad|score|both] [--score-points 10000,50000]
//                     [--no-rimls] [--no-wlop] [--no-alg1] [--no-oriented] [--write-readme FILE]
//                     [--emd-passes N] [--emd-tau T] [--emd-imfs N]
//
// Protocol "cad": n points sampled at random by area (default 20000), isotropic
// Gaussian noise σ in units of the spacing h = 0.5 sqrt(area / n), three seeds,
// k = 15, 24, 30. Metrics, in units of h: RMS point-to-surface distance overall
// and over the points within 2 h of a sharp edge; the signed error there split by
// the edge's convexity (bias and spread); the mean angle between the jet normals
// of the output (same k) and the exact normals in the band; the Chamfer distance
// both ways to the clean points (mean distances, so that holes and clusters count);
// and edge by edge, the RMS over the band of each sharp feature curve on its own
// (the points nearest to it within 2 h), so that one edge that fails is not hidden
// among the shape's others.
// "EMD oriented" (plate only): emd_smooth_point_set given jet normals oriented by
// the side of the exact normals, as a scanner's viewpoints would orient them.
//
// Protocol "score": as ScoreDenoise (Luo and Hu, ICCV 2021) evaluates: the clean
// cloud scaled into the unit bounding sphere (bounding-box centre, largest radius
// 1), noise σ = 1, 2, 3 % of the radius, 10K and 50K points; CD = mean squared
// distance to the nearest clean point both ways, P2M = mean squared distance to
// the surface plus mean squared distance from the surface to the nearest output
// point (pytorch3d's point_mesh_face_distance, with the exact surface instead of
// a mesh and 200000 surface samples instead of its faces), both × 10⁴.

#include "EMD_test_cad_shapes.h"

#include <CGAL/emd_smooth_point_set.h>

#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/bilateral_smooth_point_set.h>
#include <CGAL/jet_estimate_normals.h>
#include <CGAL/jet_smooth_point_set.h>
#include <CGAL/mst_orient_normals.h>
#include <CGAL/property_map.h>
#include <CGAL/wlop_simplify_and_regularize_point_set.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <map>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

namespace EMD = CGAL::Point_set_EMD_3;
namespace cad = EMD_test::cad;
typedef CGAL::Simple_cartesian<double> Kernel;
typedef Kernel::Point_3 Point;
typedef Kernel::Vector_3 Vector;
typedef std::pair<Point, Vector> Point_with_normal;
typedef CGAL::Parallel_tag Tag;
using cad::V3;

// ---------------------------------------------------------------------------
// Small utilities

static double now()
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

static double median(std::vector<double> v)
{
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  if (v.empty())
    return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

template <typename T>
static std::vector<T> parse_list(const std::string& s)
{
  std::vector<T> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty())
      out.push_back(T(std::atof(item.c_str())));
  return out;
}

static std::vector<std::string> parse_names(const std::string& s)
{
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty())
      out.push_back(item);
  return out;
}

template <typename F>
static void parallel_for(std::size_t n, const F& f)
{
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i)
      f(i);
  });
}

static Point to_point(const V3& v) { return Point(v.x(), v.y(), v.z()); }
static V3 to_v3(const Point& p) { return V3(p.x(), p.y(), p.z()); }

static std::string format(const char* fmt, double x)
{
  if (std::isnan(x))
    return "—";
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, x);
  return buf;
}

/// Nearest-neighbour distances from `queries` to `sites`.
static std::vector<double> nearest_distances(const std::vector<Point>& sites, const std::vector<Point>& queries)
{
  typedef CGAL::Search_traits_3<Kernel> Traits;
  typedef CGAL::Orthogonal_k_neighbor_search<Traits> Search;
  Search::Tree tree(sites.begin(), sites.end());
  tree.build();
  std::vector<double> d(queries.size());
  parallel_for(queries.size(), [&](std::size_t i) {
    Search search(tree, queries[i], 1);
    d[i] = std::sqrt(search.begin()->second);
  });
  return d;
}

// ---------------------------------------------------------------------------
// The methods

struct Run_settings
{
  std::size_t emd_passes = 0; // 0: the package's default
  double emd_tau = 0;
  std::size_t emd_imfs = 0;
};

static std::vector<Point> run_jet(std::vector<Point> p, unsigned k)
{
  CGAL::jet_smooth_point_set<Tag>(p, k);
  return p;
}

static std::vector<Point_with_normal> with_jet_normals(const std::vector<Point>& p, unsigned k)
{
  std::vector<Point_with_normal> pn(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    pn[i] = Point_with_normal(p[i], Vector(0, 0, 0));
  CGAL::jet_estimate_normals<Tag>(pn, k,
                                  CGAL::parameters::point_map(CGAL::First_of_pair_property_map<Point_with_normal>())
                                    .normal_map(CGAL::Second_of_pair_property_map<Point_with_normal>()));
  return pn;
}

static std::vector<Point_with_normal> with_oriented_normals(const std::vector<Point>& p, unsigned k)
{
  std::vector<Point_with_normal> pn = with_jet_normals(p, k);
  const auto pm = CGAL::First_of_pair_property_map<Point_with_normal>();
  const auto nm = CGAL::Second_of_pair_property_map<Point_with_normal>();
  CGAL::mst_orient_normals(pn, k, CGAL::parameters::point_map(pm).normal_map(nm));
  return pn;
}

/// Three passes of bilateral smoothing, sharpness 25°, with jet normals oriented
/// by a spanning tree (the CGAL manual's recipe).
static std::vector<Point> run_bilateral(const std::vector<Point>& p, unsigned k)
{
  std::vector<Point_with_normal> pn = with_oriented_normals(p, k);
  const auto pm = CGAL::First_of_pair_property_map<Point_with_normal>();
  const auto nm = CGAL::Second_of_pair_property_map<Point_with_normal>();
  for (int pass = 0; pass < 3; ++pass)
    CGAL::bilateral_smooth_point_set<Tag>(pn, k,
                                          CGAL::parameters::point_map(pm).normal_map(nm).sharpness_angle(25));
  std::vector<Point> out(pn.size());
  for (std::size_t i = 0; i < pn.size(); ++i)
    out[i] = pn[i].first;
  return out;
}

/// WLOP keeping every point (select_percentage 100), neighbour radius 4 h, 35
/// iterations.
static std::vector<Point> run_wlop(std::vector<Point> p, double h)
{
  std::vector<Point> out;
  CGAL::wlop_simplify_and_regularize_point_set<Tag>(p, std::back_inserter(out),
                                                    CGAL::parameters::select_percentage(100.0).neighbor_radius(4.0 * h).number_of_iterations(35));
  return out;
}

static bool rimls_available()
{
  static const int available =
    std::system("command -v meshlabserver >/dev/null 2>&1 && command -v xvfb-run >/dev/null 2>&1") == 0;
  return available;
}

/// MeshLab's RIMLS: "Compute normals for point sets" (K = k, no smoothing), then
/// "MLS projection (RIMLS)" with filter scale 4 and MeshLab's other defaults
/// (sharpness σ_n 0.75, 3 refitting and 15 projection iterations, accuracy 1e-4).
static std::vector<Point> run_rimls(const std::vector<Point>& p, unsigned k, bool& ok)
{
  ok = false;
  char dir_template[] = "/tmp/emd_rimls_XXXXXX";
  const char* dir = mkdtemp(dir_template);
  if (!dir)
    return {};
  const std::string in = std::string(dir) + "/in.xyz", out = std::string(dir) + "/out.xyz",
                    script = std::string(dir) + "/rimls.mlx";
  {
    std::ofstream f(in);
    f.precision(17);
    for (const Point& q : p)
      f << q.x() << ' ' << q.y() << ' ' << q.z() << '\n';
  }
  {
    std::ofstream f(script);
    f << "<!DOCTYPE FilterScript>\n<FilterScript>\n"
         " <filter name=\"Compute normals for point sets\">\n"
         "  <Param type=\"RichInt\" value=\""
      << k << "\" name=\"K\"/>\n"
              "  <Param type=\"RichInt\" value=\"0\" name=\"smoothIter\"/>\n"
              "  <Param type=\"RichBool\" value=\"false\" name=\"flipFlag\"/>\n"
              "  <Param type=\"RichPoint3f\" x=\"0\" y=\"0\" z=\"0\" name=\"viewPos\"/>\n"
              " </filter>\n"
              " <filter name=\"MLS projection (RIMLS)\">\n"
              "  <Param type=\"RichMesh\" value=\"0\" name=\"ControlMesh\"/>\n"
              "  <Param type=\"RichMesh\" value=\"0\" name=\"ProxyMesh\"/>\n"
              "  <Param type=\"RichBool\" value=\"false\" name=\"SelectionOnly\"/>\n"
              "  <Param type=\"RichFloat\" value=\"4\" name=\"FilterScale\"/>\n"
              "  <Param type=\"RichFloat\" value=\"0.0001\" name=\"ProjectionAccuracy\"/>\n"
              "  <Param type=\"RichInt\" value=\"15\" name=\"MaxProjectionIters\"/>\n"
              "  <Param type=\"RichFloat\" value=\"0.75\" name=\"SigmaN\"/>\n"
              "  <Param type=\"RichInt\" value=\"3\" name=\"MaxRefittingIters\"/>\n"
              "  <Param type=\"RichInt\" value=\"0\" name=\"MaxSubdivisions\"/>\n"
              "  <Param type=\"RichFloat\" value=\"10\" name=\"ThAngleInDegree\"/>\n"
              " </filter>\n</FilterScript>\n";
  }
  const std::string cmd = "xvfb-run -a meshlabserver -i " + in + " -o " + out + " -s " + script +
    " >" + std::string(dir) + "/log.txt 2>&1";
  std::vector<Point> result;
  if (std::system(cmd.c_str()) == 0) {
    std::ifstream f(out);
    double x, y, z;
    while (f >> x >> y >> z) {
      result.emplace_back(x, y, z);
      f.ignore(1 << 20, '\n');
    }
  }
  std::system(("rm -rf " + std::string(dir)).c_str());
  ok = result.size() == p.size();
  return result;
}

// `true_normals` not empty: the normal_map holds jet normals (same k) oriented by
// the side of the exact normals, as a scanner's viewpoints orient them.
static std::vector<Point> run_emd(std::vector<Point> p, unsigned k, bool algorithm_1, const Run_settings& s,
                                  const std::vector<V3>& true_normals = {})
{
  if (!true_normals.empty()) {
    std::vector<Point_with_normal> pn = with_jet_normals(p, k);
    const auto pm = CGAL::First_of_pair_property_map<Point_with_normal>();
    const auto nm = CGAL::Second_of_pair_property_map<Point_with_normal>();
    for (std::size_t i = 0; i < p.size(); ++i) {
      const V3& t = true_normals[i];
      if (pn[i].second * Vector(t.x(), t.y(), t.z()) < 0)
        pn[i].second = -pn[i].second;
    }
    CGAL::emd_smooth_point_set<Tag>(pn, k, CGAL::parameters::point_map(pm).normal_map(nm));
    for (std::size_t i = 0; i < p.size(); ++i)
      p[i] = pn[i].first;
    return p;
  }
  std::vector<std::size_t> idx(p.size());
  std::iota(idx.begin(), idx.end(), std::size_t(0));
  auto pm = CGAL::make_property_map(p);
  const auto algorithm = algorithm_1 ? EMD::Decomposition_algorithm::MESH_FREE_EMD
                                     : EMD::Decomposition_algorithm::FEATURE_PRESERVING_EMD;
  auto np = EMD::parameters::decomposition_algorithm(algorithm, CGAL::parameters::point_map(pm));
  if (s.emd_passes || s.emd_tau > 0 || s.emd_imfs) {
    const std::size_t passes = s.emd_passes ? s.emd_passes : 3;
    const double tau = s.emd_tau > 0 ? s.emd_tau : algorithm_1 ? 0.5 : 0.25; // the package's defaults
    const std::size_t imfs = s.emd_imfs ? s.emd_imfs : 3;
    const auto with = EMD::parameters::tau(tau, EMD::parameters::number_of_imfs(imfs, np));
    // number_of_passes only when asked for: given, it turns off the heavy-noise fourth pass
    if (s.emd_passes)
      CGAL::emd_smooth_point_set<Tag>(idx, k, EMD::parameters::number_of_passes(passes, with));
    else
      CGAL::emd_smooth_point_set<Tag>(idx, k, with);
  } else {
    CGAL::emd_smooth_point_set<Tag>(idx, k, np);
  }
  return p;
}

// ---------------------------------------------------------------------------
// Metrics

struct Cad_metrics
{
  double rms_all = std::nan(""), rms_band = std::nan("");
  double bias_convex = std::nan(""), spread_convex = std::nan("");
  double bias_concave = std::nan(""), spread_concave = std::nan("");
  double normal_band = std::nan("");
  std::vector<double> band_by_curve; ///< per feature curve; NaN under `min_curve_points`
  double chamfer = std::nan(""), coverage = std::nan("");
  double seconds = std::nan("");
};

static void mean_and_spread(const std::vector<double>& v, double& mean, double& spread)
{
  if (v.empty())
    return;
  mean = std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
  double s = 0;
  for (double x : v)
    s += (x - mean) * (x - mean);
  spread = std::sqrt(s / double(v.size()));
}

/// The fewest points in one feature curve's band for its RMS to count: at 20,000
/// points the prism's 150° edge holds about 80, and the RMS of fewer than 20 would
/// be mostly chance.
static const std::size_t min_curve_points = 20;

static Cad_metrics cad_metrics(const cad::Shape& shape, const std::vector<Point>& clean,
                               const std::vector<Point>& out, double h, unsigned k)
{
  Cad_metrics m;
  const std::size_t n = out.size();
  std::vector<double> d(n), signed_d(n), fd(n);
  std::vector<std::size_t> curve(n, 0); // the nearest feature curve
  parallel_for(n, [&](std::size_t i) {
    const V3 p = to_v3(out[i]);
    d[i] = shape.distance(p);
    signed_d[i] = shape.inside(p) ? -d[i] : d[i];
    fd[i] = shape.feature_distance(p, &curve[i]);
  });
  double s_all = 0, s_band = 0;
  std::size_t n_band = 0;
  std::vector<double> conv, conc;
  std::vector<double> s_curve(shape.features.size(), 0.0);
  std::vector<std::size_t> n_curve(shape.features.size(), 0);
  for (std::size_t i = 0; i < n; ++i) {
    s_all += d[i] * d[i];
    if (fd[i] <= 2 * h) { // only with features: fd is infinite without
      s_band += d[i] * d[i];
      ++n_band;
      s_curve[curve[i]] += d[i] * d[i];
      ++n_curve[curve[i]];
      (shape.features[curve[i]].convex ? conv : conc).push_back(signed_d[i] / h);
    }
  }
  for (std::size_t f = 0; f < s_curve.size(); ++f)
    m.band_by_curve.push_back(n_curve[f] >= min_curve_points ? std::sqrt(s_curve[f] / double(n_curve[f])) / h
                                                             : std::nan(""));
  m.rms_all = std::sqrt(s_all / double(n)) / h;
  if (n_band) {
    m.rms_band = std::sqrt(s_band / double(n_band)) / h;
    mean_and_spread(conv, m.bias_convex, m.spread_convex);
    mean_and_spread(conc, m.bias_concave, m.spread_concave);
    // Normals: jet normals of the output against the exact ones, unoriented.
    std::vector<Point_with_normal> pn(n);
    for (std::size_t i = 0; i < n; ++i)
      pn[i] = Point_with_normal(out[i], Vector(0, 0, 0));
    CGAL::jet_estimate_normals<Tag>(pn, k,
                                    CGAL::parameters::point_map(CGAL::First_of_pair_property_map<Point_with_normal>())
                                      .normal_map(CGAL::Second_of_pair_property_map<Point_with_normal>()));
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (fd[i] <= 2 * h) {
        const V3 e = shape.normal_near(to_v3(out[i]));
        const Vector& v = pn[i].second;
        const double c = std::abs(e.dot(V3(v.x(), v.y(), v.z()))) / std::sqrt(v.squared_length());
        sum += std::acos(std::clamp(c, 0.0, 1.0)) * 180.0 / M_PI;
      }
    m.normal_band = sum / double(n_band);
  }
  const std::vector<double> back = nearest_distances(out, clean);
  const double to_surface = std::accumulate(d.begin(), d.end(), 0.0) / double(n);
  m.coverage = std::accumulate(back.begin(), back.end(), 0.0) / double(back.size()) / h;
  m.chamfer = to_surface / h + m.coverage;
  return m;
}

struct Score_metrics
{
  double cd = std::nan(""), p2m = std::nan("");
};

static Score_metrics score_metrics(const cad::Shape& shape, const std::vector<Point>& clean,
                                   const std::vector<Point>& dense, const std::vector<Point>& out,
                                   double radius)
{
  Score_metrics m;
  const auto mean_sq = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v)
      s += x * x;
    return s / double(v.size());
  };
  const double r2 = radius * radius;
  m.cd = 1e4 * (mean_sq(nearest_distances(clean, out)) + mean_sq(nearest_distances(out, clean))) / r2;
  std::vector<double> d(out.size());
  for (std::size_t i = 0; i < out.size(); ++i)
    d[i] = shape.distance(to_v3(out[i]));
  m.p2m = 1e4 * (mean_sq(d) + mean_sq(nearest_distances(out, dense))) / r2;
  return m;
}

// ---------------------------------------------------------------------------
// Experiments

static cad::Shape make_shape(const std::string& name, std::size_t n)
{
  if (name == "cube") return cad::cube();
  if (name == "octahedron") return cad::octahedron();
  if (name == "prism") return cad::prism();
  if (name == "lblock") return cad::l_block();
  if (name == "boss") return cad::box_with_boss();
  if (name == "fillet") return cad::fillet_chamfer_part();
  if (name == "plate") return cad::thin_plate_for(n, 3.0);
  if (name == "sphere") return cad::sphere();
  if (name == "wedge") return cad::wedge();
  if (name == "hexagon") return cad::hexagonal_prism();
  if (name == "step") return cad::step_block_for(n, 3.0);
  throw std::runtime_error("unknown shape " + name);
}

// The last three were added in the tenth session, after the method's tuning, as shapes
// it had never been run on.
static const std::vector<std::string> all_shapes = {"cube", "octahedron", "prism", "lblock", "boss", "fillet",
                                                    "plate", "sphere", "wedge", "hexagon", "step"};

static void sample_noisy(const cad::Shape& shape, std::size_t n, double sigma, std::uint64_t seed,
                         std::vector<Point>& clean, std::vector<Point>& noisy, std::vector<V3>* normals = nullptr)
{
  std::vector<V3> p, nrm;
  shape.sample(n, 1000 + seed, p, nrm);
  if (normals)
    *normals = nrm;
  EMD_test::Random rng(7919 * seed + 17);
  clean.resize(n);
  noisy.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    clean[i] = to_point(p[i]);
    noisy[i] = Point(p[i].x() + rng.gaussian(sigma), p[i].y() + rng.gaussian(sigma),
                     p[i].z() + rng.gaussian(sigma));
  }
}

struct Options
{
  std::vector<std::string> shapes = all_shapes;
  std::vector<double> sigmas = {0.5, 1.0, 2.0, 3.0};
  std::vector<unsigned> ks = {15, 24, 30};
  std::size_t seeds = 3, points = 20000;
  std::vector<std::size_t> score_points = {10000, 50000};
  std::vector<double> score_sigmas = {0.01, 0.02, 0.03};
  bool cad = true, score = true, rimls = true, wlop = true, alg1 = true, oriented = true;
  std::string readme;
  Run_settings run;
};

static const std::vector<std::string> method_names = {"noisy", "jet", "bilateral", "WLOP", "RIMLS", "EMD", "EMD Alg.1", "EMD oriented"};

// results[shape][sigma][k][method] -> per-seed metrics
typedef std::map<std::string, std::map<double, std::map<unsigned, std::map<std::string, std::vector<Cad_metrics>>>>> Cad_results;

static void run_cad(const Options& o, Cad_results& results)
{
  for (const std::string& name : o.shapes) {
    const cad::Shape shape = make_shape(name, o.points);
    const double h = shape.spacing(o.points);
    for (double sigma : o.sigmas)
      for (std::size_t seed = 1; seed <= o.seeds; ++seed) {
        std::vector<Point> clean, noisy;
        std::vector<V3> true_normals;
        sample_noisy(shape, o.points, sigma * h, seed, clean, noisy, &true_normals);
        Cad_metrics wlop;
        if (o.wlop) {
          const double t0 = now();
          const std::vector<Point> w = run_wlop(noisy, h);
          wlop = cad_metrics(shape, clean, w, h, 15);
          wlop.seconds = now() - t0;
        }
        for (unsigned k : o.ks) {
          auto& r = results[name][sigma][k];
          const auto measure = [&](const std::string& method, const std::function<std::vector<Point>()>& f) {
            const double t0 = now();
            const std::vector<Point> out = f();
            const double t = now() - t0;
            if (out.empty())
              return;
            Cad_metrics m = cad_metrics(shape, clean, out, h, k);
            m.seconds = t;
            r[method].push_back(m);
          };
          measure("noisy", [&] { return noisy; });
          measure("jet", [&] { return run_jet(noisy, k); });
          measure("bilateral", [&] { return run_bilateral(noisy, k); });
          if (o.wlop)
            r["WLOP"].push_back(wlop);
          if (o.rimls && rimls_available())
            measure("RIMLS", [&] {
              bool ok = false;
              std::vector<Point> out = run_rimls(noisy, k, ok);
              return ok ? out : std::vector<Point>();
            });
          measure("EMD", [&] { return run_emd(noisy, k, false, o.run); });
          if (o.alg1 && sigma <= 1.0) // its target is at σ ≤ 1 h
            measure("EMD Alg.1", [&] { return run_emd(noisy, k, true, o.run); });
          if (o.oriented && name == "plate")
            measure("EMD oriented", [&] { return run_emd(noisy, k, false, o.run, true_normals); });
          std::fprintf(stderr, "%-10s %4.2f %zu %2u", name.c_str(), sigma, seed, k);
          for (const char* m : {"jet", "bilateral", "RIMLS", "EMD", "EMD Alg.1"})
            if (r.count(m))
              std::fprintf(stderr, " | %s %.3f %.3f", m[0] == 'E' ? (m[3] ? "A1" : "EMD") : std::string(m).substr(0, 3).c_str(),
                           r[m].back().rms_all, r[m].back().rms_band);
          if (r.count("EMD"))
            std::fprintf(stderr, " | cvx %+.2f ccv %+.2f | %.1fs", r["EMD"].back().bias_convex,
                         r["EMD"].back().bias_concave, r["EMD"].back().seconds);
          std::fprintf(stderr, "\n");
        }
      }
  }
}

// results[shape][n][sigma][method] -> per-seed metrics
typedef std::map<std::string, std::map<std::size_t, std::map<double, std::map<std::string, std::vector<Score_metrics>>>>> Score_results;

static void run_score(const Options& o, Score_results& results, unsigned k)
{
  for (const std::string& name : o.shapes)
    for (std::size_t n : o.score_points) {
      const cad::Shape shape = make_shape(name, n);
      std::vector<V3> dp, dn;
      shape.sample(200000, 424242, dp, dn);
      std::vector<Point> dense;
      for (const V3& q : dp)
        dense.push_back(to_point(q));
      for (double sigma : o.score_sigmas)
        for (std::size_t seed = 1; seed <= o.seeds; ++seed) {
          std::vector<Point> clean, noisy;
          sample_noisy(shape, n, 0.0, seed, clean, noisy);
          // the unit bounding sphere of the clean cloud
          V3 lo = to_v3(clean[0]), hi = lo;
          for (const Point& q : clean) {
            lo = lo.cwiseMin(to_v3(q));
            hi = hi.cwiseMax(to_v3(q));
          }
          const V3 centre = 0.5 * (lo + hi);
          double radius = 0;
          for (const Point& q : clean)
            radius = std::max(radius, (to_v3(q) - centre).norm());
          sample_noisy(shape, n, sigma * radius, seed, clean, noisy);
          const double h = shape.spacing(n);
          auto& r = results[name][n][sigma];
          const auto measure = [&](const std::string& method, const std::vector<Point>& out) {
            if (!out.empty())
              r[method].push_back(score_metrics(shape, clean, dense, out, radius));
          };
          measure("noisy", noisy);
          measure("jet", run_jet(noisy, k));
          measure("bilateral", run_bilateral(noisy, k));
          if (o.wlop)
            measure("WLOP", run_wlop(noisy, h));
          if (o.rimls && rimls_available()) {
            bool ok = false;
            const std::vector<Point> out = run_rimls(noisy, k, ok);
            if (ok)
              measure("RIMLS", out);
          }
          measure("EMD", run_emd(noisy, k, false, o.run));
          std::fprintf(stderr, "score %-14s n=%zu σ=%.0f%% seed %zu: jet P2M %.2f  EMD P2M %.2f\n", name.c_str(), n,
                       100 * sigma, seed, r["jet"].back().p2m, r["EMD"].back().p2m);
        }
    }
}

// ---------------------------------------------------------------------------
// Tables and verdicts

/// A Markdown table header: the leading columns, then one column per method,
/// each named with `suffix` appended.
static void table_header(std::ostream& md, const std::vector<std::string>& lead,
                         const std::vector<std::string>& methods, const std::string& suffix)
{
  md << '|';
  for (const std::string& c : lead)
    md << ' ' << c << " |";
  for (const std::string& m : methods)
    md << ' ' << m << suffix << " |";
  md << "\n|";
  for (std::size_t i = 0; i < lead.size() + methods.size(); ++i)
    md << "---|";
  md << '\n';
}

template <typename M>
static double med(const std::vector<M>& v, double M::*field)
{
  std::vector<double> x;
  for (const M& m : v)
    x.push_back(m.*field);
  return median(x);
}

static std::string cad_tables(const Options& o, const Cad_results& R, std::vector<std::string>& verdicts)
{
  std::ostringstream md;
  const std::vector<std::string> peers = {"jet", "bilateral", "WLOP", "RIMLS"};
  md << "RMS point-to-surface distance in units of h, overall | within 2 h of the sharp edges "
        "(medians over "
     << o.seeds << " seeds, " << o.points << " points). Best peer in **bold** per column pair.\n\n";
  table_header(md, {"shape", "σ/h", "k"}, method_names, "");
  struct Worst
  {
    double value = -1;
    std::string where;
    void update(double v, const std::string& w)
    {
      if (!std::isnan(v) && v > value) {
        value = v;
        where = w;
      }
    }
  };
  Worst edge_vs_peer, all_vs_peer, sphere_vs_peer, heavy_vs_cgal, alg2_vs_alg1, k_growth, plate_vs_noisy,
    plate_vs_peer, oriented_vs_noisy, oriented_vs_peer, each_edge_vs_peer;
  std::ostringstream by_edge; // rows of the edge-by-edge table
  for (const auto& [shape, by_sigma] : R) {
    const std::vector<cad::Feature_curve> curves = make_shape(shape, o.points).features;
    for (const auto& [sigma, by_k] : by_sigma)
      for (const auto& [k, by_method] : by_k) {
        md << "| " << shape << " | " << sigma << " | " << k << " |";
        for (const std::string& m : method_names) {
          auto it = by_method.find(m);
          if (it == by_method.end() || it->second.empty()) {
            md << " — |";
            continue;
          }
          const double a = med(it->second, &Cad_metrics::rms_all), b = med(it->second, &Cad_metrics::rms_band);
          md << ' ' << format("%.3f", a);
          if (!std::isnan(b))
            md << " \\| " << format("%.3f", b);
          md << " |";
        }
        md << '\n';
        // verdicts
        const auto get = [&](const std::string& m, double Cad_metrics::*f) {
          auto it = by_method.find(m);
          return it == by_method.end() || it->second.empty() ? std::nan("") : med(it->second, f);
        };
        double best_all = INFINITY, best_band = INFINITY, best_cgal_all = INFINITY;
        for (const std::string& p : peers) {
          const double a = get(p, &Cad_metrics::rms_all), b = get(p, &Cad_metrics::rms_band);
          if (!std::isnan(a)) best_all = std::min(best_all, a);
          if (!std::isnan(b)) best_band = std::min(best_band, b);
          if (p != "RIMLS" && !std::isnan(a)) best_cgal_all = std::min(best_cgal_all, a);
        }
        const double ea = get("EMD", &Cad_metrics::rms_all), eb = get("EMD", &Cad_metrics::rms_band);
        std::ostringstream where;
        where << shape << " σ=" << sigma << "h k=" << k;
        const bool sharp = shape != "sphere";
        if (sharp && sigma <= 1.0) {
          edge_vs_peer.update(eb / best_band / 0.8, where.str());
          all_vs_peer.update(ea / best_all, where.str());
          const double a1 = get("EMD Alg.1", &Cad_metrics::rms_band);
          alg2_vs_alg1.update(eb / a1 / 0.8, where.str());
          // Edge by edge: the curve where EMD's band compares worst to the best peer's.
          const auto curve_med = [&](const std::string& m, std::size_t f) {
            auto it = by_method.find(m);
            if (it == by_method.end())
              return std::nan("");
            std::vector<double> x;
            for (const Cad_metrics& c : it->second)
              if (f < c.band_by_curve.size())
                x.push_back(c.band_by_curve[f]);
            return median(x);
          };
          double worst = -1, worst_emd = 0, worst_peer = 0;
          std::size_t worst_f = 0;
          std::string worst_name;
          for (std::size_t f = 0; f < curves.size(); ++f) {
            const double e = curve_med("EMD", f);
            double best = INFINITY;
            std::string name;
            for (const std::string& p : peers) {
              const double b = curve_med(p, f);
              if (!std::isnan(b) && b < best) {
                best = b;
                name = p;
              }
            }
            if (std::isnan(e) || !std::isfinite(best))
              continue;
            const double r = e / best / 0.8;
            if (r > worst) {
              worst = r;
              worst_f = f;
              worst_emd = e;
              worst_peer = best;
              worst_name = name;
            }
          }
          if (worst >= 0) {
            const cad::Feature_curve& c = curves[worst_f];
            std::ostringstream edge;
            edge << "edge " << worst_f << " (" << (c.convex ? "convex" : "concave") << ' ' << format("%.0f", c.turn)
                 << "°)";
            each_edge_vs_peer.update(worst, where.str() + ", " + edge.str());
            by_edge << "| " << shape << " | " << sigma << " | " << k << " | " << curves.size() << " | " << edge.str() << " | "
                    << format("%.3f", worst_emd) << " | " << worst_name << ' ' << format("%.3f", worst_peer) << " | "
                    << format("%.3f", worst) << " |\n";
          }
        }
        if (!sharp && sigma <= 1.0)
          sphere_vs_peer.update(ea / best_all / 0.8, where.str());
        if (sigma >= 2.0)
          heavy_vs_cgal.update(ea / best_cgal_all / 0.9, where.str());
        if (shape == "plate") {
          plate_vs_noisy.update(ea / get("noisy", &Cad_metrics::rms_all), where.str());
          plate_vs_peer.update(ea / best_all, where.str());
          const double eo = get("EMD oriented", &Cad_metrics::rms_all);
          if (!std::isnan(eo)) {
            oriented_vs_noisy.update(eo / get("noisy", &Cad_metrics::rms_all), where.str());
            oriented_vs_peer.update(eo / best_all, where.str());
          }
        }
        if (sharp && k == 30 && by_sigma.at(sigma).count(15)) {
          const auto& m15 = by_sigma.at(sigma).at(15);
          auto it = m15.find("EMD");
          if (it != m15.end() && !it->second.empty())
            k_growth.update(eb / med(it->second, &Cad_metrics::rms_band) / 1.1, where.str());
        }
      }
  }
  const auto verdict = [&](const char* what, const Worst& w) {
    if (w.value < 0)
      return;
    std::ostringstream s;
    s << (w.value <= 1.0 ? "PASS" : "FAIL") << " | " << what << " | " << format("%.3f", w.value) << " | "
      << w.where;
    verdicts.push_back(s.str());
  };
  verdict("edge band ≤ 0.8 × best peer (sharp shapes, σ ≤ 1 h, every k)", edge_vs_peer);
  verdict("overall ≤ best peer (sharp shapes, σ ≤ 1 h, every k)", all_vs_peer);
  verdict("sphere overall ≤ 0.8 × best peer (σ ≤ 1 h)", sphere_vs_peer);
  verdict("overall ≤ 0.9 × best CGAL peer (σ ≥ 2 h)", heavy_vs_cgal);
  verdict("Algorithm 2 edge band ≤ 0.8 × Algorithm 1's (σ ≤ 1 h)", alg2_vs_alg1);
  verdict("edge band at k = 30 within 10 % of k = 15", k_growth);
  verdict("thin plate closer than the noisy input (ratio < 1)", plate_vs_noisy);
  verdict("thin plate no worse than the best peer", plate_vs_peer);
  verdict("thin plate, oriented normals given, closer than the noisy input", oriented_vs_noisy);
  verdict("thin plate, oriented normals given, no worse than the best peer", oriented_vs_peer);
  verdict("every edge on its own: its band ≤ 0.8 × the best peer's there (σ ≤ 1 h; a check beyond issue 19's "
          "targets)",
          each_edge_vs_peer);

  md << "\nEdge by edge, σ ≤ 1 h: the feature curve where EMD's band (the points nearest to that curve, within "
        "2 h) compares worst to the best peer's, ratio to 0.8 × the best peer (≤ 1 passes; curves with fewer than "
     << min_curve_points << " points in their band are left out).\n\n";
  md << "| shape | σ/h | k | curves | worst edge | EMD | best peer | ratio |\n|---|---|---|---|---|---|---|---|\n"
     << by_edge.str();

  // Bias / spread by convexity, normals and Chamfer, for EMD and the peers at σ ≤ 1 h.
  md << "\nNear the edges (within 2 h), σ ≤ 1 h: signed error by convexity, bias / spread in h "
        "(positive outside the solid); mean normal error (jet normals of the output, same k, "
        "degrees); Chamfer distance both ways (mean distances, h).\n\n";
  md << "| shape | σ/h | k | method | convex bias / spread | concave bias / spread | normal error ° | Chamfer |\n";
  md << "|---|---|---|---|---|---|---|---|\n";
  for (const auto& [shape, by_sigma] : R)
    for (const auto& [sigma, by_k] : by_sigma) {
      if (sigma > 1.0 || shape == "sphere")
        continue;
      for (const auto& [k, by_method] : by_k)
        for (const std::string& m : method_names) {
          auto it = by_method.find(m);
          if (m == "noisy" || it == by_method.end() || it->second.empty())
            continue;
          const auto& v = it->second;
          md << "| " << shape << " | " << sigma << " | " << k << " | " << m << " | "
             << format("%+.3f", med(v, &Cad_metrics::bias_convex)) << " / "
             << format("%.3f", med(v, &Cad_metrics::spread_convex)) << " | "
             << format("%+.3f", med(v, &Cad_metrics::bias_concave)) << " / "
             << format("%.3f", med(v, &Cad_metrics::spread_concave)) << " | "
             << format("%.1f", med(v, &Cad_metrics::normal_band)) << " | "
             << format("%.3f", med(v, &Cad_metrics::chamfer)) << " |\n";
        }
    }
  // Times.
  md << "\nMedian seconds per run (" << o.points << " points, 2 cores):";
  std::map<std::string, std::vector<double>> times;
  for (const auto& [shape, by_sigma] : R)
    for (const auto& [sigma, by_k] : by_sigma)
      for (const auto& [k, by_method] : by_k)
        for (const auto& [m, v] : by_method)
          for (const Cad_metrics& x : v)
            times[m].push_back(x.seconds);
  for (const std::string& m : method_names)
    if (times.count(m) && m != "noisy")
      md << ' ' << m << ' ' << format("%.2f", median(times[m])) << " s;";
  md << '\n';
  return md.str();
}

static std::string score_tables(const Options& o, const Score_results& R, unsigned k)
{
  std::ostringstream md;
  md << "ScoreDenoise protocol (unit bounding sphere; CD and P2M × 10⁴; medians over " << o.seeds
     << " seeds; k = " << k << " for every method that takes k). The shapes are ours, not the "
                               "PU-Net test set of the published tables.\n\n";
  std::vector<std::string> methods = {"noisy", "jet", "bilateral", "WLOP", "RIMLS", "EMD"};
  table_header(md, {"shape", "points", "σ"}, methods, " CD / P2M");
  std::map<std::size_t, std::map<double, std::map<std::string, std::vector<double>>>> mean_p2m, mean_cd;
  for (const auto& [shape, by_n] : R)
    for (const auto& [n, by_sigma] : by_n)
      for (const auto& [sigma, by_method] : by_sigma) {
        md << "| " << shape << " | " << n << " | " << format("%.0f %%", 100 * sigma) << " |";
        for (const std::string& m : methods) {
          auto it = by_method.find(m);
          if (it == by_method.end() || it->second.empty()) {
            md << " — |";
            continue;
          }
          const double cd = med(it->second, &Score_metrics::cd), p2m = med(it->second, &Score_metrics::p2m);
          mean_cd[n][sigma][m].push_back(cd);
          mean_p2m[n][sigma][m].push_back(p2m);
          md << ' ' << format("%.2f", cd) << " / " << format("%.2f", p2m) << " |";
        }
        md << '\n';
      }
  md << "\nMeans over the shapes:\n\n";
  table_header(md, {"points", "σ"}, methods, " CD / P2M");
  for (const auto& [n, by_sigma] : mean_p2m)
    for (const auto& [sigma, by_method] : by_sigma) {
      md << "| " << n << " | " << format("%.0f %%", 100 * sigma) << " |";
      for (const std::string& m : methods) {
        auto it = by_method.find(m);
        if (it == by_method.end()) {
          md << " — |";
          continue;
        }
        const auto& cds = mean_cd.at(n).at(sigma).at(m);
        md << ' ' << format("%.2f", std::accumulate(cds.begin(), cds.end(), 0.0) / double(cds.size())) << " / "
           << format("%.2f", std::accumulate(it->second.begin(), it->second.end(), 0.0) / double(it->second.size()))
           << " |";
      }
      md << '\n';
    }
  return md.str();
}

static void write_readme_section(const std::string& path, const std::string& text)
{
  const std::string begin = "<!-- denoising_quality: begin -->", end = "<!-- denoising_quality: end -->";
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string s = ss.str();
  const std::size_t b = s.find(begin), e = s.find(end);
  const std::string block = begin + "\n" + text + end;
  if (b != std::string::npos && e != std::string::npos && e > b)
    s.replace(b, e + end.size() - b, block);
  else
    s += "\n" + block + "\n";
  std::ofstream out(path);
  out << s;
}

int main(int argc, char** argv)
{
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--quick") {
      o.shapes = {"cube", "prism", "fillet", "plate", "sphere"};
      o.sigmas = {0.5, 1.0, 2.0};
      o.ks = {15, 30};
      o.seeds = 1;
      o.score = false;
      o.wlop = false;
    } else if (a == "--shapes")
      o.shapes = parse_names(next());
    else if (a == "--sigmas")
      o.sigmas = parse_list<double>(next());
    else if (a == "--ks")
      o.ks = parse_list<unsigned>(next());
    else if (a == "--seeds")
      o.seeds = std::size_t(std::atol(next().c_str()));
    else if (a == "--points")
      o.points = std::size_t(std::atol(next().c_str()));
    else if (a == "--score-points")
      o.score_points = parse_list<std::size_t>(next());
    else if (a == "--protocol") {
      const std::string p = next();
      o.cad = p == "cad" || p == "both";
      o.score = p == "score" || p == "both";
    } else if (a == "--no-rimls")
      o.rimls = false;
    else if (a == "--no-wlop")
      o.wlop = false;
    else if (a == "--no-alg1")
      o.alg1 = false;
    else if (a == "--no-oriented")
      o.oriented = false;
    else if (a == "--write-readme")
      o.readme = next();
    else if (a == "--emd-passes")
      o.run.emd_passes = std::size_t(std::atol(next().c_str()));
    else if (a == "--emd-tau")
      o.run.emd_tau = std::atof(next().c_str());
    else if (a == "--emd-imfs")
      o.run.emd_imfs = std::size_t(std::atol(next().c_str()));
    else {
      std::fprintf(stderr, "usage: %s [--quick] [--shapes a,b] [--sigmas 0.5,1] [--ks 15,30] [--seeds N]\n"
                           "  [--points N] [--protocol cad|score|both] [--score-points 10000,50000]\n"
                           "  [--no-rimls] [--no-wlop] [--no-alg1] [--no-oriented] [--write-readme FILE]\n"
                           "  [--emd-passes N] [--emd-tau T] [--emd-imfs N]\n",
                   argv[0]);
      return 2;
    }
  }
  if (o.rimls && !rimls_available())
    std::fprintf(stderr, "meshlabserver or xvfb-run not found: RIMLS is left out\n");
  const double t0 = now();
  std::ostringstream md;
  std::vector<std::string> verdicts;
  if (o.cad) {
    Cad_results R;
    run_cad(o, R);
    md << cad_tables(o, R, verdicts);
  }
  if (o.score) {
    Score_results S;
    run_score(o, S, 15);
    md << '\n'
       << score_tables(o, S, 15);
  }
  if (!verdicts.empty()) {
    md << "\nTargets (worst case over the configurations; ratio ≤ 1 passes):\n\n| verdict | target | worst ratio | where |\n|---|---|---|---|\n";
    for (const std::string& v : verdicts)
      md << "| " << v << " |\n";
  }
  md << "\nTotal " << format("%.0f", now() - t0) << " s.\n";
  std::cout << md.str();
  if (!o.readme.empty())
    write_readme_section(o.readme, md.str());
  return 0;
}
