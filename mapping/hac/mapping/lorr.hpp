#pragma once
/// \file
/// League of Robot Runners (LoRR) problem instances, 2023 and 2024 formats, as read by the
/// LoRR Start-Kit (github.com/MAPF-Competition/Start-Kit): a json naming a MovingAI map, an
/// agents file and a tasks file, with paths relative to the json's directory.
///
/// Agents and tasks files: optional '#' lines (the first is "# version for LoRR 2024" in 2024
/// files; '#' lines are comments wherever they appear, as in the Start-Kit), then a count, then
/// one entry per line. Locations are linearised `row * width + col` (CellIndex). An agents line
/// is one location; a 2023 task line is one location (one errand), a 2024 task line is a
/// comma-separated sequence of errand locations visited in order. Entries after the ones used
/// (teamSize agents, `count` tasks) are ignored, as in the Start-Kit.

#include <cstdint>
#include <expected>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "hac/mapping/grid_map.hpp"
#include "hac/mapping/load_error.hpp"

namespace hac::mapping {

/// One LoRR instance, fully validated: every location is in range and passable and no two
/// agents start on the same cell. A plain value; share it read-only between threads.
struct LorrInstance {
  GridMap map;                          ///< the json's mapFile
  std::int32_t team_size = 0;           ///< the json's teamSize
  std::vector<CellIndex> agent_starts;  ///< team_size start cells: the agents file's first ones
  /// One errand sequence per task, in file order (2023: one errand each; 2024: one or more).
  std::vector<std::vector<CellIndex>> tasks;
  /// The json's numTasksReveal (1 when absent): 2023 tasks revealed per agent; 2024 the open
  /// pool is `num_tasks_reveal * team_size` tasks.
  double num_tasks_reveal = 1.0;
  /// The json's taskAssignmentStrategy ("roundrobin" in 2023); absent in 2024 instances.
  std::optional<std::string> task_assignment_strategy;
  /// 2024 when the tasks file starts with "# version for LoRR 2024" or the json's "version"
  /// names 2024; otherwise 2023.
  std::int32_t format_year = 2023;
  std::filesystem::path map_file;  ///< the files actually read (a `.gz` when that was used)
  std::filesystem::path agent_file;
  std::filesystem::path task_file;
};

/// Loads the instance described by the json at `json_file`. The map, agents and tasks files are
/// read gzip'd or plain; a name `x` that does not exist is read from `x.gz`. Errors name file,
/// line and field: LoadErrc::bad_json (invalid json, missing or mistyped field: `field` is the
/// json key), LoadErrc::truncated (fewer entries than declared), LoadErrc::bad_value (a bad
/// number, a location out of range, fewer agents than teamSize, two agents on one cell),
/// LoadErrc::on_obstacle (an agent or errand on an obstacle), plus every map error. Fields are
/// "count", "agent 17", "task 5", "task 5, errand 1" (0-based). Thread-safe.
std::expected<LorrInstance, LoadError> load_lorr_instance(const std::filesystem::path& json_file);

}  // namespace hac::mapping
