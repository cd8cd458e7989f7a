// GridAStar and the grid space through the plain OMPL interface: SpaceInformation,
// ProblemDefinition, solve(ptc), PathGeometric; plus the grid-exact motion check.
#include "hac/planning/ompl/grid_astar.hpp"

#include <gtest/gtest.h>
#include <ompl/base/DiscreteMotionValidator.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/objectives/MaximizeMinClearanceObjective.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/SE2StateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/SimpleSetup.h>

#include <cmath>
#include <random>
#include <set>

#include "hac/planning/grid_path.hpp"
#include "hac/planning/grid_segment.hpp"
#include "hac/planning/ompl/grid_space.hpp"
#include "planning_test_support.hpp"

namespace hac::planning {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using test::grid;

const auto maze = [] {
  return grid({
      "..........",
      ".@@@@@@@@.",
      ".@......@.",
      ".@.@@@@.@.",
      ".@.@..@.@.",
      ".@.@@.@...",
      "...@..@@@.",
  });
};

/// One query through OMPL: start and goal cells, a fresh ProblemDefinition, solve().
struct Query {
  GridSpace g;
  std::shared_ptr<GridAStar> planner;
  ob::ProblemDefinitionPtr pdef;

  explicit Query(std::shared_ptr<const mapping::GridMap> map) : g(make_grid_space(std::move(map))) {
    planner = std::make_shared<GridAStar>(g.si);
    pdef = std::make_shared<ob::ProblemDefinition>(g.si);
  }
  ob::ScopedState<> state(CellIndex c) const {
    ob::ScopedState<> s(g.space);
    g.space->set_cell(s.get(), c);
    return s;
  }
  ob::PlannerStatus solve(
      const ob::PlannerTerminationCondition& ptc = ob::timedPlannerTerminationCondition(5.0)) {
    planner->setProblemDefinition(pdef);
    planner->setup();
    return planner->solve(ptc);
  }
  std::vector<CellIndex> cells() const {
    std::vector<CellIndex> out;
    const auto* path = pdef->getSolutionPath()->as<og::PathGeometric>();
    for (std::size_t i = 0; i < path->getStateCount(); ++i)
      out.push_back(g.space->cell_of(path->getState(i)));
    return out;
  }
};

TEST(GridAStar, SolvesThroughTheOmplInterface) {
  auto map = maze();
  Query q(map);
  const CellIndex from = map->index({2, 2}), to = map->index({0, 0});
  q.pdef->setStartAndGoalStates(q.state(from), q.state(to));
  EXPECT_EQ(q.planner->getName(), "GridAStar");
  ASSERT_EQ(q.solve(), ob::PlannerStatus::EXACT_SOLUTION);
  ASSERT_TRUE(q.pdef->hasExactSolution());
  const auto* path = q.pdef->getSolutionPath()->as<og::PathGeometric>();
  EXPECT_TRUE(path->check());
  EXPECT_DOUBLE_EQ(path->length(), static_cast<double>(test::bfs_distance(*map, from, to)));
  const auto cells = q.cells();
  EXPECT_EQ(cells.front(), from);
  EXPECT_EQ(cells.back(), to);
  EXPECT_TRUE(is_four_connected(*map, cells));
}

TEST(GridAStar, WorksInsideSimpleSetup) {
  auto map = maze();
  GridSpace g = make_grid_space(map);
  og::SimpleSetup ss(g.si);
  ob::ScopedState<> from(g.space), to(g.space);
  g.space->set_cell(from.get(), map->index({6, 0}));
  g.space->set_cell(to.get(), map->index({6, 9}));
  ss.setStartAndGoalStates(from, to);
  ss.setPlanner(std::make_shared<GridAStar>(g.si));
  ASSERT_EQ(ss.solve(1.0), ob::PlannerStatus::EXACT_SOLUTION);
  EXPECT_TRUE(ss.getSolutionPath().check());
  EXPECT_DOUBLE_EQ(
      ss.getSolutionPath().length(),
      static_cast<double>(test::bfs_distance(*map, map->index({6, 0}), map->index({6, 9}))));
}

TEST(GridAStar, ReachesTheNearestOfSeveralGoalsFromSeveralStarts) {
  auto map = maze();
  Query q(map);
  q.pdef->addStartState(q.state(map->index({4, 4})));
  q.pdef->addStartState(q.state(map->index({0, 0})));
  auto goals = std::make_shared<ob::GoalStates>(q.g.si);
  goals->addState(q.state(map->index({6, 9})));
  goals->addState(q.state(map->index({0, 3})));
  q.pdef->setGoal(goals);
  ASSERT_EQ(q.solve(), ob::PlannerStatus::EXACT_SOLUTION);
  const auto cells = q.cells();
  EXPECT_EQ(cells.front(), map->index({0, 0}));
  EXPECT_EQ(cells.back(), map->index({0, 3}));
  EXPECT_EQ(cells.size(), 4u);
}

TEST(GridAStar, ProvesThatNoPathExists) {
  auto map = grid({"..@..", "..@.."});
  Query q(map);
  q.pdef->setStartAndGoalStates(q.state(0), q.state(4));
  EXPECT_EQ(q.solve(), ob::PlannerStatus::ABORT);
  EXPECT_FALSE(q.pdef->hasSolution());
  ASSERT_TRUE(q.pdef->hasSolutionNonExistenceProof());
  const auto* proof =
      dynamic_cast<const GridSearchExhausted*>(q.pdef->getSolutionNonExistenceProof().get());
  ASSERT_NE(proof, nullptr);
  EXPECT_EQ(proof->reachable_cells(), 4u);
}

TEST(GridAStar, RejectsInvalidEndpoints) {
  auto map = grid({"..@..", "....."});
  Query q(map);
  q.pdef->setStartAndGoalStates(q.state(2), q.state(4));
  EXPECT_EQ(q.solve(), ob::PlannerStatus::INVALID_START);
  q.pdef->clearStartStates();
  q.pdef->addStartState(q.state(0));
  q.pdef->setGoalState(q.state(2));
  EXPECT_EQ(q.solve(), ob::PlannerStatus::INVALID_GOAL);
}

TEST(GridAStar, HonoursTheTerminationCondition) {
  auto map = maze();
  Query q(map);
  q.pdef->setStartAndGoalStates(q.state(0), q.state(map->index({4, 4})));
  EXPECT_EQ(q.solve(ob::plannerAlwaysTerminatingCondition()), ob::PlannerStatus::TIMEOUT);
  EXPECT_FALSE(q.pdef->hasSolution());
}

TEST(GridAStar, AnyValidityCheckerWorksThroughStates) {
  // The same blocked corridor as a plain OMPL validity function instead of GridValidityChecker.
  auto map = grid({
      "@@@@@@@",
      ".......",
      ".@@@@@.",
      ".......",
  });
  GridSpace g = make_grid_space(map);
  const CellIndex stalled = map->index({1, 3});
  const GridStateSpace* space = g.space.get();
  g.si->setStateValidityChecker([space, map, stalled](const ob::State* s) {
    const CellIndex c = space->cell_of(s);
    return map->passable(c) && c != stalled;
  });
  g.si->setup();
  auto planner = std::make_shared<GridAStar>(g.si);
  auto pdef = std::make_shared<ob::ProblemDefinition>(g.si);
  ob::ScopedState<> from(g.space), to(g.space);
  g.space->set_cell(from.get(), map->index({1, 0}));
  g.space->set_cell(to.get(), map->index({1, 6}));
  pdef->setStartAndGoalStates(from, to);
  planner->setProblemDefinition(pdef);
  ASSERT_EQ(planner->solve(ob::timedPlannerTerminationCondition(1.0)),
            ob::PlannerStatus::EXACT_SOLUTION);
  EXPECT_DOUBLE_EQ(pdef->getSolutionPath()->length(), 10.0);
}

TEST(GridAStar, ObjectivesItUnderstandsAndOneItRefuses) {
  auto map = maze();
  Query q(map);
  const CellIndex from = map->index({2, 2}), to = map->index({0, 9});
  q.pdef->setStartAndGoalStates(q.state(from), q.state(to));
  q.pdef->setOptimizationObjective(std::make_shared<ob::PathLengthOptimizationObjective>(q.g.si));
  ASSERT_EQ(q.solve(), ob::PlannerStatus::EXACT_SOLUTION);
  const double unit_length = q.pdef->getSolutionPath()->length();

  // The step-cost objective prices the path exactly as path_cost() does.
  std::vector<float> overlay(map->size(), 0.25f);
  auto step = std::make_shared<GridStepCostObjective>(q.g.si);
  step->set_extra_cost(overlay);
  q.pdef->clearSolutionPaths();
  q.pdef->setOptimizationObjective(step);
  ASSERT_EQ(q.solve(), ob::PlannerStatus::EXACT_SOLUTION);
  const auto* path = q.pdef->getSolutionPath()->as<og::PathGeometric>();
  EXPECT_DOUBLE_EQ(path->cost(step).value(), path_cost(q.cells(), overlay));
  EXPECT_DOUBLE_EQ(path->cost(step).value(), unit_length * 1.25);

  q.pdef->clearSolutionPaths();
  q.pdef->setOptimizationObjective(std::make_shared<ob::MaximizeMinClearanceObjective>(q.g.si));
  EXPECT_EQ(q.solve(), ob::PlannerStatus::ABORT);
}

TEST(GridAStar, NeedsAGridStateSpace) {
  auto space = std::make_shared<ob::SE2StateSpace>();
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0.0);
  bounds.setHigh(1.0);
  space->setBounds(bounds);
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker([](const ob::State*) { return true; });
  si->setup();
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  ob::ScopedState<> a(space), b(space);
  a.random();
  b.random();
  pdef->setStartAndGoalStates(a, b);
  GridAStar planner(si);
  planner.setProblemDefinition(pdef);
  EXPECT_EQ(planner.solve(ob::timedPlannerTerminationCondition(1.0)), ob::PlannerStatus::ABORT);
}

