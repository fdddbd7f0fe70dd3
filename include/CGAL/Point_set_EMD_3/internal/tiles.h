// SPDX-License-Identifier: GPL-3.0-or-later
//
// Spatial tiles with halos for processing a large cloud piece by piece (role: the
// tiling of CGAL::emd_smooth_point_set_in_tiles()). The cloud is cut by median planes
// along the longest side of each cell until every cell holds at most a given number of
// points; a tile is a cell's own points plus the points within the halo width of it.
// Internal header: users never include it directly.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_TILES_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_TILES_H

#include <CGAL/Point_set_EMD_3/exceptions.h>
#include <CGAL/Point_set_EMD_3/internal/point_cloud.h>

#include <CGAL/Kd_tree.h>
#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Search_traits_adapter.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/property_map.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// \cond SKIP_IN_MANUAL

/// One tile: the indices of its points, in increasing order, and for each whether the
/// point is the tile's own (its new position is kept) or in the halo.
struct Tile
{
  std::vector<std::size_t> points;
  std::vector<char> own;
  std::size_t own_count = 0;
};

/// An exception's message without the "Point_set_EMD_3: " its constructor put in front.
inline std::string without_package_prefix(const std::string& message)
{
  const std::string prefix = "Point_set_EMD_3: ";
  return message.compare(0, prefix.size(), prefix) == 0 ? message.substr(prefix.size()) : message;
}

/// The mean distance to the nearest neighbour, over at most `samples` points spread
/// evenly through the input order (the whole cloud is in the tree, so each sampled
/// distance is exact). Exact copies of a point do not count as its neighbours, as the
/// denoising counts coincident points once.
inline double sampled_mean_spacing(const std::vector<Vec3>& p, std::size_t samples)
{
  typedef CGAL::Simple_cartesian<double> K;
  typedef K::Point_3 Point;
  std::vector<Point> pts;
  pts.reserve(p.size());
  for (const Vec3& q : p)
    pts.emplace_back(q.x(), q.y(), q.z());
  typedef CGAL::Pointer_property_map<Point>::type Index_map;
  typedef CGAL::Search_traits_adapter<std::size_t, Index_map, CGAL::Search_traits_3<K>> Traits;
  typedef CGAL::Orthogonal_k_neighbor_search<Traits> Search;
  const Index_map index_map = CGAL::make_property_map(pts);
  typename Search::Tree tree(boost::counting_iterator<std::size_t>(0),
                             boost::counting_iterator<std::size_t>(pts.size()), typename Search::Tree::Splitter(),
                             Traits(index_map));
  tree.build();
  const typename Search::Distance distance(index_map);
  const std::size_t n = pts.size(), m = std::min(n, samples);
  double sum = 0;
  std::size_t counted = 0;
  for (std::size_t s = 0; s < m; ++s) {
    const std::size_t i = (s * n) / m;
    bool found = false;
    for (std::size_t want = 2; !found; want *= 8) { // more neighbours while all are copies
      Search search(tree, pts[i], (unsigned int)(std::min)(want, n), 0, true, distance);
      for (auto it = search.begin(); it != search.end(); ++it)
        if (it->first != i && it->second > 0) {
          sum += std::sqrt(it->second);
          ++counted;
          found = true;
          break;
        }
      if (want >= n)
        break;
    }
  }
  return counted > 0 ? sum / double(counted) : 0.0;
}

