#pragma once
/// \file
/// `hacfrl run --procs N`: one fleet in N processes over shared memory. The process the
/// user started is member 0: it makes sure RouDi runs, starts members 1..N-1 as copies of
/// itself (`--member I --group NAME`, hidden options), runs its share, collects the
/// results and waits for the others. docs/multiprocess.md.

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <expected>
#include <memory>
#include <string>
#include <vector>

#include <hac/fleet/simulation.hpp>

namespace hacfrl_app {

/// The other members, started by member 0. Killed (SIGTERM) and reaped on destruction if
/// still running.
class Members {
 public:
  /// Starts `procs - 1` copies of this program with `argv` plus `--member I --group NAME`.
  static std::expected<Members, std::string> start(const std::vector<std::string>& argv, std::uint32_t procs,
                                                   const std::string& group);
  Members() = default;
  Members(Members&&) noexcept;
  Members& operator=(Members&&) noexcept;
  ~Members();
  /// Waits for every member, each for at most `timeout` (then it is killed); an error
  /// names the first that failed and how. Members in `lost` (the run went on without them)
  /// are not errors: how each ended goes to `notes`.
  std::expected<void, std::string> wait(std::chrono::seconds timeout = std::chrono::seconds(30),
                                        const std::vector<std::uint32_t>& lost = {},
                                        std::vector<std::string>* notes = nullptr);

 private:
  std::vector<pid_t> pids_;
};

/// Set by SIGINT or SIGTERM once stop_at_a_safe_point_on_signals() ran.
const std::atomic<bool>& stop_requested();
/// Installs handlers for SIGINT and SIGTERM that set stop_requested() (the run then ends
/// after its current tick, closing its shared memory properly); a second signal kills.
void stop_at_a_safe_point_on_signals();

/// Sets `hooks` up for member `index` of `procs` in the shared-memory group `group`.
void join_over_shm(hac::fleet::RunHooks& hooks, std::uint32_t procs, std::uint32_t index, const std::string& group);

}  // namespace hacfrl_app
