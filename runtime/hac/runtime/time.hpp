#pragma once
/// \file
/// Time for actors: one representation, two clocks. In wall-time mode `now()` follows the
/// steady clock; in virtual-time mode it is the logical time of the epoch being processed.

#include <atomic>
#include <chrono>
#include <cstdint>

namespace hac {

/// A span of time, in nanoseconds.
using Duration = std::chrono::nanoseconds;
/// A point in time, as the duration since the actor system started.
using Time = std::chrono::nanoseconds;

using namespace std::chrono_literals;

/// How an ActorSystem advances time.
enum class ClockMode : std::uint8_t {
  wall,     ///< real time; mail is FIFO per sender, processed as it arrives (hardware)
  virtual_, ///< logical time in epochs; deterministic at any worker count (simulation)
  manual,   ///< one message at a time under a test's control (DeterministicFixture)
};

/// The clock interface both modes implement. Thread contract: `now()` is thread-safe.
class Clock {
 public:
  virtual ~Clock() = default;
  /// Current time since the system started.
  virtual Time now() const = 0;
};

/// Steady wall clock, zero at construction.
class WallClock final : public Clock {
 public:
  WallClock() : start_(std::chrono::steady_clock::now()) {}
  Time now() const override {
    return std::chrono::duration_cast<Time>(std::chrono::steady_clock::now() - start_);
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

/// Logical clock: advanced by the scheduler between epochs, read by actors during one.
class VirtualClock final : public Clock {
 public:
  // relaxed: actors read the time of the epoch they run in, set before the epoch starts
  // (the fork publishes it); other threads get a value that is at least consistent.
  Time now() const override { return Time{now_ns_.load(std::memory_order_relaxed)}; }
  /// Owner-only (the epoch coordinator, between epochs).
  void advance_to(Time t) { now_ns_.store(t.count(), std::memory_order_relaxed); }

 private:
  std::atomic<std::int64_t> now_ns_{0};
};

}  // namespace hac
