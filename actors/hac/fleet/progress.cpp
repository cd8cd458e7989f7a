#include "hac/fleet/progress.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdlib>

#include "hac/fleet/results_io.hpp"

namespace hac::fleet {
namespace {

/// Columns of the terminal behind `out`: TIOCGWINSZ, else $COLUMNS, else 80.
std::size_t terminal_width(std::FILE* out) {
  winsize ws{};
  if (::ioctl(::fileno(out), TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0) return ws.ws_col;
  if (const char* c = std::getenv("COLUMNS")) {
    const long v = std::strtol(c, nullptr, 10);
    if (v > 0 && v < 10'000) return static_cast<std::size_t>(v);
  }
  return 80;
}

}  // namespace

std::string format_progress(std::uint64_t done, std::uint64_t total, double sim_seconds,
                            double wall_seconds, std::size_t width, bool finished) {
  const double fraction =
      total == 0 ? 0.0
                 : std::clamp(static_cast<double>(done) / static_cast<double>(total), 0.0, 1.0);
  std::array<char, 16> digits{};  // to_chars: no locale's decimal comma
  const auto end = std::to_chars(digits.data(), digits.data() + digits.size(), 100.0 * fraction,
                                 std::chars_format::fixed, 1)
                       .ptr;
  std::string pct(digits.data(), end);
  pct.insert(0, pct.size() < 5 ? 5 - pct.size() : 0, ' ');
  pct += '%';
  const double eta =
      done == 0 || total == 0 || done > total
          ? -1.0
          : wall_seconds * static_cast<double>(total - done) / static_cast<double>(done);
  const std::string total_text = std::to_string(total);
  std::string done_text = std::to_string(done);
  if (done_text.size() < total_text.size())
    done_text.insert(0, total_text.size() - done_text.size(), ' ');
  const std::string rest = pct + "  " + done_text + "/" + total_text + " tasks  sim " +
                           format_clock(sim_seconds) + "  wall " + format_clock(wall_seconds) +
                           (finished ? "  done" : "  ETA " + format_clock(eta));
  constexpr std::size_t max_bar = 40, min_bar = 5;
  // The bar's width leaves room for the longest usual ETA ("ETA 0:00:00", "done" and "ETA -"
  // are shorter), so that it does not jump as the ETA changes.
  constexpr std::size_t eta_room = 11;
  const std::size_t tail = finished ? 4 : 4 + format_clock(eta).size();
  const std::size_t rest_room = rest.size() - tail + std::max(tail, eta_room);
  const std::size_t room = width > rest_room + 4 ? width - rest_room - 4 : 0;  // "[] " + 1
  const std::size_t bar = std::min(room, max_bar);
  std::string line;
  if (bar >= min_bar) {
    const auto filled = static_cast<std::size_t>(fraction * static_cast<double>(bar));
    line += '[';  // appends only: GCC 12 warns (-Wrestrict) about "x" + string
    line.append(filled, '#');
    line.append(bar - filled, '.');
    line += "] ";
  }
  line += rest;
  if (width > 0 && line.size() > width - 1) line.resize(width - 1);
  return line;
}

ProgressBar::ProgressBar(ProgressMode mode, std::FILE* out, std::chrono::milliseconds min_interval)
    : out_(out),
      enabled_(out != nullptr &&
               (mode == ProgressMode::always ||
                (mode == ProgressMode::automatic && ::isatty(::fileno(out)) == 1))),
      min_interval_(min_interval),
      width_(enabled_ ? terminal_width(out) : 80),
      start_(std::chrono::steady_clock::now()) {}

ProgressBar::~ProgressBar() {
  finish();
}

void ProgressBar::update(std::uint64_t done, std::uint64_t total, double sim_seconds) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  std::lock_guard lock(mutex_);
  if (finished_) return;
  done_ = done;
  total_ = total;
  sim_seconds_ = sim_seconds;
  if (drawn_ && now - last_draw_ < min_interval_) return;
  draw_locked(now, false);
}

void ProgressBar::finish() {
  if (!enabled_) return;
  std::lock_guard lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (!drawn_) return;
  draw_locked(std::chrono::steady_clock::now(), true);
}

void ProgressBar::draw_locked(std::chrono::steady_clock::time_point now, bool final) {
  const double wall = std::chrono::duration<double>(now - start_).count();
  std::string line = format_progress(done_, total_, sim_seconds_, wall, width_, final);
  const std::size_t length = line.size();
  if (length < last_length_) line.append(last_length_ - length, ' ');  // wipe a longer line
  line.insert(line.begin(), '\r');
  if (final) line += '\n';
  std::fwrite(line.data(), 1, line.size(), out_);
  std::fflush(out_);
  last_length_ = length;
  last_draw_ = now;
  drawn_ = true;
}

}  // namespace hac::fleet
