#pragma once
// Helpers of the planning tests: hand-made grids, shared maps, and reference searches that
// share no code with the planners under test.

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <limits>
#include <memory>
#include <queue>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "hac/mapping/grid_map.hpp"
#include "hac/mapping/movingai.hpp"

namespace hac::planning::test {

using mapping::CellIndex;
using mapping::GridMap;

inline std::filesystem::path shared_dir() {
  return std::filesystem::path(HAC_SHARED_DIR);
}

/// A grid from text rows: '@' is an obstacle, anything else free.
inline std::shared_ptr<const GridMap> grid(std::initializer_list<std::string_view> rows) {
  const auto height = static_cast<std::int32_t>(rows.size());
  const auto width = static_cast<std::int32_t>(rows.begin()->size());
  auto map = std::make_shared<GridMap>(height, width, "test");
  std::int32_t r = 0;
  for (std::string_view row : rows) {
    for (std::int32_t c = 0; c < width; ++c)
      if (row[static_cast<std::size_t>(c)] == '@')
        map->set_terrain(map->index({r, c}), mapping::Terrain::obstacle);
    ++r;
  }
  return map;
}

/// A map of /work/shared/maps, or a failed assertion.
inline std::shared_ptr<const GridMap> load_shared_map(const std::string& file) {
  auto map = mapping::load_movingai_map(shared_dir() / "maps" / file);
  if (!map) {
    ADD_FAILURE() << map.error().message();
    return nullptr;
  }
  return std::make_shared<const GridMap>(std::move(*map));
}

inline constexpr std::int64_t no_path = -1;

/// Textbook breadth-first search: moves from `from` to `to` avoiding `blocked`, or no_path.
inline std::int64_t bfs_distance(const GridMap& map, CellIndex from, CellIndex to,
                                 std::span<const CellIndex> blocked = {}) {
  if (!map.passable(from) || !map.passable(to)) return no_path;
  std::vector<std::int64_t> dist(map.size(), no_path);
  std::vector<bool> closed(map.size(), false);
  for (CellIndex b : blocked)
    if (b != from) closed[b] = true;
  if (closed[to]) return no_path;
  std::queue<CellIndex> q;
  dist[from] = 0;
  q.push(from);
  while (!q.empty()) {
    const CellIndex c = q.front();
    q.pop();
    if (c == to) return dist[c];
    std::array<CellIndex, 4> n{};
    for (std::size_t k = 0, m = map.neighbours(c, n); k < m; ++k) {
      if (closed[n[k]] || dist[n[k]] != no_path) continue;
      dist[n[k]] = dist[c] + 1;
      q.push(n[k]);
    }
  }
  return no_path;
}

/// Textbook Dijkstra (1959): cheapest cost with `1 + extra[c]` per entered cell, or -1.
inline double dijkstra_cost(const GridMap& map, CellIndex from, CellIndex to,
                            std::span<const float> extra) {
  std::vector<double> dist(map.size(), std::numeric_limits<double>::infinity());
  using Item = std::pair<double, CellIndex>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> q;
  dist[from] = 0.0;
  q.push({0.0, from});
  while (!q.empty()) {
    const auto [d, c] = q.top();
    q.pop();
    if (d > dist[c]) continue;
    if (c == to) return d;
    std::array<CellIndex, 4> n{};
    for (std::size_t k = 0, m = map.neighbours(c, n); k < m; ++k) {
      const double nd = d + 1.0 + extra[n[k]];
      if (nd < dist[n[k]]) {
        dist[n[k]] = nd;
        q.push({nd, n[k]});
      }
    }
  }
  return -1.0;
}

/// `count` passable cells drawn uniformly with a fixed seed.
inline std::vector<CellIndex> random_free_cells(const GridMap& map, std::size_t count,
                                                std::uint32_t seed) {
  std::vector<CellIndex> free;
  for (CellIndex i = 0; i < map.size(); ++i)
    if (map.passable(i)) free.push_back(i);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, free.size() - 1);
  std::vector<CellIndex> out(count);
  for (CellIndex& c : out) c = free[pick(rng)];
  return out;
}

}  // namespace hac::planning::test
