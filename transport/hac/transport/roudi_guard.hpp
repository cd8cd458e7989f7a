#pragma once
/// \file
/// The iceoryx daemon (RouDi) and this process's connection to it.
///
/// Only one RouDi may run on a machine (a second one aborts), and stopping RouDi terminates
/// every process still registered with it. So RouDi is shared, and stopped only by whoever
/// started it once nobody uses it any more:
///
/// - scripts/roudi.sh starts one for test runs and CI and stops only the one it started;
/// - RoudiGuard connects to a running RouDi or starts one (posix_spawn of iox-roudi with
///   the project's transport/roudi.toml) and, when the last user of a RouDi that a guard
///   started is gone, stops it;
/// - ensure_iceoryx_runtime() registers this process with RouDi (once per process).
///
/// Users are counted with shared flock(2)s on /tmp/hacfrl-roudi-users.lock, held by every
/// RoudiGuard and by every process that registered with RouDi (until it exits: iceoryx
/// deregisters a process only at exit). Starting and stopping are serialised by
/// /tmp/hacfrl-roudi-start.lock, which scripts/roudi.sh takes too. The kernel drops a
/// killed process's locks, so the count heals itself.

#include <chrono>
#include <cstdint>
#include <expected>
#include <string>
#include <sys/types.h>

#include "hac/transport/transport_error.hpp"

namespace hac::transport {

/// How RoudiGuard finds or starts RouDi.
struct RoudiOptions {
  /// The RouDi program. Empty: $HAC_ROUDI_BIN, else iox-roudi on PATH, else /usr/bin/iox-roudi.
  std::string binary;
  /// RouDi's config file. Empty: $HAC_ROUDI_CONFIG, else the project's transport/roudi.toml
  /// (source tree, then install tree).
  std::string config;
  /// Where RouDi's output goes. Empty: /tmp/hacfrl-roudi.log (one start at a time).
  std::string log_file;
  /// How long to wait for "RouDi is ready for clients".
  std::chrono::milliseconds ready_timeout{20'000};
  /// Free space /dev/shm must have before a start (the project's config needs ~160 MB).
  std::uint64_t min_free_shm_bytes = 200ull << 20;
  /// If false, acquire() fails with roudi_not_running instead of starting one.
  bool start_if_absent = true;
};

/// A share in the machine's RouDi: connects to a running one or starts one. Move-only.
/// Thread contract: acquire() is thread-safe; a guard object is owner-only.
class RoudiGuard {
 public:
  /// Uses the running RouDi or starts one. Errors: roudi_not_running (none runs and
  /// start_if_absent is false), shm_too_small, roudi_start_failed, io_error. Thread-safe
  /// (serialised machine-wide with other starters).
  static std::expected<RoudiGuard, TransportError> acquire(const RoudiOptions& options = {});

  /// True if a RouDi runs on this machine (its socket answers, or its lock is held).
  /// Thread-safe.
  static bool running();

  /// Fails with roudi_unresponsive if the running RouDi is deadlocked: its monitoring thread
  /// ("Mon+Discover", which wakes every 100 ms) has not run for `window`. iceoryx 2.0 ends up
  /// so when a process is killed inside publish() (iceoryx issue 1711), and then never
  /// answers a registration. Succeeds, without waiting, if no RouDi or no such thread is
  /// visible (another pid namespace). Waits until the thread runs: at most 100 ms when healthy.
  /// Thread-safe.
  static std::expected<void, TransportError> check_responsive(
      std::chrono::milliseconds window = std::chrono::milliseconds{1000});

  /// Succeeds if `dir` (a tmpfs such as /dev/shm) has at least `min_free_bytes` free, else
  /// shm_too_small with the sizes and how to enlarge it. Thread-safe.
  static std::expected<void, TransportError> check_shm_space(std::uint64_t min_free_bytes,
                                                             const std::string& dir = "/dev/shm");

  RoudiGuard(RoudiGuard&& other) noexcept;
  RoudiGuard& operator=(RoudiGuard&& other) noexcept;
  RoudiGuard(const RoudiGuard&) = delete;
  RoudiGuard& operator=(const RoudiGuard&) = delete;
  /// release().
  ~RoudiGuard();

  /// True if this guard started the RouDi (rather than finding one running). Owner-only.
  bool started() const { return started_; }
  /// The RouDi's pid if this guard started it, else 0. Owner-only.
  pid_t pid() const { return pid_; }

  /// Gives up this share. If no other user is left and a RoudiGuard started the RouDi, stops
  /// it (SIGTERM, then waits); if this process is registered with RouDi itself, that stop
  /// happens when the process exits, after iceoryx deregistered it. Idempotent. Owner-only.
  void release() noexcept;

 private:
  RoudiGuard() = default;
  int users_fd_ = -1;  ///< holds a shared lock on the users file while the guard lives
  bool started_ = false;
  pid_t pid_ = 0;
};

/// Registers this process with the running RouDi, once (later calls return at once), under
/// the name "hacfrl_<pid>", and counts it as a RouDi user until it exits. Everything in
/// this process that uses iceoryx (ShmTransport, raw publishers in tests and benchmarks)
/// calls this first. Errors: roudi_not_running and roudi_unresponsive (for both, iceoryx
/// itself would wait 60 s and then terminate the process), wrong_process (called in a
/// fork() child of a registered process: exec a program instead). Thread-safe.
std::expected<void, TransportError> ensure_iceoryx_runtime();

namespace detail {
/// True if process `pid` has a thread named `name` (its /proc comm) that was not scheduled
/// once (no context switch of either kind) in `window`; false as soon as it is, or if there
/// is no such thread. Linux only. For check_responsive() and its tests.
bool thread_stalled(pid_t pid, const std::string& name, std::chrono::milliseconds window);
}  // namespace detail

}  // namespace hac::transport
