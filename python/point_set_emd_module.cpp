// SPDX-License-Identifier: GPL-3.0-or-later
//
// Python bindings of the package's public functions (module point_set_emd): NumPy
// arrays in and out, the GIL released while computing, the package's exceptions
// turned into ValueError and ArithmeticError.

#include <CGAL/emd_decompose_point_set.h>
#include <CGAL/emd_detect_feature_points.h>
#include <CGAL/emd_enhance_point_set.h>
#include <CGAL/emd_smooth_point_set.h>
#include <CGAL/emd_smooth_point_set_in_tiles.h>

#include <CGAL/Point_set_EMD_3/internal/tiles.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/property_map.h>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace py = pybind11;
namespace EMD = CGAL::Point_set_EMD_3;

namespace {

typedef CGAL::Simple_cartesian<double> Kernel;
typedef Kernel::Point_3 Point;
typedef Kernel::Vector_3 Vector;
typedef CGAL::Parallel_if_available_tag Tag;
typedef py::array_t<double, py::array::c_style | py::array::forcecast> Array;

struct Cancelled : std::exception
{
  const char* what() const noexcept override { return "cancelled by the callback"; }
};

std::vector<Point> read_points(const Array& a, const char* what = "points")
{
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw EMD::Invalid_input(std::string(what) + " must be an (n, 3) array");
  const auto r = a.unchecked<2>();
  std::vector<Point> p;
  p.reserve(std::size_t(a.shape(0)));
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    p.emplace_back(r(i, 0), r(i, 1), r(i, 2));
  return p;
}

Array to_array(const std::vector<Point>& p)
{
  Array a({py::ssize_t(p.size()), py::ssize_t(3)});
  auto w = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int c = 0; c < 3; ++c)
      w(py::ssize_t(i), c) = p[i][c];
  return a;
}

