// GridPlanner on every map of shared/maps: many random queries, each checked for validity and
// for optimality against a breadth-first distance field.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <vector>

#include "hac/planning/grid_planner.hpp"
#include "planning_test_support.hpp"

namespace hac::planning {
namespace {

std::vector<std::string> shared_map_files() {
  std::vector<std::string> out;
  for (const auto& entry : std::filesystem::directory_iterator(test::shared_dir() / "maps"))
    if (entry.path().extension() == ".map") out.push_back(entry.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

class SharedMaps : public ::testing::TestWithParam<std::string> {};

TEST_P(SharedMaps, RandomQueriesAreValidAndShortest) {
  auto map = test::load_shared_map(GetParam());
  ASSERT_TRUE(map);
  GridPlanner planner(map);
  constexpr std::size_t goals = 20, starts_per_goal = 25;
  const auto goal_cells = test::random_free_cells(*map, goals, 2024);
  const auto start_cells = test::random_free_cells(*map, goals * starts_per_goal, 1968);
  std::size_t solved = 0;
  for (std::size_t g = 0; g < goals; ++g) {
    const CellIndex goal = goal_cells[g];
    const auto field = distance_field(*map, goal);
    ASSERT_TRUE(field.has_value());
    for (std::size_t k = 0; k < starts_per_goal; ++k) {
      const CellIndex start = start_cells[g * starts_per_goal + k];
      const auto path = planner.plan(start, goal);
      if ((*field)[start] == unreachable_distance) {
        ASSERT_FALSE(path.has_value());
        EXPECT_EQ(path.error(), PlanError::unreachable);
        continue;
      }
      ASSERT_TRUE(path.has_value()) << start << " -> " << goal << ": " << to_string(path.error());
      ASSERT_EQ(path->front(), start);
      ASSERT_EQ(path->back(), goal);
      ASSERT_TRUE(is_four_connected(*map, *path));
      ASSERT_EQ(path->size() - 1, (*field)[start]) << start << " -> " << goal;
      ++solved;
    }
  }
  EXPECT_GT(solved, goals * starts_per_goal / 2);
  // Spot-check the field itself against the textbook search.
  for (std::size_t k = 0; k < 10; ++k) {
    const auto field = distance_field(*map, goal_cells[0]).value();
    const CellIndex s = start_cells[k];
    const std::int64_t d = test::bfs_distance(*map, s, goal_cells[0]);
    EXPECT_EQ(field[s], d == test::no_path ? unreachable_distance : static_cast<std::uint32_t>(d));
  }
}

INSTANTIATE_TEST_SUITE_P(AllMaps, SharedMaps, ::testing::ValuesIn(shared_map_files()),
                         [](const ::testing::TestParamInfo<std::string>& param_info) {
                           std::string name =
                               param_info.param.substr(0, param_info.param.size() - 4);
                           for (char& c : name)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });

}  // namespace
}  // namespace hac::planning
