// A*: Hart, Nilsson & Raphael (1968). See grid_astar.hpp for the contract.
#include "hac/planning/ompl/grid_astar.hpp"

#include <ompl/base/goals/GoalState.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/util/Console.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>

namespace hac::planning {

namespace ob = ompl::base;
using mapping::CellIndex;
using mapping::invalid_cell;

namespace {

/// Heap order: the entry that should be expanded later is "less" (std heaps are max-heaps).
struct ExpandLater {
  template <class Entry>
  bool operator()(const Entry& a, const Entry& b) const {
    if (a.f != b.f) return a.f > b.f;
    if (a.g != b.g) return a.g < b.g;
    return a.cell > b.cell;
  }
};

}  // namespace

GridAStar::GridAStar(const ob::SpaceInformationPtr& si) : ob::Planner(si, "GridAStar") {
  specs_.recognizedGoal =
      ob::GOAL_SAMPLEABLE_REGION;  // GoalState and GoalStates, checked in solve()
  specs_.approximateSolutions = false;
  specs_.optimizingPaths = true;
  specs_.provingSolutionNonExistence = true;
  specs_.directed = false;
}

void GridAStar::setup() {
  ob::Planner::setup();
  grid_ = dynamic_cast<const GridStateSpace*>(si_->getStateSpace().get());
  if (grid_ == nullptr) {
    OMPL_ERROR("%s: the state space is not a GridStateSpace", getName().c_str());
    return;
  }
  if (nodes_.size() != grid_->map().size()) {
    nodes_.assign(grid_->map().size(), Node{0.0, invalid_cell, 0});
    goal_stamp_.assign(grid_->map().size(), 0);
    generation_ = 0;
  }
}

void GridAStar::clear() {
  ob::Planner::clear();
  open_.clear();
  path_cells_.clear();
  found_ = invalid_cell;
  expanded_ = 0;
}

void GridAStar::next_generation() {
  // Stamps are 2g (seen) and 2g+1 (closed); restart before 2g+1 overflows.
  if (++generation_ >= 0x7FFF'FFFFu) {
    for (Node& n : nodes_) n.stamp = 0;
    std::fill(goal_stamp_.begin(), goal_stamp_.end(), 0u);
    generation_ = 1;
  }
}

template <class Valid, class StepCost>
GridAStar::SearchResult GridAStar::search(const ob::PlannerTerminationCondition& ptc,
                                          const Valid& valid, const StepCost& step_cost) {
  const mapping::GridMap& map = grid_->map();
  const std::int32_t rows = map.rows(), cols = map.cols();
  const std::uint32_t seen = 2 * generation_, closed = seen + 1;
  const bool one_goal = goal_cells_.size() == 1;
  const mapping::Cell goal0 = goal_cells_.front();
  const auto heuristic = [&](std::int32_t r, std::int32_t c) {
    if (one_goal) return static_cast<double>(std::abs(r - goal0.row) + std::abs(c - goal0.col));
    std::int32_t best = std::numeric_limits<std::int32_t>::max();
    for (const mapping::Cell& g : goal_cells_)
      best = std::min(best, std::abs(r - g.row) + std::abs(c - g.col));
    return static_cast<double>(best);
  };

  open_.clear();
  for (CellIndex s : starts_) {
    Node& node = nodes_[s];
    if (node.stamp == seen) continue;  // duplicate start
    node = Node{0.0, invalid_cell, seen};
    const mapping::Cell sc = map.cell(s);
    open_.push_back({heuristic(sc.row, sc.col), 0.0, s});
    std::push_heap(open_.begin(), open_.end(), ExpandLater{});
  }

  std::uint32_t pops = 0;
  while (!open_.empty()) {
    if ((pops++ & 255u) == 0 && ptc()) return SearchResult::terminated;
    std::pop_heap(open_.begin(), open_.end(), ExpandLater{});
    const OpenEntry top = open_.back();
    open_.pop_back();
    Node& current = nodes_[top.cell];
    if (current.stamp == closed) continue;  // a stale duplicate of an expanded cell
    current.stamp = closed;
    ++expanded_;
    if (goal_stamp_[top.cell] == generation_) {
      found_ = top.cell;
      return SearchResult::found;
    }
    const std::int32_t r = static_cast<std::int32_t>(top.cell / static_cast<CellIndex>(cols));
    const std::int32_t c = static_cast<std::int32_t>(top.cell % static_cast<CellIndex>(cols));
    bool bad_cost = false;
    const auto relax = [&](CellIndex n, std::int32_t nr, std::int32_t nc) {
      Node& next = nodes_[n];
      if (next.stamp == closed) return;
      const bool was_seen = next.stamp == seen;
      if (!was_seen && !valid(n)) {
        next.stamp = closed;  // never look at it again this query
        return;
      }
      const double step = step_cost(n);
      if (!(step >= 1.0 && step < std::numeric_limits<double>::infinity())) {
        bad_cost = true;
        return;
      }
      const double g = top.g + step;
      if (was_seen && g >= next.g) return;
      next = Node{g, top.cell, seen};
      open_.push_back({g + heuristic(nr, nc), g, n});
      std::push_heap(open_.begin(), open_.end(), ExpandLater{});
    };
    // Up, down, left, right: the order of GridMap::neighbours.
    if (r > 0) relax(top.cell - static_cast<CellIndex>(cols), r - 1, c);
    if (r + 1 < rows) relax(top.cell + static_cast<CellIndex>(cols), r + 1, c);
    if (c > 0) relax(top.cell - 1, r, c - 1);
    if (c + 1 < cols) relax(top.cell + 1, r, c + 1);
    if (bad_cost) return SearchResult::bad_cost;
  }
  return SearchResult::exhausted;
}

ob::PlannerStatus GridAStar::solve(const ob::PlannerTerminationCondition& ptc) {
  checkValidity();  // as every OMPL planner: sets up, throws without start or goal
  expanded_ = 0;
  found_ = invalid_cell;
  if (grid_ == nullptr) {
    OMPL_ERROR("%s: the state space is not a GridStateSpace", getName().c_str());
    return ob::PlannerStatus::ABORT;
  }
  const mapping::GridMap& map = grid_->map();

  // Cost model.
  std::span<const float> extra;
  if (pdef_->hasOptimizationObjective()) {
    const ob::OptimizationObjective* objective = pdef_->getOptimizationObjective().get();
    if (const auto* step = dynamic_cast<const GridStepCostObjective*>(objective)) {
      extra = step->extra_cost();
    } else if (dynamic_cast<const ob::PathLengthOptimizationObjective*>(objective) == nullptr) {
      OMPL_ERROR("%s: unsupported optimization objective '%s'", getName().c_str(),
                 objective->getDescription().c_str());
      return ob::PlannerStatus::ABORT;
    }
    if (!extra.empty() && extra.size() != map.size()) {
      OMPL_ERROR("%s: extra cost has %zu entries for %zu cells", getName().c_str(), extra.size(),
                 map.size());
      return ob::PlannerStatus::ABORT;
    }
  }

  // Validity: by index for a GridValidityChecker, through a State for any other checker.
  const auto* fast = dynamic_cast<const GridValidityChecker*>(si_->getStateValidityChecker().get());
  ob::State* probe = fast != nullptr ? nullptr : si_->allocState();
  const auto valid_fast = [fast](CellIndex c) { return fast->cell_valid(c); };
  const auto valid_slow = [this, probe](CellIndex c) {
    grid_->set_cell(probe, c);
    return si_->isValid(probe);
  };
  const auto valid = [&](CellIndex c) { return fast != nullptr ? valid_fast(c) : valid_slow(c); };
  struct ProbeGuard {
    const ob::SpaceInformation* si;
    ob::State* state;
    ~ProbeGuard() {
      if (state != nullptr) si->freeState(state);
    }
  } probe_guard{si_.get(), probe};

  next_generation();

  // Goals.
  goals_.clear();
  const ob::Goal* goal = pdef_->getGoal().get();
  const auto add_goal = [&](const ob::State* s) {
    if (si_->satisfiesBounds(s)) goals_.push_back(grid_->cell_of(s));
  };
  if (const auto* one = dynamic_cast<const ob::GoalState*>(goal)) {
    add_goal(one->getState());
  } else if (const auto* many = dynamic_cast<const ob::GoalStates*>(goal)) {
    for (std::size_t i = 0; i < many->getStateCount(); ++i)
      add_goal(many->getState(static_cast<unsigned int>(i)));
  } else {
    OMPL_ERROR("%s: needs a GoalState or GoalStates goal", getName().c_str());
    return ob::PlannerStatus::UNRECOGNIZED_GOAL_TYPE;
  }
  goal_cells_.clear();
  for (CellIndex g : goals_) {
    if (!valid(g) || goal_stamp_[g] == generation_) continue;
    goal_stamp_[g] = generation_;
    goal_cells_.push_back(map.cell(g));
  }
  if (goal_cells_.empty()) return ob::PlannerStatus::INVALID_GOAL;

  // Starts.
  starts_.clear();
  for (unsigned int i = 0; i < pdef_->getStartStateCount(); ++i) {
    const ob::State* s = pdef_->getStartState(i);
    if (!si_->satisfiesBounds(s)) continue;
    const CellIndex c = grid_->cell_of(s);
    if (valid(c)) starts_.push_back(c);
  }
  if (starts_.empty()) return ob::PlannerStatus::INVALID_START;

  SearchResult result;
  if (extra.empty()) {
    const auto unit = [](CellIndex) { return 1.0; };
    result = fast != nullptr ? search(ptc, valid_fast, unit) : search(ptc, valid_slow, unit);
  } else {
    const auto overlay = [extra](CellIndex c) { return 1.0 + static_cast<double>(extra[c]); };
    result = fast != nullptr ? search(ptc, valid_fast, overlay) : search(ptc, valid_slow, overlay);
  }

  switch (result) {
    case SearchResult::terminated:
      return ob::PlannerStatus::TIMEOUT;
    case SearchResult::bad_cost:
      OMPL_ERROR("%s: extra cost must be finite and non-negative", getName().c_str());
      return ob::PlannerStatus::ABORT;
    case SearchResult::exhausted:
      pdef_->setSolutionNonExistenceProof(std::make_shared<GridSearchExhausted>(si_, expanded_));
      return ob::PlannerStatus::ABORT;
    case SearchResult::found:
      break;
  }

  path_cells_.clear();
  for (CellIndex c = found_; c != invalid_cell; c = nodes_[c].parent) path_cells_.push_back(c);
  auto path = std::make_shared<ompl::geometric::PathGeometric>(si_);
  std::vector<ob::State*>& states = path->getStates();
  states.reserve(path_cells_.size());
  for (auto it = path_cells_.rbegin(); it != path_cells_.rend(); ++it) {
    ob::State* s = si_->allocState();
    grid_->set_cell(s, *it);
    states.push_back(s);  // the path owns and frees its states
  }
  OMPL_DEBUG("%s: path of %zu cells after %zu expansions", getName().c_str(), path_cells_.size(),
             expanded_);
  pdef_->addSolutionPath(path, false, 0.0, getName());
  return ob::PlannerStatus::EXACT_SOLUTION;
}

}  // namespace hac::planning
