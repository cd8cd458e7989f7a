#include "hac/planning/grid_planner.hpp"

#include <ompl/base/ProblemDefinition.h>
#include <ompl/geometric/PathGeometric.h>

#include <algorithm>
#include <array>
#include <exception>

#include "hac/planning/ompl/grid_astar.hpp"
#include "hac/planning/ompl/grid_space.hpp"

namespace hac::planning {

namespace ob = ompl::base;

struct GridPlanner::Impl {
  std::shared_ptr<const mapping::GridMap> map;
  GridSpace grid;  // empty when `map` is null or empty
  std::shared_ptr<GridStepCostObjective> objective;
  std::shared_ptr<GridAStar> planner;
  ob::ProblemDefinitionPtr pdef;
  ob::State* start = nullptr;
  ob::State* goal = nullptr;
  std::vector<std::uint32_t> component;    // of the static map: different ones cannot connect
  std::vector<std::uint32_t> flood_stamp;  // scratch of goal_sealed_off(), generation-stamped
  std::vector<CellIndex> flood;
  std::uint32_t flood_generation = 0;
  std::size_t last_expanded = 0;

  explicit Impl(std::shared_ptr<const mapping::GridMap> m) : map(std::move(m)) {
    if (!map || map->rows() <= 0 || map->cols() <= 0) return;
    try {
      grid = make_grid_space(map);
      objective = std::make_shared<GridStepCostObjective>(grid.si);
      planner = std::make_shared<GridAStar>(grid.si);
      pdef = std::make_shared<ob::ProblemDefinition>(grid.si);
      pdef->setOptimizationObjective(objective);
      planner->setProblemDefinition(pdef);
      planner->setup();
      start = grid.si->allocState();
      goal = grid.si->allocState();
      component = connected_components(*map);
      flood_stamp.assign(map->size(), 0);
    } catch (const std::exception&) {
      planner.reset();  // every query will report start_invalid
    }
  }
  ~Impl() {
    if (start != nullptr) grid.si->freeState(start);
    if (goal != nullptr) grid.si->freeState(goal);
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  std::expected<GridPath, PlanError> plan(CellIndex from, CellIndex to, const PlanOptions& options);
  std::expected<GridPath, PlanError> solve(CellIndex from, CellIndex to,
                                           const PlanOptions& options);
  bool goal_sealed_off(CellIndex from, CellIndex to);
};

/// Blocked cells can seal the goal into a pocket (a dead-end aisle behind a stalled robot);
/// A* from the start would then expand the start's whole component before giving up. So with
/// blocked cells, first flood from the goal over at most `pocket_probe_cells` cells: if the
/// flood dies out without meeting the start, no path exists.
bool GridPlanner::Impl::goal_sealed_off(CellIndex from, CellIndex to) {
  constexpr std::size_t pocket_probe_cells = 512;
  if (++flood_generation == 0) {
    std::fill(flood_stamp.begin(), flood_stamp.end(), 0u);
    flood_generation = 1;
  }
  flood.clear();
  flood.push_back(to);
  flood_stamp[to] = flood_generation;
  std::array<CellIndex, 4> next{};
  for (std::size_t head = 0; head < flood.size(); ++head) {
    if (flood.size() > pocket_probe_cells) return false;  // too big to be a pocket: search
    const std::size_t n = map->neighbours(flood[head], next);
    for (std::size_t k = 0; k < n; ++k) {
      const CellIndex c = next[k];
      if (c == from) return false;
      if (flood_stamp[c] == flood_generation || !grid.checker->cell_valid(c)) continue;
      flood_stamp[c] = flood_generation;
      flood.push_back(c);
    }
  }
  last_expanded = flood.size();
  return true;
}

std::expected<GridPath, PlanError> GridPlanner::Impl::plan(CellIndex from, CellIndex to,
                                                           const PlanOptions& options) {
  last_expanded = 0;
  if (!planner) return std::unexpected(PlanError::start_invalid);
  if (!map->passable(from)) return std::unexpected(PlanError::start_invalid);
  if (!map->passable(to)) return std::unexpected(PlanError::goal_invalid);
  if (!options.extra_cost.empty() && options.extra_cost.size() != map->size())
    return std::unexpected(PlanError::invalid_argument);
  if (component[from] != component[to]) return std::unexpected(PlanError::unreachable);
  std::expected<GridPath, PlanError> result = std::unexpected(PlanError::internal);
  try {
    result = solve(from, to, options);
  } catch (const std::exception&) {
    result = std::unexpected(PlanError::internal);
  }
  // Forget this query's spans: they belong to the caller.
  grid.checker->clear_blocked();
  objective->set_extra_cost({});
  return result;
}

std::expected<GridPath, PlanError> GridPlanner::Impl::solve(CellIndex from, CellIndex to,
                                                            const PlanOptions& options) {
  grid.checker->set_blocked(options.blocked, from);
  if (!grid.checker->cell_valid(to)) return std::unexpected(PlanError::goal_invalid);
  if (!options.blocked.empty() && goal_sealed_off(from, to))
    return std::unexpected(PlanError::unreachable);
  objective->set_extra_cost(options.extra_cost);

  pdef->clearSolutionPaths();
  pdef->clearSolutionNonExistenceProof();
  pdef->clearStartStates();
  grid.space->set_cell(start, from);
  pdef->addStartState(start);
  grid.space->set_cell(goal, to);
  pdef->setGoalState(goal);

  // A plain deadline check: OMPL's timed condition with an interval would start a thread.
  const ob::PlannerTerminationCondition ptc =
      options.time_budget
          ? ob::PlannerTerminationCondition(
                [deadline = std::chrono::steady_clock::now() + *options.time_budget] {
                  return std::chrono::steady_clock::now() >= deadline;
                })
          : ob::plannerNonTerminatingCondition();
  const ob::PlannerStatus status = planner->solve(ptc);
  last_expanded = planner->expanded_count();

  switch (ob::PlannerStatus::StatusType(status)) {
    case ob::PlannerStatus::EXACT_SOLUTION:
      break;
    case ob::PlannerStatus::TIMEOUT:
      return std::unexpected(PlanError::timeout);
    case ob::PlannerStatus::INVALID_START:
      return std::unexpected(PlanError::start_invalid);
    case ob::PlannerStatus::INVALID_GOAL:
      return std::unexpected(PlanError::goal_invalid);
    case ob::PlannerStatus::ABORT:
      if (pdef->hasSolutionNonExistenceProof()) return std::unexpected(PlanError::unreachable);
      // The only other abort our set-up can cause is a bad overlay entry.
      return std::unexpected(options.extra_cost.empty() ? PlanError::internal
                                                        : PlanError::invalid_argument);
    default:
      return std::unexpected(PlanError::internal);
  }

  const auto* path = pdef->getSolutionPath()->as<ompl::geometric::PathGeometric>();
  GridPath cells;
  cells.reserve(path->getStateCount());
  for (std::size_t i = 0; i < path->getStateCount(); ++i)
    cells.push_back(grid.space->cell_of(path->getState(i)));

  // Validate before handing out: OMPL's own check (grid-exact motions, blocked cells
  // included), then endpoints and 4-adjacency.
  bool ok = path->check() && !cells.empty() && cells.front() == from && cells.back() == to;
  for (std::size_t i = 1; ok && i < cells.size(); ++i)
    ok = map->manhattan(cells[i - 1], cells[i]) == 1 && grid.checker->cell_valid(cells[i]);
  if (!ok) return std::unexpected(PlanError::internal);
  return cells;
}

GridPlanner::GridPlanner(std::shared_ptr<const mapping::GridMap> map)
    : impl_(std::make_unique<Impl>(std::move(map))) {}
GridPlanner::~GridPlanner() = default;
GridPlanner::GridPlanner(GridPlanner&&) noexcept = default;
GridPlanner& GridPlanner::operator=(GridPlanner&&) noexcept = default;

std::expected<GridPath, PlanError> GridPlanner::plan(CellIndex from, CellIndex to,
                                                     const PlanOptions& options) {
  if (!impl_) return std::unexpected(PlanError::start_invalid);
  return impl_->plan(from, to, options);
}

std::expected<std::uint32_t, PlanError> GridPlanner::distance(CellIndex from, CellIndex to,
                                                              const PlanOptions& options) {
  const auto path = plan(from, to, options);
  if (!path) return std::unexpected(path.error());
  return static_cast<std::uint32_t>(path->size() - 1);
}

const std::shared_ptr<const mapping::GridMap>& GridPlanner::map() const {
  static const std::shared_ptr<const mapping::GridMap> none;
  return impl_ ? impl_->map : none;
}

std::size_t GridPlanner::last_expanded() const {
  return impl_ ? impl_->last_expanded : 0;
}

}  // namespace hac::planning
