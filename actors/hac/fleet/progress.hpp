#pragma once
/// \file
/// A one-line progress bar for long runs: bar, percent, tasks done / total, simulated time,
/// wall time and ETA, redrawn in place with '\r' at most every 100 ms. By default it draws
/// only when its stream is a terminal, so logs and pipes get no output at all.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>

namespace hac::fleet {

/// When a ProgressBar draws.
enum class ProgressMode : std::uint8_t {
  automatic,  ///< only when the stream is a terminal (isatty)
  always,     ///< also into files and pipes (`hacfrl run --progress`)
  never,      ///< not at all (`--no-progress`)
};

/// The bar's line for `width` columns (at most width - 1 characters, so the terminal does not
/// wrap), e.g. `[#########.........]  45.2%  2260/5000 tasks  sim 0:09:25  wall 0:00:12  ETA
/// 0:00:14`; `finished` puts "done" in place of the ETA. `done` is padded to the width of
/// `total` so that the line keeps its length. The bar shrinks, then disappears, on narrow
/// terminals. Pure; for tests.
std::string format_progress(std::uint64_t done, std::uint64_t total, double sim_seconds,
                            double wall_seconds, std::size_t width, bool finished = false);

/// Draws progress on a stream (stderr by default). Thread contract: update() and finish() may
/// be called from any thread (one mutex, taken only when the bar is enabled).
class ProgressBar {
 public:
  /// `min_interval`: the least time between two redraws.
  explicit ProgressBar(ProgressMode mode = ProgressMode::automatic, std::FILE* out = stderr,
                       std::chrono::milliseconds min_interval = std::chrono::milliseconds(100));
  /// Calls finish().
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  /// True when the bar draws anything.
  bool enabled() const { return enabled_; }

  /// Records the state; redraws when the last redraw is at least `min_interval` ago (the first
  /// call always draws).
  void update(std::uint64_t done, std::uint64_t total, double sim_seconds);

  /// Draws the last state once more and ends the line. Idempotent; a bar that never drew
  /// writes nothing.
  void finish();

 private:
  void draw_locked(std::chrono::steady_clock::time_point now, bool final);

  std::FILE* out_;
  bool enabled_;
  std::chrono::steady_clock::duration min_interval_;
  std::size_t width_;
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_{};
  bool drawn_ = false;
  bool finished_ = false;
  std::size_t last_length_ = 0;
  std::uint64_t done_ = 0, total_ = 0;
  double sim_seconds_ = 0;
};

}  // namespace hac::fleet
