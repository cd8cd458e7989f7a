#include "hac/mapping/occupancy3d.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <thread>
#include <vector>

#include "hac/mapping/movingai.hpp"
#include "hac/mapping/warehouse_generator.hpp"

namespace hac::mapping {
namespace {

/// 5 x 5 cells, one shelf in the middle: cell (2, 2), x and y in [2, 3) m, z in [0, 2) m.
GridMap one_shelf() {
  GridMap map(5, 5, "one_shelf");
  map.set_terrain(map.index({2, 2}), Terrain::obstacle);
  return map;
}

OccupancyMap3D build(const GridMap& grid, const Occupancy3DParams& p = {}) {
  auto m = OccupancyMap3D::from_grid(grid, p);
  EXPECT_TRUE(m.has_value()) << m.error().message();
  return std::move(*m);
}

TEST(OccupancyMap3D, BoundsAndVoxelCounts) {
  const OccupancyMap3D m = build(one_shelf());
  const Bounds3D& b = m.bounds();
  EXPECT_DOUBLE_EQ(b.min_x, 0.0);
  EXPECT_DOUBLE_EQ(b.max_x, 5.0);
  EXPECT_DOUBLE_EQ(b.max_y, 5.0);
  EXPECT_DOUBLE_EQ(b.max_z, 4.0);
  EXPECT_EQ(m.voxel_count(), 20u * 20u * 16u);
  EXPECT_EQ(m.occupied_voxel_count(), 4u * 4u * 8u);  // 1 m x 1 m x 2 m at 0.25 m
}

TEST(OccupancyMap3D, AShelfColumnIsOccupiedBelowItsHeightAndFreeAbove) {
  const OccupancyMap3D m = build(one_shelf());
  for (double z : {0.0, 0.1, 1.0, 1.9, 1.99}) EXPECT_TRUE(m.occupied(2.5, 2.5, z)) << z;
  for (double z : {2.0, 2.01, 2.1, 3.0, 3.99}) EXPECT_FALSE(m.occupied(2.5, 2.5, z)) << z;
  // The shelf covers exactly [2, 3) in x and y.
  EXPECT_TRUE(m.occupied(2.0, 2.0, 1.0));
  EXPECT_TRUE(m.occupied(2.99, 2.99, 1.0));
  EXPECT_FALSE(m.occupied(1.99, 2.5, 1.0));
  EXPECT_FALSE(m.occupied(3.0, 2.5, 1.0));
  EXPECT_FALSE(m.occupied(2.5, 3.01, 1.0));
  EXPECT_FALSE(m.occupied(0.5, 0.5, 0.5));
}

TEST(OccupancyMap3D, UnknownSpaceOutsideTheBoundsIsOccupied) {
  const OccupancyMap3D m = build(one_shelf());
  EXPECT_TRUE(m.occupied(-0.01, 1.0, 1.0));
  EXPECT_TRUE(m.occupied(5.0, 1.0, 1.0));
  EXPECT_TRUE(m.occupied(1.0, 5.0, 1.0));
  EXPECT_TRUE(m.occupied(1.0, 1.0, -0.01));
  EXPECT_TRUE(m.occupied(1.0, 1.0, 4.0));
  EXPECT_TRUE(m.occupied(std::nan(""), 1.0, 1.0));
  EXPECT_DOUBLE_EQ(m.clearance(1.0, 1.0, 4.5), 0.0);
  EXPECT_DOUBLE_EQ(m.clearance(-1.0, 1.0, 1.0), 0.0);
}

TEST(OccupancyMap3D, ClearanceIsTheCentreDistanceToTheNearestShelfVoxel) {
  const OccupancyMap3D m = build(one_shelf());
  // Shelf voxel centres: x, y in {2.125 .. 2.875}, z in {0.125 .. 1.875}.
  EXPECT_DOUBLE_EQ(m.clearance(2.6, 2.6, 1.0), 0.0);          // inside
  EXPECT_NEAR(m.clearance(1.875, 2.625, 1.125), 0.25, 1e-6);  // the neighbouring voxel
  EXPECT_NEAR(m.clearance(1.125, 2.625, 1.125), 1.0, 1e-6);
  EXPECT_NEAR(m.clearance(1.1, 2.7, 1.2), 1.0, 1e-6);                   // any point of that voxel
  EXPECT_NEAR(m.clearance(2.625, 2.625, 3.125), 1.25, 1e-6);            // above: 3.125 - 1.875
  EXPECT_NEAR(m.clearance(2.625, 2.625, 2.125), 0.25, 1e-6);            // just above the top
  EXPECT_NEAR(m.clearance(1.625, 1.625, 1.125), std::sqrt(0.5), 1e-6);  // diagonal: (0.5, 0.5, 0)
  EXPECT_NEAR(m.clearance(1.375, 1.625, 2.375), std::sqrt(0.75 * 0.75 + 0.25 + 0.25), 1e-6);
  // (0.125, 0.125, 3.875) is sqrt(12) = 3.46 m from (2.125, 2.125, 1.875): capped at 2 m.
  EXPECT_DOUBLE_EQ(m.clearance(0.125, 0.125, 3.875), 2.0);
}

TEST(OccupancyMap3D, FloorAndCeilingAreNotObstacles) {
  GridMap empty(4, 4, "empty");
  const OccupancyMap3D m = build(empty);
  EXPECT_EQ(m.occupied_voxel_count(), 0u);
  EXPECT_FALSE(m.occupied(2.0, 2.0, 0.0));
  EXPECT_DOUBLE_EQ(m.clearance(2.0, 2.0, 0.01), 2.0);
  EXPECT_DOUBLE_EQ(m.clearance(2.0, 2.0, 3.99), 2.0);
}

TEST(OccupancyMap3D, ParametersShapeTheVolume) {
  Occupancy3DParams p;
  p.cell_size = 2.0;
  p.resolution = 0.5;
  p.obstacle_height = 1.2;  // layers with centre 0.25 and 0.75 are shelf; 1.25 is not
  p.ceiling_height = 2.9;   // rounded up to 3.0
  p.max_clearance = 1.0;
  const OccupancyMap3D m = build(one_shelf(), p);
  EXPECT_DOUBLE_EQ(m.bounds().max_x, 10.0);
  EXPECT_DOUBLE_EQ(m.bounds().max_z, 3.0);
  EXPECT_DOUBLE_EQ(m.params().ceiling_height, 3.0);
  EXPECT_EQ(m.voxel_count(), 20u * 20u * 6u);
  EXPECT_EQ(m.occupied_voxel_count(), 4u * 4u * 2u);
  EXPECT_TRUE(m.occupied(5.0, 5.0, 0.9));
  EXPECT_FALSE(m.occupied(5.0, 5.0, 1.0));
  EXPECT_TRUE(m.occupied(4.0, 4.0, 0.1));
  EXPECT_FALSE(m.occupied(3.99, 4.0, 0.1));
  EXPECT_DOUBLE_EQ(m.clearance(0.1, 0.1, 2.9), 1.0);  // capped
  EXPECT_EQ(m.cell_at(5.5, 4.1), (Cell{2, 2}));
  EXPECT_EQ(m.cell_at(-0.1, 0.0), (Cell{0, -1}));
}

TEST(OccupancyMap3D, MatchesTheGridForEveryCellOfAWarehouse) {
  WarehouseParams wp;
  wp.shelf_block_rows = 3;
  wp.shelf_block_cols = 2;
  wp.pick_stations = 4;
  wp.drop_stations = 2;
  wp.chargers = 2;
  const auto grid = generate_warehouse(wp);
  ASSERT_TRUE(grid.has_value());
  const OccupancyMap3D m = build(*grid);
  for (CellIndex i = 0; i < grid->size(); ++i) {
    const Cell c = grid->cell(i);
    const double x = c.col + 0.5, y = c.row + 0.5;
    ASSERT_EQ(m.occupied(x, y, 1.0), !grid->passable(i)) << c.row << "," << c.col;
    ASSERT_FALSE(m.occupied(x, y, 3.0)) << c.row << "," << c.col;
    ASSERT_EQ(m.clearance(x, y, 1.0) == 0.0, !grid->passable(i));
    ASSERT_EQ(m.cell_at(x, y), c);
  }
}

TEST(OccupancyMap3D, RandomPointsMatchTheExtrusionRule) {
  const auto grid = generate_warehouse(default_warehouse_params());
  ASSERT_TRUE(grid.has_value());
  Occupancy3DParams p;
  p.obstacle_height = 1.3;  // layers with centres 0.125 .. 1.125 are shelf: solid up to 1.25 m
  const OccupancyMap3D m = build(*grid, p);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(0, 100), uy(0, 76), uz(0, 4);
  for (int i = 0; i < 100000; ++i) {
    const double x = ux(rng), y = uy(rng), z = uz(rng);
    const Cell c = m.cell_at(x, y);
    const bool shelf = !grid->passable(c);
    ASSERT_EQ(m.occupied(x, y, z), shelf && z < 1.25) << x << " " << y << " " << z;
  }
}

TEST(OccupancyMap3D, ClearanceMatchesABruteForceDistanceTransform) {
  // A 6 x 6 grid with a few shelves, at 0.5 m: every voxel against every shelf voxel.
  GridMap grid(6, 6, "scatter");
  for (Cell c : {Cell{0, 0}, Cell{1, 4}, Cell{3, 2}, Cell{3, 3}, Cell{5, 5}})
    grid.set_terrain(grid.index(c), Terrain::obstacle);
  Occupancy3DParams p;
  p.resolution = 0.5;
  p.obstacle_height = 1.0;
  p.ceiling_height = 3.0;
  p.max_clearance = 2.5;
  const OccupancyMap3D m = build(grid, p);
  std::vector<std::array<double, 3>> shelf_voxels;
  for (int iy = 0; iy < 12; ++iy)
    for (int ix = 0; ix < 12; ++ix)
      for (int iz = 0; iz < 2; ++iz)
        if (!grid.passable(Cell{iy / 2, ix / 2}))
          shelf_voxels.push_back({ix * 0.5 + 0.25, iy * 0.5 + 0.25, iz * 0.5 + 0.25});
  for (int iy = 0; iy < 12; ++iy)
    for (int ix = 0; ix < 12; ++ix)
      for (int iz = 0; iz < 6; ++iz) {
        const double x = ix * 0.5 + 0.25, y = iy * 0.5 + 0.25, z = iz * 0.5 + 0.25;
        double best = 1e9;
        for (const auto& v : shelf_voxels)
          best = std::min(best, std::hypot(x - v[0], y - v[1], z - v[2]));
        ASSERT_NEAR(m.clearance(x, y, z), std::min(best, 2.5), 1e-5) << x << " " << y << " " << z;
      }
}

TEST(OccupancyMap3D, ConcurrentReadersSeeTheSameAnswers) {
  const auto grid = generate_warehouse(default_warehouse_params());
  ASSERT_TRUE(grid.has_value());
  Occupancy3DParams p;
  p.resolution = 0.5;
  const OccupancyMap3D m = build(*grid, p);
  struct Sample {
    double x, y, z;
  };
  std::vector<Sample> samples;
  for (int i = 0; i < 20000; ++i)
    samples.push_back({(i * 7919 % 10000) / 100.0, (i * 104729 % 7600) / 100.0, (i % 40) / 10.0});
  std::vector<double> expected;
  for (const Sample& s : samples)
    expected.push_back(m.clearance(s.x, s.y, s.z) + (m.occupied(s.x, s.y, s.z) ? 100 : 0));
  std::vector<int> mismatches(4, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      const OccupancyMap3D copy = m;  // copies share the data
      for (std::size_t i = 0; i < samples.size(); ++i) {
        const Sample& s = samples[(i + static_cast<std::size_t>(t) * 5000) % samples.size()];
        const double got = copy.clearance(s.x, s.y, s.z) + (copy.occupied(s.x, s.y, s.z) ? 100 : 0);
        if (got != expected[(i + static_cast<std::size_t>(t) * 5000) % samples.size()])
          ++mismatches[static_cast<std::size_t>(t)];
      }
    });
  for (auto& th : threads) th.join();
  for (int t = 0; t < 4; ++t) EXPECT_EQ(mismatches[static_cast<std::size_t>(t)], 0) << t;
}

struct BadVolume {
  const char* name;
  void (*edit)(Occupancy3DParams&);
  const char* field;
};

// Names the case in test listings instead of dumping its bytes.
void PrintTo(const BadVolume& v, std::ostream* os) {
  *os << v.name;
}

class InvalidOccupancyParams : public ::testing::TestWithParam<BadVolume> {};

TEST_P(InvalidOccupancyParams, AreRejectedNamingTheParameter) {
  Occupancy3DParams p;
  GetParam().edit(p);
  const auto m = OccupancyMap3D::from_grid(one_shelf(), p);
  ASSERT_FALSE(m.has_value());
  EXPECT_EQ(m.error().code, LoadErrc::bad_param);
  EXPECT_EQ(m.error().field, GetParam().field) << m.error().message();
}

INSTANTIATE_TEST_SUITE_P(
    Mapping, InvalidOccupancyParams,
    ::testing::Values(
        BadVolume{"zero_resolution", [](Occupancy3DParams& p) { p.resolution = 0; }, "resolution"},
        BadVolume{"nan_resolution", [](Occupancy3DParams& p) { p.resolution = std::nan(""); },
                  "resolution"},
        BadVolume{"negative_cell", [](Occupancy3DParams& p) { p.cell_size = -1; }, "cell_size"},
        BadVolume{"cell_not_whole_voxels", [](Occupancy3DParams& p) { p.resolution = 0.3; },
                  "cell_size"},
        BadVolume{"cell_smaller_than_voxel", [](Occupancy3DParams& p) { p.resolution = 2.0; },
                  "cell_size"},
        BadVolume{"negative_height", [](Occupancy3DParams& p) { p.obstacle_height = -0.5; },
                  "obstacle_height"},
        BadVolume{"shelf_above_ceiling", [](Occupancy3DParams& p) { p.obstacle_height = 5; },
                  "obstacle_height"},
        BadVolume{"no_ceiling", [](Occupancy3DParams& p) { p.ceiling_height = 0; },
                  "ceiling_height"},
        BadVolume{"no_clearance", [](Occupancy3DParams& p) { p.max_clearance = 0; },
                  "max_clearance"},
        BadVolume{"too_many_voxels", [](Occupancy3DParams& p) { p.max_voxels = 1000; },
                  "max_voxels"},
        BadVolume{"too_fine",  // 5 m / (1/8192 m) = 40960 voxels per axis: beyond OctoMap's keys
                  [](Occupancy3DParams& p) {
                    p.resolution = 1.0 / 8192;
                    p.ceiling_height = 1.0;
                    p.obstacle_height = 0.5;
                    p.max_voxels = ~std::size_t{0};
                  },
                  "resolution"}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

TEST(OccupancyMap3D, EmptyGridIsRejected) {
  const auto m = OccupancyMap3D::from_grid(GridMap{});
  ASSERT_FALSE(m.has_value());
  EXPECT_EQ(m.error().field, "grid");
}

TEST(OccupancyMap3D, LorrWarehouseAtQuarterMetreIsRefusedBeforeAllocating) {
  const auto grid =
      load_movingai_map(std::filesystem::path(HAC_SHARED_DIR) / "maps" / "warehouse_large.map");
  ASSERT_TRUE(grid.has_value());
  const auto fine = OccupancyMap3D::from_grid(*grid);  // 2000 x 560 x 16 = 17.9 M voxels
  ASSERT_FALSE(fine.has_value());
  EXPECT_EQ(fine.error().field, "max_voxels");
  Occupancy3DParams coarse;
  coarse.resolution = 1.0;
  const auto m = OccupancyMap3D::from_grid(*grid, coarse);
  ASSERT_TRUE(m.has_value()) << m.error().message();
  EXPECT_EQ(m->voxel_count(), 500u * 140u * 4u);
  EXPECT_EQ(m->occupied_voxel_count(), 31414u * 2u);
}

}  // namespace
}  // namespace hac::mapping
