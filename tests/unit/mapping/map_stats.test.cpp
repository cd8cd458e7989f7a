#include "hac/mapping/map_stats.hpp"

#include <gtest/gtest.h>

#include <string>

#include "hac/mapping/movingai.hpp"

namespace hac::mapping {
namespace {

GridMap from_rows(const std::string& rows, std::int32_t h, std::int32_t w) {
  auto map = parse_movingai_text("type octile\nheight " + std::to_string(h) + "\nwidth " +
                                     std::to_string(w) + "\nmap\n" + rows,
                                 "hand");
  EXPECT_TRUE(map.has_value()) << map.error().message();
  return map ? std::move(*map) : GridMap{};
}

TEST(MapStats, CountsEachTerrain) {
  const GridMap map = from_rows("..@E\nSC@.\n", 2, 4);
  const TerrainCounts c = count_terrain(map);
  EXPECT_EQ(c[Terrain::free], 3u);
  EXPECT_EQ(c[Terrain::obstacle], 2u);
  EXPECT_EQ(c[Terrain::pick], 1u);
  EXPECT_EQ(c[Terrain::drop], 1u);
  EXPECT_EQ(c[Terrain::charger], 1u);
  EXPECT_EQ(c.passable(), 6u);
  EXPECT_EQ(c.passable(), map.passable_count());
}

TEST(MapStats, AWallSplitsTheMapInTwo) {
  // Column 2 is a wall; the left part has 6 cells, the right part 3.
  const GridMap map = from_rows("..@.\n..@.\n..@.\n", 3, 4);
  const Components comp = label_components(map);
  ASSERT_EQ(comp.count(), 2u);
  EXPECT_EQ(comp.size[0], 6u);
  EXPECT_EQ(comp.size[1], 3u);
  EXPECT_EQ(comp.label[map.index({0, 0})], 0u);
  EXPECT_EQ(comp.label[map.index({2, 3})], 1u);
  EXPECT_EQ(comp.label[map.index({1, 2})], Components::none);
  EXPECT_TRUE(comp.connected(map.index({0, 0}), map.index({2, 1})));
  EXPECT_FALSE(comp.connected(map.index({0, 0}), map.index({0, 3})));
  EXPECT_FALSE(comp.connected(map.index({0, 2}), map.index({0, 2})));  // obstacle
  EXPECT_FALSE(comp.connected(0, 1000));                               // out of range
  EXPECT_FALSE(is_connected(map));
}

TEST(MapStats, DiagonalContactDoesNotConnect) {
  // 4-connectivity: the two free cells touch only at a corner.
  const GridMap map = from_rows(".@\n@.\n", 2, 2);
  EXPECT_EQ(label_components(map).count(), 2u);
  EXPECT_FALSE(is_connected(map));
}

TEST(MapStats, OneGapJoinsTheParts) {
  const GridMap map = from_rows("..@.\n....\n..@.\n", 3, 4);
  EXPECT_EQ(label_components(map).count(), 1u);
  EXPECT_TRUE(is_connected(map));
}

TEST(MapStats, DegenerateMapsAreConnected) {
  EXPECT_TRUE(is_connected(GridMap{}));
  EXPECT_TRUE(is_connected(from_rows("@@\n@@\n", 2, 2)));
  EXPECT_TRUE(is_connected(from_rows("@.\n@@\n", 2, 2)));
  EXPECT_EQ(label_components(from_rows("@@\n@@\n", 2, 2)).count(), 0u);
}

TEST(MapStats, LorrWarehouseIsOneComponent) {
  const auto map =
      load_movingai_map(std::filesystem::path(HAC_SHARED_DIR) / "maps" / "warehouse_large.map");
  ASSERT_TRUE(map.has_value()) << map.error().message();
  const Components comp = label_components(*map);
  EXPECT_EQ(comp.count(), 1u);
  EXPECT_EQ(comp.size.at(0), map->passable_count());
}

}  // namespace
}  // namespace hac::mapping
