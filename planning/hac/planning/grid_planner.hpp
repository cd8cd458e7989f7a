#pragma once
/// \file
/// The ground robots' planning API: shortest 4-connected grid paths on a GridMap.
///
/// The fleet includes only this header; OMPL stays behind it. Underneath, every query goes
/// through OMPL's framework (GridStateSpace, GridValidityChecker, GridMotionValidator,
/// ProblemDefinition, PathGeometric) and is solved by GridAStar, an A* registered as an OMPL
/// planner (see hac/planning/ompl/). The same pattern serves drones in DronePlanner.

#include <chrono>
#include <cstdint>
#include <expected>
#include <memory>
#include <optional>
#include <span>

#include "hac/mapping/grid_map.hpp"
#include "hac/planning/distance_field.hpp"
#include "hac/planning/grid_path.hpp"
#include "hac/planning/plan_error.hpp"

namespace hac::planning {

/// Per-query options. The spans are read during plan() only and must outlive that call.
struct PlanOptions {
  /// Cells to treat as obstacles for this query only (e.g. held by stalled robots). The start
  /// cell is exempt, since the robot stands on it; a blocked goal gives goal_invalid.
  std::span<const CellIndex> blocked{};
  /// Empty, or one finite non-negative extra cost per map cell (congestion): entering cell `c`
  /// costs `1 + extra_cost[c]`. A negative or non-finite entry met by the search gives
  /// invalid_argument.
  std::span<const float> extra_cost{};
  /// Wall-clock budget for the search; none means search until solved or proven unreachable.
  std::optional<std::chrono::microseconds> time_budget{};
};

/// Optimal 4-connected paths on one GridMap.
///
/// A* (Hart, Nilsson & Raphael 1968) with the Manhattan heuristic, which is consistent for
/// move costs of at least 1, so paths are shortest (or cheapest under `extra_cost`). Ties
/// are broken deterministically: the same query on the same map always gives the same path.
/// Queries between different connected components of the map are answered `unreachable`
/// at once (components are labelled at construction, O(cells)); a goal sealed into a small
/// pocket by blocked cells is found by a bounded flood from the goal. Other unreachable
/// goals cost an exhaustive search of the start's region (about 4 ms on warehouse_large):
/// set a time budget where that matters.
/// Every returned path has been validated: OMPL's PathGeometric::check() with the grid-exact
/// motion validator, endpoints, 4-adjacency and passability.
///
/// Thread contract: owner-only. A GridPlanner keeps per-query scratch buffers (sized to the
/// map, reused across queries), so use one GridPlanner per thread; any number of them may
/// share one GridMap, which is immutable.
class GridPlanner {
 public:
  /// A planner for `map`. A null or empty map gives a planner whose every query fails with
  /// start_invalid.
  explicit GridPlanner(std::shared_ptr<const mapping::GridMap> map);
  ~GridPlanner();
  GridPlanner(GridPlanner&&) noexcept;
  GridPlanner& operator=(GridPlanner&&) noexcept;
  GridPlanner(const GridPlanner&) = delete;
  GridPlanner& operator=(const GridPlanner&) = delete;

  /// A cheapest path from `from` to `to`, both inclusive. Errors: start_invalid, goal_invalid,
  /// unreachable, timeout, invalid_argument (extra_cost of the wrong size or a bad entry),
  /// internal.
  std::expected<GridPath, PlanError> plan(CellIndex from, CellIndex to,
                                          const PlanOptions& options = {});

  /// Moves of a shortest path from `from` to `to` under `options` (`plan(...)->size() - 1`).
  std::expected<std::uint32_t, PlanError> distance(CellIndex from, CellIndex to,
                                                   const PlanOptions& options = {});

  /// The map this planner plans on (null if constructed with none).
  const std::shared_ptr<const mapping::GridMap>& map() const;

  /// Cells the last successful or failed search expanded (a cost measure for tuning).
  std::size_t last_expanded() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hac::planning
