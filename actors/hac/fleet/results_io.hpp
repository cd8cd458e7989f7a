#pragma once
/// \file
/// Results of a fleet run as files and as a terminal table. The results JSON is a pure function
/// of `Results`: keys in a fixed order, numbers in a fixed locale-independent format (integers
/// exactly, other numbers with 9 significant digits), so identical results give byte-identical
/// files. docs/config.md describes the files. All functions are thread-safe (no shared state).

#include <expected>
#include <filesystem>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "hac/fleet/results.hpp"

namespace hac::fleet {

/// A number as the result files write it: 9 significant digits, shortest form ("0.25",
/// "36000", "1.5e-07"), `null` for NaN and infinities. Independent of the C and C++ locales.
std::string format_number(double v);

/// `s` as a JSON string, quotes included: `"` and `\` escaped, control characters as \u00XX,
/// bytes that are not well-formed UTF-8 as U+FFFD (a file name may hold any bytes).
std::string json_string(std::string_view s);

/// Seconds as `h:mm:ss` (rounded to the second; "-" when negative or not finite).
std::string format_clock(double seconds);

/// The task conservation equation with the run's counts, e.g.
/// "created 5000 = on_time 4800 + late 100 + expired 50 + pending 50"; "!=" and the sum when
/// it does not hold.
std::string conservation_equation(const Results& r);

/// True when tasks_created = on time + late + expired + pending.
bool conservation_holds(const Results& r);

/// Writes `r` as a JSON object (a trailing newline included). Returns `out`.
std::ostream& write_results_json(const Results& r, std::ostream& out);

/// Writes the wall-clock figures as a JSON object. Returns `out`.
std::ostream& write_wall_json(const WallStats& w, std::ostream& out);

/// Writes the per-tick series as CSV: a header line, then one line per sample. Returns `out`.
std::ostream& write_series_csv(std::span<const TickSample> series, std::ostream& out);

/// A plain-text table for the terminal: tasks (success rate, deadline misses), completion
/// time, energy, distance, conflicts, Phase 2 (reservation, deadlocks detected and resolved by
/// yield / edge server, livelocks, waiting, deadlock frequency, message costs), messages (total
/// and the largest types), density, ticks, simulated and wall time. Columns aligned with
/// spaces; ends with a newline.
std::string summary_table(const Results& r, const WallStats& w);

/// A file beside `file`, named by its stem and `suffix` ("out/run.json", ".wall.json" ->
/// "out/run.wall.json").
std::filesystem::path beside(const std::filesystem::path& file, std::string_view suffix);

/// Where the wall statistics of results file `output` go: beside it, `<stem>.wall.json`
/// ("out/run.json" -> "out/run.wall.json").
std::filesystem::path wall_stats_path(const std::filesystem::path& output);

/// True if `a` and `b` name one file: "./x" and "x", or a symbolic link and its target.
bool same_file(const std::filesystem::path& a, const std::filesystem::path& b);

/// A file a program is about to write, and what set it (a key or an option).
struct OutputFile {
  std::string by;
  std::filesystem::path path;
};

/// The first output that names the same file as an earlier one set by something else, as
/// (its index, the earlier one's index); nothing if they all differ. (Files of one setter,
/// such as a results file and the wall statistics beside it, are not compared.)
std::optional<std::pair<std::size_t, std::size_t>> clashing_outputs(std::span<const OutputFile> files);

/// A file a program reads, as messages name it ("the --config file", "map.path's mapFile").
struct InputFile {
  std::string what;
  std::filesystem::path path;
};

/// The first output that is one of the inputs (empty input paths are skipped), as (output
/// index, input index); nothing if none is. Writing it would destroy the input.
std::optional<std::pair<std::size_t, std::size_t>> overwritten_input(
    std::span<const OutputFile> outputs, std::span<const InputFile> inputs);

/// Checks that `file` could be written: its directory exists, is a directory and a file can
/// be created in it, and `file` is not a directory. The error names the path and the reason.
std::expected<void, std::string> check_writable(const std::filesystem::path& file);

/// Writes `content` to a temporary file beside `file`, then renames it over `file`, so
/// readers never see a half-written file. The error names the path and the reason (directory
/// missing or not writable, disk full...); the temporary file is removed on failure.
std::expected<void, std::string> write_file_atomic(const std::filesystem::path& file,
                                                   std::string_view content);

}  // namespace hac::fleet
