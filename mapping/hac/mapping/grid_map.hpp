#pragma once
/// \file
/// A 2D warehouse grid: which cells are passable and what each free cell is for.
/// Knows nothing of robots or actors; planning and the fleet build on it.

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace hac::mapping {

/// Linear cell index, `row * cols + col`: the linearisation League of Robot Runners uses.
using CellIndex = std::uint32_t;
/// "No cell" marker for callers that need one.
inline constexpr CellIndex invalid_cell = 0xFFFF'FFFFu;

/// Row and column of a cell; row 0 is the first map line.
struct Cell {
  std::int32_t row = 0;
  std::int32_t col = 0;
  friend constexpr bool operator==(Cell, Cell) = default;
};

/// What a cell is. Everything except `obstacle` is passable.
enum class Terrain : std::uint8_t {
  free,      ///< aisle or open floor ('.')
  obstacle,  ///< shelf, wall or out of the map ('@', 'T', 'O', 'W')
  pick,      ///< pick station / shelf face where loads are picked up ('E' in LoRR maps)
  drop,      ///< drop-off station ('S' in LoRR maps)
  charger,   ///< charging pad ('C', a hacfrl extension of the MovingAI format)
};

/// True for every terrain a ground robot may stand on.
constexpr bool is_passable(Terrain t) {
  return t != Terrain::obstacle;
}

/// A rectangular 4-connected grid. Thread contract: immutable after construction, so it
/// may be shared by any number of threads for reading.
class GridMap {
 public:
  GridMap() = default;
  /// A map of `rows` x `cols` cells, all free.
  GridMap(std::int32_t rows, std::int32_t cols, std::string name = {})
      : rows_(rows),
        cols_(cols),
        name_(std::move(name)),
        terrain_(static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols), Terrain::free) {}

  /// Number of rows (map lines).
  std::int32_t rows() const { return rows_; }
  /// Number of columns (characters per map line).
  std::int32_t cols() const { return cols_; }
  /// Number of cells, rows() * cols().
  std::size_t size() const { return terrain_.size(); }
  /// The map's name (a file stem for loaded maps).
  const std::string& name() const { return name_; }

  /// True when `c` lies on the map.
  bool in_bounds(Cell c) const {
    return c.row >= 0 && c.col >= 0 && c.row < rows_ && c.col < cols_;
  }
  /// Linear index of `c` (which must be in bounds).
  CellIndex index(Cell c) const { return static_cast<CellIndex>(c.row * cols_ + c.col); }
  /// Row and column of index `i`.
  Cell cell(CellIndex i) const {
    return {static_cast<std::int32_t>(i / static_cast<CellIndex>(cols_)),
            static_cast<std::int32_t>(i % static_cast<CellIndex>(cols_))};
  }

  /// Terrain of cell `i` (which must be < size()).
  Terrain terrain(CellIndex i) const { return terrain_[i]; }
  /// True when `i` is on the map and passable.
  bool passable(CellIndex i) const { return i < terrain_.size() && is_passable(terrain_[i]); }
  /// True when `c` is on the map and passable.
  bool passable(Cell c) const { return in_bounds(c) && is_passable(terrain_[index(c)]); }
  /// Sets the terrain of cell `i`; for builders only, before the map is shared.
  void set_terrain(CellIndex i, Terrain t) { terrain_[i] = t; }

  /// The passable 4-neighbours of `i` (up, down, left, right order), written into `out`;
  /// returns how many.
  std::size_t neighbours(CellIndex i, std::array<CellIndex, 4>& out) const {
    const Cell c = cell(i);
    std::size_t n = 0;
    constexpr std::array<Cell, 4> steps{{{-1, 0}, {1, 0}, {0, -1}, {0, 1}}};
    for (Cell d : steps) {
      const Cell m{c.row + d.row, c.col + d.col};
      if (passable(m)) out[n++] = index(m);
    }
    return n;
  }

  /// Manhattan distance between two cells (the 4-connected lower bound).
  std::int32_t manhattan(CellIndex a, CellIndex b) const {
    const Cell ca = cell(a), cb = cell(b);
    return std::abs(ca.row - cb.row) + std::abs(ca.col - cb.col);
  }

  /// Number of passable cells.
  std::size_t passable_count() const {
    std::size_t n = 0;
    for (Terrain t : terrain_) n += is_passable(t) ? 1 : 0;
    return n;
  }

  /// All cells of terrain `t`, in index order.
  std::vector<CellIndex> cells_of(Terrain t) const {
    std::vector<CellIndex> out;
    for (std::size_t i = 0; i < terrain_.size(); ++i)
      if (terrain_[i] == t) out.push_back(static_cast<CellIndex>(i));
    return out;
  }

  /// All cells in index order.
  std::span<const Terrain> terrain() const { return terrain_; }

 private:
  std::int32_t rows_ = 0;
  std::int32_t cols_ = 0;
  std::string name_;
  std::vector<Terrain> terrain_;
};

}  // namespace hac::mapping
