// SPDX-License-Identifier: GPL-3.0-or-later
//
// Benchmark against Table 1 of the paper (Section 5.4) and a scaling study.
//
//   table1 [--runs N] [--rows 1,2,...] [--max-points P] [--no-bilateral]
//   table1 --scaling [--runs N] [--large-runs N] [--sizes 25000,100000,...] [--max-points P]
//
// Every measurement runs in a child process (fork), so that each row and each size
// gets its own peak memory (VmHWM of /proc/self/status and getrusage ru_maxrss).
// The clouds are synthetic CAD-like surfaces: a box with a cylindrical boss on its top
// face, sampled uniformly at random by area, with isotropic Gaussian noise of
// 0.25 × spacing (spacing h = the expected mean nearest-neighbour distance of the
// sampling, 0.5 sqrt(area / n)). All algorithms use CGAL::Parallel_tag.
// The BLAS runs with the environment's settings, as in a user's program (OpenBLAS: one
// thread per core unless OPENBLAS_NUM_THREADS says otherwise); the decomposition
// limits OpenBLAS to one thread itself (internal/blas_threads.h).

#include <CGAL/Point_set_EMD_3/Point_set_mode_decomposition.h>
#include <CGAL/Point_set_EMD_3/internal/blas_threads.h>
#include <CGAL/Point_set_EMD_3/internal/cpu_dispatch.h>
#include <CGAL/compute_structure_measure.h>
#include <CGAL/emd_smooth_point_set.h>
#include <CGAL/point_set_laplacian_matrix.h>

#include <CGAL/Simple_cartesian.h>
#include <CGAL/bilateral_smooth_point_set.h>
#include <CGAL/jet_estimate_normals.h>
#include <CGAL/jet_smooth_point_set.h>
#include <CGAL/mst_orient_normals.h>
#include <CGAL/property_map.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace EMD = CGAL::Point_set_EMD_3;
typedef CGAL::Simple_cartesian<double> Kernel;
typedef Kernel::Point_3 Point;
typedef Kernel::Vector_3 Vector;
typedef CGAL::Parallel_tag Tag;

// ---------------------------------------------------------------------------
// Utilities

static double now()
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

static double median(std::vector<double> v)
{
  if (v.empty())
    return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

/// Peak resident memory of this process in MiB: VmHWM, else ru_maxrss.
static double peak_memory_mib()
{
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0)
      return std::atof(line.c_str() + 6) / 1024.0; // kB
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return double(ru.ru_maxrss) / 1024.0;
}

static double maxrss_mib()
{
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return double(ru.ru_maxrss) / 1024.0;
}

/// The BLAS / LAPACK / CHOLMOD libraries mapped into this process.
static std::vector<std::string> loaded_blas()
{
  std::set<std::string> libs;
  std::ifstream in("/proc/self/maps");
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t slash = line.find('/');
    if (slash == std::string::npos)
      continue;
    const std::string path = line.substr(slash);
    if (path.find("blas") != std::string::npos || path.find("lapack") != std::string::npos ||
        path.find("cholmod") != std::string::npos || path.find("libmkl") != std::string::npos)
      libs.insert(path);
  }
  return std::vector<std::string>(libs.begin(), libs.end());
}

static std::vector<long> parse_list(const std::string& s)
{
  std::vector<long> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty())
      out.push_back(std::atol(item.c_str()));
  return out;
}

/// Runs `work` in a child process; the child writes "key value" lines to a pipe,
/// which are returned. Returns an empty map if the child failed.
static std::map<std::string, std::vector<double>>
run_in_child(const std::function<void(FILE*)>& work)
{
  std::map<std::string, std::vector<double>> out;
  int fd[2];
  if (pipe(fd) != 0) {
    std::perror("pipe");
    return out;
  }
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid < 0) {
    std::perror("fork");
    return out;
  }
  if (pid == 0) {
    close(fd[0]);
    FILE* w = fdopen(fd[1], "w");
    int rc = 0;
    try {
      work(w);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "child: exception: %s\n", e.what());
      rc = 2;
    }
    std::fclose(w);
    std::fflush(stdout);
    _exit(rc);
  }
  close(fd[1]);
  FILE* r = fdopen(fd[0], "r");
  char key[128];
  double value;
  while (std::fscanf(r, "%127s %lf", key, &value) == 2)
    out[key].push_back(value);
  std::fclose(r);
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::fprintf(stderr, "child failed (status %d)\n", status);
    out.clear();
  }
  return out;
}

