#pragma once
/// \file
/// A whole fleet run: load or generate the map, spawn a cell actor per free cell, the
/// robots, the task source (and the dispatcher of a central allocator), then advance
/// virtual time tick by tick, committing and validating every tick, until every task has
/// ended or the configured duration is reached; finally aggregate the results.

#include <cstdint>
#include <expected>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hac/fleet/bid.hpp"
#include "hac/fleet/config.hpp"
#include "hac/fleet/results.hpp"

namespace hac::fleet {

/// Callbacks during a run (main thread).
struct RunHooks {
  std::function<void(std::uint64_t done, std::uint64_t total, double sim_seconds)> on_progress;
  /// The bid adjustment; null means phi = 0 (the plain auction).
  std::shared_ptr<const BidAdjustment> phi;
};

struct RunOutput {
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

}  // namespace hac::fleet
