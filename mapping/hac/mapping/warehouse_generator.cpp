#include "hac/mapping/warehouse_generator.hpp"

#include <utility>
#include <vector>

#include "hac/mapping/movingai.hpp"

namespace hac::mapping {
namespace {

std::unexpected<LoadError> bad(std::string field, std::string what) {
  return std::unexpected(LoadError{LoadErrc::bad_param, {}, 0, std::move(field), std::move(what)});
}

/// Index of the i-th of k items spread evenly over n slots (k <= n): the centre of share i.
std::int64_t spread(std::int64_t i, std::int64_t k, std::int64_t n) {
  return ((2 * i + 1) * n) / (2 * k);
}

/// Map height and width; int64 so that validated parameters (each <= 2^26) cannot overflow.
struct WarehouseExtent {
  std::int64_t rows = 0;
  std::int64_t cols = 0;
};

WarehouseExtent warehouse_extent(const WarehouseParams& p) {
  auto span = [&](std::int64_t blocks, std::int64_t block) {
    return 2 * std::int64_t{p.border_width} + blocks * block + (blocks - 1) * p.aisle_width;
  };
  return {span(p.shelf_block_rows, p.shelf_block_height),
          span(p.shelf_block_cols, p.shelf_block_width)};
}

}  // namespace

WarehouseParams default_warehouse_params() {
  return WarehouseParams{};
}

std::expected<void, LoadError> validate_warehouse_params(const WarehouseParams& p) {
  const std::pair<const char*, std::int32_t> positive[] = {
      {"shelf_block_rows", p.shelf_block_rows},
      {"shelf_block_cols", p.shelf_block_cols},
      {"shelf_block_height", p.shelf_block_height},
      {"shelf_block_width", p.shelf_block_width},
      {"aisle_width", p.aisle_width},
      {"border_width", p.border_width}};
  for (const auto& [field, v] : positive) {
    if (v < 1) return bad(field, "must be at least 1, is " + std::to_string(v));
    if (v > (1 << 26)) return bad(field, "is " + std::to_string(v) + ", larger than any map");
  }
  const std::pair<const char*, std::int32_t> counts[] = {{"pick_stations", p.pick_stations},
                                                         {"drop_stations", p.drop_stations},
                                                         {"chargers", p.chargers}};
  for (const auto& [field, v] : counts)
    if (v < 0) return bad(field, "must not be negative, is " + std::to_string(v));

  const WarehouseExtent e = warehouse_extent(p);
  // Every size is <= 2^26 here, so rows and cols are < 2^54 and the product check below is
  // only reached when both are <= 2^26.
  if (e.rows > std::int64_t{1} << 26 || e.cols > std::int64_t{1} << 26 ||
      e.rows * e.cols > static_cast<std::int64_t>(max_map_cells)) {
    // Named after the larger of the two sizes along the longer side.
    const bool wide = e.cols >= e.rows;
    const char* field = wide ? (p.shelf_block_width >= p.shelf_block_cols ? "shelf_block_width"
                                                                          : "shelf_block_cols")
                             : (p.shelf_block_height >= p.shelf_block_rows ? "shelf_block_height"
                                                                           : "shelf_block_rows");
    return bad(field, "the layout would be " + std::to_string(e.rows) + " x " +
                          std::to_string(e.cols) + " cells, more than " +
                          std::to_string(max_map_cells));
  }
  if (p.charger_bays) {
    if (p.charger_bay_shift < 0 || p.charger_bay_shift >= p.shelf_block_cols)
      return bad("charger_bay_shift", "must be in [0, shelf_block_cols - 1] = [0, " +
                                          std::to_string(p.shelf_block_cols - 1) + "], is " +
                                          std::to_string(p.charger_bay_shift));
    const std::int64_t blocks = std::int64_t{p.shelf_block_rows} * p.shelf_block_cols;
    if (p.chargers > blocks)
      return bad("chargers", std::to_string(p.chargers) + " charger bays do not fit in the " +
                                 std::to_string(blocks) +
                                 " shelf blocks (at most one bay per block)");
  } else {
    if (p.charger_edges != 1 && p.charger_edges != 2)
      return bad("charger_edges",
                 "must be 1 (top) or 2 (top and bottom), is " + std::to_string(p.charger_edges));
    const std::int64_t charger_slots =
        p.charger_edges * (e.cols - 2 * std::int64_t{p.border_width});
    if (p.chargers > charger_slots)
      return bad("chargers",
                 std::to_string(p.chargers) + " chargers do not fit on the " +
                     std::to_string(charger_slots) +
                     (p.charger_edges == 1 ? " top-edge cells" : " top- and bottom-edge cells"));
  }
  const std::int64_t drop_slots = 2 * (e.rows - 2 * std::int64_t{p.border_width});
  if (p.drop_stations > drop_slots)
    return bad("drop_stations", std::to_string(p.drop_stations) +
                                    " drop stations do not fit on the " +
                                    std::to_string(drop_slots) + " left- and right-edge cells");
  return {};
}

std::expected<GridMap, LoadError> generate_warehouse(const WarehouseParams& p) {
  if (auto ok = validate_warehouse_params(p); !ok) return std::unexpected(std::move(ok.error()));
  const WarehouseExtent e = warehouse_extent(p);
  const auto rows = static_cast<std::int32_t>(e.rows);
  const auto cols = static_cast<std::int32_t>(e.cols);
  const std::int32_t b = p.border_width;
  GridMap map(rows, cols, p.name);

  // The top-left cell of the block in block row `br`, block column `bc`.
  const auto block_top_left = [&](std::int64_t br, std::int64_t bc) {
    return Cell{static_cast<std::int32_t>(b + br * (p.shelf_block_height + p.aisle_width)),
                static_cast<std::int32_t>(b + bc * (p.shelf_block_width + p.aisle_width))};
  };
  for (std::int32_t br = 0; br < p.shelf_block_rows; ++br)
    for (std::int32_t bc = 0; bc < p.shelf_block_cols; ++bc) {
      const Cell corner = block_top_left(br, bc);
      for (std::int32_t r = corner.row; r < corner.row + p.shelf_block_height; ++r)
        for (std::int32_t c = corner.col; c < corner.col + p.shelf_block_width; ++c)
          map.set_terrain(map.index({r, c}), Terrain::obstacle);
    }

  // Chargers on row 0 (and the last row) and drops on the outer columns, all between the
  // border corners, so they never share a cell. `count` items go evenly along one edge:
  // along a row (`along_row`) or down a column, at the fixed row or column `line`.
  const auto place_on_edge = [&](bool along_row, std::int32_t line, std::int64_t count, Terrain t) {
    const std::int64_t slots = (along_row ? cols : rows) - 2 * b;
    for (std::int64_t i = 0; i < count; ++i) {
      const auto at = static_cast<std::int32_t>(b + spread(i, count, slots));
      map.set_terrain(map.index(along_row ? Cell{line, at} : Cell{at, line}), t);
    }
  };
  if (p.charger_bays) {
    // One bay in each of `chargers` blocks spread evenly in row-major order, at the block's
    // top-left corner and its bottom-right corner in turn: the bay opens on two aisles. Each
    // block row's choice moves charger_bay_shift columns further along the row than the
    // row above's (wrapping round).
    const std::int64_t blocks = std::int64_t{p.shelf_block_rows} * p.shelf_block_cols;
    for (std::int64_t i = 0; i < p.chargers; ++i) {
      const std::int64_t block = spread(i, p.chargers, blocks);
      const std::int64_t row = block / p.shelf_block_cols;
      const std::int64_t col = (block + row * p.charger_bay_shift) % p.shelf_block_cols;
      Cell at = block_top_left(row, col);
      if (i % 2 == 1) at = {at.row + p.shelf_block_height - 1, at.col + p.shelf_block_width - 1};
      map.set_terrain(map.index(at), Terrain::charger);
    }
  } else {
    const std::int64_t top_chargers = p.charger_edges == 1 ? p.chargers : (p.chargers + 1) / 2;
    place_on_edge(true, 0, top_chargers, Terrain::charger);
    place_on_edge(true, rows - 1, p.chargers - top_chargers, Terrain::charger);
  }
  place_on_edge(false, 0, (p.drop_stations + 1) / 2, Terrain::drop);
  place_on_edge(false, cols - 1, p.drop_stations / 2, Terrain::drop);

  // Pick stations: the still-free cells beside a shelf, in index order, spread evenly.
  std::vector<CellIndex> faces;
  for (CellIndex i = 0; i < map.size(); ++i) {
    if (map.terrain(i) != Terrain::free) continue;
    const Cell c = map.cell(i);
    for (Cell n : {Cell{c.row - 1, c.col}, Cell{c.row + 1, c.col}, Cell{c.row, c.col - 1},
                   Cell{c.row, c.col + 1}})
      if (map.in_bounds(n) && map.terrain(map.index(n)) == Terrain::obstacle) {
        faces.push_back(i);
        break;
      }
  }
  if (static_cast<std::size_t>(p.pick_stations) > faces.size())
    return bad("pick_stations", std::to_string(p.pick_stations) +
                                    " pick stations do not fit on the " +
                                    std::to_string(faces.size()) + " free shelf-face cells");
  const auto n_faces = static_cast<std::int64_t>(faces.size());
  for (std::int64_t i = 0; i < p.pick_stations; ++i)
    map.set_terrain(faces[static_cast<std::size_t>(spread(i, p.pick_stations, n_faces))],
                    Terrain::pick);
  return map;
}

}  // namespace hac::mapping
