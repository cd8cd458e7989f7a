#pragma once
/// \file
/// A deterministic generator of warehouse layouts: a grid of solid shelf blocks separated by
/// aisles, ringed by a corridor, with drop stations on the left and right edges, pick stations
/// on shelf faces and chargers in bays cut into the corners of blocks spread in row-major
/// order (or, with charger_bays false, along the top and bottom edges, or the top edge only).
/// 3 x 3 blocks of 2 x 5, aisle 1, border 2, 6 picks, 4 drops, 4 charger bays (the output of
/// write_movingai_map):
///
///     .....................
///     ..........E..........
///     ..@@@@@.C@@@@.@@@@@..      C  charger: a bay cut into a block corner
///     ..@@@@@.@@@@@E@@@@@..      @  shelf block (shelf_block_height x shelf_block_width)
///     S...............E...S      E  pick station: a free cell beside a shelf
///     ..@@@@@.@@@@@.C@@@@..      S  drop station: left and right edges, alternately
///     ..@@@@C.@@@@@.@@@@@..
///     ....E................
///     S.@@@@@E@@@@@.@@@@@.S
///     ..@@@@@.@@@@C.@@@@@..
///     ..........E..........
///     .....................
///
/// Every free cell reaches every other one (aisles and border are at least one cell wide).

#include <cstdint>
#include <expected>
#include <string>

#include "hac/mapping/grid_map.hpp"
#include "hac/mapping/load_error.hpp"

namespace hac::mapping {

/// Sizes in cells; counts of stations. The defaults are default_warehouse_params().
struct WarehouseParams {
  std::int32_t shelf_block_rows = 24;   ///< shelf blocks stacked top to bottom
  std::int32_t shelf_block_cols = 14;   ///< shelf blocks side by side
  std::int32_t shelf_block_height = 2;  ///< rows of one block
  std::int32_t shelf_block_width = 10;  ///< columns of one block
  std::int32_t aisle_width = 2;         ///< free cells between neighbouring blocks (>= 1)
  std::int32_t border_width = 3;        ///< free corridor between the blocks and the edges (>= 1)
  std::int32_t pick_stations = 400;     ///< Terrain::pick cells, spread over the shelf faces
  std::int32_t drop_stations = 64;      ///< Terrain::drop cells, alternately left and right edge
  std::int32_t chargers = 120;          ///< Terrain::charger cells, in bays or on the edges
  /// Without bays: 1, every charger on the top edge; 2, half on the top edge, half on the
  /// bottom (the top takes the odd one). Two edges halve the way to a charger and the crowd.
  std::int32_t charger_edges = 2;
  /// true: the chargers stand in bays cut into shelf blocks spread evenly in row-major order
  /// (then shifted along each row by charger_bay_shift), one corner cell of a block each,
  /// top-left and bottom-right in turn; charger_edges is then not read. A robot charging in
  /// a bay stands in no aisle, and the way to a charger is short from anywhere
  /// (docs/design/phase2.md, "Charger bays"). false: on the edges.
  bool charger_bays = true;
  /// With bays: each block row's bays sit this many block columns further along the row than
  /// the row above's (wrapping round; 0 to shelf_block_cols - 1). With 0 and the defaults,
  /// 120 bays in 24 rows of 14 blocks fall in the same 5 block columns in every row; 5 (about
  /// 0.382 of a row, a golden-ratio step) puts 8 or 9 in each of the 14 (docs/design/phase2.md,
  /// "Charger bays").
  std::int32_t charger_bay_shift = 0;
  std::string name = "hac_warehouse";   ///< GridMap::name()
};

/// 100 x 172 cells, 336 blocks of 2 x 10 shelves, 120 of them with a charger bay, 10,600
/// passable cells: 1,000 robots (the HAC-FRL fleet size) fill 9.4% of them, a working density
/// for a warehouse fleet.
WarehouseParams default_warehouse_params();

/// Checks the parameters: positive sizes, at most max_map_cells cells, charger_edges 1 or 2,
/// chargers <= charger_edges * (cols - 2 * border) (the edge cells between the border corners)
/// or, with charger_bays, chargers <= the number of shelf blocks,
/// drops <= 2 * (rows - 2 * border).
/// LoadErrc::bad_param, `field` names the parameter. (generate_warehouse additionally checks
/// that the pick stations fit on the shelf faces.)
std::expected<void, LoadError> validate_warehouse_params(const WarehouseParams& p);

/// Builds the layout. Deterministic: the same parameters give the same map, cell for cell.
/// Stations are spread evenly (centred in equal shares of their candidate cells).
/// Thread-safe (no shared state).
std::expected<GridMap, LoadError> generate_warehouse(const WarehouseParams& p);

}  // namespace hac::mapping
