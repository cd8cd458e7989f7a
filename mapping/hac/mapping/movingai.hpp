#pragma once
/// \file
/// MovingAI `.map` files (Sturtevant 2012; the MAPF benchmark of Stern et al. 2019).
///
/// Characters: '.' and 'G' free; '@', 'O', 'T', 'W' obstacles; 'E' (LoRR emitter) is
/// Terrain::pick and 'S' (LoRR service) Terrain::drop. hacfrl extension: 'C' is Terrain::charger
/// (no MovingAI or LoRR map uses it). All functions are thread-safe (no shared state).

#include <cstddef>
#include <expected>
#include <filesystem>
#include <istream>
#include <ostream>
#include <string>
#include <string_view>

#include "hac/mapping/grid_map.hpp"
#include "hac/mapping/load_error.hpp"

namespace hac::mapping {

/// The most cells a loaded map may have (64 Mi): larger headers are rejected, not allocated.
inline constexpr std::size_t max_map_cells = std::size_t{1} << 26;

/// Reads a MovingAI map: `type octile`, `height H`, `width W`, `map`, then H rows of W
/// characters. '.', 'G', 'S' (LoRR service) and 'E' (LoRR emitter) are passable; '@', 'O',
/// 'T', 'W' are obstacles. 'E' cells become Terrain::pick, 'S' cells Terrain::drop, 'C' cells
/// (hacfrl extension) Terrain::charger.
/// Strict: the four header lines in that order (`type` takes any value), exactly H rows of
/// exactly W characters; a trailing '\r' on any line and blank lines after the last row are
/// tolerated. A gzip'd file, or `file.gz` when `file` is absent, is read transparently.
/// The map is named after the file's stem ("warehouse_large").
std::expected<GridMap, LoadError> load_movingai_map(const std::filesystem::path& file);

/// Same, from a stream; `source_name` is used in error messages in place of a file name.
std::expected<GridMap, LoadError> parse_movingai_map(std::istream& in,
                                                     const std::string& source_name);

/// Same, from text in memory; the map is named `map_name`, or `source_name` when that is empty.
std::expected<GridMap, LoadError> parse_movingai_text(std::string_view text,
                                                      const std::string& source_name,
                                                      std::string map_name = {});

/// The MovingAI character of a terrain: '.', '@', 'E' (pick), 'S' (drop), 'C' (charger).
char movingai_char(Terrain t);

/// Writes `map` in the MovingAI format (`type octile`), one movingai_char per cell, so that
/// load_movingai_map reads back the same terrain. The name is not stored (the format has no
/// field for it). Returns `out`.
std::ostream& write_movingai_map(const GridMap& map, std::ostream& out);

/// Writes `map` to `file` (created or truncated); LoadErrc::cannot_open when that fails.
std::expected<void, LoadError> save_movingai_map(const GridMap& map,
                                                 const std::filesystem::path& file);

}  // namespace hac::mapping
