#pragma once
/// \file
/// A whole fleet run: load or generate the map, spawn a cell actor per free cell, the
/// robots, the task source (and the dispatcher of a central allocator), then advance
/// virtual time tick by tick, committing and validating every tick, until every task has
/// ended or the configured duration is reached; finally aggregate the results.

#include <atomic>
#include <cstdint>
#include <expected>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "hac/fleet/bid.hpp"
#include "hac/fleet/config.hpp"
#include "hac/fleet/driver.hpp"
#include "hac/fleet/protocol.hpp"
#include "hac/runtime/actor_system.hpp"
#include "hac/runtime/process_group.hpp"
#include "hac/fleet/results.hpp"
#include "hac/mapping/grid_map.hpp"

namespace hac::fleet {

/// What a tick callback sees (main thread, after the tick was committed and validated).
struct TickView {
  std::uint64_t tick = 0;
  double time = 0;
  const TickSample* sample = nullptr;  ///< the series row of this tick
  std::span<const CellIndex> positions;
  std::int32_t map_rows = 0, map_cols = 0;
  std::uint64_t tasks_created = 0, tasks_completed = 0, tasks_expired = 0;
  std::uint64_t deadlocks = 0, failures = 0;
  bool last = false;  ///< the run ends after this tick
};

/// Callbacks during a run (main thread).
struct RunHooks {
  /// After every committed tick (e.g. a telemetry publisher).
  std::function<void(const TickView&)> on_tick;
  std::function<void(std::uint64_t done, std::uint64_t total, double sim_seconds)> on_progress;
  /// The bid adjustment; null means phi = 0 (the plain auction).
  std::shared_ptr<const BidAdjustment> phi;
  /// Split the fleet over `procs` processes; this one is member `proc_index` (node
  /// proc_index + 1). Every member runs run_simulation with the same configuration; robots,
  /// cells and edge servers go to the process that owns their zone, the task source and
  /// dispatcher to member 0, which also collects the results. docs/multiprocess.md.
  std::uint32_t procs = 1, proc_index = 0;
  /// With procs > 1: joins the run's actor system to the group (for example over shared
  /// memory). The returned object owns the connection and is destroyed before the system.
  std::function<std::expected<std::unique_ptr<ProcessGroup>, std::string>(ActorSystem&)> join_group;
  /// Embedded robots: each runs alone on its own member, after the zone members (robot
  /// embedded[i] on member procs - embedded.size() + i), which own no zone. The same list on
  /// every member.
  std::vector<RobotId> embedded;
  /// The body of each robot this process runs (`battery` < 0: full); null: the built-in
  /// SimDriver. An embedded robot's process passes its own.
  std::function<std::unique_ptr<Driver>(World&, RobotId, CellIndex start, double battery)> make_driver;
  /// Checked after every committed tick: once true, the run stops there with an error (a
  /// signal handler sets it, so that a process leaves its shared memory at a safe point).
  const std::atomic<bool>* stop_requested = nullptr;
  /// Called by every member after each tick is committed (tests: stop a member there).
  std::function<void(std::uint64_t tick)> after_tick;
};

struct RunOutput {
  /// False on the members of a process group other than 0: their results are partial
  /// (member 0 has the whole run's).
  bool complete = true;
  /// Ended early: no task had ended for stall_seconds() while some task was open.
  bool stalled = false;
  Results results;
  WallStats wall;
  std::vector<TickSample> series;
};

/// Why a run could not be done.
struct RunError {
  bool bad_input = true;  ///< the configuration or a file is at fault (exit code 2), else a failure
  std::string message;    ///< names the file, line and field, or the setting at fault
};

/// Builds the world from `cfg` and runs it.
std::expected<RunOutput, RunError> run_simulation(const FleetConfig& cfg, const RunHooks& hooks = {});

/// A run without a fixed duration (sim.duration 0) ends early, as stalled, when no task has
/// ended for this many simulated seconds while some task was open: 3 x max(deadline_max, 60).
double stall_seconds(const FleetConfig& cfg);

/// The run's map, generated or loaded exactly as run_simulation does; the error names the key
/// or the file.
std::expected<std::shared_ptr<const mapping::GridMap>, std::string> load_run_map(const FleetConfig& cfg);

}  // namespace hac::fleet