py::array_t<double> to_array(const std::vector<double>& v)
{
  py::array_t<double> a(py::ssize_t(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

/// The keyword arguments of a call: each one read at most once, and any left over
/// reported, so that a misspelt name is not silently ignored.
class Keywords
{
public:
  explicit Keywords(const py::kwargs& kw) : m_kw(kw) {}

  template <typename T>
  std::optional<T> get(const char* name)
  {
    m_used.insert(name);
    if (!m_kw.contains(name) || m_kw[name].is_none())
      return std::nullopt;
    try {
      return m_kw[name].cast<T>();
    } catch (const py::cast_error&) {
      throw py::type_error(std::string("keyword argument '") + name + "' has the wrong type (" +
                           std::string(py::str(py::type::handle_of(m_kw[name]).attr("__name__"))) + ")");
    }
  }
  void check_all_used(const char* function) const
  {
    for (const auto& item : m_kw) {
      const std::string name = py::str(item.first);
      if (!m_used.count(name))
        throw py::type_error(std::string(function) + "() got an unexpected keyword argument '" + name + "'");
    }
  }

private:
  const py::kwargs& m_kw;
  std::set<std::string> m_used;
};

/// The user's callback as the package's: called with the GIL, through a pointer so
/// that the package may copy it without the GIL.
std::function<bool(double)> wrap_callback(const std::optional<py::function>& f)
{
  if (!f)
    return std::function<bool(double)>();
  const py::function* p = &*f;
  return [p](double x) {
    py::gil_scoped_acquire gil;
    const py::object r = (*p)(x);
    return r.is_none() || py::bool_(r).cast<bool>(); // only a false value cancels, not None
  };
}

void require(bool done)
{
  if (!done)
    throw Cancelled();
}

Array smooth(const Array& points, unsigned int k, const py::kwargs& kwargs)
{
  Keywords kw(kwargs);
  std::vector<Point> p = read_points(points);
  const std::size_t imfs = kw.get<std::size_t>("number_of_imfs").value_or(3);
  const std::optional<std::size_t> passes = kw.get<std::size_t>("number_of_passes");
  const std::optional<double> tau = kw.get<double>("tau");
  const std::optional<double> noise = kw.get<double>("noise_level");
  const double filter_angle = kw.get<double>("normal_filter_angle").value_or(0.0); // 0: the default
  const std::optional<Array> normals = kw.get<Array>("normals");
  const std::optional<py::function> callback = kw.get<py::function>("callback");
  kw.check_all_used("smooth");
  std::vector<Vector> n;
  if (normals) {
    for (const Point& q : read_points(*normals, "normals"))
      n.emplace_back(q.x(), q.y(), q.z());
    if (n.size() != p.size())
      throw EMD::Invalid_input("normals must have as many rows as points");
  }
  const std::function<bool(double)> cb = wrap_callback(callback);
  bool done = false;
  {
    py::gil_scoped_release release;
    // tau: the function's own default (0.25 with the feature-aware operator) unless given
    auto base = EMD::parameters::normal_filter_angle(
      filter_angle, EMD::parameters::number_of_imfs(imfs, CGAL::parameters::callback(cb)));
    // number_of_passes only when given: given, it turns off the heavy-noise fourth pass
    const auto with_passes = [&](const auto& go, const auto& np) {
      return passes ? go(EMD::parameters::number_of_passes(*passes, np)) : go(np);
    };
    const auto run = [&](const auto& np) {
      if (noise)
        return CGAL::emd_smooth_point_set<Tag>(p, k, EMD::parameters::noise_level(*noise, np));
      return CGAL::emd_smooth_point_set<Tag>(p, k, np);
    };
    const auto with_tau = [&](const auto& np) { return tau ? run(EMD::parameters::tau(*tau, np)) : run(np); };
    if (normals) {
      std::vector<std::pair<Point, Vector>> pn;
      for (std::size_t i = 0; i < p.size(); ++i)
        pn.emplace_back(p[i], n[i]);
      auto np = base.point_map(CGAL::First_of_pair_property_map<std::pair<Point, Vector>>())
                  .normal_map(CGAL::Second_of_pair_property_map<std::pair<Point, Vector>>());
      const auto run_pn = [&](const auto& q) {
        if (noise)
          return CGAL::emd_smooth_point_set<Tag>(pn, k, EMD::parameters::noise_level(*noise, q));
        return CGAL::emd_smooth_point_set<Tag>(pn, k, q);
      };
      done = with_passes([&](const auto& q) { return tau ? run_pn(EMD::parameters::tau(*tau, q)) : run_pn(q); }, np);
      if (done)
        for (std::size_t i = 0; i < p.size(); ++i)
          p[i] = pn[i].first;
    } else {
      done = with_passes(with_tau, base);
    }
  }
  require(done);
  return to_array(p);
}

Array enhance(const Array& points, unsigned int k, const std::vector<double>& phi, const py::kwargs& kwargs)
{
  Keywords kw(kwargs);
  std::vector<Point> p = read_points(points);
  const std::size_t imfs = kw.get<std::size_t>("number_of_imfs").value_or(phi.size());
  const std::optional<py::function> callback = kw.get<py::function>("callback");
  kw.check_all_used("enhance");
  const std::function<bool(double)> cb = wrap_callback(callback);
  bool done = false;
  {
    py::gil_scoped_release release;
    done = CGAL::emd_enhance_point_set<Tag>(
      p, k, EMD::parameters::scaling_coefficients(phi, EMD::parameters::number_of_imfs(imfs, CGAL::parameters::callback(cb))));
  }
  require(done);
  return to_array(p);
}

py::dict decompose(const Array& points, unsigned int k, const py::kwargs& kwargs)
{
  Keywords kw(kwargs);
  const std::vector<Point> p = read_points(points);
  const std::size_t imfs = kw.get<std::size_t>("number_of_imfs").value_or(3);
  const bool feature_aware = kw.get<bool>("feature_aware_laplacian").value_or(false);
  const std::optional<py::function> callback = kw.get<py::function>("callback");
  kw.check_all_used("decompose");
  const std::function<bool(double)> cb = wrap_callback(callback);
  EMD::Point_set_mode_decomposition<Tag> d;
  bool done = false;
  {
    py::gil_scoped_release release;
    done = d.compute(p, k, EMD::parameters::number_of_imfs(imfs, EMD::parameters::feature_aware_laplacian(feature_aware, CGAL::parameters::callback(cb))));
  }
  require(done);
  py::array_t<double> h({py::ssize_t(d.number_of_imfs()), py::ssize_t(p.size())});
  for (std::size_t i = 0; i < d.number_of_imfs(); ++i) {
    const std::vector<double> v = d.imf(i);
    std::copy(v.begin(), v.end(), h.mutable_data() + i * p.size());
  }
  std::vector<Point> nrm;
  for (const auto& v : d.normals())
    nrm.emplace_back(v.x(), v.y(), v.z());
  py::dict out;
  out["signal"] = to_array(d.signal());
  out["imfs"] = h;
  out["residue"] = to_array(d.residue());
  out["structure_measure"] = to_array(d.structure_measure());
  out["normals"] = to_array(nrm);
  return out;
}

py::array_t<std::int64_t> detect_feature_points(const Array& points, unsigned int k, const py::kwargs& kwargs)
{
  Keywords kw(kwargs);
  const std::vector<Point> p = read_points(points);
  const std::size_t imfs = kw.get<std::size_t>("number_of_imfs").value_or(10);
  const std::size_t t = kw.get<std::size_t>("feature_threshold").value_or(std::min<std::size_t>(4, imfs));
  const double min_D = kw.get<double>("min_structure_measure").value_or(0.05);
  const std::optional<py::function> callback = kw.get<py::function>("callback");
  kw.check_all_used("detect_feature_points");
  const std::function<bool(double)> cb = wrap_callback(callback);
  std::vector<std::size_t> idx;
  bool done = false;
  {
    py::gil_scoped_release release;
    done = CGAL::emd_detect_feature_points<Tag>(
      p, k, std::back_inserter(idx),
      EMD::parameters::number_of_imfs(imfs, EMD::parameters::feature_threshold(t, EMD::parameters::min_structure_measure(min_D, CGAL::parameters::callback(cb)))));
  }
  require(done);
  py::array_t<std::int64_t> a(py::ssize_t(idx.size()));
  std::copy(idx.begin(), idx.end(), a.mutable_data());
  return a;
}

Array tiled_smooth(const Array& points, unsigned int k, const py::kwargs& kwargs)
{
  Keywords kw(kwargs);
  std::vector<Point> p = read_points(points);
  const std::size_t tile_size = kw.get<std::size_t>("tile_size").value_or(EMD::internal::default_tile_size);
  const std::optional<double> halo = kw.get<double>("halo_width");
  const std::optional<py::function> callback = kw.get<py::function>("callback");
  kw.check_all_used("tiled_smooth");
  const std::function<bool(double)> cb = wrap_callback(callback);
  bool done = false;
  {
    py::gil_scoped_release release;
    const auto np = EMD::parameters::tile_size(tile_size, CGAL::parameters::callback(cb));
    done = halo ? CGAL::emd_smooth_point_set_in_tiles<Tag>(p, k, EMD::parameters::halo_width(*halo, np))
                : CGAL::emd_smooth_point_set_in_tiles<Tag>(p, k, np);
  }
  require(done);
  return to_array(p);
}

/// The tiles of `CGAL::emd_smooth_point_set_in_tiles()` for these points: a list of
/// (indices of the tile's points with its halo, in the order it processes them, and
/// which of them are its own), for a driver that runs the tiles elsewhere.
py::list tile_plan(const Array& points, unsigned int k, const py::kwargs& kwargs)
{
  Keywords kw(kwargs);
  const std::vector<Point> p = read_points(points);
  const std::size_t tile_size = kw.get<std::size_t>("tile_size").value_or(EMD::internal::default_tile_size);
  const std::optional<double> halo = kw.get<double>("halo_width");
  kw.check_all_used("tile_plan");
  std::vector<EMD::internal::Tile> tiles;
  {
    py::gil_scoped_release release;
    EMD::internal::Local_points cloud = EMD::internal::read_points(p, CGAL::Identity_property_map<Point>());
    EMD::internal::check_point_set(cloud, k);
    // the checks and rules of emd_smooth_point_set_in_tiles()
    EMD::internal::count_parameter(EMD::parameters::tile_size(double(tile_size)), EMD::internal_np::tile_size, "tile_size",
                                   EMD::internal::default_tile_size, EMD::internal::least_tile_size(k),
                                   EMD::internal::largest_tile_size);
    const double halo_width =
      halo ? EMD::internal::optional_positive_parameter(EMD::parameters::halo_width(*halo), EMD::internal_np::halo_width, "halo_width")
           : 0.0;
    tiles = EMD::internal::plan_tiles(cloud.local, tile_size, halo_width);
  }
  py::list out;
  for (const EMD::internal::Tile& t : tiles) {
    py::array_t<std::int64_t> idx(py::ssize_t(t.points.size()));
    std::copy(t.points.begin(), t.points.end(), idx.mutable_data());
    py::array_t<bool> own(py::ssize_t(t.own.size()));
    for (std::size_t a = 0; a < t.own.size(); ++a)
      own.mutable_data()[a] = t.own[a] != 0;
    out.append(py::make_tuple(idx, own));
  }
  return out;
}

/// One tile of `tile_plan()`, denoised as `CGAL::emd_smooth_point_set_in_tiles()`
/// denoises it (sequentially, the defaults), so that a driver gets its result bitwise.
Array smooth_tile(const Array& points, unsigned int k)
{
  std::vector<Point> p = read_points(points);
  bool done = false;
  {
    py::gil_scoped_release release;
    done = CGAL::emd_smooth_point_set<CGAL::Sequential_tag>(p, k);
  }
  require(done);
  return to_array(p);
}

} // namespace

PYBIND11_MODULE(_point_set_emd, m)
{
  m.doc() = "Feature-preserving empirical mode decomposition of point clouds (CGAL Point_set_EMD_3)";
  static py::exception<Cancelled> cancelled(m, "Cancelled");
  py::register_exception_translator([](std::exception_ptr e) {
    try {
      if (e)
        std::rethrow_exception(e);
    } catch (const Cancelled& x) {
      cancelled(x.what());
    } catch (const EMD::Invalid_input& x) {
      PyErr_SetString(PyExc_ValueError, x.what());
    } catch (const EMD::Numerical_failure& x) {
      PyErr_SetString(PyExc_ArithmeticError, x.what());
    }
  });
  m.def("smooth", &smooth, py::arg("points"), py::arg("k") = 15,
        "Denoises the points, keeping sharp edges (CGAL::emd_smooth_point_set). Keywords: "
        "number_of_imfs (3), number_of_passes (3, or 4 under heavy noise), tau, noise_level, "
        "normal_filter_angle (degrees; 0: from the normals' scatter), normals ((n, 3) oriented), callback.");
  m.def("enhance", &enhance, py::arg("points"), py::arg("k"), py::arg("phi"),
        "Scales IMF i by phi[i] and rebuilds the points (CGAL::emd_enhance_point_set). "
        "Keywords: number_of_imfs (len(phi)), callback.");
  m.def("decompose", &decompose, py::arg("points"), py::arg("k"),
        "Decomposes the Laplacian signal: a dict of signal (n), imfs (d, n), residue (n), "
        "structure_measure (n) and normals (n, 3). Keywords: number_of_imfs (3), "
        "feature_aware_laplacian (False), callback.");
  m.def("detect_feature_points", &detect_feature_points, py::arg("points"), py::arg("k"),
        "Indices of the feature points (CGAL::emd_detect_feature_points). Keywords: "
        "number_of_imfs (10), feature_threshold (4, or number_of_imfs if smaller), min_structure_measure (0.05), callback.");
  m.def("tiled_smooth", &tiled_smooth, py::arg("points"), py::arg("k") = 15,
        "smooth() in spatial tiles with halos (CGAL::emd_smooth_point_set_in_tiles). "
        "Keywords: tile_size (250000), halo_width (16 spacings), callback (called from the "
        "worker threads, one call at a time).");
  m.def("tile_plan", &tile_plan, py::arg("points"), py::arg("k") = 15,
        "The tiles of tiled_smooth(): a list of (indices, own) arrays, the indices of each tile's "
        "points with its halo and which are its own. Keywords: tile_size, halo_width.");
  m.def("smooth_tile", &smooth_tile, py::arg("points"), py::arg("k") = 15,
        "One tile of tile_plan() denoised as tiled_smooth() denoises it.");
}
