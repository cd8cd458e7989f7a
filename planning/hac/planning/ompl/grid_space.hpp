#pragma once
/// \file
/// A GridMap seen through OMPL: state space, validity checker, grid-exact motion validator
/// and the step-cost objective, wired together by make_grid_space().
///
/// States are 2D points (x = column, y = row) bounded to the map; a state lies in the cell
/// that contains it, and planners of this module put states at cell centres
/// (column + 0.5, row + 0.5). Sampling planners (RRTConnect, PRM...) may use the same space,
/// which is how bench_grid_planning compares them with GridAStar on equal terms.

#include <ompl/base/MotionValidator.h>
#include <ompl/base/OptimizationObjective.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>

#include <cstdint>
#include <memory>
#include <span>
#include <utility>
#include <vector>

#include "hac/mapping/grid_map.hpp"
#include "hac/planning/ompl/console.hpp"

namespace hac::planning {

/// The plane of a GridMap: RealVectorStateSpace(2) with bounds [0, cols] x [0, rows].
class GridStateSpace : public ompl::base::RealVectorStateSpace {
 public:
  /// The space of a non-empty `map`, which it keeps alive.
  explicit GridStateSpace(std::shared_ptr<const mapping::GridMap> map);

  /// The map the space covers.
  const mapping::GridMap& map() const { return *map_; }
  const std::shared_ptr<const mapping::GridMap>& shared_map() const { return map_; }

  /// The cell containing `state`; coordinates outside the map are clamped into it.
  mapping::CellIndex cell_of(const ompl::base::State* state) const {
    const auto* s = state->as<StateType>();
    return map_->index({clamp(s->values[1], map_->rows()), clamp(s->values[0], map_->cols())});
  }

  /// Puts `state` at the centre of `cell`.
  void set_cell(ompl::base::State* state, mapping::CellIndex cell) const {
    const mapping::Cell c = map_->cell(cell);
    auto* s = state->as<StateType>();
    s->values[0] = c.col + 0.5;
    s->values[1] = c.row + 0.5;
  }

  /// Moves `state` to the centre of the cell containing it.
  void snap(ompl::base::State* state) const { set_cell(state, cell_of(state)); }

 private:
  static std::int32_t clamp(double v, std::int32_t n) {
    if (!(v >= 0.0)) return 0;
    return v >= n ? n - 1 : static_cast<std::int32_t>(v);
  }

  std::shared_ptr<const mapping::GridMap> map_;
};

/// Valid states: inside the map, in a passable cell that is not temporarily blocked.
///
/// Thread contract: isValid() and cell_valid() may run on many threads at once (as OMPL
/// requires) while nobody calls set_blocked(); set_blocked() is owner-only, between queries.
class GridValidityChecker : public ompl::base::StateValidityChecker {
 public:
  /// A checker for `si`, whose state space is `space`.
  GridValidityChecker(ompl::base::SpaceInformation* si,
                      std::shared_ptr<const GridStateSpace> space);

  bool isValid(const ompl::base::State* state) const override;

  /// The check of isValid() for a cell given by index, without a State (GridAStar's fast path).
  bool cell_valid(mapping::CellIndex cell) const {
    return map_->passable(cell) && blocked_stamp_[cell] != blocked_generation_;
  }

  /// Blocks `cells` until the next call (each call replaces the last set); `exempt` (e.g. the
  /// start cell of the coming query) stays valid. Indices outside the map are ignored.
  /// O(cells.size()): a generation counter un-blocks the previous set without clearing.
  void set_blocked(std::span<const mapping::CellIndex> cells,
                   mapping::CellIndex exempt = mapping::invalid_cell);

  /// Same as set_blocked({}).
  void clear_blocked() { set_blocked({}); }

 private:
  std::shared_ptr<const GridStateSpace> space_;
  const mapping::GridMap* map_;
  std::vector<std::uint32_t> blocked_stamp_;  // == blocked_generation_ means blocked
  std::uint32_t blocked_generation_ = 1;
};

/// A motion is valid iff every cell its segment touches is valid, found by exact traversal
/// (for_each_segment_cell); in particular a move between 4-adjacent cells is valid iff both
/// cells are. Replaces OMPL's interval-sampling DiscreteMotionValidator, which clips corners.
class GridMotionValidator : public ompl::base::MotionValidator {
 public:
  /// A validator for `si` (on a GridStateSpace, else ompl::Exception) testing cells with
  /// `checker`, which should be `si`'s own checker: it does not follow a later
  /// setStateValidityChecker().
  GridMotionValidator(ompl::base::SpaceInformation* si,
                      std::shared_ptr<const GridValidityChecker> checker);

  bool checkMotion(const ompl::base::State* s1, const ompl::base::State* s2) const override;
  bool checkMotion(const ompl::base::State* s1, const ompl::base::State* s2,
                   std::pair<ompl::base::State*, double>& last_valid) const override;

 private:
  const GridStateSpace* space_;
  std::shared_ptr<const GridValidityChecker> checker_;
};

/// The grid planners' cost as an OMPL objective: a motion costs one per cell it enters plus
/// that cell's extra cost (congestion overlay), so for a 4-connected PathGeometric,
/// `path.cost(objective)` equals `hac::planning::path_cost(cells, extra_cost)`. Without an
/// overlay it is the path length. GridAStar recognises it and searches with it directly.
class GridStepCostObjective : public ompl::base::OptimizationObjective {
 public:
  /// The objective on `si` (on a GridStateSpace, else ompl::Exception), without overlay.
  explicit GridStepCostObjective(const ompl::base::SpaceInformationPtr& si);

  /// Uses `extra_cost` (empty, or one entry per map cell; must outlive its use) from now on.
  void set_extra_cost(std::span<const float> extra_cost) { extra_cost_ = extra_cost; }
  std::span<const float> extra_cost() const { return extra_cost_; }

  ompl::base::Cost stateCost(const ompl::base::State* state) const override;
  ompl::base::Cost motionCost(const ompl::base::State* s1,
                              const ompl::base::State* s2) const override;
  /// The Manhattan distance in cells: admissible, since every move costs at least 1.
  ompl::base::Cost motionCostHeuristic(const ompl::base::State* s1,
                                       const ompl::base::State* s2) const override;

 private:
  const GridStateSpace* space_;
  std::span<const float> extra_cost_;
};

/// The OMPL objects of one GridMap, wired and set up.
struct GridSpace {
  std::shared_ptr<GridStateSpace> space;
  std::shared_ptr<GridValidityChecker> checker;
  ompl::base::SpaceInformationPtr si;
};

/// A set-up SpaceInformation for `map` (non-null, non-empty) with GridValidityChecker and
/// GridMotionValidator. Calls quiet_ompl_console().
/// Throws ompl::Exception, as OMPL does, for an empty map.
GridSpace make_grid_space(std::shared_ptr<const mapping::GridMap> map);

}  // namespace hac::planning
