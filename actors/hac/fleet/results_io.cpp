#include "hac/fleet/results_io.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <concepts>
#include <cstdio>
#include <cstring>
#include <system_error>
#include <utility>
#include <vector>

namespace hac::fleet {
namespace {

/// `v` with `decimals` digits after the point (std::to_chars: locale-independent).
std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  std::array<char, 400> buf{};  // a fixed double has at most 309 integer digits
  const auto r =
      std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::fixed, decimals);
  std::string s(buf.data(), r.ptr);
  if (s.starts_with('-') && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

std::string hex64(std::uint64_t v) {
  std::array<char, 17> buf{};
  for (int i = 15; i >= 0; --i) {
    buf[static_cast<std::size_t>(i)] = "0123456789abcdef"[v & 15];
    v >>= 4;
  }
  return std::string(buf.data(), 16);
}

/// A JSON writer with two-space indentation; keys come out in the order they are written.
class JsonWriter {
 public:
  explicit JsonWriter(std::ostream& out) : out_(out) {}

  void open(std::string_view key = {}) {
    item(key);
    out_ << '{';
    first_.push_back(true);
  }
  void close() {
    const bool empty = first_.back();
    first_.pop_back();
    if (!empty) newline();
    out_ << '}';
    if (first_.empty()) out_ << '\n';
  }

  template <class T>
  void field(std::string_view key, const T& v) {
    item(key);
    if constexpr (std::is_same_v<T, bool>)
      out_ << (v ? "true" : "false");
    else if constexpr (std::integral<T>)
      out_ << std::to_string(v);
    else if constexpr (std::floating_point<T>)
      out_ << format_number(v);
    else
      out_ << json_string(v);
  }

  void distribution(std::string_view key, const Distribution& d) {
    open(key);
    field("count", d.count);
    field("mean", d.mean);
    field("p50", d.p50);
    field("p95", d.p95);
    field("max", d.max);
    close();
  }

 private:
  void item(std::string_view key) {
    if (first_.empty()) return;  // the root object
    if (!first_.back()) out_ << ',';
    first_.back() = false;
    newline();
    out_ << json_string(key) << ": ";
  }
  void newline() {
    out_ << '\n';
    for (std::size_t i = 0; i < first_.size(); ++i) out_ << "  ";
  }

  std::ostream& out_;
  std::vector<bool> first_;  ///< per open object: nothing written in it yet
};

/// Rows of label, value, note under section headings, aligned for a terminal.
class Table {
 public:
  void section(std::string title) { rows_.push_back({std::move(title), {}, {}, true}); }
  void row(std::string label, std::string value, std::string note = {}) {
    rows_.push_back({std::move(label), std::move(value), std::move(note), false});
  }

  std::string text() const {
    std::size_t label_w = 0, value_w = 0;
    for (const Row& r : rows_)
      if (!r.heading) {
        label_w = std::max(label_w, r.label.size());
        value_w = std::max(value_w, r.value.size());
      }
    std::string out;
    for (const Row& r : rows_) {
      if (r.heading) {
        out += r.label;
        out += '\n';
        continue;
      }
      std::string line = "  " + r.label;
      line.append(label_w - r.label.size() + 2 + value_w - r.value.size(), ' ');
      line += r.value;
      if (!r.note.empty()) {
        line += "  ";
        line += r.note;
      }
      line.erase(line.find_last_not_of(' ') + 1);
      out += line;
      out += '\n';
    }
    return out;
  }

 private:
  struct Row {
    std::string label, value, note;
    bool heading;
  };
  std::vector<Row> rows_;
};

std::string percent(std::uint64_t part, std::uint64_t whole) {
  if (whole == 0) return "-";
  return fixed(100.0 * static_cast<double>(part) / static_cast<double>(whole), 1) + " %";
}

/// A quantity with three significant digits or more: 1234.5 -> "1235", 12.345 -> "12.35",
/// 0.01234 -> "0.0123".
std::string human(double v) {
  if (!std::isfinite(v)) return fixed(v, 0);
  const double a = std::fabs(v);
  if (a == 0) return "0";
  if (a >= 1e12 || a < 1e-3) return format_number(v);
  if (a >= 1000) return fixed(v, 0);
  if (a >= 100) return fixed(v, 1);
  if (a >= 1) return fixed(v, 2);
  return fixed(v, 3 - static_cast<int>(std::floor(std::log10(a))) - 1);
}

std::string bytes(std::uint64_t b) {
  const double v = static_cast<double>(b);
  if (b >= 1'000'000'000) return fixed(v / 1e9, 2) + " GB";
  if (b >= 1'000'000) return fixed(v / 1e6, 2) + " MB";
  if (b >= 1'000) return fixed(v / 1e3, 1) + " kB";
  return std::to_string(b) + " B";
}

std::string spread(const Distribution& d, std::string_view unit) {
  const std::string u = unit.empty() ? "" : " " + std::string(unit);
  return "p50 " + human(d.p50) + u + ", p95 " + human(d.p95) + u + ", max " + human(d.max) + u +
         " (n = " + std::to_string(d.count) + ")";
}

std::string system_error_text(int err) {
  return std::generic_category().message(err);
}

}  // namespace

std::string format_number(double v) {
  if (!std::isfinite(v)) return "null";
  if (v == 0) return "0";  // also -0
  std::array<char, 64> buf{};
  const auto r =
      std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::general, 9);
  return std::string(buf.data(), r.ptr);
}

std::string format_clock(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "-";
  const auto s = static_cast<std::uint64_t>(std::llround(std::min(seconds, 1e15)));
  std::array<char, 32> buf{};
  const auto n = std::snprintf(buf.data(), buf.size(), "%llu:%02u:%02u",
                               static_cast<unsigned long long>(s / 3600),
                               static_cast<unsigned>(s / 60 % 60), static_cast<unsigned>(s % 60));
  return std::string(buf.data(), static_cast<std::size_t>(std::max(n, 0)));
}

bool conservation_holds(const Results& r) {
  // Compared without overflow: each term is at most the total when the equation holds.
  std::uint64_t left = r.tasks_created;
  for (std::uint64_t part :
       {r.tasks_completed_on_time, r.tasks_completed_late, r.tasks_expired, r.tasks_pending}) {
    if (part > left) return false;
    left -= part;
  }
  return left == 0;
}

std::string conservation_equation(const Results& r) {
  const bool holds = conservation_holds(r);
  std::string s = "created " + std::to_string(r.tasks_created) + (holds ? " = " : " != ") +
                  "on_time " + std::to_string(r.tasks_completed_on_time) + " + late " +
                  std::to_string(r.tasks_completed_late) + " + expired " +
                  std::to_string(r.tasks_expired) + " + pending " + std::to_string(r.tasks_pending);
  if (!holds) {
    // The sum as a long double so that four near-2^64 counts are still told apart.
    const long double sum = static_cast<long double>(r.tasks_completed_on_time) +
                            r.tasks_completed_late + r.tasks_expired + r.tasks_pending;
    s += " (= " + fixed(static_cast<double>(sum), 0) + ")";
  }
  return s;
}

std::ostream& write_results_json(const Results& r, std::ostream& out) {
  JsonWriter j(out);
  j.open();
  j.field("format", std::string_view("hacfrl-results/1"));

  j.open("run");
  j.field("map_name", r.map_name);
  j.field("map_rows", r.map_rows);
  j.field("map_cols", r.map_cols);
  j.field("free_cells", r.free_cells);
  j.field("robots", r.robots);
  j.field("robots_per_free_cell", r.robots_per_free_cell);
  j.field("allocator", r.allocator);
  j.field("seed", r.seed);
  j.field("cell_actors", r.cell_actors);
  j.close();

  j.open("time");
  j.field("ticks", r.ticks);
  j.field("tick_seconds", r.tick_seconds);
  j.field("sim_seconds", r.sim_seconds);
  j.close();

  j.open("tasks");
  j.field("tasks_created", r.tasks_created);
  j.field("tasks_completed_on_time", r.tasks_completed_on_time);
  j.field("tasks_completed_late", r.tasks_completed_late);
  j.field("tasks_expired", r.tasks_expired);
  j.field("tasks_expired_blocked", r.tasks_expired_blocked);
  j.field("tasks_expired_unreachable", r.tasks_expired_unreachable);
  j.field("tasks_pending", r.tasks_pending);
  j.field("tasks_held", r.tasks_held);
  j.field("task_hold_seconds", r.task_hold_seconds);
  j.field("conservation", conservation_equation(r));
  j.field("conservation_holds", conservation_holds(r));
  j.field("success_rate", r.success_rate);
  j.field("deadline_misses", r.deadline_misses);
  j.distribution("completion_time", r.completion_time);
  j.close();

  j.open("auction");
  j.distribution("auction_latency", r.auction_latency);
  j.field("announcements", r.announcements);
  j.field("bids", r.bids);
  j.field("awards_rejected", r.awards_rejected);
  j.field("optimality_snapshots", r.optimality_snapshots);
  j.field("auction_over_optimal", r.auction_over_optimal);
  j.close();

  j.open("robots");
  j.field("energy_total_j", r.energy_total_j);
  j.field("energy_per_task_j", r.energy_per_task_j);
  j.field("distance_cells", r.distance_cells);
  j.field("charging_trips", r.charging_trips);
  j.field("robots_depleted", r.robots_depleted);
  j.field("robots_rescued", r.robots_rescued);
  j.close();

  j.open("safety");
  j.field("vertex_conflicts", r.vertex_conflicts);
  j.field("edge_conflicts", r.edge_conflicts);
  j.close();

  j.open("phase2");
  j.field("reservation", r.reservation);
  j.field("window", r.window);
  j.field("reservations", r.reservations);
  j.field("deadlocks_detected", r.deadlocks_detected);
  j.field("resolved_by_yield", r.resolved_by_yield);
  j.field("resolved_by_edge", r.resolved_by_edge);
  j.field("livelocks", r.livelocks);
  j.field("make_way", r.make_way);
  j.field("robot_seconds_waiting", r.robot_seconds_waiting);
  j.field("longest_wait", r.longest_wait);
  j.field("deadlock_frequency", r.deadlock_frequency);
  j.field("deadlocks_at_end", r.deadlocks_at_end);
  j.field("reservation_messages_per_robot_tick", r.reservation_messages_per_robot_tick);
  j.field("detection_messages_per_robot_tick", r.detection_messages_per_robot_tick);
  j.close();

  j.open("phase3");
  j.field("heartbeats", r.heartbeats);
  j.field("robots_crashed", r.robots_crashed);
  j.field("robots_recovered", r.robots_recovered);
  j.field("failures_detected", r.failures_detected);
  j.field("false_alarms", r.false_alarms);
  j.field("tasks_reallocated_after_failure", r.tasks_reallocated_after_failure);
  j.field("tasks_requeued_after_failure", r.tasks_requeued_after_failure);
  j.field("tasks_lost_with_robot", r.tasks_lost_with_robot);
  j.distribution("detection_time", r.detection_time);
  j.distribution("recovery_time", r.recovery_time);
  j.distribution("reassignment_time", r.reassignment_time);
  j.field("delay_verdicts", r.delay_verdicts);
  j.field("network", r.network);
  j.field("radio_messages", r.radio_messages);
  j.field("radio_lost", r.radio_lost);
  j.field("radio_relayed", r.radio_relayed);
  j.field("radio_bytes", r.radio_bytes);
  j.field("radio_bytes_per_second", r.radio_bytes_per_second);
  j.field("radio_bytes_per_robot_second", r.radio_bytes_per_robot_second);
  j.field("radio_messages_per_second", r.radio_messages_per_second);
  j.close();

  j.open("messages");
  j.field("messages_total", r.messages_total);
  j.field("dead_letters", r.dead_letters);
  j.field("trace_hash", hex64(r.trace_hash));  // a string: JSON numbers lose bits above 2^53
  j.open("by_type");
  for (const auto& [type, m] : r.messages) {  // std::map: sorted by name
    j.open(type);
    j.field("count", m.count);
    j.field("bytes", m.bytes);
    j.close();
  }
  j.close();
  j.close();

  j.close();
  return out;
}

std::ostream& write_wall_json(const WallStats& w, std::ostream& out) {
  JsonWriter j(out);
  j.open();
  j.field("format", std::string_view("hacfrl-wall/1"));
  j.field("wall_seconds", w.wall_seconds);
  j.field("ms_per_tick_mean", w.ms_per_tick_mean);
  j.field("ms_per_tick_p95", w.ms_per_tick_p95);
  j.field("messages_per_second", w.messages_per_second);
  j.field("auction_wall_us_mean", w.auction_wall_us_mean);
  j.field("threads", w.threads);
  j.field("procs", w.procs);
  j.field("lockstep_rounds", w.lockstep_rounds);
  j.open("members_lost");  // by member index
  for (const WallStats::LostMember& m : w.members_lost) {
    j.open(std::to_string(m.member));
    j.field("last_tick", m.last_tick);
    j.field("taken_over_after_tick", m.tick);
    j.close();
  }
  j.close();
  j.close();
  return out;
}

std::ostream& write_series_csv(std::span<const TickSample> series, std::ostream& out) {
  out << "tick,time,moving,idle,charging,open_tasks,completed,vertex_conflicts,edge_conflicts,"
         "battery_mean\n";
  for (const TickSample& s : series) {
    std::string line = std::to_string(s.tick) + ',' + format_number(s.time) + ',' +
                       std::to_string(s.moving) + ',' + std::to_string(s.idle) + ',' +
                       std::to_string(s.charging) + ',' + std::to_string(s.open_tasks) + ',' +
                       std::to_string(s.completed) + ',' + std::to_string(s.vertex_conflicts) +
                       ',' + std::to_string(s.edge_conflicts) + ',' +
                       format_number(s.battery_mean) + '\n';
    out << line;
  }
  return out;
}

std::string summary_table(const Results& r, const WallStats& w) {
  Table t;
  t.section("Run");
  t.row("map", r.map_name, std::to_string(r.map_rows) + " x " + std::to_string(r.map_cols));
  t.row("free cells", std::to_string(r.free_cells), std::to_string(r.cell_actors) + " cell actors");
  t.row("robots", std::to_string(r.robots), human(r.robots_per_free_cell) + " per free cell");
  t.row("allocator", r.allocator, "seed " + std::to_string(r.seed));

  t.section("Tasks");
  t.row("created", std::to_string(r.tasks_created));
  t.row("on time", std::to_string(r.tasks_completed_on_time),
        "success rate " + fixed(100.0 * r.success_rate, 1) + " %");
  t.row("late", std::to_string(r.tasks_completed_late));
  std::string why;
  if (r.tasks_expired_blocked > 0)
    why = std::to_string(r.tasks_expired_blocked) + " with the pickup or drop held by a body";
  if (r.tasks_expired_unreachable > 0)
    why += (why.empty() ? "" : "; ") + std::to_string(r.tasks_expired_unreachable) +
           " dealt to a robot that cannot get there";
  t.row("expired", std::to_string(r.tasks_expired), why);
  t.row("pending at end", std::to_string(r.tasks_pending));
  if (r.tasks_held > 0)
    t.row("held back", std::to_string(r.tasks_held),
          "by auction.crowd_limit; " +
              human(r.task_hold_seconds / static_cast<double>(r.tasks_held)) + " s each, mean");
  t.row("deadline misses", std::to_string(r.deadline_misses),
        percent(r.deadline_misses, r.tasks_created) + " of created");
  t.row("conservation", conservation_holds(r) ? "holds" : "BROKEN", conservation_equation(r));
  t.row("completion time", human(r.completion_time.mean) + " s",
        "mean; " + spread(r.completion_time, "s"));

  t.section("Auction");
  t.row("decision latency", human(r.auction_latency.mean) + " s",
        "virtual, mean; " + spread(r.auction_latency, "s"));
  t.row("decision (wall)", human(w.auction_wall_us_mean) + " us", "mean wall time of an award");
  t.row("announcements", std::to_string(r.announcements), std::to_string(r.bids) + " bids");
  t.row("awards rejected", std::to_string(r.awards_rejected));
  if (r.optimality_snapshots > 0)
    t.row("cost / optimal", fixed(r.auction_over_optimal, 3),
          "mean over " + std::to_string(r.optimality_snapshots) + " snapshots");

  t.section("Robots");
  t.row("energy per task", human(r.energy_per_task_j) + " J",
        "total " + human(r.energy_total_j) + " J");
  t.row("distance", std::to_string(r.distance_cells) + " cells");
  t.row("charging trips", std::to_string(r.charging_trips));
  t.row("batteries depleted", std::to_string(r.robots_depleted),
        r.robots_rescued > 0
            ? std::to_string(r.robots_rescued) + " swapped by staff (sim.rescue_after)"
            : "");

  t.section("Conflicts (independent validator, every tick)");
  t.row("vertex conflicts", std::to_string(r.vertex_conflicts));
  t.row("edge conflicts", std::to_string(r.edge_conflicts));

  t.section("Phase 2 (cell reservation, deadlocks)");
  if (!r.reservation) {
    t.row("reservation", "off", "Phase 1 only: robots do not reserve cells");
  } else {
    t.row("reservation", "on",
          r.window == 0   ? "window: the whole path"
          : r.window == 1 ? "window 1 cell"
                          : "window " + std::to_string(r.window) + " cells");
    t.row("reserve requests", std::to_string(r.reservations));
    t.row("deadlocks detected", std::to_string(r.deadlocks_detected));
    t.row("  resolved by yield", std::to_string(r.resolved_by_yield),
          percent(r.resolved_by_yield, r.deadlocks_detected));
    t.row("  resolved by edge", std::to_string(r.resolved_by_edge),
          percent(r.resolved_by_edge, r.deadlocks_detected));
    t.row("livelocks", std::to_string(r.livelocks), "robots stuck for K ticks");
    t.row("make-way requests", std::to_string(r.make_way), "idle robots asked to step aside");
    t.row("waiting", human(r.robot_seconds_waiting) + " robot-s",
          "longest single wait " + human(r.longest_wait) + " s");
    t.row("unresolved at the end", std::to_string(r.deadlocks_at_end), "wait-for cycles among robots still blocked");
    t.row("deadlock frequency", fixed(r.deadlock_frequency, 2) + " %",
          "of completed tasks whose robot met a deadlock");
    t.row("reservation messages", human(r.reservation_messages_per_robot_tick),
          "per robot per tick");
    t.row("detection messages", human(r.detection_messages_per_robot_tick), "per robot per tick");
  }

  if (r.heartbeats && (r.robots_crashed > 0 || r.failures_detected > 0)) {
    t.section("Phase 3 (failures)");
    t.row("robots crashed", std::to_string(r.robots_crashed), std::to_string(r.robots_recovered) + " came back");
    t.row("failures detected", std::to_string(r.failures_detected),
          std::to_string(r.false_alarms) + " false alarms");
    t.row("detection time", human(r.detection_time.mean) + " s", "mean; " + spread(r.detection_time, "s"));
    t.row("recovery time", human(r.recovery_time.mean) + " s",
          "crash to its last task reassigned; " + spread(r.recovery_time, "s"));
    t.row("reassignment time", human(r.reassignment_time.mean) + " s",
          "verdict to its last task reassigned; " + spread(r.reassignment_time, "s"));
    t.row("tasks reallocated", std::to_string(r.tasks_reallocated_after_failure),
          std::to_string(r.tasks_requeued_after_failure) + " back to the auction");
    t.row("tasks lost", std::to_string(r.tasks_lost_with_robot), "load on board of a failed robot");
  }

  if (r.network) {
    t.section("Radio (simulated)");
    t.row("messages", std::to_string(r.radio_messages), human(r.radio_messages_per_second) + " per second");
    t.row("lost", std::to_string(r.radio_lost), percent(r.radio_lost, r.radio_messages));
    t.row("relayed", std::to_string(r.radio_relayed), "beyond R_c, through the edge server");
    t.row("bandwidth", bytes(static_cast<std::uint64_t>(r.radio_bytes_per_second)) + "/s",
          bytes(static_cast<std::uint64_t>(r.radio_bytes_per_robot_second)) + "/s per robot");
  }

  t.section("Messages");
  std::uint64_t total_bytes = 0;
  for (const auto& [type, m] : r.messages) total_bytes += m.bytes;
  t.row("total", std::to_string(r.messages_total), bytes(total_bytes) + " in fleet messages");
  t.row("dead letters", std::to_string(r.dead_letters));
  std::vector<std::pair<std::string, MessageCount>> by_count(r.messages.begin(), r.messages.end());
  std::stable_sort(by_count.begin(), by_count.end(),
                   [](const auto& a, const auto& b) { return a.second.count > b.second.count; });
  constexpr std::size_t top_types = 5;
  for (std::size_t i = 0; i < by_count.size() && i < top_types; ++i)
    t.row("  " + by_count[i].first, std::to_string(by_count[i].second.count),
          percent(by_count[i].second.count, r.messages_total) + ", " +
              bytes(by_count[i].second.bytes));
  if (by_count.size() > top_types)
    t.row("  (" + std::to_string(by_count.size() - top_types) + " more types)", "");

  t.section("Time");
  t.row("ticks", std::to_string(r.ticks), human(r.tick_seconds) + " s each");
  t.row("simulated", human(r.sim_seconds) + " s", format_clock(r.sim_seconds));
  t.row("wall", human(w.wall_seconds) + " s",
        std::to_string(w.threads) + (w.threads == 1 ? " thread" : " threads") +
            (w.procs > 1 ? " in each of " + std::to_string(w.procs) + " processes (" +
                               std::to_string(w.lockstep_rounds) + " lockstep rounds)"
                         : std::string()));
  for (const WallStats::LostMember& m : w.members_lost)
    t.row("member lost", std::to_string(m.member),
          "its process ended after tick " + std::to_string(m.last_tick) + "; taken over after tick " +
              std::to_string(m.tick) + " (its robots failed, its zones to the others)");
  t.row("ms per tick", human(w.ms_per_tick_mean), "mean; p95 " + human(w.ms_per_tick_p95));
  t.row("messages per second", human(w.messages_per_second), "wall");
  return t.text();
}

std::filesystem::path beside(const std::filesystem::path& file, std::string_view suffix) {
  std::filesystem::path p = file;
  p.replace_filename(file.stem().string() + std::string(suffix));
  return p;
}

std::filesystem::path wall_stats_path(const std::filesystem::path& output) { return beside(output, ".wall.json"); }

bool same_file(const std::filesystem::path& a, const std::filesystem::path& b) {
  auto canonical = [](const std::filesystem::path& p) {
    std::error_code ec;
    auto c = std::filesystem::weakly_canonical(std::filesystem::absolute(p, ec), ec);
    return ec ? p.lexically_normal() : c;
  };
  return canonical(a) == canonical(b);
}

std::optional<std::pair<std::size_t, std::size_t>> clashing_outputs(std::span<const OutputFile> files) {
  for (std::size_t i = 0; i < files.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (files[i].by != files[j].by && same_file(files[i].path, files[j].path)) return std::pair{i, j};
  return std::nullopt;
}

std::optional<std::pair<std::size_t, std::size_t>> overwritten_input(
    std::span<const OutputFile> outputs, std::span<const InputFile> inputs) {
  for (std::size_t i = 0; i < outputs.size(); ++i)
    for (std::size_t j = 0; j < inputs.size(); ++j)
      if (!inputs[j].path.empty() && same_file(outputs[i].path, inputs[j].path))
        return std::pair{i, j};
  return std::nullopt;
}

std::expected<void, std::string> check_writable(const std::filesystem::path& file) {
  if (file.empty()) return std::unexpected("no file name given");
  const std::string name = file.string();
  if (!file.has_filename()) return std::unexpected("cannot write " + name + ": not a file name");
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    return std::unexpected("cannot write " + name + ": it is a directory");
  // Written by renaming a new file over it: a device or a FIFO would be replaced.
  if (std::filesystem::exists(std::filesystem::symlink_status(file, ec)) &&
      !std::filesystem::is_regular_file(file, ec))
    return std::unexpected("cannot write " + name + ": it exists and is not a regular file");
  const std::filesystem::path dir = file.has_parent_path() ? file.parent_path() : ".";
  const auto st = std::filesystem::status(dir, ec);
  if (!std::filesystem::exists(st))
    return std::unexpected("cannot write " + name + ": directory " + dir.string() +
                           " does not exist");
  if (!std::filesystem::is_directory(st))
    return std::unexpected("cannot write " + name + ": " + dir.string() + " is not a directory");
  // Creating a file is the test: access() says yes to root on a read-only mount or on /sys.
  const std::filesystem::path probe = dir / (".hacfrl-probe." + std::to_string(::getpid()));
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0 && errno != EEXIST)
    return std::unexpected("cannot write " + name + ": cannot create a file in " + dir.string() +
                           " (" + system_error_text(errno) + ")");
  if (fd >= 0) {
    ::close(fd);
    ::unlink(probe.c_str());
  }
  return {};
}

std::expected<void, std::string> write_file_atomic(const std::filesystem::path& file,
                                                   std::string_view content) {
  if (auto ok = check_writable(file); !ok) return ok;
  const std::string name = file.string();
  static std::atomic<unsigned> counter{0};  // unique temporary names within this process
  std::filesystem::path tmp;
  int fd = -1;
  for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
    std::string tmp_name = ".";  // appends only: GCC 12 warns (-Wrestrict) about "x" + string
    // The file's name in it, cut so that the whole stays within a file name's 255 bytes.
    tmp_name += file.filename().string().substr(0, 200);
    tmp_name += ".tmp.";
    tmp_name += std::to_string(::getpid());
    tmp_name += '.';
    // relaxed: the counter only has to hand out distinct values
    tmp_name += std::to_string(counter.fetch_add(1, std::memory_order_relaxed));
    tmp = file;
    tmp.replace_filename(tmp_name);
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0 && errno != EEXIST)
      return std::unexpected("cannot write " + name + ": cannot create " + tmp.string() + " (" +
                             system_error_text(errno) + ")");
  }
  if (fd < 0) return std::unexpected("cannot write " + name + ": no free temporary file name");

