// GridPlanner, the fleet's planning API: optimality against BFS/Dijkstra references, errors,
// per-query options, determinism and the one-planner-per-thread contract.
#include "hac/planning/grid_planner.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "planning_test_support.hpp"

namespace hac::planning {
namespace {

using test::bfs_distance;
using test::grid;
using test::no_path;

/// Asserts `path` is a valid answer to (from, to) on `map`.
void expect_valid(const mapping::GridMap& map, const GridPath& path, CellIndex from, CellIndex to) {
  ASSERT_FALSE(path.empty());
  EXPECT_EQ(path.front(), from);
  EXPECT_EQ(path.back(), to);
  EXPECT_TRUE(is_four_connected(map, path));
}

/// Plans every ordered pair of free cells and compares with BFS.
void expect_optimal_all_pairs(const std::shared_ptr<const mapping::GridMap>& map) {
  GridPlanner planner(map);
  for (CellIndex a = 0; a < map->size(); ++a) {
    if (!map->passable(a)) continue;
    for (CellIndex b = 0; b < map->size(); ++b) {
      if (!map->passable(b)) continue;
      const std::int64_t expected = bfs_distance(*map, a, b);
      const auto path = planner.plan(a, b);
      if (expected == no_path) {
        ASSERT_FALSE(path.has_value()) << a << " -> " << b;
        EXPECT_EQ(path.error(), PlanError::unreachable);
        continue;
      }
      ASSERT_TRUE(path.has_value()) << a << " -> " << b << ": " << to_string(path.error());
      EXPECT_EQ(static_cast<std::int64_t>(path->size()) - 1, expected) << a << " -> " << b;
      expect_valid(*map, *path, a, b);
    }
  }
}

TEST(GridPlanner, OptimalOnHandMadeGrids) {
  expect_optimal_all_pairs(grid({
      "..........",
      ".@@@@@@@@.",
      ".@......@.",
      ".@.@@@@.@.",
      ".@.@..@.@.",
      ".@.@@.@...",
      "...@..@@@.",
  }));
  expect_optimal_all_pairs(grid({
      "@.@.@.@",
      ".......",
      "@.@@@.@",
      ".......",
  }));
  expect_optimal_all_pairs(grid({"........"}));          // one row
  expect_optimal_all_pairs(grid({".", ".", "@", "."}));  // one column, split in two
}

TEST(GridPlanner, StartAtGoalGivesOneCell) {
  auto map = grid({"...", "..."});
  GridPlanner planner(map);
  const auto path = planner.plan(4, 4);
  ASSERT_TRUE(path.has_value());
  EXPECT_EQ(*path, GridPath{4});
  EXPECT_EQ(planner.distance(4, 4).value(), 0u);
}

TEST(GridPlanner, WalledOffGoalIsUnreachable) {
  auto map = grid({
      "...@...",
      "...@.@.",
      "...@@..",
  });
  GridPlanner planner(map);
  const auto path = planner.plan(map->index({0, 0}), map->index({0, 6}));
  ASSERT_FALSE(path.has_value());
  EXPECT_EQ(path.error(), PlanError::unreachable);
  EXPECT_EQ(planner.last_expanded(), 0u);  // different components: no search needed
}

TEST(GridPlanner, StartSealedInAPocketIsProvenBySearch) {
  // The goal's side is too big for the pocket flood, so A* proves it, expanding only the
  // start's pocket (the start cell).
  auto map = std::make_shared<mapping::GridMap>(3, 250);
  GridPlanner planner(map);
  const std::vector<CellIndex> stalled{map->index({0, 1}), map->index({1, 0})};
  const auto path = planner.plan(map->index({0, 0}), map->index({2, 249}), {.blocked = stalled});
  ASSERT_FALSE(path.has_value());
  EXPECT_EQ(path.error(), PlanError::unreachable);
  EXPECT_EQ(planner.last_expanded(), 1u);
}

TEST(GridPlanner, GoalSealedInAPocketIsFoundWithoutASearch) {
  auto map = grid({
      "..............................",
      "..............................",
      "..............................",
  });
  GridPlanner planner(map);
  const CellIndex goal = map->index({0, 29});
  const std::vector<CellIndex> stalled{map->index({0, 28}), map->index({1, 29})};
  const auto path = planner.plan(map->index({2, 0}), goal, {.blocked = stalled});
  ASSERT_FALSE(path.has_value());
  EXPECT_EQ(path.error(), PlanError::unreachable);
  EXPECT_EQ(planner.last_expanded(), 1u);  // the flood from the goal, not 88 cells of A*
  EXPECT_EQ(planner.distance(map->index({2, 0}), goal).value(), 31u);
}

TEST(ConnectedComponents, LabelsEachRegion) {
  auto map = grid({
      "..@.",
      "@@@.",
      ".@..",
  });
  const auto label = connected_components(*map);
  EXPECT_EQ(label[0], 0u);
  EXPECT_EQ(label[1], 0u);
  EXPECT_EQ(label[2], no_component);
  EXPECT_EQ(label[3], 1u);
  EXPECT_EQ(label[map->index({2, 3})], 1u);
  EXPECT_EQ(label[map->index({2, 2})], 1u);
  EXPECT_EQ(label[map->index({2, 0})], 2u);
}

TEST(GridPlanner, InvalidEndpoints) {
  auto map = grid({"..@", "..."});
  GridPlanner planner(map);
  EXPECT_EQ(planner.plan(2, 0).error(), PlanError::start_invalid);   // obstacle
  EXPECT_EQ(planner.plan(99, 0).error(), PlanError::start_invalid);  // outside
  EXPECT_EQ(planner.plan(mapping::invalid_cell, 0).error(), PlanError::start_invalid);
  EXPECT_EQ(planner.plan(0, 2).error(), PlanError::goal_invalid);
  EXPECT_EQ(planner.plan(0, 6).error(), PlanError::goal_invalid);
  const std::vector<CellIndex> blocked{5};
  EXPECT_EQ(planner.plan(0, 5, {.blocked = blocked}).error(), PlanError::goal_invalid);
}

TEST(GridPlanner, NullEmptyOrMovedFromPlannerFailsCleanly) {
  GridPlanner none(nullptr);
  EXPECT_EQ(none.plan(0, 0).error(), PlanError::start_invalid);
  GridPlanner empty(std::make_shared<mapping::GridMap>());
  EXPECT_EQ(empty.plan(0, 0).error(), PlanError::start_invalid);
  GridPlanner planner(grid({".."}));
  GridPlanner moved = std::move(planner);
  EXPECT_EQ(moved.distance(0, 1).value(), 1u);
  EXPECT_EQ(planner.plan(0, 1).error(),
            PlanError::start_invalid);  // NOLINT(bugprone-use-after-move)
}

TEST(GridPlanner, BlockedCellsAreAvoidedForOneQueryOnly) {
  // Two routes from S (row 1, col 0) to G (row 1, col 6): the middle row (6 moves) or the
  // detour through row 3 (10 moves).
  auto map = grid({
      "@@@@@@@",
      ".......",
      ".@@@@@.",
      ".......",
  });
  const CellIndex s = map->index({1, 0}), g = map->index({1, 6});
  GridPlanner planner(map);
  EXPECT_EQ(planner.distance(s, g).value(), 6u);

  const std::vector<CellIndex> stalled{map->index({1, 3})};
  const auto detour = planner.plan(s, g, {.blocked = stalled});
  ASSERT_TRUE(detour.has_value());
  EXPECT_EQ(detour->size() - 1, 10u);
  EXPECT_EQ(std::ranges::count(*detour, stalled[0]), 0);
  EXPECT_EQ(static_cast<std::int64_t>(detour->size()) - 1, bfs_distance(*map, s, g, stalled));

  // The start cell is exempt: the robot itself stands there.
  const std::vector<CellIndex> with_start{s, stalled[0]};
  EXPECT_EQ(planner.distance(s, g, {.blocked = with_start}).value(), 10u);

  const std::vector<CellIndex> both_routes{map->index({1, 3}), map->index({3, 3})};
  EXPECT_EQ(planner.plan(s, g, {.blocked = both_routes}).error(), PlanError::unreachable);

  // Nothing leaks into the next query.
  EXPECT_EQ(planner.distance(s, g).value(), 6u);
}

TEST(GridPlanner, CostOverlayChangesThePath) {
  auto map = grid({
      ".......",
      ".......",
      ".......",
  });
  const CellIndex s = map->index({1, 0}), g = map->index({1, 6});
  GridPlanner planner(map);
  const auto direct = planner.plan(s, g);
  ASSERT_TRUE(direct.has_value());
  EXPECT_EQ(direct->size() - 1, 6u);

  // Congestion on the middle of the straight route: going round costs 2 more moves but
  // avoids 5 congested cells.
  std::vector<float> congestion(map->size(), 0.0f);
  for (std::int32_t c = 1; c <= 5; ++c) congestion[map->index({1, c})] = 3.0f;
  const auto around = planner.plan(s, g, {.extra_cost = congestion});
  ASSERT_TRUE(around.has_value());
  expect_valid(*map, *around, s, g);
  EXPECT_NE(*around, *direct);
  EXPECT_EQ(around->size() - 1, 8u);
  EXPECT_DOUBLE_EQ(path_cost(*around, congestion), 8.0);
  EXPECT_DOUBLE_EQ(path_cost(*direct, congestion), 6.0 + 5 * 3.0);
}

TEST(GridPlanner, CostOverlayPathsAreCheapest) {
  auto map = test::load_shared_map("room-32-32-4.map");
  ASSERT_TRUE(map);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> cost(0.0f, 4.0f);
  std::vector<float> overlay(map->size());
  for (float& c : overlay) c = cost(rng);
  const auto cells = test::random_free_cells(*map, 200, 11);
  GridPlanner planner(map);
  for (std::size_t i = 0; i + 1 < cells.size(); i += 2) {
    const double expected = test::dijkstra_cost(*map, cells[i], cells[i + 1], overlay);
    const auto path = planner.plan(cells[i], cells[i + 1], {.extra_cost = overlay});
    if (expected < 0) {
      EXPECT_EQ(path.error(), PlanError::unreachable);
      continue;
    }
    ASSERT_TRUE(path.has_value()) << to_string(path.error());
    expect_valid(*map, *path, cells[i], cells[i + 1]);
    EXPECT_NEAR(path_cost(*path, overlay), expected, 1e-3);
  }
}

TEST(GridPlanner, BadOverlayIsAnInvalidArgument) {
  auto map = grid({"....", "...."});
  GridPlanner planner(map);
  const std::vector<float> short_overlay(3, 0.0f);
  EXPECT_EQ(planner.plan(0, 3, {.extra_cost = short_overlay}).error(), PlanError::invalid_argument);
  std::vector<float> negative(map->size(), 0.0f);
  negative[1] = -0.5f;
  EXPECT_EQ(planner.plan(0, 3, {.extra_cost = negative}).error(), PlanError::invalid_argument);
  std::vector<float> nan(map->size(), 0.0f);
  nan[1] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(planner.plan(0, 3, {.extra_cost = nan}).error(), PlanError::invalid_argument);
  EXPECT_EQ(planner.distance(0, 3).value(), 3u);  // and the planner still works
}

TEST(GridPlanner, SameQuerySamePath) {
  auto map = test::load_shared_map("warehouse-10-20-10-2-1.map");
  ASSERT_TRUE(map);
  const auto cells = test::random_free_cells(*map, 100, 3);
  GridPlanner first(map), second(map);
  std::vector<GridPath> paths;
  for (std::size_t i = 0; i + 1 < cells.size(); i += 2)
    paths.push_back(first.plan(cells[i], cells[i + 1]).value());
  // A fresh planner, and the same planner after other queries, give identical paths.
  for (std::size_t i = 0; i + 1 < cells.size(); i += 2) {
    EXPECT_EQ(second.plan(cells[i], cells[i + 1]).value(), paths[i / 2]);
    EXPECT_EQ(first.plan(cells[i], cells[i + 1]).value(), paths[i / 2]);
  }
}

TEST(GridPlanner, ZeroTimeBudgetTimesOut) {
  auto map = test::load_shared_map("warehouse_large.map");
  ASSERT_TRUE(map);
  const auto cells = test::random_free_cells(*map, 2, 5);
  GridPlanner planner(map);
  EXPECT_EQ(planner.plan(cells[0], cells[1], {.time_budget = std::chrono::microseconds(0)}).error(),
            PlanError::timeout);
  EXPECT_TRUE(
      planner.plan(cells[0], cells[1], {.time_budget = std::chrono::seconds(5)}).has_value());
}

TEST(GridPlanner, OnePlannerPerThreadOnASharedMap) {
  auto map = test::load_shared_map("warehouse_large.map");
  ASSERT_TRUE(map);
  const auto cells = test::random_free_cells(*map, 400, 9);
  std::vector<std::uint32_t> reference;
  {
    GridPlanner planner(map);
    for (std::size_t i = 0; i + 1 < cells.size(); i += 2)
      reference.push_back(planner.distance(cells[i], cells[i + 1]).value());
  }
  std::vector<std::uint32_t> got[2];
  std::thread workers[2];
  for (int w = 0; w < 2; ++w) {
    workers[w] = std::thread([&, w] {
      GridPlanner planner(map);
      for (std::size_t i = 0; i + 1 < cells.size(); i += 2)
        got[w].push_back(planner.distance(cells[i], cells[i + 1]).value_or(0));
    });
  }
  for (auto& t : workers) t.join();
  EXPECT_EQ(got[0], reference);
  EXPECT_EQ(got[1], reference);
}

TEST(DistanceField, MatchesBreadthFirstSearch) {
  auto map = test::load_shared_map("random-32-32-20.map");
  ASSERT_TRUE(map);
  for (CellIndex goal : test::random_free_cells(*map, 5, 1)) {
    const auto field = distance_field(*map, goal);
    ASSERT_TRUE(field.has_value());
    for (CellIndex c = 0; c < map->size(); ++c) {
      const std::int64_t d = bfs_distance(*map, c, goal);
      if (d == no_path)
        EXPECT_EQ((*field)[c], unreachable_distance);
      else
        EXPECT_EQ((*field)[c], static_cast<std::uint32_t>(d));
    }
  }
  EXPECT_EQ(distance_field(*map, mapping::invalid_cell).error(), PlanError::goal_invalid);
}

TEST(PlanError, HasNames) {
  EXPECT_EQ(to_string(PlanError::unreachable), "unreachable");
  EXPECT_EQ(to_string(PlanError::invalid_argument), "invalid_argument");
}

}  // namespace
}  // namespace hac::planning
