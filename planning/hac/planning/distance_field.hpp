#pragma once
/// \file
/// All-cells distances to one cell, for fast cost estimates (task assignment, heuristics).

#include <cstdint>
#include <expected>
#include <vector>

#include "hac/mapping/grid_map.hpp"
#include "hac/planning/plan_error.hpp"

namespace hac::planning {

/// Distance of a cell that cannot reach the goal (or is an obstacle).
inline constexpr std::uint32_t unreachable_distance = 0xFFFF'FFFFu;

/// Breadth-first search (Moore 1959, "The shortest path through a maze") from `goal` over
/// the passable cells of `map`: entry `i` is the number of moves of a shortest 4-connected
/// path between cell `i` and `goal` (moves are reversible, so both directions agree), or
/// `unreachable_distance`. O(cells). Errors: goal_invalid when `goal` is not passable.
std::expected<std::vector<std::uint32_t>, PlanError> distance_field(const mapping::GridMap& map,
                                                                    mapping::CellIndex goal);

/// Label of an obstacle cell in connected_components().
inline constexpr std::uint32_t no_component = 0xFFFF'FFFFu;

/// The 4-connected components of the passable cells: entry `i` is the same number for two
/// cells iff a path joins them (labels count up from 0 in index order of each component's
/// first cell), or `no_component` for obstacles. O(cells); lets a caller reject a query
/// between components in O(1) instead of an exhaustive search.
std::vector<std::uint32_t> connected_components(const mapping::GridMap& map);

}  // namespace hac::planning