// ---------------------------------------------------------------------------
// Synthetic CAD-like surface: the box [0,2]x[0,1.5]x[0,1] with a cylinder of
// radius 0.35 and height 0.4 standing on the centre of its top face.

struct Cloud
{
  std::vector<Point> points;
  double spacing = 0; ///< expected mean nearest-neighbour distance
};

static Cloud make_cad_cloud(std::size_t n, unsigned seed)
{
  const double X = 2.0, Y = 1.5, Z = 1.0, R = 0.35, H = 0.4, cx = 1.0, cy = 0.75;
  const double disk = M_PI * R * R;
  // Areas: bottom, top (minus the disk), 4 sides, cylinder side, cylinder cap.
  const double areas[8] = {X * Y, X * Y - disk, X * Z, X * Z, Y * Z, Y * Z, 2 * M_PI * R * H, disk};
  double total = 0;
  for (double a : areas)
    total += a;
  Cloud c;
  c.spacing = 0.5 * std::sqrt(total / double(n));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::normal_distribution<double> N(0.0, 0.25 * c.spacing);
  std::discrete_distribution<int> face(areas, areas + 8);
  c.points.reserve(n);
  while (c.points.size() < n) {
    const int f = face(rng);
    const double u = U(rng), v = U(rng);
    double x = 0, y = 0, z = 0;
    switch (f) {
    case 0:
      x = u * X;
      y = v * Y;
      z = 0;
      break;
    case 1:
      x = u * X;
      y = v * Y;
      z = Z;
      if ((x - cx) * (x - cx) + (y - cy) * (y - cy) < R * R)
        continue; // rejection: the disk under the boss
      break;
    case 2:
      x = u * X;
      y = 0;
      z = v * Z;
      break;
    case 3:
      x = u * X;
      y = Y;
      z = v * Z;
      break;
    case 4:
      x = 0;
      y = u * Y;
      z = v * Z;
      break;
    case 5:
      x = X;
      y = u * Y;
      z = v * Z;
      break;
    case 6: {
      const double a = 2 * M_PI * u;
      x = cx + R * std::cos(a);
      y = cy + R * std::sin(a);
      z = Z + v * H;
      break;
    }
    default: {
      const double a = 2 * M_PI * u, r = R * std::sqrt(v);
      x = cx + r * std::cos(a);
      y = cy + r * std::sin(a);
      z = Z + H;
      break;
    }
    }
    c.points.emplace_back(x + N(rng), y + N(rng), z + N(rng));
  }
  return c;
}

