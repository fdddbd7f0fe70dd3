// SPDX-License-Identifier: GPL-3.0-or-later
//
// emd_smooth_point_set_in_tiles() against the untiled emd_smooth_point_set() on the
// same noisy cloud (the fillet-and-chamfer part of the denoising benchmark, σ = 0.5 h):
// the difference (RMS and largest, in units of h; overall and for the points within
// 2 h of a cell border) for several halo widths, the distance of both to the exact
// surface, time and peak memory. Last row: the untiled run on the cloud moved by a
// fraction of h and back, against the untiled run: the floor set by rounding alone. Each run is in its own child process (fork), so that
// the peak memory (VmHWM) is the run's.
//
//   tiles [--points N] [--tile-size T] [--halos 4,8,16,32] [--noise-level-in-h S]
//         [--scale-only] [--sizes 1000000,4000000]
//
// --noise-level-in-h S passes noise_level(S h) to both, to separate the per-tile noise
// estimate from the halo's effect. --scale-only runs only the tiled path at the given
// sizes (time and peak memory).

#include "EMD_test_cad_shapes.h"

#include <CGAL/Simple_cartesian.h>
#include <CGAL/emd_smooth_point_set.h>
#include <CGAL/emd_smooth_point_set_in_tiles.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

typedef CGAL::Simple_cartesian<double> K;
typedef K::Point_3 Point;
typedef K::Vector_3 Vector;
namespace EMD = CGAL::Point_set_EMD_3;
namespace cad = EMD_test::cad;
typedef CGAL::Parallel_if_available_tag Tag;

static double peak_mib()
{
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0)
      return std::stod(line.substr(6)) / 1024.0;
  return 0;
}

static std::vector<double> parse_list(const std::string& s)
{
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    v.push_back(std::atof(item.c_str()));
  return v;
}

static std::vector<Point> noisy_part(std::size_t n, double& h)
{
  const cad::Shape part = cad::fillet_chamfer_part();
  h = part.spacing(n);
  std::vector<cad::V3> v, nv;
  part.sample(n, 4242, v, nv);
  EMD_test::Random rng(31);
  std::vector<Point> p;
  p.reserve(n);
  for (const cad::V3& q : v)
    p.emplace_back(q.x() + rng.gaussian(0.5 * h), q.y() + rng.gaussian(0.5 * h), q.z() + rng.gaussian(0.5 * h));
  return p;
}

// Runs `job` in a child process that writes its points to `path`; returns seconds and
// peak MiB (negative on failure).
template <class Job>
static std::pair<double, double> in_child(const std::string& path, Job job)
{
  int fd[2];
  if (pipe(fd) != 0)
    return {-1, -1};
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<Point> p = job();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double m = peak_mib();
    if (!path.empty()) {
      std::ofstream out(path, std::ios::binary);
      out.write(reinterpret_cast<const char*>(p.data()), std::streamsize(p.size() * sizeof(Point)));
    }
    double r[2] = {s, m};
    if (write(fd[1], r, sizeof(r)) != ssize_t(sizeof(r)))
      _exit(1);
    _exit(0);
  }
  close(fd[1]);
  double r[2] = {-1, -1};
  const bool ok = read(fd[0], r, sizeof(r)) == ssize_t(sizeof(r));
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (!ok || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    return {-1, -1};
  return {r[0], r[1]};
}

static std::vector<Point> read_points_file(const std::string& path, std::size_t n)
{
  std::vector<Point> p(n);
  std::ifstream in(path, std::ios::binary);
  in.read(reinterpret_cast<char*>(p.data()), std::streamsize(n * sizeof(Point)));
  return p;
}