// ---- the grid-exact motion check ----

TEST(GridMotionValidator, AdjacentCellsAreValidIffBothAreFree) {
  auto map = grid({"..@", "..."});
  GridSpace g = make_grid_space(map);
  ob::ScopedState<> a(g.space), b(g.space);
  const auto motion = [&](CellIndex x, CellIndex y) {
    g.space->set_cell(a.get(), x);
    g.space->set_cell(b.get(), y);
    return g.si->checkMotion(a.get(), b.get());
  };
  EXPECT_TRUE(motion(0, 1));
  EXPECT_TRUE(motion(1, 4));
  EXPECT_FALSE(motion(1, 2));
  EXPECT_TRUE(motion(4, 5));
}

TEST(GridMotionValidator, CatchesTheCornerThatIntervalSamplingClips) {
  // A diagonal from (0,0) to (1,1) passes exactly through the shared corner of the obstacle
  // cell (0,1): OMPL's sampled check sees only free cells, the grid-exact one refuses.
  auto map = grid({".@", ".."});
  GridSpace g = make_grid_space(map);
  ob::ScopedState<> a(g.space), b(g.space);
  g.space->set_cell(a.get(), 0);
  g.space->set_cell(b.get(), 3);
  EXPECT_FALSE(g.si->checkMotion(a.get(), b.get()));
  ob::DiscreteMotionValidator sampled(g.si);
  EXPECT_TRUE(sampled.checkMotion(a.get(), b.get()));

  // The lastValid form stops just before the first bad cell.
  std::pair<ob::State*, double> last{g.si->allocState(), 0.0};
  EXPECT_FALSE(g.si->getMotionValidator()->checkMotion(a.get(), b.get(), last));
  EXPECT_NEAR(last.second, 0.5, 1e-5);
  EXPECT_TRUE(g.si->isValid(last.first));
  g.si->freeState(last.first);
}