/// Cuts the points into cells of at most `max_points` (median splits along the longest
/// side, so every cell holds at least about half as many) and returns the tiles: each
/// cell's points and the points within `halo` of the cell.
inline std::vector<Tile> make_tiles(const std::vector<Vec3>& p, std::size_t max_points, double halo)
{
  struct Node
  {
    int axis = -1; // -1: a leaf
    double split = 0; // left: coordinate <= split (within the halo: both)
    int child[2] = {-1, -1};
    int leaf = -1;
  };
  std::vector<Node> nodes;
  std::vector<std::vector<std::size_t>> cells;
  std::vector<std::size_t> all(p.size());
  for (std::size_t i = 0; i < all.size(); ++i)
    all[i] = i;

  // Recursive median splits on index ranges; `lo`, `hi` bound the cell's points.
  struct Splitter
  {
    const std::vector<Vec3>& p;
    std::size_t max_points;
    std::vector<Node>& nodes;
    std::vector<std::vector<std::size_t>>& cells;
    int operator()(std::vector<std::size_t>::iterator b, std::vector<std::size_t>::iterator e)
    {
      const int id = int(nodes.size());
      nodes.emplace_back();
      const std::size_t count = std::size_t(e - b);
      Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
      for (auto it = b; it != e; ++it) {
        lo = lo.cwiseMin(p[*it]);
        hi = hi.cwiseMax(p[*it]);
      }
      int axis = 0;
      (hi - lo).maxCoeff(&axis);
      if (count <= max_points || !(hi[axis] > lo[axis])) {
        nodes[std::size_t(id)].leaf = int(cells.size());
        cells.emplace_back(b, e);
        std::sort(cells.back().begin(), cells.back().end());
        return id;
      }
      const auto mid = b + std::ptrdiff_t(count / 2);
      std::nth_element(b, mid, e, [&](std::size_t u, std::size_t v) {
        return p[u][axis] < p[v][axis] || (p[u][axis] == p[v][axis] && u < v);
      });
      const double split = p[*mid][axis];
      const int left = (*this)(b, mid), right = (*this)(mid, e);
      Node& node = nodes[std::size_t(id)];
      node.axis = axis;
      node.split = split;
      node.child[0] = left;
      node.child[1] = right;
      return id;
    }
  };
  Splitter{p, max_points, nodes, cells}(all.begin(), all.end());
  std::vector<std::size_t>().swap(all);

  // Every point goes to each cell it lies within `halo` of (its own included: the
  // left side takes coordinates up to split + halo, the right side from split - halo).
  std::vector<Tile> tiles(cells.size());
  std::vector<int> stack;
  for (std::size_t i = 0; i < p.size(); ++i) {
    stack.assign(1, 0);
    while (!stack.empty()) {
      const Node& node = nodes[std::size_t(stack.back())];
      stack.pop_back();
      if (node.leaf >= 0) {
        tiles[std::size_t(node.leaf)].points.push_back(i);
        continue;
      }
      const double x = p[i][node.axis];
      if (x <= node.split + halo)
        stack.push_back(node.child[0]);
      if (x >= node.split - halo)
        stack.push_back(node.child[1]);
    }
  }
  for (std::size_t t = 0; t < tiles.size(); ++t) {
    Tile& tile = tiles[t];
    const std::vector<std::size_t>& cell = cells[t];
    tile.own.assign(tile.points.size(), 0);
    // both lists are sorted: mark the cell's points
    std::size_t c = 0;
    for (std::size_t a = 0; a < tile.points.size() && c < cell.size(); ++a)
      if (tile.points[a] == cell[c]) {
        tile.own[a] = 1;
        ++c;
      }
    tile.own_count = c;
    CGAL_assertion(c == cell.size());
  }
  return tiles;
}

/// \endcond

/// The tile sizes `emd_smooth_point_set_in_tiles()` accepts for k neighbours, and its default.
inline std::size_t least_tile_size(unsigned int k) { return std::max<std::size_t>(1000, 4 * (std::size_t(k) + 1)); }
constexpr std::size_t largest_tile_size = std::size_t(std::numeric_limits<int>::max());
constexpr std::size_t default_tile_size = 250000;

/// The tiles of `emd_smooth_point_set_in_tiles()` for a checked `tile_size`: one tile of all
/// the points if they fit in one, else `make_tiles()` with `halo` (0: the default of 16 times
/// the mean spacing, estimated on 20,000 points).
inline std::vector<Tile> plan_tiles(const std::vector<Vec3>& p, std::size_t tile_size, double halo)
{
  if (p.size() <= tile_size) {
    Tile all;
    all.points.resize(p.size());
    for (std::size_t i = 0; i < p.size(); ++i)
      all.points[i] = i;
    all.own.assign(p.size(), 1);
    all.own_count = p.size();
    return {std::move(all)};
  }
  if (!(halo > 0)) {
    const double h = sampled_mean_spacing(p, 20000);
    if (!(h > 0))
      throw Invalid_input("emd_smooth_point_set_in_tiles: the mean spacing of the points is zero");
    halo = 16.0 * h;
  }
  return make_tiles(p, tile_size, halo);
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_TILES_H
