#pragma once
/// \file
/// Paths of ground robots: sequences of 4-adjacent grid cells.

#include <span>
#include <vector>

#include "hac/mapping/grid_map.hpp"

namespace hac::planning {

using mapping::CellIndex;

/// Cells from start to goal inclusive, each 4-adjacent to the next; a query whose start is
/// its goal gives one cell. Its length in moves is `size() - 1`.
using GridPath = std::vector<CellIndex>;

/// True when `path` is non-empty, every cell is passable on `map` and each consecutive pair
/// is 4-adjacent (same row and neighbouring columns, or the reverse).
bool is_four_connected(const mapping::GridMap& map, std::span<const CellIndex> path);

/// The cost a grid planner minimises: one per move plus `extra_cost[c]` for every cell `c`
/// the path enters (its start cell is free). An empty `extra_cost` means unit costs.
double path_cost(std::span<const CellIndex> path, std::span<const float> extra_cost = {});

}  // namespace hac::planning
