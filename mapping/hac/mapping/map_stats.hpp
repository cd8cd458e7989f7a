#pragma once
/// \file
/// Whole-map facts: terrain counts and 4-connected components of the passable cells.
/// All functions are pure and thread-safe (they only read the map).

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "hac/mapping/grid_map.hpp"

namespace hac::mapping {

/// How many cells of each Terrain a map has, indexed by the enumerator's value.
struct TerrainCounts {
  std::array<std::size_t, 5> by_terrain{};  ///< cells per Terrain, indexed by its value

  /// Cells of terrain `t`.
  std::size_t operator[](Terrain t) const { return by_terrain[static_cast<std::size_t>(t)]; }
  /// Cells a ground robot may stand on (all but Terrain::obstacle).
  std::size_t passable() const;
};

/// Counts the cells of each terrain in one pass.
TerrainCounts count_terrain(const GridMap& map);

/// The 4-connected components of the passable cells.
struct Components {
  /// Label that obstacle cells get in `label`.
  static constexpr std::uint32_t none = 0xFFFF'FFFFu;
  /// Component of each cell (0 .. count-1, numbered in index order of their first cell), or
  /// `none` for obstacles.
  std::vector<std::uint32_t> label;
  /// Cells in each component.
  std::vector<std::size_t> size;

  /// Number of components.
  std::size_t count() const { return size.size(); }
  /// True when cells `a` and `b` are both passable and in the same component.
  bool connected(CellIndex a, CellIndex b) const {
    return a < label.size() && b < label.size() && label[a] != none && label[a] == label[b];
  }
};

/// Labels the 4-connected components of the passable cells (breadth-first, O(cells)).
Components label_components(const GridMap& map);

/// True when every passable cell can reach every other one (also for maps with at most one
/// passable cell).
bool is_connected(const GridMap& map);

}  // namespace hac::mapping