// Oriented normals as the package estimates them when no normal map is given:
// jet fitting over k neighbours, minimum spanning tree orientation.
static std::vector<Vector> oriented_normals(const std::vector<Point>& points, unsigned k,
                                            double* t_mst = nullptr)
{
  typedef std::pair<Point, Vector> PN;
  std::vector<PN> pn(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    pn[i] = PN(points[i], Vector(0, 0, 0));
  const auto pm = CGAL::First_of_pair_property_map<PN>();
  const auto nm = CGAL::Second_of_pair_property_map<PN>();
  CGAL::jet_estimate_normals<Tag>(pn, k, CGAL::parameters::point_map(pm).normal_map(nm));
  const double t0 = now();
  CGAL::mst_orient_normals(pn, k, CGAL::parameters::point_map(pm).normal_map(nm));
  if (t_mst)
    *t_mst = now() - t0;
  std::vector<Vector> normals(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    normals[i] = pn[i].second;
  return normals;
}

// ---------------------------------------------------------------------------
// Table 1

struct Row
{
  const char* fig;
  long n, imfs, k;
  double sm, lb, emd, total; // paper, seconds
};

static const Row table1_rows[] = {
  {"Fig. 1", 165954, 3, 15, 36.08, 144.11, 276.37, 470.80},
  {"Fig. 6", 25038, 3, 25, 3.88, 21.76, 36.66, 64.57},
  {"Fig. 9(a)", 40240, 10, 25, 6.44, 34.78, 51.17, 111.08},
  {"Fig. 9(b)", 69827, 10, 15, 12.24, 60.45, 57.15, 151.50},
  {"Fig. 9(c)", 16944, 15, 30, 2.66, 15.78, 31.92, 65.47},
  {"Fig. 9(d)", 16805, 10, 15, 2.501, 14.42, 3.87, 36.36},
  {"Fig. 10(b)", 14142, 3, 25, 2.13, 10.59, 14.82, 30.07},
  {"Fig. 10(d)", 42514, 3, 25, 6.94, 36.89, 54.87, 103.81},
  {"Fig. 12(b)", 93047, 3, 25, 17.54, 84.15, 132.55, 247.24},
  {"Fig. 12(d)", 44445, 3, 25, 7.30, 40.17, 58.45, 111.01},
  {"Fig. 12(f)", 108744, 3, 25, 20.51, 84.15, 148.6, 279.07},
  {"Fig. 13", 24578, 1, 15, 3.61, 18.65, 8.51, 37.23},
  {"Fig. 14", 27827, 1, 15, 5.10, 22.42, 11.34, 42.20},
};

// One run of the whole chain on one row, written as "key value" lines.
static void table1_run(const Row& row, bool bilateral, FILE* out)
{
  const unsigned k = unsigned(row.k);
  const Cloud cloud = make_cad_cloud(std::size_t(row.n), 1234u + unsigned(row.n));
  const std::vector<Point>& P = cloud.points;
  const std::size_t n = P.size();
  std::vector<std::size_t> items(n);
  for (std::size_t i = 0; i < n; ++i)
    items[i] = i;
  const auto pm = CGAL::make_property_map(P);

  // SM: standalone compute_structure_measure (its own kNN + local frames + voting).
  std::vector<double> D(n, 0.0);
  double t = now();
  CGAL::compute_structure_measure<Tag>(
    items, k, EMD::parameters::structure_measure_map(CGAL::make_property_map(D)).point_map(pm));
  std::fprintf(out, "sm %.6f\n", now() - t);

  // LB: standalone isotropic point_set_laplacian_matrix (its own kNN + frames).
  t = now();
  {
    const Eigen::SparseMatrix<double> L = CGAL::point_set_laplacian_matrix<Tag>(
      items, k, CGAL::parameters::point_map(pm));
    std::fprintf(out, "lb %.6f\n", now() - t);
    std::fprintf(out, "nnz %.0f\n", double(L.nonZeros()));
  }
  // LB_D: the feature-aware Laplacian (Eq. 17), reading D.
  t = now();
  {
    const Eigen::SparseMatrix<double> LD = CGAL::point_set_laplacian_matrix<Tag>(
      items, k, EMD::parameters::structure_measure_map(CGAL::make_property_map(D)).point_map(pm));
    std::fprintf(out, "lbd %.6f\n", now() - t);
  }

  // The CGAL peer of the normal estimation: jet_estimate_normals + mst_orient_normals
  // (the normals for bilateral_smooth_point_set below).
  double t_mst = 0;
  t = now();
  std::vector<Vector> normals = oriented_normals(P, k, &t_mst);
  std::fprintf(out, "cgal_normals %.6f\n", now() - t);
  std::fprintf(out, "mst %.6f\n", t_mst);

  // Whole chain: compute() (which estimates the normals itself), reconstruct from the
  // residue.  Stage boundaries inside compute() from the progress callback (reported
  // from the calling thread): 0.1 local geometry (kNN + frames), 0.15 normals (jet fit +
  // spanning-tree orientation), 0.2 structure measure, 0.3 isotropic L, 0.4
  // feature-aware L (and the signal), 1.0 decomposition.
  const double marks[5] = {0.1, 0.15, 0.2, 0.3, 0.4};
  double stamp[5] = {0, 0, 0, 0, 0};
  std::vector<double> level_end; // one report per extracted IMF after 0.4
  const std::function<bool(double)> cb = [&](double p) {
    for (int i = 0; i < 5; ++i)
      if (stamp[i] == 0 && p >= marks[i] - 1e-12)
        stamp[i] = now();
    if (stamp[4] != 0 && p > 0.4 + 1e-9)
      level_end.push_back(now());
    return true;
  };
  EMD::Point_set_mode_decomposition<Tag> dec;
  const double t_chain = now();
  const double t_compute0 = t_chain;
  dec.compute(items, k,
              EMD::parameters::number_of_imfs(unsigned(row.imfs),
                                              CGAL::parameters::point_map(pm).callback(cb)));
  const double t_compute1 = now();
  const double t_normals = stamp[1] - stamp[0];
  const std::vector<double> residue = dec.residue();
  const double t_rec0 = now();
  const std::vector<Eigen::Vector3d> rec = dec.reconstruct(residue);
  const double t_rec1 = now();
  const double total = t_rec1 - t_chain;

  std::fprintf(out, "normals %.6f\n", t_normals);
  std::fprintf(out, "compute %.6f\n", t_compute1 - t_compute0);
  std::fprintf(out, "st_geometry %.6f\n", stamp[0] - t_compute0);
  std::fprintf(out, "st_sm %.6f\n", stamp[2] - stamp[1]);
  std::fprintf(out, "st_l %.6f\n", stamp[3] - stamp[2]);
  std::fprintf(out, "st_ld %.6f\n", stamp[4] - stamp[3]);
  std::fprintf(out, "emd %.6f\n", t_compute1 - stamp[4]);
  for (std::size_t l = 0; l < level_end.size() && l < 3; ++l)
    std::fprintf(out, "level%zu %.6f\n", l + 1, level_end[l] - (l ? level_end[l - 1] : stamp[4]));
  std::fprintf(out, "rec %.6f\n", t_rec1 - t_rec0);
  std::fprintf(out, "total %.6f\n", total);
  std::fprintf(out, "imfs_found %.0f\n", double(dec.number_of_imfs()));

  // Re-synthesis (Eq. 23) with new coefficients: the user who explores
  // coefficients factorises once (prepare_resynthesis), then re-solves.
  std::vector<double> phi(dec.number_of_imfs(), 0.5);
  if (!phi.empty())
    phi[0] = 0.0;
  t = now();
  dec.prepare_resynthesis();
  std::fprintf(out, "prepare %.6f\n", now() - t);
  t = now();
  const std::vector<double> fp = dec.synthesize(phi);
  const std::vector<Eigen::Vector3d> rec2 = dec.reconstruct(fp);
  std::fprintf(out, "resynth %.6f\n", now() - t);
  volatile double sink = rec[0].x() + rec2[0].x();
  (void)sink;

  // CGAL peers on the same cloud with the same k.
  {
    std::vector<Point> jet = P;
    t = now();
    CGAL::jet_smooth_point_set<Tag>(jet, k);
    const double tj = now() - t;
    std::fprintf(out, "jet %.6f\n", tj);
    std::fprintf(out, "total_over_jet %.6f\n", total / tj);
  }
  if (bilateral) {
    typedef std::pair<Point, Vector> PN;
    std::vector<PN> pn(n);
    for (std::size_t i = 0; i < n; ++i)
      pn[i] = PN(P[i], normals[i]);
    t = now();
    CGAL::bilateral_smooth_point_set<Tag>(
      pn, k,
      CGAL::parameters::point_map(CGAL::First_of_pair_property_map<PN>())
        .normal_map(CGAL::Second_of_pair_property_map<PN>())
        .sharpness_angle(25));
    const double tb = now() - t;
    std::fprintf(out, "bilateral %.6f\n", tb);
    std::fprintf(out, "total_over_bilateral %.6f\n", total / tb);
  }
  std::fflush(out);
}

static std::string pass_fail(bool ok) { return ok ? "PASS" : "FAIL"; }

static int table1_main(int runs, const std::vector<long>& row_ids, long max_points, bool bilateral)
{
  std::printf("\nTable 1 rows: synthetic box-with-boss clouds of #P points, noise 0.25 h, "
              "Parallel_tag, median of %d runs (each row in its own child process)\n",
              runs);
  std::printf("Columns (seconds):\n"
              "  SM    = compute_structure_measure() alone (incl. its own kNN + local frames)\n"
              "  LB    = point_set_laplacian_matrix(), isotropic, alone (incl. its own kNN + frames)\n"
              "  LBD   = point_set_laplacian_matrix() with the D map (feature-aware, Eq. 17), alone\n"
              "  EMD   = decomposition stage inside compute(): extrema, envelope solves, shock filter\n"
              "          (from the end of its L_D assembly to its return; excludes SM and L)\n"
              "  Total = whole chain: compute() (kNN, frames, normals (jet fit + spanning tree), SM, L,\n"
              "          L_D, signal, decomposition) + first reconstruct() from the residue (iterative)\n"
              "  norm  = the normals inside compute(); cgalN = CGAL jet_estimate_normals + mst_orient_normals\n"
              "          on the same cloud (not part of Total)\n"
              "  Resyn = synthesize(new phi) + reconstruct() after prepare_resynthesis() (Eq. 23)\n"
              "  x     = paper Total / our Total;  /jet, /bil = our Total / CGAL jet_smooth_point_set,\n"
              "          bilateral_smooth_point_set (sharpness 25, 1 iteration, given the normals),\n"
              "          same cloud, same k, same run (median of per-run ratios)\n"
              "  MiB   = peak resident memory of the row's child (VmHWM)\n\n");
  std::printf("%-10s %7s %3s %3s | %7s %7s %7s %7s %7s | %7s %7s %7s %7s | %6s %6s %6s %6s %6s | %6s %6s %6s | %6s\n",
              "Fig", "#P", "IMF", "NB", "SM", "LB", "LBD", "EMD", "Total", "pSM", "pLB", "pEMD",
              "pTotal", "x", "Resyn", "Rec", "norm", "cgalN", "jet", "/jet", "/bil", "MiB");
  struct Summary
  {
    long n;
    double total, paper, resynth;
  };
  std::vector<Summary> summary;
  for (std::size_t r = 0; r < sizeof(table1_rows) / sizeof(table1_rows[0]); ++r) {
    const Row& row = table1_rows[r];
    if (!row_ids.empty() && std::find(row_ids.begin(), row_ids.end(), long(r + 1)) == row_ids.end())
      continue;
    if (max_points > 0 && row.n > max_points)
      continue;
    auto res = run_in_child([&](FILE* out) {
      for (int i = 0; i < runs; ++i)
        table1_run(row, bilateral, out);
      std::fprintf(out, "peak_mib %.1f\nmaxrss_mib %.1f\n", peak_memory_mib(), maxrss_mib());
    });
    if (res.empty()) {
      std::printf("%-10s %7ld: FAILED\n", row.fig, row.n);
      continue;
    }
    auto m = [&](const char* key) { return res.count(key) ? median(res[key]) : std::nan(""); };
    const double total = m("total");
    std::printf("%-10s %7ld %3ld %3ld | %7.3f %7.3f %7.3f %7.3f %7.3f | %7.2f %7.2f %7.2f %7.2f | %6.1f %6.3f %6.3f %6.3f %6.3f | %6.3f %6.2f %6.2f | %6.0f\n",
                row.fig, row.n, row.imfs, row.k, m("sm"), m("lb"), m("lbd"), m("emd"), total,
                row.sm, row.lb, row.emd, row.total, row.total / total, m("resynth"), m("rec"),
                m("normals"), m("cgal_normals"), m("jet"), m("total_over_jet"), m("total_over_bilateral"),
                m("peak_mib"));
    if (m("imfs_found") < double(row.imfs))
      std::printf("           note: only %.0f of %ld IMFs extracted (too few extrema)\n", m("imfs_found"), row.imfs);
    summary.push_back({row.n, total, row.total, m("resynth")});
    if (row.n == 165954)
      std::printf("           stages of the chain at %ld (median s): compute(): kNN+frames %.3f, normals %.3f, "
                  "SM %.3f, L %.3f, L_D+signal %.3f, decomposition %.3f | first reconstruct (iterative) %.3f"
                  " | prepare_resynthesis (factorise, once) %.3f | re-synthesis %.3f\n"
                  "           CGAL peer of the normals: jet_estimate_normals + mst_orient_normals %.3f (of which MST %.3f)\n"
                  "           decomposition per IMF level (the first includes the envelope solver set-up): "
                  "%.3f, %.3f, %.3f\n",
                  row.n, m("st_geometry"), m("normals"), m("st_sm"), m("st_l"), m("st_ld"), m("emd"),
                  m("rec"), m("prepare"), m("resynth"), m("cgal_normals"), m("mst"), m("level1"), m("level2"),
                  m("level3"));
    std::fflush(stdout);
  }
  std::printf("\nTargets (Table 1):\n");
  for (const Summary& s : summary) {
    const double limit = s.paper / 50.0;
    std::printf("  %s  #P %7ld: Total %.3f s <= paper/50 = %.3f s (speed-up %.1fx)\n",
                pass_fail(s.total <= limit).c_str(), s.n, s.total, limit, s.paper / s.total);
    if (s.n == 165954)
      std::printf("  %s  #P %7ld: re-synthesis (synthesize + reconstruct, factorised) %.3f s <= 0.5 s\n",
                  pass_fail(s.resynth <= 0.5).c_str(), s.n, s.resynth);
  }
  return 0;
}

// ---------------------------------------------------------------------------
// Scaling: 1-IMF denoising with emd_smooth_point_set (k = 15) against jet smoothing.

static void scaling_run(std::size_t n, unsigned k, FILE* out)
{
  const Cloud cloud = make_cad_cloud(n, 777u + unsigned(n));
  std::vector<Point> pts = cloud.points;
  double t = now();
  CGAL::emd_smooth_point_set<Tag>(pts, k, EMD::parameters::number_of_imfs(1));
  std::fprintf(out, "emd %.6f\n", now() - t);
  std::fprintf(out, "peak_after_emd_mib %.1f\n", peak_memory_mib());
  std::vector<Point> jet = cloud.points;
  t = now();
  CGAL::jet_smooth_point_set<Tag>(jet, k);
  std::fprintf(out, "jet %.6f\n", now() - t);
  std::fflush(out);
}

static double slope(const std::vector<double>& x, const std::vector<double>& y)
{
  const std::size_t m = x.size();
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < m; ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= double(m);
  my /= double(m);
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < m; ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
  }
  return sxy / sxx;
}

static int scaling_main(int runs, int large_runs, std::vector<long> sizes, long max_points)
{
  const unsigned k = 15;
  const double mem_limit_mib = 16.0 * 1024, time_limit_s = 600;
  std::printf("\nScaling: emd_smooth_point_set<Parallel_tag>(k = 15, number_of_imfs = 1), includes "
              "its normals (jet fit + spanning tree), decomposition and reconstruction; jet = CGAL::jet_smooth_point_set "
              "(k = 15) on the same cloud in the same child; median of %d runs; each size in its own "
              "child process (sizes above 250k: %d run(s), --large-runs); MiB = peak resident memory of the child (VmHWM, after the EMD run)\n\n",
              runs, large_runs);
  std::printf("%9s | %9s %9s %7s | %9s\n", "#P", "EMD s", "jet s", "EMD/jet", "peak MiB");
  std::vector<double> lx, ly;
  std::map<long, double> time_at, jet_at, ratio_at, mem_at;
  std::sort(sizes.begin(), sizes.end());
  for (long n : sizes) {
    if (max_points > 0 && n > max_points)
      continue;
    if (!lx.empty() && n > 250000) {
      // Extrapolate from the largest size measured so far: time with the exponent
      // measured so far (at least 1.3), memory linearly.
      const double n0 = std::exp(lx.back()), t0 = std::exp(ly.back());
      const double e = lx.size() >= 2 ? std::max(1.3, slope(lx, ly)) : 1.3;
      const double t_pred = t0 * std::pow(double(n) / n0, e); // one EMD run
      const double m_pred = mem_at[long(n0 + 0.5)] * double(n) / n0;
      std::printf("%9ld | predicted from %.0f: %.0f s per EMD run (exponent %.2f), %.0f MiB\n", n, n0,
                  t_pred, e, m_pred);
      if (m_pred > mem_limit_mib || t_pred > time_limit_s) {
        std::printf("%9ld | SKIPPED: predicted peak > 16 GiB or time > 10 min\n", n);
        continue;
      }
    }
    const int size_runs = n > 250000 ? large_runs : runs;
    auto res = run_in_child([&](FILE* out) {
      for (int i = 0; i < size_runs; ++i)
        scaling_run(std::size_t(n), k, out);
      std::fprintf(out, "peak_mib %.1f\n", peak_memory_mib());
    });
    if (res.empty()) {
      std::printf("%9ld | FAILED\n", n);
      continue;
    }
    std::vector<double> ratios;
    for (std::size_t i = 0; i < res["emd"].size() && i < res["jet"].size(); ++i)
      ratios.push_back(res["emd"][i] / res["jet"][i]);
    const double te = median(res["emd"]), tj = median(res["jet"]), mem = median(res["peak_after_emd_mib"]);
    std::printf("%9ld | %9.3f %9.3f %7.2f | %9.0f\n", n, te, tj, median(ratios), mem);
    std::fflush(stdout);
    lx.push_back(std::log(double(n)));
    ly.push_back(std::log(te));
    time_at[n] = te;
    jet_at[n] = tj;
    ratio_at[n] = median(ratios);
    mem_at[n] = mem;
  }
  if (lx.size() >= 2)
    std::printf("\nGrowth exponent (least-squares slope of log time vs log n over %zu sizes): %.3f\n",
                lx.size(), slope(lx, ly));
  double e_100k_1m = std::nan("");
  if (time_at.count(100000) && time_at.count(1000000)) {
    e_100k_1m = std::log(time_at[1000000] / time_at[100000]) / std::log(10.0);
    std::printf("Growth exponent 100k -> 1M: %.3f\n", e_100k_1m);
  }
  std::printf("\nTargets (scaling):\n");
  if (ratio_at.count(100000))
    std::printf("  %s  100k: emd_smooth_point_set (1 IMF) %.3f s <= 10 x jet_smooth_point_set (%.3f s): ratio %.2f\n",
                pass_fail(ratio_at[100000] <= 10).c_str(), time_at[100000], jet_at[100000], ratio_at[100000]);
  if (time_at.count(1000000)) {
    std::printf("  %s  1M: 1-IMF denoising %.1f s <= 120 s\n", pass_fail(time_at[1000000] <= 120).c_str(),
                time_at[1000000]);
    std::printf("  %s  1M: peak memory %.0f MiB <= 12 GB (11444 MiB)\n",
                pass_fail(mem_at[1000000] <= 12e9 / 1048576.0).c_str(), mem_at[1000000]);
    std::printf("  %s  growth 100k -> 1M: n^%.3f <= n^1.3\n", pass_fail(e_100k_1m <= 1.3).c_str(), e_100k_1m);
  } else {
    std::printf("  n/a   1M targets (time, memory, growth 100k -> 1M): 1M not measured\n");
  }
  return 0;
}

// ---------------------------------------------------------------------------

int main(int argc, char** argv)
{
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  int runs = 3, large_runs = 1;
  bool scaling = false, bilateral = true;
  std::vector<long> rows, sizes = {25000, 100000, 250000, 1000000};
  long max_points = 0;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--runs" && a + 1 < argc)
      runs = std::max(1, std::atoi(argv[++a]));
    else if (arg == "--large-runs" && a + 1 < argc)
      large_runs = std::max(1, std::atoi(argv[++a]));
    else if (arg == "--rows" && a + 1 < argc)
      rows = parse_list(argv[++a]);
    else if (arg == "--sizes" && a + 1 < argc)
      sizes = parse_list(argv[++a]);
    else if (arg == "--max-points" && a + 1 < argc)
      max_points = std::atol(argv[++a]);
    else if (arg == "--scaling")
      scaling = true;
    else if (arg == "--no-bilateral")
      bilateral = false;
    else {
      std::printf("usage: %s [--runs N] [--rows 1,2,..] [--max-points P] [--no-bilateral]\n"
                  "       %s --scaling [--runs N] [--large-runs N] [--sizes n1,n2,..] [--max-points P]\n",
                  argv[0], argv[0]);
      return arg == "--help" || arg == "-h" ? 0 : 1;
    }
  }
  const char* obt = std::getenv("OPENBLAS_NUM_THREADS");
  std::printf("OPENBLAS_NUM_THREADS=%s, OpenBLAS threads %d (0: OpenBLAS not loaded), hardware threads %ld\n",
              obt ? obt : "(unset)", EMD::internal::openblas_threads(), sysconf(_SC_NPROCESSORS_ONLN));
  for (const std::string& lib : loaded_blas())
    std::printf("loaded: %s\n", lib.c_str());
  std::printf("solver kernels: %s\n", EMD::internal::has_avx2_fma() ? "AVX2 + FMA build, chosen at run time" : "the build of this program's compiler flags (no run-time choice)");
  return scaling ? scaling_main(runs, large_runs, sizes, max_points) : table1_main(runs, rows, max_points, bilateral);
}