  auto fail = [&](std::string what, int err) -> std::expected<void, std::string> {
    if (fd >= 0) ::close(fd);
    ::unlink(tmp.c_str());
    return std::unexpected("cannot write " + name + ": " + what + " (" + system_error_text(err) +
                           ")");
  };
  const char* p = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return fail("write failed", errno);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 && errno != EINVAL && errno != EROFS) return fail("fsync failed", errno);
  const int closed = ::close(fd);
  fd = -1;
  if (closed != 0) return fail("close failed", errno);
  if (::rename(tmp.c_str(), file.c_str()) != 0)
    return fail("cannot rename " + tmp.string() + " to it", errno);
  return {};
}

std::string json_string(std::string_view s) {
  std::string q = "\"";
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c == '"' || c == '\\') {
      q += '\\';
      q += static_cast<char>(c);
      ++i;
    } else if (c < 0x20) {
      static constexpr char hex[] = "0123456789abcdef";
      q += "\\u00";
      q += hex[c >> 4];
      q += hex[c & 15];
      ++i;
    } else if (c < 0x80) {
      q += static_cast<char>(c);
      ++i;
    } else {
      // A well-formed UTF-8 sequence is copied; any other byte becomes U+FFFD, so that the
      // file stays JSON (which is UTF-8) whatever bytes a file name held.
      const std::size_t n = c >= 0xF0 && c <= 0xF4   ? 4
                            : c >= 0xE0              ? 3
                            : c >= 0xC2 && c <= 0xDF ? 2
                                                     : 0;
      bool ok = n > 0 && i + n <= s.size();
      for (std::size_t k = 1; ok && k < n; ++k)
        ok = (static_cast<unsigned char>(s[i + k]) & 0xC0) == 0x80;
      if (ok && n == 3) {  // no overlong forms, no surrogates
        const auto c1 = static_cast<unsigned char>(s[i + 1]);
        ok = !(c == 0xE0 && c1 < 0xA0) && !(c == 0xED && c1 >= 0xA0);
      }
      if (ok && n == 4) {
        const auto c1 = static_cast<unsigned char>(s[i + 1]);
        ok = !(c == 0xF0 && c1 < 0x90) && !(c == 0xF4 && c1 >= 0x90);
      }
      if (ok) {
        q.append(s.substr(i, n));
        i += n;
      } else {
        q += "\xEF\xBF\xBD";
        ++i;
      }
    }
  }
  q += '"';
  return q;
}

}  // namespace hac::fleet
