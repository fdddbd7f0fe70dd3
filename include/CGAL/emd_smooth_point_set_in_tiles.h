// SPDX-License-Identifier: GPL-3.0-or-later
//
// Feature-preserving denoising of a large point set, tile by tile: the solvers hold
// one tile and its halo at a time, so the peak memory follows the tile size, not the
// size of the cloud.

#ifndef CGAL_EMD_SMOOTH_POINT_SET_IN_TILES_H
#define CGAL_EMD_SMOOTH_POINT_SET_IN_TILES_H

#include <CGAL/emd_smooth_point_set.h>
#include <CGAL/Point_set_EMD_3/exceptions.h>
#include <CGAL/Point_set_EMD_3/parameters.h>
#include <CGAL/Point_set_EMD_3/internal/concurrency.h>
#include <CGAL/Point_set_EMD_3/internal/named_parameters.h>
#include <CGAL/Point_set_EMD_3/internal/point_cloud.h>
#include <CGAL/Point_set_EMD_3/internal/tiles.h>

#include <CGAL/Named_function_parameters.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/boost/graph/named_params_helper.h>
#include <CGAL/property_map.h>
#include <CGAL/tags.h>

#include <atomic>
#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <type_traits>
#include <vector>

namespace CGAL {

/**
   \ingroup PkgPointSetEMD3Ref

   Denoises `points` in place like `CGAL::emd_smooth_point_set()`, one spatial tile at a
   time, for clouds too large for one set of solves. The cloud is cut by median planes
   into cells of at most `tile_size` points; each cell is denoised together with the
   points within `halo_width` of it (its halo), on their own, and only the cell's own
   points keep their new positions. Tiles run concurrently with `CGAL::Parallel_tag`
   (each tile is then denoised sequentially); the result does not depend on the tag.
   A cloud of at most `tile_size` points is denoised in one piece, bitwise as
   `CGAL::emd_smooth_point_set()` does.

   The result is as close to the true surface as the untiled one, but not equal to it:
   each tile takes the statistics of a pass (the spacing, the noise level, the scale of μ
   and τ, the medians behind the shock filter's floor and the normals' filter) over its
   own points and halo, and decides for itself whether the noise is heavy enough for a
   fourth pass (`number_of_passes`), so tiles of a cloud near that threshold may run 3 and
   4 passes side by side. With tiles of 250,000 points the difference is about 0.016 h RMS
   at 1M points at σ = 0.5 h, everywhere alike (benchmark/README.md, "Tiles (`tiles`,
   issue 22)"); a halo over the whole cloud gives bitwise the untiled result.

   \tparam ConcurrencyTag `CGAL::Sequential_tag` or `CGAL::Parallel_tag`.
   \tparam PointRange a model of `Range`; the value type of its iterator is the key type
           of the property maps.

   \param points the points, relocated in place.
   \param k the number of nearest neighbours (at least 2).
   \param np an optional sequence of \ref bgl_namedparameters "Named Parameters" among the
          ones listed below, and every named parameter of `CGAL::emd_smooth_point_set()`,
          passed on to the denoising of every tile.

   \cgalNamedParamsBegin
     \cgalParamNBegin{tile_size}
       \cgalParamDescription{the largest number of own points of a tile
                             (`CGAL::Point_set_EMD_3::parameters::tile_size()`)}
       \cgalParamType{a whole number, at least 1000 and at least 4 (k + 1)}
       \cgalParamDefault{250000}
       \cgalParamExtra{The peak memory grows with the tile size and the number of tiles
                       run at once (one per core with `CGAL::Parallel_tag`): about 0.8 GB
                       per tile of 250,000 points and its halo.}
     \cgalParamNEnd
     \cgalParamNBegin{halo_width}
       \cgalParamDescription{how far around its cell a tile reaches, a length
                             (`CGAL::Point_set_EMD_3::parameters::halo_width()`)}
       \cgalParamType{`double`, finite and positive}
       \cgalParamDefault{16 h, with h the mean distance between nearest neighbours
                         (estimated on a sample of 20,000 points); wider halos cost time and
                         did not bring the result closer to the untiled one}
     \cgalParamNEnd
     \cgalParamNBegin{point_map}
       \cgalParamDescription{a property map associating points to the elements of the point range `points`}
       \cgalParamType{a model of `ReadWritePropertyMap` whose key type is the value type of the
                      iterator of `PointRange` and whose value type is a point type with `x()`,
                      `y()` and `z()` and a constructor from three `double`}
       \cgalParamDefault{`CGAL::Identity_property_map` of the value type of `PointRange`}
     \cgalParamNEnd
     \cgalParamNBegin{normal_map}
       \cgalParamDescription{the points' normals, read once and passed on to each tile
                             (see `CGAL::emd_smooth_point_set()`)}
       \cgalParamType{a model of `ReadablePropertyMap` whose key type is the value type of
                      the iterator of `PointRange` and whose value type is a vector type with
                      `x()`, `y()` and `z()`}
       \cgalParamDefault{none: the normals are estimated in every tile}
     \cgalParamNEnd
     \cgalParamNBegin{callback}
       \cgalParamDescription{a mechanism to get feedback on the advancement of the algorithm
                             while it's running and to interrupt it if needed}
       \cgalParamType{an instance of `std::function<bool(double)>`}
       \cgalParamDefault{unused}
       \cgalParamExtra{It is called with the advancement in [0, 1], one call at a time but,
                       with `CGAL::Parallel_tag`, from the threads that run the tiles. If it
                       returns `false`, the tiles stop, the function returns `false` and no
                       point is moved.}
     \cgalParamNEnd
   \cgalNamedParamsEnd

   \return `false` if the callback cancelled the denoising; `true` otherwise.

   \throw CGAL::Point_set_EMD_3::Invalid_input, before any point is moved, for the input
          errors of `CGAL::emd_smooth_point_set()` on the whole cloud, a `tile_size` or
          `halo_width` out of range, or a tile that its own denoising rejects (the message
          names the tile).
   \throw CGAL::Point_set_EMD_3::Numerical_failure if a solver fails in a tile; no point
          is moved.
*/
template <typename ConcurrencyTag, typename PointRange,
          typename NamedParameters = parameters::Default_named_parameters>
bool emd_smooth_point_set_in_tiles(PointRange& points, unsigned int k,
                                   const NamedParameters& np = parameters::default_values())
{
  CGAL_POINT_SET_EMD_3_CHECK_CONCURRENCY_TAG(ConcurrencyTag);
  namespace EMD = Point_set_EMD_3;
  using CGAL::parameters::get_parameter;
  using CGAL::parameters::is_default_parameter;
  typedef Point_set_processing_3_np_helper<PointRange, NamedParameters> NP_helper;
  typedef typename NP_helper::Point_map Point_map;
  typedef typename boost::property_traits<Point_map>::value_type Point;
  typedef CGAL::Simple_cartesian<double>::Point_3 Tile_point;
  typedef CGAL::Simple_cartesian<double>::Vector_3 Tile_vector;
  const Point_map point_map = NP_helper::get_point_map(points, np);

  // The whole cloud is checked first: nothing is computed on bad input.
  EMD::internal::Local_points cloud = EMD::internal::read_points(points, point_map);
  EMD::internal::check_point_set(cloud, k);
  const std::size_t tile_size =
    EMD::internal::count_parameter(np, EMD::internal_np::tile_size, "tile_size", EMD::internal::default_tile_size,
                                   EMD::internal::least_tile_size(k), EMD::internal::largest_tile_size);
  const double halo = EMD::internal::optional_positive_parameter(np, EMD::internal_np::halo_width, "halo_width");
  if (cloud.size() <= tile_size)
    return emd_smooth_point_set<ConcurrencyTag>(points, k, np);
  const std::vector<EMD::internal::Tile> tiles = EMD::internal::plan_tiles(cloud.local, tile_size, halo);
  std::vector<EMD::internal::Vec3>().swap(cloud.local);

  // The points as they are read (not re-centred: one tile must be the untiled call),
  // the user's normals if any, and the results, all in the input's order.
  std::vector<Tile_point> input;
  input.reserve(points.size());
  for (const auto& item : points) {
    const Point& q = get(point_map, item);
    input.emplace_back(double(q.x()), double(q.y()), double(q.z()));
  }
  std::vector<Tile_vector> normals;
  constexpr bool has_normals = !is_default_parameter<NamedParameters, CGAL::internal_np::normal_t>::value;
  if constexpr (has_normals) {
    const auto user_normals = get_parameter(np, CGAL::internal_np::normal_map);
    normals.reserve(points.size());
    for (const auto& item : points) {
      const auto& v = get(user_normals, item);
      normals.emplace_back(double(v.x()), double(v.y()), double(v.z()));
    }
  }
  std::vector<Tile_point> output(input.size());

  // Progress over all tiles, weighted by their sizes; the user's callback is called one
  // call at a time, and its `false` stops every tile.
  const std::function<bool(double)> callback = EMD::internal::callback_parameter(np);
  std::size_t total = 0;
  for (const EMD::internal::Tile& tile : tiles)
    total += tile.points.size();
  std::mutex callback_mutex;
  std::atomic<bool> cancelled(false);
  std::vector<double> tile_progress(tiles.size(), 0.0);
  auto report = [&](std::size_t t, double x) {
    if (cancelled.load())
      return false;
    if (!callback)
      return true;
    std::lock_guard<std::mutex> lock(callback_mutex);
    tile_progress[t] = x;
    double done = 0;
    for (std::size_t u = 0; u < tiles.size(); ++u)
      done += tile_progress[u] * double(tiles[u].points.size());
    if (!callback(std::min(1.0, done / double(total))))
      cancelled.store(true);
    return !cancelled.load();
  };

  // The first failure, with the tile it came from; the other tiles then stop.
  std::mutex error_mutex;
  std::exception_ptr error;
  auto keep_first_error = [&](std::exception_ptr e) {
    std::lock_guard<std::mutex> lock(error_mutex);
    if (!error)
      error = e;
    cancelled.store(true);
  };
  auto tile_name = [&](std::size_t t) {
    return "tile " + std::to_string(t) + " of " + std::to_string(tiles.size());
  };
  auto run_tile = [&](std::size_t t) {
    if (cancelled.load())
      return;
    const EMD::internal::Tile& tile = tiles[t];
    std::vector<Tile_point> tile_points;
    tile_points.reserve(tile.points.size());
    for (std::size_t i : tile.points)
      tile_points.push_back(input[i]);
    const std::function<bool(double)> tile_callback = [&report, t](double x) { return report(t, x); };
    std::vector<std::size_t> tile_range(tile_points.size()); // the keys of the tile's maps
    for (std::size_t a = 0; a < tile_range.size(); ++a)
      tile_range[a] = a;
    auto tile_map = CGAL::make_property_map(tile_points);
    // The tile's point map and callback go first in the chain, so they are found
    // before the user's; every other parameter is the user's.
    const CGAL::Named_function_parameters<std::function<bool(double)>, CGAL::internal_np::callback_t, NamedParameters>
      with_callback(tile_callback, np);
    const CGAL::Named_function_parameters<decltype(tile_map), CGAL::internal_np::point_t, decltype(with_callback)>
      with_map(tile_map, with_callback);
    bool done = false;
    try {
      if constexpr (has_normals) {
        std::vector<Tile_vector> tile_normals;
        tile_normals.reserve(tile.points.size());
        for (std::size_t i : tile.points)
          tile_normals.push_back(normals[i]);
        done = emd_smooth_point_set<CGAL::Sequential_tag>(tile_range, k,
                                                          with_map.normal_map(CGAL::make_property_map(tile_normals)));
      } else {
        done = emd_smooth_point_set<CGAL::Sequential_tag>(tile_range, k, with_map);
      }
    } catch (const EMD::Invalid_input& e) {
      keep_first_error(std::make_exception_ptr(EMD::Invalid_input(
        tile_name(t) + " (" + std::to_string(tile.points.size()) + " points with its halo): " +
        EMD::internal::without_package_prefix(e.what()))));
      return;
    } catch (const EMD::Numerical_failure& e) {
      keep_first_error(std::make_exception_ptr(
        EMD::Numerical_failure(tile_name(t) + ": " + EMD::internal::without_package_prefix(e.what()))));
      return;
    } catch (...) {
      keep_first_error(std::current_exception());
      return;
    }
    if (!done) {
      cancelled.store(true);
      return;
    }
    for (std::size_t a = 0; a < tile.points.size(); ++a)
      if (tile.own[a])
        output[tile.points[a]] = tile_points[a];
  };
  EMD::internal::for_each_chunk(tiles.size(), 1, EMD::internal::is_parallel<ConcurrencyTag>,
                                [&](std::size_t t0, std::size_t t1) {
                                  for (std::size_t t = t0; t < t1; ++t)
                                    run_tile(t);
                                });
  if (error)
    std::rethrow_exception(error);
  if (cancelled.load())
    return false;

  // Commit: only now are the user's points written.
  std::size_t i = 0;
  for (auto& item : points) {
    const Tile_point& q = output[i++];
    put(point_map, item, Point(q.x(), q.y(), q.z()));
  }
  return true;
}

} // namespace CGAL

#endif // CGAL_EMD_SMOOTH_POINT_SET_IN_TILES_H
