#include "hac/planning/ompl/grid_space.hpp"

#include <ompl/util/Exception.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "hac/planning/grid_segment.hpp"

namespace hac::planning {

namespace ob = ompl::base;

GridStateSpace::GridStateSpace(std::shared_ptr<const mapping::GridMap> map)
    : ob::RealVectorStateSpace(2), map_(std::move(map)) {
  if (!map_ || map_->rows() <= 0 || map_->cols() <= 0)
    throw ompl::Exception("GridStateSpace", "needs a non-empty GridMap");
  setName("GridStateSpace");
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, 0.0);
  bounds.setHigh(0, map_->cols());
  bounds.setLow(1, 0.0);
  bounds.setHigh(1, map_->rows());
  setBounds(bounds);
  setDimensionName(0, "col");
  setDimensionName(1, "row");
}

GridValidityChecker::GridValidityChecker(ob::SpaceInformation* si,
                                         std::shared_ptr<const GridStateSpace> space)
    : ob::StateValidityChecker(si),
      space_(std::move(space)),
      map_(&space_->map()),
      blocked_stamp_(map_->size(), 0) {}

bool GridValidityChecker::isValid(const ob::State* state) const {
  return space_->satisfiesBounds(state) && cell_valid(space_->cell_of(state));
}

void GridValidityChecker::set_blocked(std::span<const mapping::CellIndex> cells,
                                      mapping::CellIndex exempt) {
  if (++blocked_generation_ == 0) {  // wrapped after 2^32 calls: forget all old stamps
    std::fill(blocked_stamp_.begin(), blocked_stamp_.end(), 0u);
    blocked_generation_ = 1;
  }
  for (mapping::CellIndex c : cells)
    if (c < blocked_stamp_.size() && c != exempt) blocked_stamp_[c] = blocked_generation_;
}

GridMotionValidator::GridMotionValidator(ob::SpaceInformation* si,
                                         std::shared_ptr<const GridValidityChecker> checker)
    : ob::MotionValidator(si),
      space_(dynamic_cast<const GridStateSpace*>(si->getStateSpace().get())),
      checker_(std::move(checker)) {
  if (space_ == nullptr || !checker_)
    throw ompl::Exception("GridMotionValidator",
                          "needs a GridStateSpace and a GridValidityChecker");
}

bool GridMotionValidator::checkMotion(const ob::State* s1, const ob::State* s2) const {
  const auto* a = s1->as<GridStateSpace::StateType>();
  const auto* b = s2->as<GridStateSpace::StateType>();
  const mapping::GridMap& map = space_->map();
  const bool ok =
      space_->satisfiesBounds(s1) && space_->satisfiesBounds(s2) &&
      for_each_segment_cell(
          map.rows(), map.cols(), a->values[0], a->values[1], b->values[0], b->values[1],
          [this](mapping::CellIndex c, double, SegmentCell) { return checker_->cell_valid(c); });
  ok ? ++valid_ : ++invalid_;
  return ok;
}

bool GridMotionValidator::checkMotion(const ob::State* s1, const ob::State* s2,
                                      std::pair<ob::State*, double>& last_valid) const {
  const auto* a = s1->as<GridStateSpace::StateType>();
  const auto* b = s2->as<GridStateSpace::StateType>();
  const mapping::GridMap& map = space_->map();
  double t_bad = 0.0;
  bool ok = space_->satisfiesBounds(s1);
  if (ok) {
    ok = for_each_segment_cell(map.rows(), map.cols(), a->values[0], a->values[1], b->values[0],
                               b->values[1], [&](mapping::CellIndex c, double t, SegmentCell) {
                                 if (checker_->cell_valid(c)) return true;
                                 t_bad = t;
                                 return false;
                               });
    if (ok && !space_->satisfiesBounds(s2)) {
      ok = false;
      t_bad = 1.0;
    }
  }
  if (ok) {
    ++valid_;
    return true;
  }
  // The last valid point lies just before the segment enters the first invalid cell.
  const double t_valid = std::max(0.0, t_bad - 1e-6);
  last_valid.second = t_valid;
  if (last_valid.first != nullptr) space_->interpolate(s1, s2, t_valid, last_valid.first);
  ++invalid_;
  return false;
}

GridStepCostObjective::GridStepCostObjective(const ob::SpaceInformationPtr& si)
    : ob::OptimizationObjective(si),
      space_(dynamic_cast<const GridStateSpace*>(si->getStateSpace().get())) {
  if (space_ == nullptr) throw ompl::Exception("GridStepCostObjective", "needs a GridStateSpace");
  description_ = "Grid step cost";
}

ob::Cost GridStepCostObjective::stateCost(const ob::State*) const {
  return identityCost();
}

ob::Cost GridStepCostObjective::motionCost(const ob::State* s1, const ob::State* s2) const {
  const auto* a = s1->as<GridStateSpace::StateType>();
  const auto* b = s2->as<GridStateSpace::StateType>();
  const mapping::GridMap& map = space_->map();
  double cost = 0.0;
  bool first = true;
  for_each_segment_cell(map.rows(), map.cols(), a->values[0], a->values[1], b->values[0],
                        b->values[1], [&](mapping::CellIndex c, double, SegmentCell kind) {
                          if (kind != SegmentCell::on_path) return true;
                          if (!first) cost += 1.0 + (extra_cost_.empty() ? 0.0 : extra_cost_[c]);
                          first = false;
                          return true;
                        });
  return ob::Cost(cost);
}

ob::Cost GridStepCostObjective::motionCostHeuristic(const ob::State* s1,
                                                    const ob::State* s2) const {
  return ob::Cost(space_->map().manhattan(space_->cell_of(s1), space_->cell_of(s2)));
}

GridSpace make_grid_space(std::shared_ptr<const mapping::GridMap> map) {
  quiet_ompl_console();
  GridSpace g;
  g.space = std::make_shared<GridStateSpace>(std::move(map));
  g.si = std::make_shared<ob::SpaceInformation>(g.space);
  g.checker = std::make_shared<GridValidityChecker>(g.si.get(), g.space);
  g.si->setStateValidityChecker(g.checker);
  g.si->setMotionValidator(std::make_shared<GridMotionValidator>(g.si.get(), g.checker));
  g.si->setup();
  return g;
}

}  // namespace hac::planning
