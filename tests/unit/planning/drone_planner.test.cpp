// DronePlanner: RRTConnect in 3D behind the same kind of API as GridPlanner, with analytic
// worlds, and OccupancyMap3D plugged in through its clearance function.
#include "hac/planning/drone_planner.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "hac/mapping/occupancy3d.hpp"
#include "planning_test_support.hpp"

namespace hac::planning {
namespace {

using namespace std::chrono_literals;

const Box3 world{{0.0, 0.0, 0.0}, {10.0, 10.0, 5.0}};

/// A wall across the whole width between start and goal, 3 m high: the way is over it.
bool free_of_wall(double x, double, double z) {
  return !(x >= 4.0 && x <= 6.0 && z <= 3.0);
}

/// Euclidean distance to the box [4,6] x [2,8] x [0,5] (0 inside), a 1-Lipschitz clearance.
double clearance_to_pillar(double x, double y, double z) {
  const double dx = std::max({4.0 - x, 0.0, x - 6.0});
  const double dy = std::max({2.0 - y, 0.0, y - 8.0});
  const double dz = std::max({0.0 - z, 0.0, z - 5.0});
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

/// Samples every segment of `path` every millimetre.
template <class Free>
void expect_every_point_free(const DronePath& path, Free&& free) {
  ASSERT_GE(path.size(), 2u);
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const Point3 a = path[i], b = path[i + 1];
    const double length = std::hypot(b.x - a.x, b.y - a.y, b.z - a.z);
    const int steps = std::max(1, static_cast<int>(length / 0.001));
    for (int k = 0; k <= steps; ++k) {
      const double t = static_cast<double>(k) / steps;
      const Point3 p{a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.z + t * (b.z - a.z)};
      ASSERT_TRUE(free(p)) << "segment " << i << " at t=" << t << ": " << p.x << "," << p.y << ","
                           << p.z;
    }
  }
}

TEST(DronePlanner, FliesOverAWall) {
  auto planner = DronePlanner::with_validity(world, free_of_wall, 0.01);
  ASSERT_TRUE(planner.has_value());
  const Point3 from{1.0, 5.0, 1.0}, to{9.0, 5.0, 1.0};
  EXPECT_FALSE(planner->segment_free(from, to));
  for (bool simplify : {false, true}) {
    const auto path = planner->plan(from, to, {.time_budget = 2s, .simplify = simplify});
    ASSERT_TRUE(path.has_value()) << to_string(path.error());
    EXPECT_EQ(path->front(), from);
    EXPECT_EQ(path->back(), to);
    // Sampled at 1 cm, a segment may clip a corner by at most half of that.
    expect_every_point_free(
        *path, [](Point3 p) { return !(p.x >= 4.005 && p.x <= 5.995 && p.z <= 2.995); });
    const double top = std::ranges::max(*path, {}, &Point3::z).z;
    EXPECT_GT(top, 3.0);
    for (const Point3& p : *path) EXPECT_TRUE(planner->is_free(p));
  }
}

TEST(DronePlanner, KeepsItsRadiusAroundAPillar) {
  constexpr double radius = 0.5;
  auto planner = DronePlanner::with_clearance(world, clearance_to_pillar, radius, 0.005);
  ASSERT_TRUE(planner.has_value());
  const Point3 from{2.0, 5.0, 2.5}, to{8.0, 5.0, 2.5};
  EXPECT_FALSE(planner->segment_free(from, to));
  EXPECT_TRUE(planner->segment_free({2.0, 1.0, 2.5}, {8.0, 1.0, 2.5}));  // 1 m from the pillar
  const auto path = planner->plan(from, to);
  ASSERT_TRUE(path.has_value()) << to_string(path.error());
  expect_every_point_free(*path, [&](Point3 p) {
    // Sphere tracing may cut into the margin by at most its tolerance.
    return clearance_to_pillar(p.x, p.y, p.z) > radius - 0.005;
  });
}

TEST(DronePlanner, EveryPathInAClutteredWorldIsValid) {
  // Random spheres: the setting where OMPL's simplifier sometimes returns invalid paths.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(1.0, 9.0), uz(0.5, 4.5), ur(0.3, 0.9);
  std::vector<std::array<double, 4>> spheres(40);
  for (auto& s : spheres) s = {ux(rng), ux(rng), uz(rng), ur(rng)};
  const auto free = [&](double x, double y, double z) {
    for (const auto& s : spheres)
      if (std::hypot(x - s[0], y - s[1], z - s[2]) <= s[3]) return false;
    return true;
  };
  auto planner = DronePlanner::with_validity(world, free, 0.005);
  ASSERT_TRUE(planner.has_value());
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int solved = 0;
  for (int query = 0; query < 30; ++query) {
    Point3 from, to;
    do from = {0.2 + 9.6 * u(rng), 0.2 + 9.6 * u(rng), 0.2 + 4.6 * u(rng)};
    while (!free(from.x, from.y, from.z));
    do to = {0.2 + 9.6 * u(rng), 0.2 + 9.6 * u(rng), 0.2 + 4.6 * u(rng)};
    while (!free(to.x, to.y, to.z));
    const auto path = planner->plan(from, to, {.time_budget = 1s});
    if (!path) {
      EXPECT_EQ(path.error(), PlanError::timeout);
      continue;
    }
    ++solved;
    EXPECT_EQ(path->front(), from);
    EXPECT_EQ(path->back(), to);
    // Each segment was checked at 5 mm; sample at 1 mm with a 5 mm allowance on the radius.
    expect_every_point_free(*path, [&](Point3 p) {
      for (const auto& s : spheres)
        if (std::hypot(p.x - s[0], p.y - s[1], p.z - s[2]) <= s[3] - 0.005) return false;
      return true;
    });
  }
  EXPECT_GE(solved, 25);
}

TEST(DronePlanner, ReportsBadQueriesAndArguments) {
  auto planner = DronePlanner::with_validity(world, free_of_wall, 0.05);
  ASSERT_TRUE(planner.has_value());
  EXPECT_EQ(planner->plan({5.0, 5.0, 1.0}, {9.0, 5.0, 1.0}).error(), PlanError::start_invalid);
  EXPECT_EQ(planner->plan({1.0, 5.0, 1.0}, {5.0, 5.0, 1.0}).error(), PlanError::goal_invalid);
  EXPECT_EQ(planner->plan({1.0, 5.0, 1.0}, {11.0, 5.0, 1.0}).error(), PlanError::goal_invalid);

  const auto sealed = [](double x, double, double) { return x < 4.0 || x > 6.0; };
  auto blocked = DronePlanner::with_validity(world, sealed, 0.05);
  ASSERT_TRUE(blocked.has_value());
  EXPECT_EQ(blocked->plan({1.0, 5.0, 1.0}, {9.0, 5.0, 1.0}, {.time_budget = 50ms}).error(),
            PlanError::timeout);

  EXPECT_EQ(DronePlanner::with_validity({{0, 0, 0}, {0, 1, 1}}, free_of_wall, 0.1).error(),
            PlanError::invalid_argument);
  EXPECT_EQ(DronePlanner::with_validity(world, nullptr, 0.1).error(), PlanError::invalid_argument);
  EXPECT_EQ(DronePlanner::with_validity(world, free_of_wall, 0.0).error(),
            PlanError::invalid_argument);
  EXPECT_EQ(DronePlanner::with_clearance(world, clearance_to_pillar, -1.0).error(),
            PlanError::invalid_argument);
}

TEST(DronePlanner, PlugsIntoOccupancyMap3D) {
  // Two shelf rows across a small floor; the drone crosses them between aisles.
  const auto floor = test::grid({
      "..........",
      ".@@@@@@@@.",
      "..........",
      ".@@@@@@@@.",
      "..........",
  });
  mapping::Occupancy3DParams params;
  params.resolution = 0.1;
  params.obstacle_height = 2.0;
  params.ceiling_height = 4.0;
  const auto occupancy = mapping::OccupancyMap3D::from_grid(*floor, params);
  ASSERT_TRUE(occupancy.has_value()) << occupancy.error().message();
  const mapping::Bounds3D& b = occupancy->bounds();
  const double pad = params.resolution * std::sqrt(3.0);
  constexpr double radius = 0.1;
  auto planner = DronePlanner::with_clearance(
      {{b.min_x, b.min_y, b.min_z}, {b.max_x, b.max_y, b.max_z}},
      [&](double x, double y, double z) { return occupancy->clearance(x, y, z); }, radius + pad,
      params.resolution / 2);
  ASSERT_TRUE(planner.has_value());
  const Point3 from{5.0, 0.5, 1.0}, to{5.0, 4.5, 1.0};  // aisle 0 to aisle 4, under shelf top
  const auto path = planner->plan(from, to, {.time_budget = 2s});
  ASSERT_TRUE(path.has_value()) << to_string(path.error());
  expect_every_point_free(*path, [&](Point3 p) { return !occupancy->occupied(p.x, p.y, p.z); });
}

}  // namespace
}  // namespace hac::planning