int main(int argc, char** argv)
{
  std::size_t n = 1000000, tile = 100000;
  std::vector<double> halos = {4, 8, 16, 32}, sizes;
  double noise_in_h = 0;
  bool scale_only = false;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--points" && a + 1 < argc)
      n = std::size_t(std::atof(argv[++a]));
    else if (arg == "--tile-size" && a + 1 < argc)
      tile = std::size_t(std::atof(argv[++a]));
    else if (arg == "--halos" && a + 1 < argc)
      halos = parse_list(argv[++a]);
    else if (arg == "--noise-level-in-h" && a + 1 < argc)
      noise_in_h = std::atof(argv[++a]);
    else if (arg == "--sizes" && a + 1 < argc)
      sizes = parse_list(argv[++a]);
    else if (arg == "--scale-only")
      scale_only = true;
    else {
      std::printf("usage: %s [--points N] [--tile-size T] [--halos h1,h2,..] [--noise-level-in-h S] "
                  "[--scale-only --sizes n1,n2,..]\n",
                  argv[0]);
      return arg == "--help" ? 0 : 1;
    }
  }
  const unsigned int k = 15;
  if (scale_only) {
    std::printf("Tiled denoising (k = 15, tile_size %zu, default halo), fillet part, sigma = 0.5 h\n", tile);
    std::printf("%10s | %9s %9s | %10s\n", "points", "seconds", "s / 1M", "peak MiB");
    for (double s : sizes) {
      const std::size_t m = std::size_t(s);
      const auto r = in_child("", [&] {
        double h = 0;
        std::vector<Point> p = noisy_part(m, h);
        CGAL::emd_smooth_point_set_in_tiles<Tag>(p, k, EMD::parameters::tile_size(tile));
        return std::vector<Point>();
      });
      std::printf("%10zu | %9.1f %9.1f | %10.0f\n", m, r.first, r.first / (double(m) / 1e6), r.second);
      std::fflush(stdout);
    }
    return 0;
  }
  double h = 0;
  const std::vector<Point> noisy = noisy_part(n, h);
  const cad::Shape part = cad::fillet_chamfer_part();
  auto rms_to_surface = [&](const std::vector<Point>& p) {
    double s = 0, sb = 0;
    std::size_t nb = 0;
    for (const Point& q : p) {
      const cad::V3 v(q.x(), q.y(), q.z());
      const double d2 = std::pow(part.distance(v), 2);
      s += d2;
      if (part.feature_distance(v) < 2 * h) {
        sb += d2;
        ++nb;
      }
    }
    return std::make_pair(std::sqrt(s / double(p.size())) / h, std::sqrt(sb / double(std::max<std::size_t>(nb, 1))) / h);
  };
  std::printf("Tiles: %zu points of the fillet part, sigma = 0.5 h, k = 15, tile_size %zu%s\n", n, tile,
              noise_in_h > 0 ? " (noise_level given to both)" : "");
  const std::string base = "/tmp/emd_tiles_untiled.bin";
  const auto ru = in_child(base, [&] {
    std::vector<Point> p = noisy;
    if (noise_in_h > 0)
      CGAL::emd_smooth_point_set<Tag>(p, k, EMD::parameters::noise_level(noise_in_h * h));
    else
      CGAL::emd_smooth_point_set<Tag>(p, k);
    return p;
  });
  const std::vector<Point> whole = read_points_file(base, n);
  const auto eu = rms_to_surface(whole);
  std::printf("untiled: %.1f s, peak %.0f MiB; RMS to the surface / h %.4f | edges %.4f\n", ru.first, ru.second,
              eu.first, eu.second);
  // points near a cell border: in the halo of another tile at the smallest halo (2 h)
  std::vector<char> near_border(n, 0);
  {
    std::vector<EMD::internal::Vec3> v;
    for (const Point& q : noisy) v.emplace_back(q.x(), q.y(), q.z());
    for (const EMD::internal::Tile& t : EMD::internal::make_tiles(v, tile, 2 * h))
      for (std::size_t a = 0; a < t.points.size(); ++a)
        if (!t.own[a]) near_border[t.points[a]] = 1;
  }
  std::printf("%8s | %9s %9s | %9s %9s | %9s %9s | %7s %9s\n", "halo / h", "RMS diff", "max diff", "border RMS",
              "border max", "to surf.", "edges", "seconds", "peak MiB");
  const auto compare = [&](const std::string& label, const std::string& path, std::pair<double, double> run) {
    const std::vector<Point> other = read_points_file(path, n);
    double s = 0, mx = 0, sb = 0, mb = 0;
    std::size_t nb = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double d2 = CGAL::squared_distance(whole[i], other[i]);
      s += d2;
      mx = std::max(mx, d2);
      if (near_border[i]) {
        sb += d2;
        mb = std::max(mb, d2);
        ++nb;
      }
    }
    const auto et = rms_to_surface(other);
    std::printf("%8s | %9.4f %9.4f | %9.4f %9.4f | %9.4f %9.4f | %7.1f %9.0f\n", label.c_str(),
                std::sqrt(s / double(n)) / h, std::sqrt(mx) / h, std::sqrt(sb / double(std::max<std::size_t>(nb, 1))) / h,
                std::sqrt(mb) / h, et.first, et.second, run.first, run.second);
    std::fflush(stdout);
  };
  const std::string path = "/tmp/emd_tiles_tiled.bin";
  for (double halo : halos) {
    const auto rt = in_child(path, [&] {
      std::vector<Point> p = noisy;
      auto np = EMD::parameters::tile_size(tile, EMD::parameters::halo_width(halo * h));
      if (noise_in_h > 0)
        CGAL::emd_smooth_point_set_in_tiles<Tag>(p, k, EMD::parameters::noise_level(noise_in_h * h, np));
      else
        CGAL::emd_smooth_point_set_in_tiles<Tag>(p, k, np);
      return p;
    });
    char label[32];
    std::snprintf(label, sizeof(label), "%.0f", halo);
    compare(label, path, rt);
  }
  // The floor: the untiled run's own sensitivity to rounding. The same cloud moved by a
  // fraction of h and back changes only the last bits of the coordinates (the local
  // origin moves with it); the discrete choices at the edges (the snapping) amplify that.
  const auto rm = in_child(path, [&] {
    std::vector<Point> p = noisy;
    const Vector t(0.37 * h, 0.21 * h, 0.13 * h);
    for (Point& q : p) q = q + t;
    if (noise_in_h > 0)
      CGAL::emd_smooth_point_set<Tag>(p, k, EMD::parameters::noise_level(noise_in_h * h));
    else
      CGAL::emd_smooth_point_set<Tag>(p, k);
    for (Point& q : p) q = q - t;
    return p;
  });
  compare("moved", path, rm);
  std::printf("(moved: untiled, on the cloud moved by (0.37, 0.21, 0.13) h and back: the floor of the differences)\n");
  return 0;
}
