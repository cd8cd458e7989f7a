#include "hac/mapping/warehouse_generator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>
#include <vector>

#include "hac/mapping/map_stats.hpp"
#include "hac/mapping/movingai.hpp"

namespace hac::mapping {
namespace {

/// Chargers in each block row and in each block column of a generated layout with bays.
struct BaysPerBlockLine {
  std::vector<std::size_t> row;
  std::vector<std::size_t> col;
};

BaysPerBlockLine bays_per_block_line(const GridMap& map, const WarehouseParams& p) {
  BaysPerBlockLine n{std::vector<std::size_t>(static_cast<std::size_t>(p.shelf_block_rows), 0),
                     std::vector<std::size_t>(static_cast<std::size_t>(p.shelf_block_cols), 0)};
  for (CellIndex i : map.cells_of(Terrain::charger)) {
    const Cell at = map.cell(i);
    n.row[static_cast<std::size_t>((at.row - p.border_width) /
                                   (p.shelf_block_height + p.aisle_width))] += 1;
    n.col[static_cast<std::size_t>((at.col - p.border_width) /
                                   (p.shelf_block_width + p.aisle_width))] += 1;
  }
  return n;
}

bool beside_obstacle(const GridMap& map, CellIndex i) {
  const Cell c = map.cell(i);
  for (Cell n : {Cell{c.row - 1, c.col}, Cell{c.row + 1, c.col}, Cell{c.row, c.col - 1},
                 Cell{c.row, c.col + 1}})
    if (map.in_bounds(n) && map.terrain(map.index(n)) == Terrain::obstacle) return true;
  return false;
}

// 1000 robots at about 10% of the free cells: a working density (a warehouse fleet runs at
// 5-10%; the density sweep goes to 30%).
TEST(WarehouseGenerator, DefaultFitsAThousandRobots) {
  const auto map = generate_warehouse(default_warehouse_params());
  ASSERT_TRUE(map.has_value()) << map.error().message();
  EXPECT_EQ(map->rows(), 100);
  EXPECT_EQ(map->cols(), 172);
  EXPECT_EQ(map->name(), "hac_warehouse");
  const std::size_t free_cells = map->passable_count();
  EXPECT_EQ(free_cells, 10600u);       // 17200 cells - 336 blocks x 20 shelves + 120 charger bays
  EXPECT_LE(1000u * 10u, free_cells);  // 1000 robots take at most 10% of the free cells
  EXPECT_TRUE(is_connected(*map));
}

TEST(WarehouseGenerator, PlacesExactlyTheStationsAskedForOnTheEdges) {
  WarehouseParams p = default_warehouse_params();
  p.charger_bays = false;
  const auto map = generate_warehouse(p);
  ASSERT_TRUE(map.has_value());
  const TerrainCounts c = count_terrain(*map);
  EXPECT_EQ(c[Terrain::pick], static_cast<std::size_t>(p.pick_stations));
  EXPECT_EQ(c[Terrain::drop], static_cast<std::size_t>(p.drop_stations));
  EXPECT_EQ(c[Terrain::charger], static_cast<std::size_t>(p.chargers));
  EXPECT_EQ(c[Terrain::obstacle], 6720u);
  for (CellIndex i : map->cells_of(Terrain::pick)) EXPECT_TRUE(beside_obstacle(*map, i)) << i;
  std::size_t left = 0, right = 0;
  for (CellIndex i : map->cells_of(Terrain::drop)) {
    const Cell cell = map->cell(i);
    EXPECT_TRUE(cell.col == 0 || cell.col == map->cols() - 1) << i;
    EXPECT_GE(cell.row, p.border_width);
    EXPECT_LT(cell.row, map->rows() - p.border_width);
    (cell.col == 0 ? left : right) += 1;
  }
  EXPECT_EQ(left, 32u);
  EXPECT_EQ(right, 32u);
  std::size_t top = 0, bottom = 0;
  for (CellIndex i : map->cells_of(Terrain::charger)) {
    const Cell cell = map->cell(i);
    EXPECT_TRUE(cell.row == 0 || cell.row == map->rows() - 1) << i;
    EXPECT_GE(cell.col, p.border_width);
    EXPECT_LT(cell.col, map->cols() - p.border_width);
    (cell.row == 0 ? top : bottom) += 1;
  }
  EXPECT_EQ(top, 60u);
  EXPECT_EQ(bottom, 60u);
}

TEST(WarehouseGenerator, OneChargerEdgeIsTheTopEdge) {
  WarehouseParams p = default_warehouse_params();
  p.charger_bays = false;
  p.charger_edges = 1;
  p.chargers = 7;
  const auto map = generate_warehouse(p);
  ASSERT_TRUE(map.has_value()) << map.error().message();
  EXPECT_EQ(count_terrain(*map)[Terrain::charger], 7u);
  for (CellIndex i : map->cells_of(Terrain::charger)) EXPECT_EQ(map->cell(i).row, 0) << i;
  p.charger_edges = 2;  // the odd one on the top edge
  const auto two = generate_warehouse(p);
  ASSERT_TRUE(two.has_value()) << two.error().message();
  std::size_t top = 0;
  for (CellIndex i : two->cells_of(Terrain::charger)) top += two->cell(i).row == 0 ? 1 : 0;
  EXPECT_EQ(top, 4u);
  EXPECT_EQ(count_terrain(*two)[Terrain::charger], 7u);
}

// A bay is a block's corner cell: shelves on its two inner sides, aisle on its two outer
// ones, so a robot charging there stands in no aisle. Bays alternate between the top-left
// and the bottom-right corner of blocks spread in row-major order: every block row has some.
// With the defaults they fall in 5 of the 14 block columns; charger_bay_shift 5 spreads them
// over all 14.
TEST(WarehouseGenerator, ChargerBaysAreBlockCornersInEveryBlockRow) {
  const WarehouseParams p = default_warehouse_params();  // bays, the default
  ASSERT_TRUE(p.charger_bays);
  const auto map = generate_warehouse(p);
  ASSERT_TRUE(map.has_value()) << map.error().message();
  const TerrainCounts c = count_terrain(*map);
  EXPECT_EQ(c[Terrain::charger], 120u);
  EXPECT_EQ(c[Terrain::obstacle], 6720u - 120u);  // each bay is cut out of a shelf block
  EXPECT_EQ(map->passable_count(), 10600u);
  EXPECT_TRUE(is_connected(*map));
  const std::int32_t pitch_r = p.shelf_block_height + p.aisle_width;
  const std::int32_t pitch_c = p.shelf_block_width + p.aisle_width;
  std::size_t top_left = 0, bottom_right = 0, on_edge = 0;
  for (CellIndex i : map->cells_of(Terrain::charger)) {
    const Cell at = map->cell(i);
    const std::int32_t r = at.row - p.border_width, col = at.col - p.border_width;
    ASSERT_GE(r, 0) << i;
    ASSERT_GE(col, 0) << i;
    const std::int32_t in_r = r % pitch_r, in_c = col % pitch_c;
    if (in_r == 0 && in_c == 0) ++top_left;
    if (in_r == p.shelf_block_height - 1 && in_c == p.shelf_block_width - 1) ++bottom_right;
    std::size_t shelves = 0, open = 0;
    for (Cell n : {Cell{at.row - 1, at.col}, Cell{at.row + 1, at.col}, Cell{at.row, at.col - 1},
                   Cell{at.row, at.col + 1}}) {
      ASSERT_TRUE(map->in_bounds(n));
      (map->terrain(map->index(n)) == Terrain::obstacle ? shelves : open) += 1;
    }
    EXPECT_EQ(shelves, 2u) << i;
    EXPECT_EQ(open, 2u) << i;
    if (at.row == 0 || at.row == map->rows() - 1) ++on_edge;
  }
  EXPECT_EQ(top_left, 60u);
  EXPECT_EQ(bottom_right, 60u);
  EXPECT_EQ(on_edge, 0u);
  // 120 bays: 5 in each of the 24 block rows, 24 in each of 5 block columns.
  const BaysPerBlockLine per = bays_per_block_line(*map, p);
  EXPECT_TRUE(std::ranges::all_of(per.row, [](std::size_t n) { return n == 5; }));
  EXPECT_EQ(std::ranges::count(per.col, 24u), 5);
  EXPECT_EQ(std::ranges::count(per.col, 0u), 9);
  EXPECT_EQ(c[Terrain::pick], static_cast<std::size_t>(p.pick_stations));
  EXPECT_EQ(c[Terrain::drop], static_cast<std::size_t>(p.drop_stations));
}

TEST(WarehouseGenerator, ShiftedChargerBaysFillEveryBlockColumn) {
  WarehouseParams p = default_warehouse_params();
  p.charger_bay_shift = 5;
  const auto map = generate_warehouse(p);
  ASSERT_TRUE(map.has_value()) << map.error().message();
  ASSERT_EQ(count_terrain(*map)[Terrain::charger], 120u);
  EXPECT_TRUE(is_connected(*map));
  const BaysPerBlockLine per = bays_per_block_line(*map, p);
  EXPECT_TRUE(std::ranges::all_of(per.row, [](std::size_t n) { return n == 5; }));
  EXPECT_TRUE(std::ranges::all_of(per.col, [](std::size_t n) { return n == 8 || n == 9; }));
}

TEST(WarehouseGenerator, ChargerBaysFitOnePerBlock) {
  WarehouseParams p = default_warehouse_params();
  p.charger_bays = true;
  p.charger_edges = 7;  // not read with bays
  p.chargers = 336;     // every block
  const auto all = generate_warehouse(p);
  ASSERT_TRUE(all.has_value()) << all.error().message();
  EXPECT_EQ(count_terrain(*all)[Terrain::charger], 336u);
  EXPECT_TRUE(is_connected(*all));
  p.chargers = 337;
  const auto more = generate_warehouse(p);
  ASSERT_FALSE(more.has_value());
  EXPECT_EQ(more.error().field, "chargers");
  EXPECT_NE(more.error().message().find("336 shelf blocks"), std::string::npos)
      << more.error().message();
}

TEST(WarehouseGenerator, IsDeterministic) {
  const auto a = generate_warehouse(default_warehouse_params());
  const auto b = generate_warehouse(default_warehouse_params());
  ASSERT_TRUE(a && b);
  EXPECT_TRUE(std::ranges::equal(a->terrain(), b->terrain()));
  WarehouseParams other = default_warehouse_params();
  other.pick_stations -= 1;
  const auto c = generate_warehouse(other);
  ASSERT_TRUE(c.has_value());
  EXPECT_FALSE(std::ranges::equal(a->terrain(), c->terrain()));
}

TEST(WarehouseGenerator, ShelfBlocksSitWhereTheParametersSay) {
  WarehouseParams p;
  p.shelf_block_rows = 2;
  p.shelf_block_cols = 3;
  p.shelf_block_height = 2;
  p.shelf_block_width = 4;
  p.aisle_width = 1;
  p.border_width = 2;
  p.pick_stations = 0;
  p.drop_stations = 0;
  p.chargers = 0;
  const auto map = generate_warehouse(p);
  ASSERT_TRUE(map.has_value()) << map.error().message();
  EXPECT_EQ(map->rows(), 2 * 2 + 2 * 2 + 1);  // 9
  EXPECT_EQ(map->cols(), 2 * 2 + 3 * 4 + 2);  // 18
  std::ostringstream out;
  write_movingai_map(*map, out);
  EXPECT_EQ(out.str(),
            "type octile\nheight 9\nwidth 18\nmap\n"
            "..................\n"
            "..................\n"
            "..@@@@.@@@@.@@@@..\n"
            "..@@@@.@@@@.@@@@..\n"
            "..................\n"
            "..@@@@.@@@@.@@@@..\n"
            "..@@@@.@@@@.@@@@..\n"
            "..................\n"
            "..................\n");
}

// The picture in warehouse_generator.hpp is this output; keep them in step.
TEST(WarehouseGenerator, TheHeaderPictureIsItsOutput) {
  WarehouseParams p;
  p.shelf_block_rows = 3;
  p.shelf_block_cols = 3;
  p.shelf_block_height = 2;
  p.shelf_block_width = 5;
  p.aisle_width = 1;
  p.border_width = 2;
  p.pick_stations = 6;
  p.drop_stations = 4;
  p.chargers = 4;
  const auto map = generate_warehouse(p);
  ASSERT_TRUE(map.has_value()) << map.error().message();
  std::ostringstream out;
  write_movingai_map(*map, out);
  EXPECT_EQ(out.str(),
            "type octile\nheight 12\nwidth 21\nmap\n"
            ".....................\n"
            "..........E..........\n"
            "..@@@@@.C@@@@.@@@@@..\n"
            "..@@@@@.@@@@@E@@@@@..\n"
            "S...............E...S\n"
            "..@@@@@.@@@@@.C@@@@..\n"
            "..@@@@C.@@@@@.@@@@@..\n"
            "....E................\n"
            "S.@@@@@E@@@@@.@@@@@.S\n"
            "..@@@@@.@@@@C.@@@@@..\n"
            "..........E..........\n"
            ".....................\n");
}

TEST(WarehouseGenerator, EveryShapeIsConnected) {
  for (std::int32_t aisle : {1, 2, 3})
    for (std::int32_t border : {1, 2})
      for (std::int32_t h : {1, 2, 5})
        for (std::int32_t w : {1, 3, 10}) {
          WarehouseParams p;
          p.shelf_block_rows = 4;
          p.shelf_block_cols = 3;
          p.shelf_block_height = h;
          p.shelf_block_width = w;
          p.aisle_width = aisle;
          p.border_width = border;
          p.pick_stations = 5;
          p.drop_stations = 3;
          p.chargers = 2;
          for (bool bays : {false, true}) {
            p.charger_bays = bays;
            const auto map = generate_warehouse(p);
            ASSERT_TRUE(map.has_value()) << map.error().message();
            EXPECT_TRUE(is_connected(*map))
                << aisle << " " << border << " " << h << " " << w << " " << bays;
            const TerrainCounts c = count_terrain(*map);
            // a bay is cut out of a block, even when that takes the whole block (1 x 1)
            EXPECT_EQ(c[Terrain::obstacle], static_cast<std::size_t>(12 * h * w - (bays ? 2 : 0)));
            EXPECT_EQ(c[Terrain::pick], 5u);
            EXPECT_EQ(c[Terrain::drop], 3u);
            EXPECT_EQ(c[Terrain::charger], 2u);
          }
        }
}

TEST(WarehouseGenerator, WriteThenLoadRoundTrips) {
  const auto map = generate_warehouse(default_warehouse_params());
  ASSERT_TRUE(map.has_value());
  std::ostringstream out;
  write_movingai_map(*map, out);
  const auto back = parse_movingai_text(out.str(), "generated");
  ASSERT_TRUE(back.has_value()) << back.error().message();
  EXPECT_EQ(back->rows(), map->rows());
  EXPECT_EQ(back->cols(), map->cols());
  EXPECT_TRUE(std::ranges::equal(back->terrain(), map->terrain()));
}

struct BadParams {
  const char* name;
  void (*edit)(WarehouseParams&);
  const char* field;
};

// Names the case in test listings instead of dumping its bytes.
void PrintTo(const BadParams& v, std::ostream* os) {
  *os << v.name;
}

class InvalidWarehouseParams : public ::testing::TestWithParam<BadParams> {};

TEST_P(InvalidWarehouseParams, AreRejectedNamingTheParameter) {
  WarehouseParams p = default_warehouse_params();
  GetParam().edit(p);
  const auto checked = validate_warehouse_params(p);
  const auto map = generate_warehouse(p);
  ASSERT_FALSE(map.has_value());
  EXPECT_EQ(map.error().code, LoadErrc::bad_param);
  EXPECT_EQ(map.error().field, GetParam().field) << map.error().message();
  EXPECT_TRUE(map.error().file.empty());
  EXPECT_FALSE(map.error().what.empty());
  if (std::string_view(GetParam().field) != "pick_stations") {  // needs the layout, see the header
    ASSERT_FALSE(checked.has_value());
    EXPECT_EQ(checked.error().field, GetParam().field);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Mapping, InvalidWarehouseParams,
    ::testing::Values(
        BadParams{"zero_rows", [](WarehouseParams& p) { p.shelf_block_rows = 0; },
                  "shelf_block_rows"},
        BadParams{"negative_cols", [](WarehouseParams& p) { p.shelf_block_cols = -2; },
                  "shelf_block_cols"},
        BadParams{"zero_height", [](WarehouseParams& p) { p.shelf_block_height = 0; },
                  "shelf_block_height"},
        BadParams{"zero_width", [](WarehouseParams& p) { p.shelf_block_width = 0; },
                  "shelf_block_width"},
        BadParams{"no_aisle", [](WarehouseParams& p) { p.aisle_width = 0; }, "aisle_width"},
        BadParams{"no_border", [](WarehouseParams& p) { p.border_width = 0; }, "border_width"},
        BadParams{"negative_picks", [](WarehouseParams& p) { p.pick_stations = -1; },
                  "pick_stations"},
        BadParams{"negative_drops", [](WarehouseParams& p) { p.drop_stations = -1; },
                  "drop_stations"},
        BadParams{"negative_chargers", [](WarehouseParams& p) { p.chargers = -1; }, "chargers"},
        BadParams{"huge_block", [](WarehouseParams& p) { p.shelf_block_width = 2'000'000'000; },
                  "shelf_block_width"},
        BadParams{"too_many_cells",
                  [](WarehouseParams& p) {
                    p.shelf_block_rows = 10000;
                    p.shelf_block_cols = 10000;
                  },
                  "shelf_block_cols"},  // the longer side, and its larger size
        BadParams{"too_wide_blocks", [](WarehouseParams& p) { p.shelf_block_width = 100000; },
                  "shelf_block_width"},
        BadParams{"too_tall_blocks", [](WarehouseParams& p) { p.shelf_block_height = 100000; },
                  "shelf_block_height"},
        BadParams{"too_many_charger_bays", [](WarehouseParams& p) { p.chargers = 337; },
                  "chargers"},
        BadParams{"negative_bay_shift", [](WarehouseParams& p) { p.charger_bay_shift = -1; },
                  "charger_bay_shift"},
        BadParams{"bay_shift_of_a_whole_row", [](WarehouseParams& p) { p.charger_bay_shift = 14; },
                  "charger_bay_shift"},
        BadParams{"too_many_chargers_on_the_edges",
                  [](WarehouseParams& p) {
                    p.charger_bays = false;
                    p.chargers = 333;
                  },
                  "chargers"},
        BadParams{"too_many_chargers_on_one_edge",
                  [](WarehouseParams& p) {
                    p.charger_bays = false;
                    p.charger_edges = 1;
                    p.chargers = 167;
                  },
                  "chargers"},
        BadParams{"three_charger_edges",
                  [](WarehouseParams& p) {
                    p.charger_bays = false;
                    p.charger_edges = 3;
                  },
                  "charger_edges"},
        BadParams{"no_charger_edge",
                  [](WarehouseParams& p) {
                    p.charger_bays = false;
                    p.charger_edges = 0;
                  },
                  "charger_edges"},
        BadParams{"too_many_drops", [](WarehouseParams& p) { p.drop_stations = 189; },
                  "drop_stations"},
        BadParams{"too_many_picks", [](WarehouseParams& p) { p.pick_stations = 100000; },
                  "pick_stations"}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

TEST(WarehouseGenerator, StationLimitsAreInclusive) {
  WarehouseParams p = default_warehouse_params();
  p.charger_bays = false;
  p.chargers = 332;       // 2 edges * (cols - 2 * border): every cell between the corners
  p.drop_stations = 188;  // 2 * (rows - 2 * border)
  const auto map = generate_warehouse(p);
  ASSERT_TRUE(map.has_value()) << map.error().message();
  const TerrainCounts c = count_terrain(*map);
  EXPECT_EQ(c[Terrain::charger], 332u);
  EXPECT_EQ(c[Terrain::drop], 188u);
  p.charger_edges = 1;
  p.chargers = 166;
  const auto one = generate_warehouse(p);
  ASSERT_TRUE(one.has_value()) << one.error().message();
  EXPECT_EQ(count_terrain(*one)[Terrain::charger], 166u);
}

}  // namespace
}  // namespace hac::mapping
