#pragma once
/// \file
/// The telemetry topic of a fleet run (`hacfrl run --telemetry NAME`): one sample per tick on
/// the iceoryx service {"hacfrl", "telemetry", NAME}. A plain struct with no dependency on
/// hacfrl, so that a program using only the iceoryx API can subscribe to it
/// (examples/fleet_monitor does).
#include <algorithm>
#include <cstdint>
#include <string_view>

namespace hacfrl_telemetry {

/// A run's telemetry name: 1 to 64 letters, digits, '-', '_' or '.'.
inline bool valid_name(std::string_view name) {
  return !name.empty() && name.size() <= 64 && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '_' ||
           c == '.';
  });
}

inline constexpr char service[] = "hacfrl";
inline constexpr char instance[] = "telemetry";
inline constexpr std::uint32_t version = 1;

struct Tick {
  static constexpr std::uint32_t max_poses = 8192;  ///< robots beyond are counted but not placed
  static constexpr std::uint32_t flag_last = 1;     ///< the run's final sample
  std::uint32_t format = version;
  std::uint32_t flags = 0;
  std::uint64_t tick = 0;
  double time = 0;  ///< simulated seconds
  std::uint32_t robots = 0, moving = 0, idle = 0, charging = 0;
  std::int32_t map_rows = 0, map_cols = 0;
  std::uint64_t tasks_created = 0, tasks_completed = 0, tasks_expired = 0, tasks_open = 0;
  std::uint64_t deadlocks = 0;          ///< detected so far
  std::uint64_t failures = 0;           ///< robots declared failed so far
  std::uint64_t vertex_conflicts = 0, edge_conflicts = 0;
  std::uint32_t pose_count = 0;         ///< entries of `cells` used (min(robots, max_poses))
  std::uint32_t cells[max_poses]{};     ///< robot i's cell, row * map_cols + col
};

}  // namespace hacfrl_telemetry