TEST(GridSegment, VisitsEveryCellTheSegmentTouches) {
  constexpr std::int32_t rows = 20, cols = 30;
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> ux(0.0, cols), uy(0.0, rows);
  std::uniform_int_distribution<int> pick(0, 3);
  for (int trial = 0; trial < 2000; ++trial) {
    double x0 = ux(rng), y0 = uy(rng), x1 = ux(rng), y1 = uy(rng);
    if (pick(rng) == 0) {  // grid-aligned points make vertex crossings and axis-parallel runs
      x0 = std::floor(x0) + 0.5, y0 = std::floor(y0) + 0.5;
      x1 = std::floor(x1) + 0.5, y1 = std::floor(y1) + 0.5;
    }
    std::vector<CellIndex> chain;
    std::set<CellIndex> touched;
    for_each_segment_cell(rows, cols, x0, y0, x1, y1, [&](CellIndex c, double, SegmentCell kind) {
      if (kind == SegmentCell::on_path) chain.push_back(c);
      touched.insert(c);
      return true;
    });
    const auto cell = [](double x, double y) {
      return static_cast<CellIndex>(static_cast<std::int32_t>(y) * cols +
                                    static_cast<std::int32_t>(x));
    };
    ASSERT_EQ(chain.front(), cell(x0, y0));
    ASSERT_EQ(chain.back(), cell(x1, y1));
    const mapping::GridMap plane(rows, cols);
    ASSERT_TRUE(is_four_connected(plane, chain)) << x0 << "," << y0 << " -> " << x1 << "," << y1;
    EXPECT_EQ(chain.size() - 1,
              static_cast<std::size_t>(plane.manhattan(chain.front(), chain.back())));
    for (int k = 0; k <= 1000; ++k) {  // dense samples all land in touched cells
      const double t = k / 1000.0;
      ASSERT_TRUE(touched.contains(cell(x0 + t * (x1 - x0), y0 + t * (y1 - y0))));
    }
  }
}

}  // namespace
}  // namespace hac::planning
