#include "experiment.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <expected>
#include <filesystem>
#include <functional>
#include <hac/fleet/config_io.hpp>
#include <hac/fleet/learned_bid.hpp>
#include <hac/fleet/results_io.hpp>
#include <hac/fleet/simulation.hpp>
#include <hac/fleet/training.hpp>
#include <hac/learning/policy_file.hpp>
#include <hac/learning/stats.hpp>
#include <hac/mapping/lorr.hpp>
#include <hac/mapping/movingai.hpp>
#include <hac/mapping/warehouse_generator.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "cli_checks.hpp"

namespace hacfrl_app {
namespace {

using hac::fleet::FleetConfig;
using hac::fleet::Results;
using hac::fleet::RunOutput;
using hac::fleet::WallStats;

constexpr int exit_ok = 0;
constexpr int exit_runtime = 1;
constexpr int exit_input = 2;

void complain(const std::string& message) {
  std::fprintf(stderr, "hacfrl: experiment: %s\n", message.c_str());
}

// ---------------------------------------------------------------------------------------------
// Statistics.

using hac::learning::estimate;
using hac::learning::Estimate;

// ---------------------------------------------------------------------------------------------
// Text.

/// `v` with `decimals` digits after the point, locale-independent; "-" when not finite.
std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  std::array<char, 400> buf{};
  const auto r =
      std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::fixed, decimals);
  std::string s(buf.data(), r.ptr);
  if (s.starts_with('-') && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

/// Three significant digits or more, with k / M for large values.
std::string short_number(double v) {
  if (!std::isfinite(v)) return "-";
  const double a = std::fabs(v);
  if (a >= 1e12) return hac::fleet::format_number(v);
  if (a >= 1e7) return fixed(v / 1e6, 1) + "M";
  if (a >= 1e5) return fixed(v / 1e3, 0) + "k";
  if (a >= 100) return fixed(v, 0);
  if (a >= 10) return fixed(v, 1);
  if (a >= 1) return fixed(v, 2);
  if (a == 0) return "0";
  if (a >= 1e-3) return fixed(v, 3 - static_cast<int>(std::floor(std::log10(a))) - 1);
  return hac::fleet::format_number(v);
}

std::string with_ci(const Estimate& e, const std::function<std::string(double)>& f) {
  if (!std::isfinite(e.ci)) return f(e.mean);
  return f(e.mean) + " ± " + f(e.ci);
}

/// A CSV field: numbers as the result files write them, NaN as an empty field.
std::string csv_number(double v) {
  return std::isfinite(v) ? hac::fleet::format_number(v) : std::string();
}

std::string csv_text(std::string_view s) {
  if (s.find_first_of(",\"\n") == std::string_view::npos) return std::string(s);
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

/// UTF-8 aware display width (the table uses "±").
std::size_t display_width(std::string_view s) {
  std::size_t w = 0;
  for (unsigned char c : s)
    if ((c & 0xC0) != 0x80) ++w;
  return w;
}

/// A column table: the first `left` columns left-aligned, the rest right-aligned.
std::string format_table(const std::vector<std::vector<std::string>>& rows, std::size_t left) {
  std::vector<std::size_t> width;
  for (const auto& r : rows)
    for (std::size_t i = 0; i < r.size(); ++i) {
      if (width.size() <= i) width.push_back(0);
      width[i] = std::max(width[i], display_width(r[i]));
    }
  std::string out;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    std::string line;
    for (std::size_t i = 0; i < rows[k].size(); ++i) {
      const std::string& cell = rows[k][i];
      const std::size_t pad = width[i] - display_width(cell);
      if (i > 0) line += "  ";
      if (i < left) {
        line += cell;
        line.append(pad, ' ');
      } else {
        line.append(pad, ' ');
        line += cell;
      }
    }
    line.erase(line.find_last_not_of(' ') + 1);
    out += line + '\n';
    if (k == 0) {  // a rule under the header
      std::size_t total = 0;
      for (std::size_t i = 0; i < width.size(); ++i) total += width[i] + (i ? 2 : 0);
      out += std::string(total, '-') + '\n';
    }
  }
  return out;
}

/// "5 seeds (sim.seed 1 to 5)", "1 seed (sim.seed 1)".
std::string seeds_text(unsigned seeds, std::uint64_t first) {
  if (seeds == 1) return "1 seed (sim.seed " + std::to_string(first) + ")";
  return std::to_string(seeds) + " seeds (sim.seed " + std::to_string(first) + " to " +
         std::to_string(first + seeds - 1) + ")";
}

std::string ci_note(unsigned seeds) {
  if (seeds < 2) return "One seed per point: no confidence interval (give --seeds 2 or more).\n";
  return "Means over " + std::to_string(seeds) +
         " seeds; ± is the half-width of the 95% confidence interval of the mean (Student t, " +
         std::to_string(seeds - 1) + (seeds == 2 ? " degree" : " degrees") + " of freedom).\n";
}

// ---------------------------------------------------------------------------------------------
// Metrics: what each run contributes to a point.

struct Metric {
  std::string_view name;  ///< CSV column stem: <name>_mean, <name>_ci95
  std::function<double(const Results&, const WallStats&)> value;
};

double messages_per_robot_tick(const Results& r) {
  const double robot_ticks = static_cast<double>(r.robots) * static_cast<double>(r.ticks);
  return robot_ticks > 0 ? static_cast<double>(r.messages_total) / robot_ticks : 0;
}

double completed(const Results& r) {
  return static_cast<double>(r.tasks_completed_on_time + r.tasks_completed_late);
}

template <class T>
double d(T v) {
  return static_cast<double>(v);
}

const std::vector<Metric>& density_metrics() {
  static const std::vector<Metric> m = {
      {"success_rate", [](const Results& r, const WallStats&) { return r.success_rate; }},
      {"completion_time",
       [](const Results& r, const WallStats&) { return r.completion_time.mean; }},
      {"tasks_completed", [](const Results& r, const WallStats&) { return completed(r); }},
      {"deadlock_frequency",
       [](const Results& r, const WallStats&) { return r.deadlock_frequency; }},
      {"deadlocks_detected",
       [](const Results& r, const WallStats&) { return d(r.deadlocks_detected); }},
      {"resolved_by_yield",
       [](const Results& r, const WallStats&) { return d(r.resolved_by_yield); }},
      {"resolved_by_edge",
       [](const Results& r, const WallStats&) { return d(r.resolved_by_edge); }},
      {"livelocks", [](const Results& r, const WallStats&) { return d(r.livelocks); }},
      {"vertex_conflicts",
       [](const Results& r, const WallStats&) { return d(r.vertex_conflicts); }},
      {"edge_conflicts", [](const Results& r, const WallStats&) { return d(r.edge_conflicts); }},
      {"messages_total", [](const Results& r, const WallStats&) { return d(r.messages_total); }},
      {"messages_per_robot_tick",
       [](const Results& r, const WallStats&) { return messages_per_robot_tick(r); }},
      {"reservation_messages_per_robot_tick",
       [](const Results& r, const WallStats&) { return r.reservation_messages_per_robot_tick; }},
      {"detection_messages_per_robot_tick",
       [](const Results& r, const WallStats&) { return r.detection_messages_per_robot_tick; }},
      {"robot_seconds_waiting",
       [](const Results& r, const WallStats&) { return r.robot_seconds_waiting; }},
      {"longest_wait", [](const Results& r, const WallStats&) { return r.longest_wait; }},
      {"wall_ms_per_tick", [](const Results&, const WallStats& w) { return w.ms_per_tick_mean; }},
  };
  return m;
}

const std::vector<Metric>& lorr_metrics() {
  static const std::vector<Metric> m = {
      {"errands_completed", [](const Results& r, const WallStats&) { return completed(r); }},
      {"errands_per_step",
       [](const Results& r, const WallStats&) {
         return r.ticks ? completed(r) / static_cast<double>(r.ticks) : 0.0;
       }},
      {"wall_ms_per_step", [](const Results&, const WallStats& w) { return w.ms_per_tick_mean; }},
      {"wall_ms_per_step_p95",
       [](const Results&, const WallStats& w) { return w.ms_per_tick_p95; }},
      {"vertex_conflicts",
       [](const Results& r, const WallStats&) { return d(r.vertex_conflicts); }},
      {"edge_conflicts", [](const Results& r, const WallStats&) { return d(r.edge_conflicts); }},
      {"deadlocks_detected",
       [](const Results& r, const WallStats&) { return d(r.deadlocks_detected); }},
      {"resolved_by_yield",
       [](const Results& r, const WallStats&) { return d(r.resolved_by_yield); }},
      {"resolved_by_edge",
       [](const Results& r, const WallStats&) { return d(r.resolved_by_edge); }},
      {"livelocks", [](const Results& r, const WallStats&) { return d(r.livelocks); }},
      {"messages_total", [](const Results& r, const WallStats&) { return d(r.messages_total); }},
      {"messages_per_robot_tick",
       [](const Results& r, const WallStats&) { return messages_per_robot_tick(r); }},
      {"wall_seconds", [](const Results&, const WallStats& w) { return w.wall_seconds; }},
  };
  return m;
}

/// The samples of one point: one vector per metric, one value per seed.
struct Point {
  std::vector<std::pair<std::string, std::string>> keys;  ///< leading columns, name and value
  std::vector<std::vector<double>> samples;
  double per_free_cell = 0;
  Estimate get(const std::vector<Metric>& metrics, std::string_view name) const {
    for (std::size_t i = 0; i < metrics.size(); ++i)
      if (metrics[i].name == name) return estimate(samples[i]);
    return {};
  }
};

std::string csv_of(const std::vector<Point>& points, const std::vector<std::string>& key_names,
                   const std::vector<Metric>& metrics) {
  std::string s;
  for (std::size_t i = 0; i < key_names.size(); ++i) {  // appends only: GCC 12 -Wrestrict
    if (i) s += ',';
    s += key_names[i];
  }
  for (const Metric& m : metrics) {
    s += ',';
    s += m.name;
    s += "_mean,";
    s += m.name;
    s += "_ci95";
  }
  s += '\n';
  for (const Point& p : points) {
    for (std::size_t i = 0; i < p.keys.size(); ++i) {
      if (i) s += ',';
      s += csv_text(p.keys[i].second);
    }
    for (const auto& v : p.samples) {
      const Estimate e = estimate(v);
      s += ',' + csv_number(e.mean) + ',' + csv_number(e.ci);
    }
    s += '\n';
  }
  return s;
}

// ---------------------------------------------------------------------------------------------
// Configuration.

bool was_given(const CLI::Option* o) {
  return o != nullptr && o->count() > 0;
}

/// The defaults, the file, then --set; validated. Errors are printed; nullopt then.
std::optional<FleetConfig> base_config(const ExperimentOptions& o) {
  FleetConfig cfg;
  if (!o.config_file.empty()) {
    auto loaded = hac::fleet::load_config_yaml(o.config_file);
    if (!loaded) {
      complain("--config: " + loaded.error().message());
      return std::nullopt;
    }
    cfg = std::move(*loaded);
  }
  for (const std::string& s : o.sets)
    if (auto ok = hac::fleet::apply_config_override(cfg, s); !ok) {
      const auto& e = ok.error();
      complain("--set " + s + ": " + (e.field.empty() ? e.what : e.field + ": " + e.what));
      return std::nullopt;
    }
  if (was_given(o.threads_opt)) cfg.sim.threads = o.threads;
  // Each run's own files would overwrite each other; the experiment writes only its CSV.
  cfg.output.clear();
  cfg.trace.clear();
  cfg.series.clear();
  return cfg;
}

/// validate_config on a run's configuration; the message names what the experiment set.
bool check_run_config(const FleetConfig& cfg, const std::string& what) {
  if (auto ok = hac::fleet::validate_config(cfg); !ok) {
    complain(what + ": " + ok.error().message());
    return false;
  }
  return true;
}

struct MapInfo {
  std::string name;
  std::int32_t rows = 0, cols = 0;
  std::uint64_t free_cells = 0;
};

std::expected<MapInfo, std::string> map_info(const FleetConfig& cfg) {
  using Kind = hac::fleet::MapSource::Kind;
  std::expected<hac::mapping::GridMap, hac::mapping::LoadError> map =
      std::unexpected(hac::mapping::LoadError{});
  switch (cfg.map.kind) {
    case Kind::generated:
      map = hac::mapping::generate_warehouse(cfg.map.warehouse);
      break;
    case Kind::movingai:
      map = hac::mapping::load_movingai_map(cfg.map.path);
      break;
    case Kind::lorr: {
      auto inst = hac::mapping::load_lorr_instance(cfg.map.path);
      if (!inst) return std::unexpected(inst.error().message());
      map = std::move(inst->map);
      break;
    }
  }
  if (!map) return std::unexpected(map.error().message());
  return MapInfo{map->name(), map->rows(), map->cols(), map->passable_count()};
}

// ---------------------------------------------------------------------------------------------
// Running.

struct Runner {
  const ExperimentOptions& o;
  std::size_t total = 0;
  std::size_t done = 0;

  /// One run; the error is printed and the exit code returned on failure.
  std::expected<RunOutput, int> run(const FleetConfig& cfg, const std::string& label,
                                    const hac::fleet::RunHooks& hooks = {}) {
    ++done;
    const auto t0 = std::chrono::steady_clock::now();
    auto out = hac::fleet::run_simulation(cfg, hooks);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!out) {
      complain(label + ": " + out.error().message);
      return std::unexpected(out.error().bad_input ? exit_input : exit_runtime);
    }
    if (!o.quiet) {
      std::fprintf(stderr, "[%zu/%zu] %s: %s s wall, %llu ticks\n", done, total, label.c_str(),
                   short_number(s).c_str(), static_cast<unsigned long long>(out->results.ticks));
      std::fflush(stderr);
    }
    return std::move(*out);
  }

  /// Runs `cfg` at seeds first_seed, first_seed + 1, ... (`seeds` runs) and collects every
  /// metric of each: the samples of one point. `label(seed)` names a run in the progress
  /// lines; `hooks()`, if given, makes the hooks of each run (fresh ones: a learned phi has
  /// per-run state).
  std::expected<Point, int> collect(FleetConfig cfg, unsigned seeds, std::uint64_t first_seed,
                                    const std::vector<Metric>& metrics,
                                    const std::function<std::string(std::uint64_t)>& label,
                                    const std::function<hac::fleet::RunHooks()>& hooks = {}) {
    Point point;
    point.samples.resize(metrics.size());
    for (unsigned s = 0; s < seeds; ++s) {
      cfg.sim.seed = first_seed + s;
      auto out = run(cfg, label(cfg.sim.seed), hooks ? hooks() : hac::fleet::RunHooks{});
      if (!out) return std::unexpected(out.error());
      for (std::size_t m = 0; m < metrics.size(); ++m)
        point.samples[m].push_back(metrics[m].value(out->results, out->wall));
    }
    return point;
  }
};

bool write_csv(const std::string& file, const std::string& text) {
  if (auto ok = hac::fleet::write_file_atomic(file, text); !ok) {
    complain(ok.error());
    return false;
  }
  return true;
}

void print(const std::string& text) {
  std::fwrite(text.data(), 1, text.size(), stdout);
  std::fflush(stdout);
}

// --- density ---------------------------------------------------------------------------------

struct Variant {
  std::string_view name;
  bool reservation;
  bool deadlock_handling;
  std::string_view meaning;
};

constexpr std::array<Variant, 3> variants = {{
    {"hacfrl", true, true, "Phase 2 on: reservation, deadlock detection and resolution"},
    {"no-deadlock-handling", true, false, "reservation, no deadlock handling (may stall)"},
    {"phase1-only", false, false, "no reservation: robots ignore each other (collides)"},
}};

/// --out, and the paired CSV beside it, may be written: a writable place that is none of
/// the experiment's inputs. Else says why.
bool out_is_safe(const std::string& out_file, const std::vector<hac::fleet::InputFile>& inputs) {
  if (auto ok = hac::fleet::check_writable(out_file); !ok) {
    complain("--out: " + ok.error());
    return false;
  }
  const hac::fleet::OutputFile outputs[] = {{"--out", out_file},
                                            {"--out", hac::fleet::beside(out_file, ".paired.csv")}};
  if (const auto hit = hac::fleet::overwritten_input(outputs, inputs)) {
    const auto& [i, j] = *hit;
    complain("--out: " + outputs[i].path.string() + " is " + inputs[j].what + " (" +
             inputs[j].path.string() + "): writing it would destroy it");
    return false;
  }
  return true;
}

/// The files an experiment reads, before any run: --config, the base's map and task file,
/// --instance, the --policy weights.
std::vector<hac::fleet::InputFile> experiment_inputs(const ExperimentOptions& o,
                                                     const FleetConfig& base) {
  std::vector<hac::fleet::InputFile> in{{"the --config file", o.config_file},
                                        {"the base's map.path", base.map.path},
                                        {"the base's tasks.file", base.tasks.file},
                                        {"the --instance file", o.instance}};
  for (const std::string& spec : o.policies)
    if (const auto eq = spec.find('='); eq != std::string::npos)
      in.push_back({"a --policy file", spec.substr(eq + 1)});
  return in;
}

int run_density(const ExperimentOptions& o, FleetConfig base, const std::string& out_file) {
  std::vector<double> points = o.points;
  if (!was_given(o.points_opt))
    points = o.quick ? std::vector<double>{10, 25} : std::vector<double>{10, 25, 50, 100, 200, 300};
  const double duration = was_given(o.duration_opt) ? o.duration : (o.quick ? 120.0 : 900.0);
  const double per_robot =
      was_given(o.tasks_per_robot_opt) ? o.tasks_per_robot : (o.quick ? 1.0 : 3.0);
  const unsigned seeds = was_given(o.seeds_opt) ? o.seeds : (o.quick ? 2u : o.seeds);

  const auto info = map_info(base);
  if (!info) {
    complain(info.error());
    return exit_input;
  }
  const double zone = base.reservation.zone_size;
  const double cells = static_cast<double>(info->rows) * static_cast<double>(info->cols);
  const double free = static_cast<double>(info->free_cells);
  const double zone_free = zone * zone * free / cells;  // free cells of a zone, on average

  // Arrivals end tasks.deadline_max before the end, so that every task's deadline has passed
  // when the run ends and the success rate counts no task that could still be on time; when
  // the run is too short for that, arrivals take its first third.
  const double arrivals = duration - base.tasks.deadline_max >= duration / 4
                              ? duration - base.tasks.deadline_max
                              : duration / 3;
  struct Plan {
    double per_zone;
    std::size_t robots;
    std::size_t tasks;
    double rate;
  };
  std::vector<Plan> plans;
  for (double p : points) {
    const auto robots = static_cast<std::size_t>(std::llround(p * free / zone_free));
    if (robots < 1) {
      complain("--points " + short_number(p) + ": less than one robot on the " +
               std::to_string(info->free_cells) + " free cells of " + info->name + " (a zone is " +
               fixed(zone, 0) + "^2 cells, " + fixed(zone_free, 1) + " of them free on average)");
      return exit_input;
    }
    if (robots > info->free_cells) {
      complain("--points " + short_number(p) + ": " + std::to_string(robots) +
               " robots do not fit on the " + std::to_string(info->free_cells) + " free cells of " +
               info->name + " (a zone is " + fixed(zone, 0) + "^2 cells, " + fixed(zone_free, 1) +
               " of them free on average)");
      return exit_input;
    }
    const double want = std::round(per_robot * static_cast<double>(robots));
    if (want < 1) {
      complain("--tasks-per-robot " + short_number(per_robot) + ": less than one task for the " +
               std::to_string(robots) + " robots of --points " + short_number(p));
      return exit_input;
    }
    // Only a count that converts exactly; the point's configuration below names the limit.
    if (want > 1e15) {
      complain("--tasks-per-robot " + short_number(per_robot) + ": " + short_number(want) +
               " tasks for the " + std::to_string(robots) + " robots of --points " +
               short_number(p) + " is not a task count");
      return exit_input;
    }
    const auto tasks = static_cast<std::size_t>(want);
    plans.push_back({p, robots, tasks, static_cast<double>(tasks) / arrivals});
  }
  const auto point_config = [&](const Plan& plan, const Variant& v) {
    FleetConfig cfg = base;
    cfg.robots = plan.robots;
    cfg.tasks.count = plan.tasks;
    cfg.tasks.rate = plan.rate;
    cfg.sim.duration = duration;
    cfg.reservation.enabled = v.reservation;
    cfg.reservation.deadlock_handling = v.deadlock_handling;
    return cfg;
  };
  // Every point's configuration is checked before the first run, so that a bad last point
  // does not end a sweep hours in.
  for (const Plan& plan : plans)
    for (const Variant& v : variants)
      if (auto ok = hac::fleet::validate_config(point_config(plan, v)); !ok) {
        complain("--points " + short_number(plan.per_zone) + " with --tasks-per-robot " +
                 short_number(per_robot) + " (" + std::to_string(plan.robots) + " robots, " +
                 short_number(static_cast<double>(plan.tasks)) + " tasks, " + std::string(v.name) +
                 "): " + ok.error().message());
        return exit_input;
      }

  const std::vector<std::string> key_names = {
      "variant",   "robots", "robots_per_zone", "robots_per_free_cell", "free_cells",
      "zone_size", "tasks",  "task_rate",       "duration_s",           "seeds"};
  const auto& metrics = density_metrics();
  std::vector<Point> results;
  Runner runner{o, plans.size() * variants.size() * seeds};

  std::string head = "Density sweep on " + info->name + " (" + std::to_string(info->rows) + " x " +
                     std::to_string(info->cols) + ", " + std::to_string(info->free_cells) +
                     " free cells); a zone is " + fixed(zone, 0) + " x " + fixed(zone, 0) +
                     " cells, " + fixed(zone_free, 1) + " free on average\n" +
                     "Each run: " + fixed(duration, 0) + " s simulated, " +
                     short_number(per_robot) + " tasks per robot arriving over the first " +
                     fixed(arrivals, 0) + " s (deadlines " + short_number(base.tasks.deadline_min) +
                     " to " + short_number(base.tasks.deadline_max) + " s); " +
                     seeds_text(seeds, base.sim.seed) + " per point\n";
  if (!o.quiet) std::fputs(head.c_str(), stderr);

  for (const Plan& plan : plans) {
    for (const Variant& v : variants) {
      const FleetConfig cfg = point_config(plan, v);
      const std::string what = std::string(v.name) + ", " + std::to_string(plan.robots) + " robots";
      auto collected = runner.collect(cfg, seeds, base.sim.seed, metrics, [&](std::uint64_t seed) {
        return what + " (" + short_number(plan.per_zone) + " per zone), seed " + std::to_string(seed);
      });
      if (!collected) return collected.error();
      Point point = std::move(*collected);
      point.keys = {{"variant", std::string(v.name)},
                    {"robots", std::to_string(plan.robots)},
                    {"robots_per_zone", csv_number(plan.per_zone)},
                    {"robots_per_free_cell", csv_number(static_cast<double>(plan.robots) / free)},
                    {"free_cells", std::to_string(info->free_cells)},
                    {"zone_size", std::to_string(base.reservation.zone_size)},
                    {"tasks", std::to_string(plan.tasks)},
                    {"task_rate", csv_number(plan.rate)},
                    {"duration_s", csv_number(duration)},
                    {"seeds", std::to_string(seeds)}};
      point.per_free_cell = static_cast<double>(plan.robots) / free;
      results.push_back(std::move(point));
      // Rewritten after every point: a long sweep that is interrupted keeps what it measured.
      if (!write_csv(out_file, csv_of(results, key_names, metrics))) return exit_runtime;
    }
  }

  std::vector<std::vector<std::string>> rows = {
      {"variant", "robots", "per zone", "per free cell", "success %", "completion s", "deadlock %",
       "deadlocks", "by yield", "by edge", "livelocks", "vertex", "edge", "messages",
       "msg/robot/tick", "ms/tick"}};
  for (const Point& p : results) {
    auto e = [&](std::string_view name) { return p.get(metrics, name); };
    rows.push_back(
        {p.keys[0].second, p.keys[1].second, p.keys[2].second, fixed(p.per_free_cell, 3),
         with_ci(e("success_rate"), [](double v) { return fixed(100 * v, 1); }),
         with_ci(e("completion_time"), [](double v) { return fixed(v, 1); }),
         fixed(e("deadlock_frequency").mean, 2), short_number(e("deadlocks_detected").mean),
         short_number(e("resolved_by_yield").mean), short_number(e("resolved_by_edge").mean),
         short_number(e("livelocks").mean), short_number(e("vertex_conflicts").mean),
         short_number(e("edge_conflicts").mean), short_number(e("messages_total").mean),
         short_number(e("messages_per_robot_tick").mean), fixed(e("wall_ms_per_tick").mean, 2)});
  }
  std::string text = head + "\n" + format_table(rows, 1) + "\n";
  text += ci_note(seeds);
  text +=
      "Conflicts from the independent validator (vertex, edge); deadlocks: cycles detected, "
      "resolved by yield / by the edge server.\n";
  for (const Variant& v : variants)
    text += "  " + std::string(v.name) + ": " + std::string(v.meaning) + "\n";
  text += "CSV: " + out_file + "\n";
  print(text);
  return exit_ok;
}

// --- lorr ------------------------------------------------------------------------------------

int run_lorr(const ExperimentOptions& o, FleetConfig base, const std::string& out_file) {
  if (o.instance.empty()) {
    complain(
        "--kind lorr needs --instance FILE: a League of Robot Runners 2023 instance .json "
        "(e.g. TR23-warehouse_large.json)");
    return exit_input;
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(o.instance, ec)) {
    complain("--instance " + o.instance + ": " +
             (std::filesystem::exists(o.instance, ec) ? "is not a file" : "does not exist"));
    return exit_input;
  }
  const auto inst = hac::mapping::load_lorr_instance(o.instance);
  if (!inst) {
    complain("--instance: " + inst.error().message());
    return exit_input;
  }
  if (!out_is_safe(out_file, {{"the instance's mapFile", inst->map_file},
                              {"the instance's agentFile", inst->agent_file},
                              {"the instance's taskFile", inst->task_file}}))
    return exit_input;
  const std::uint64_t steps = was_given(o.steps_opt) ? o.steps : (o.quick ? 200 : 5000);
  const unsigned seeds = was_given(o.seeds_opt) ? o.seeds : 1u;
  const auto team = static_cast<std::size_t>(inst->team_size);
  const std::size_t agents = o.quick ? std::min<std::size_t>(team, 100) : team;
  if (agents < 1 || inst->tasks.empty()) {
    complain("--instance " + o.instance + ": no agents or no tasks");
    return exit_input;
  }

  FleetConfig cfg = base;
  cfg.map.kind = hac::fleet::MapSource::Kind::lorr;
  cfg.map.path = o.instance;
  cfg.tasks.file.clear();
  cfg.allocator = hac::fleet::AllocatorKind::roundrobin;
  cfg.robots = agents;
  hac::fleet::RobotClass unit;  // unit speed, a battery and a payload that never limit
  unit.name = "lorr";
  unit.speed = 1;
  unit.payload_capacity = 1e9;
  unit.battery_capacity = 1e12;
  unit.share = 1;
  cfg.classes = {unit};
  cfg.tasks.count = o.quick ? std::min(inst->tasks.size(), agents * 10) : inst->tasks.size();
  cfg.tasks.rate = 1e6;  // every errand is there from the start; round robin reveals them
  cfg.tasks.handling_time = 0;
  cfg.tasks.deadline_min = cfg.tasks.deadline_max = 1e9;  // no deadline that matters
  cfg.sim.duration = static_cast<double>(steps);          // one tick per second at speed 1
  if (!check_run_config(cfg, "lorr")) return exit_input;

  const double free = static_cast<double>(inst->map.passable_count());
  std::string head =
      "League of Robot Runners 2023 lifelong run: " + o.instance + " (" +
      std::to_string(inst->map.rows()) + " x " + std::to_string(inst->map.cols()) + ", " +
      std::to_string(inst->map.passable_count()) + " free cells)\n" + std::to_string(agents) +
      " agents (" + fixed(static_cast<double>(agents) / free, 4) + " per free cell), " +
      std::to_string(steps) + " steps, unit speed, round-robin errands (" +
      std::to_string(cfg.tasks.count) + "), " + seeds_text(seeds, base.sim.seed) + "\n";
  if (!o.quiet) std::fputs(head.c_str(), stderr);

  const auto& metrics = lorr_metrics();
  Runner runner{o, seeds};
  auto collected = runner.collect(cfg, seeds, base.sim.seed, metrics, [&](std::uint64_t seed) {
    return "lorr, " + std::to_string(agents) + " agents, seed " + std::to_string(seed);
  });
  if (!collected) return collected.error();
  Point point = std::move(*collected);
  point.keys = {{"instance", o.instance},
                {"agents", std::to_string(agents)},
                {"robots_per_free_cell", csv_number(static_cast<double>(agents) / free)},
                {"free_cells", std::to_string(inst->map.passable_count())},
                {"steps", std::to_string(steps)},
                {"allocator", "roundrobin"},
                {"seeds", std::to_string(seeds)}};
  const std::vector<std::string> key_names = {
      "instance", "agents", "robots_per_free_cell", "free_cells", "steps", "allocator", "seeds"};
  if (!write_csv(out_file, csv_of({point}, key_names, metrics))) return exit_runtime;

  auto e = [&](std::string_view name) { return point.get(metrics, name); };
  std::vector<std::vector<std::string>> rows;
  if (seeds > 1)
    rows.push_back({"", "mean", "± (95% CI)"});
  else
    rows.push_back({"", "value"});
  auto row = [&](std::string label, std::string_view name, int decimals) {
    const Estimate x = e(name);
    rows.push_back({std::move(label), fixed(x.mean, decimals)});
    if (seeds > 1) rows.back().push_back(fixed(x.ci, decimals));
  };
  const int count_decimals = seeds > 1 ? 1 : 0;  // counts are whole numbers for one seed
  row("errands completed", "errands_completed", count_decimals);
  row("errands per step", "errands_per_step", 3);
  row("wall ms per step", "wall_ms_per_step", 2);
  row("wall ms per step, p95", "wall_ms_per_step_p95", 2);
  row("vertex conflicts", "vertex_conflicts", count_decimals);
  row("edge conflicts", "edge_conflicts", count_decimals);
  row("deadlocks detected", "deadlocks_detected", count_decimals);
  row("  resolved by yield", "resolved_by_yield", count_decimals);
  row("  resolved by edge", "resolved_by_edge", count_decimals);
  row("livelocks", "livelocks", count_decimals);
  row("messages per robot per tick", "messages_per_robot_tick", 3);
  row("wall seconds", "wall_seconds", 1);
  std::string text = head + "\n" + format_table(rows, 1) + "\n";
  if (seeds > 1) text += ci_note(seeds);
  text += "For reference: best 2023 entry: 19,758 errands (not comparable: different rules).\n";
  text += "CSV: " + out_file + "\n";
  print(text);
  return exit_ok;
}

// --- faults ----------------------------------------------------------------------------------

/// One point of a Phase 3 sweep: which sweep, the value shown, how it changes the base.
struct FaultPoint {
  std::string sweep;
  std::string value;
  std::function<void(FleetConfig&)> apply;
};

int run_faults(const ExperimentOptions& o, FleetConfig base, const std::string& out_file) {
  const unsigned seeds = was_given(o.seeds_opt) ? o.seeds : (o.quick ? 2u : 5u);
  if (o.quick) {
    base.robots = std::min<std::size_t>(base.robots, 60);
    base.tasks.count = std::min<std::size_t>(base.tasks.count, 120);
  }
  // The common ground of every point: the radio on (50 ms), heartbeats, a 15-minute run.
  base.network.enabled = true;
  base.network.latency_min = 0.05;
  base.network.latency_max = 0.05;
  if (!was_given(o.duration_opt)) base.sim.duration = o.quick ? 300 : 900;
  else base.sim.duration = o.duration;
  base.faults.crash_start = 60;
  base.faults.crash_end = std::min(300.0, base.sim.duration / 2);
  if (base.faults.crash_end <= base.faults.crash_start) {
    complain("--duration " + short_number(base.sim.duration) +
             ": the faults sweeps crash robots between 60 s and half the run (at most 300 s), so a "
             "run must be "
             "longer than 120 s");
    return exit_input;
  }
  auto num = [](double v) { return short_number(v); };
  std::vector<FaultPoint> points;
  for (double l : {0.05, 0.1, 0.2, 0.4, 0.8})
    points.push_back({"latency", num(l), [l](FleetConfig& c) { c.network.latency_max = l; }});
  for (double f : {0.0, 0.1, 0.2, 0.3, 0.4, 0.5})
    points.push_back({"failures", num(f), [f](FleetConfig& c) { c.faults.crash_fraction = f; }});
  for (double r : {10.0, 20.0, 40.0, 80.0, 0.0})
    points.push_back({"radius", r == 0 ? std::string("unlimited") : num(r), [r](FleetConfig& c) { c.network.range = r; }});
  for (double p : {0.0, 0.1, 0.2, 0.3})
    points.push_back({"loss", num(p), [p](FleetConfig& c) { c.network.loss = p; }});
  for (double n : {0.25, 0.5, 1.0, 2.0}) {
    const auto robots = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(n * static_cast<double>(base.robots))));
    const auto tasks = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(n * static_cast<double>(base.tasks.count))));
    const double rate = n * base.tasks.rate;
    points.push_back({"robots", std::to_string(robots), [=](FleetConfig& c) {
                        c.robots = robots;
                        c.tasks.count = tasks;
                        c.tasks.rate = rate;
                      }});
  }
  for (auto kind : {hac::fleet::AllocatorKind::hacfrl, hac::fleet::AllocatorKind::greedy,
                    hac::fleet::AllocatorKind::optimal})
    points.push_back({"allocator (30% crashes; 10% loss; 300 ms)", std::string(hac::fleet::to_string(kind)),
                      [kind](FleetConfig& c) {
                        c.allocator = kind;
                        c.faults.crash_fraction = 0.3;
                        c.network.loss = 0.1;
                        c.network.latency_max = 0.3;
                      }});
  const std::vector<Metric> metrics = {
      {"success_rate", [](const Results& r, const WallStats&) { return r.success_rate; }},
      {"completed_share",
       [](const Results& r, const WallStats&) {
         return r.tasks_created ? completed(r) / static_cast<double>(r.tasks_created) : 0.0;
       }},
      {"completion_time", [](const Results& r, const WallStats&) { return r.completion_time.mean; }},
      {"conflicts", [](const Results& r, const WallStats&) { return d(r.vertex_conflicts + r.edge_conflicts); }},
      {"conservation_holds",
       [](const Results& r, const WallStats&) { return hac::fleet::conservation_holds(r) ? 1.0 : 0.0; }},
      {"robots_crashed", [](const Results& r, const WallStats&) { return d(r.robots_crashed); }},
      {"failures_detected", [](const Results& r, const WallStats&) { return d(r.failures_detected); }},
      {"false_alarms", [](const Results& r, const WallStats&) { return d(r.false_alarms); }},
      {"detection_time", [](const Results& r, const WallStats&) { return r.detection_time.mean; }},
      {"recovery_time", [](const Results& r, const WallStats&) { return r.recovery_time.mean; }},
      {"recovery_time_p95", [](const Results& r, const WallStats&) { return r.recovery_time.p95; }},
      {"tasks_lost_with_robot", [](const Results& r, const WallStats&) { return d(r.tasks_lost_with_robot); }},
      {"radio_messages_per_second", [](const Results& r, const WallStats&) { return r.radio_messages_per_second; }},
      {"radio_bytes_per_second", [](const Results& r, const WallStats&) { return r.radio_bytes_per_second; }},
      {"radio_bytes_per_robot_second",
       [](const Results& r, const WallStats&) { return r.radio_bytes_per_robot_second; }},
      {"radio_loss_share",
       [](const Results& r, const WallStats&) {
         return r.radio_messages ? d(r.radio_lost) / d(r.radio_messages) : 0.0;
       }},
      {"wall_seconds", [](const Results&, const WallStats& w) { return w.wall_seconds; }},
  };
  const auto info = map_info(base);
  if (!info) {
    complain(info.error());
    return exit_input;
  }
  std::string head = "Phase 3 sweeps on " + info->name + " (" + std::to_string(info->free_cells) + " free cells), " +
                     std::to_string(base.robots) + " robots, " + std::to_string(base.tasks.count) + " tasks at " +
                     short_number(base.tasks.rate) + "/s, " + short_number(base.sim.duration) +
                     " s each; radio on (latency 50 ms, no loss, unlimited range) unless the sweep says otherwise; "
                     "crashes at uniform times in [" + short_number(base.faults.crash_start) + ", " +
                     short_number(base.faults.crash_end) + "] s; " + seeds_text(seeds, base.sim.seed) + " per point\n";
  if (!o.quiet) std::fputs(head.c_str(), stderr);
  Runner runner{o, points.size() * seeds};
  std::vector<Point> results;
  const std::vector<std::string> key_names = {"sweep", "value", "robots", "seeds"};
  for (const FaultPoint& p : points) {
    FleetConfig cfg = base;
    p.apply(cfg);
    const std::string what = p.sweep + " " + p.value;
    if (!check_run_config(cfg, what)) return exit_input;
    auto collected = runner.collect(cfg, seeds, base.sim.seed, metrics,
                                    [&](std::uint64_t seed) { return what + ", seed " + std::to_string(seed); });
    if (!collected) return collected.error();
    Point point = std::move(*collected);
    point.keys = {{"sweep", p.sweep}, {"value", p.value}, {"robots", std::to_string(cfg.robots)},
                  {"seeds", std::to_string(seeds)}};
    results.push_back(std::move(point));
    if (!write_csv(out_file, csv_of(results, key_names, metrics))) return exit_runtime;
  }
  std::vector<std::vector<std::string>> rows = {{"sweep", "value", "robots", "success %", "completed %",
                                                 "conflicts", "failures", "false", "recovery s", "msgs/s",
                                                 "kB/s", "B/s/robot", "lost %"}};
  for (const Point& p : results) {
    auto e = [&](std::string_view name) { return p.get(metrics, name); };
    rows.push_back({p.keys[0].second, p.keys[1].second, p.keys[2].second,
                    with_ci(e("success_rate"), [](double x) { return fixed(100 * x, 1); }),
                    with_ci(e("completed_share"), [](double x) { return fixed(100 * x, 1); }),
                    short_number(e("conflicts").mean), short_number(e("failures_detected").mean),
                    short_number(e("false_alarms").mean),
                    with_ci(e("recovery_time"), [](double x) { return fixed(x, 2); }),
                    short_number(e("radio_messages_per_second").mean),
                    fixed(e("radio_bytes_per_second").mean / 1000, 1),
                    fixed(e("radio_bytes_per_robot_second").mean, 0),
                    fixed(100 * e("radio_loss_share").mean, 1)});
  }
  std::string text = head + "\n" + format_table(rows, 3) + "\n" + ci_note(seeds);
  text += "success: on time / created; completed: on time + late; recovery: crash to its last task reassigned.\n";
  text += "CSV: " + out_file + "\n";
  print(text);
  return exit_ok;
}

// --- policy ----------------------------------------------------------------------------------

/// The evaluation layouts: the training layout (on other seeds) and another warehouse that
/// training never saw (narrower blocks, wider aisles, more robots).
std::vector<std::pair<std::string, FleetConfig>> evaluation_layouts(const FleetConfig& base) {
  FleetConfig a = hac::fleet::TrainConfig::training_episode();
  a.sim.threads = base.sim.threads;
  FleetConfig b = a;
  b.map.warehouse.shelf_block_rows = 6;
  b.map.warehouse.shelf_block_cols = 6;
  b.map.warehouse.shelf_block_height = 3;
  b.map.warehouse.shelf_block_width = 6;
  b.map.warehouse.aisle_width = 3;
  b.map.warehouse.border_width = 2;
  b.map.warehouse.pick_stations = 72;
  b.map.warehouse.drop_stations = 16;
  b.map.warehouse.chargers = 16;
  b.map.warehouse.name = "hac_eval_b";
  b.robots = 90;
  b.tasks.count = 360;
  b.tasks.rate = 3.0;
  return {{"training-layout", a}, {"other-layout", b}};
}

int run_policy(const ExperimentOptions& o, const FleetConfig& base, const std::string& out_file) {
  // phi = 0 first, then each --policy NAME=FILE.
  std::vector<std::pair<std::string, std::shared_ptr<const hac::learning::BidPolicy>>> policies_loaded;
  for (const std::string& spec : o.policies) {
    const auto eq = spec.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size()) {
      complain("--policy " + spec + ": expected NAME=FILE");
      return exit_input;
    }
    auto p = hac::learning::load_policy(spec.substr(eq + 1));
    if (!p) {
      complain("--policy " + spec.substr(0, eq) + ": " + p.error().message);
      return exit_input;
    }
    policies_loaded.emplace_back(spec.substr(0, eq), std::make_shared<hac::learning::BidPolicy>(std::move(*p)));
  }
  const unsigned seeds = was_given(o.seeds_opt) ? o.seeds : (o.quick ? 2u : 5u);
  const std::uint64_t first_seed = 500;  // hacfrl train scores on 101 to 499 at most and rolls out from 1000
  const std::vector<Metric> metrics = {
      {"success_rate", [](const Results& r, const WallStats&) { return r.success_rate; }},
      {"completion_time", [](const Results& r, const WallStats&) { return r.completion_time.mean; }},
      {"energy_per_task_j", [](const Results& r, const WallStats&) { return r.energy_per_task_j; }},
      {"deadlock_frequency", [](const Results& r, const WallStats&) { return r.deadlock_frequency; }},
      {"tasks_completed", [](const Results& r, const WallStats&) { return completed(r); }},
      {"vertex_conflicts", [](const Results& r, const WallStats&) { return d(r.vertex_conflicts); }},
      {"edge_conflicts", [](const Results& r, const WallStats&) { return d(r.edge_conflicts); }},
  };
  auto layouts = evaluation_layouts(base);
  if (o.quick)
    for (auto& [name, cfg] : layouts) {
      cfg.robots /= 3;
      cfg.tasks.count /= 6;
    }
  const std::size_t n_variants = policies_loaded.size() + 1;
  Runner runner{o, layouts.size() * n_variants * seeds};
  std::vector<Point> results;
  const std::vector<std::string> key_names = {"layout", "variant", "robots", "tasks", "seeds"};
  std::string head = "Evaluation of the bid adjustment phi_theta: seeds " + std::to_string(first_seed) + " to " +
                     std::to_string(first_seed + seeds - 1) + " (training uses others), two layouts\n";
  if (!o.quiet) std::fputs(head.c_str(), stderr);
  for (const auto& [layout, cfg0] : layouts) {
    FleetConfig cfg = cfg0;
    if (!check_run_config(cfg, layout)) return exit_input;
    for (std::size_t v = 0; v < n_variants; ++v) {
      const std::string name = v == 0 ? "phi=0" : policies_loaded[v - 1].first;
      auto collected = runner.collect(
          cfg, seeds, first_seed, metrics,
          [&](std::uint64_t seed) { return layout + ", " + name + ", seed " + std::to_string(seed); },
          [&] {
            hac::fleet::RunHooks hooks;
            if (v > 0)
              hooks.phi = std::make_shared<hac::fleet::LearnedAdjustment>(
                  policies_loaded[v - 1].second, cfg.robots, hac::fleet::LearnedAdjustment::Mode::deploy);
            return hooks;
          });
      if (!collected) return collected.error();
      Point point = std::move(*collected);
      point.keys = {{"layout", layout},
                    {"variant", name},
                    {"robots", std::to_string(cfg.robots)},
                    {"tasks", std::to_string(cfg.tasks.count)},
                    {"seeds", std::to_string(seeds)}};
      results.push_back(std::move(point));
      if (!write_csv(out_file, csv_of(results, key_names, metrics))) return exit_runtime;
    }
  }
  // Success, completion time, energy per task and deadlock frequency, as the tables print them.
  auto outcome_cells = [&](const Point& p) {
    auto e = [&](std::string_view name) { return p.get(metrics, name); };
    return std::vector<std::string>{with_ci(e("success_rate"), [](double x) { return fixed(100 * x, 2); }),
                                    with_ci(e("completion_time"), [](double x) { return fixed(x, 2); }),
                                    with_ci(e("energy_per_task_j"), [](double x) { return fixed(x, 0); }),
                                    with_ci(e("deadlock_frequency"), [](double x) { return fixed(x, 2); })};
  };
  std::vector<std::vector<std::string>> rows = {
      {"layout", "variant", "robots", "success %", "completion s", "energy/task J", "deadlock %", "conflicts"}};
  for (const Point& p : results) {
    std::vector<std::string> row{p.keys[0].second, p.keys[1].second, p.keys[2].second};
    for (std::string& cell : outcome_cells(p)) row.push_back(std::move(cell));
    row.push_back(short_number(p.get(metrics, "vertex_conflicts").mean + p.get(metrics, "edge_conflicts").mean));
    rows.push_back(std::move(row));
  }
  std::string text = head + "\n" + format_table(rows, 3) + "\n" + ci_note(seeds);
  // Paired by seed: each policy's run minus phi = 0's on the same seed and layout. The seeds
  // make most of the spread between runs, so the interval of the difference is much narrower
  // than the two intervals above and says whether a policy changed anything.
  std::vector<Point> paired;
  std::vector<std::vector<std::string>> diff_rows = {
      {"layout", "variant - phi=0", "success pts", "completion s", "energy/task J", "deadlock pts"}};
  for (std::size_t l = 0; l < layouts.size(); ++l) {
    const Point& base_point = results[l * n_variants];
    for (std::size_t v = 1; v < n_variants && l * n_variants + v < results.size(); ++v) {
      const Point& p = results[l * n_variants + v];
      Point d{p.keys, {}, 0};
      for (std::size_t m = 0; m < metrics.size(); ++m) {
        std::vector<double> delta;
        for (std::size_t k = 0; k < p.samples[m].size() && k < base_point.samples[m].size(); ++k)
          delta.push_back(p.samples[m][k] - base_point.samples[m][k]);
        d.samples.push_back(std::move(delta));
      }
      std::vector<std::string> row{p.keys[0].second, p.keys[1].second};
      for (std::string& cell : outcome_cells(d)) row.push_back(std::move(cell));
      diff_rows.push_back(std::move(row));
      paired.push_back(std::move(d));
    }
  }
  std::string paired_file;
  if (!paired.empty()) {
    paired_file = hac::fleet::beside(out_file, ".paired.csv").string();
    if (!write_csv(paired_file, csv_of(paired, key_names, metrics))) return exit_runtime;
    text += "\nPaired by seed (a policy's run minus phi = 0's on the same seed and layout; an interval that "
            "does not contain 0 is a difference):\n" +
            format_table(diff_rows, 2) + "\n";
  }
  // The signs SYSTEM.md asks of phi (Eq. 8), on each policy with a fresh memory.
  std::vector<std::vector<std::string>> probe = {
      {"variant", "phi(C=0.8) - phi(C=0)", "phi(closest idle) - phi", "|phi| at B=0.1", "|phi|"}};
  for (const auto& [name, p] : policies_loaded) {
    const hac::fleet::Eq8Probe e = hac::fleet::probe_eq8(*p);
    probe.push_back({name, fixed(e.congested_minus_empty, 4), fixed(e.closest_idle_minus_typical, 4),
                     fixed(e.low_battery_abs, 4), fixed(e.typical_abs, 4)});
  }
  if (probe.size() > 1)
    text += "\nEq. 8 behaviour (the paper: positive when congested, negative for the closest idle robot, near 0 "
            "at low battery), in bid units (s):\n" +
            format_table(probe, 1) + "\n";
  text += "CSV: " + out_file + (paired_file.empty() ? std::string() : ", " + paired_file) + "\n";
  print(text);
  return exit_ok;
}

/// The robots per zone of `--points`: numbers separated by commas, none of them empty.
std::expected<std::vector<double>, std::string> parse_points(const std::string& list) {
  std::vector<double> points;
  const auto bad = [&](const std::string& what) {
    return std::unexpected("entry " + std::to_string(points.size() + 1) + " of '" + list + "' " +
                           what);
  };
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = std::min(list.find(',', start), list.size());
    const std::string item = list.substr(start, comma - start);
    double v = 0;
    const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
    if (item.empty()) return bad("is empty");
    if (ec == std::errc::result_out_of_range) return bad("is out of range: '" + item + "'");
    if (ec != std::errc{} || ptr != item.data() + item.size())
      return bad("is not a number: '" + item + "'");
    points.push_back(v);
    if (comma == list.size()) return points;
    start = comma + 1;
  }
}

}  // namespace

void add_experiment_options(CLI::App& sub, ExperimentOptions& o) {
  sub.add_option("--kind", o.kind,
                 "density (robots per zone sweep, three variants) | lorr (League of Robot "
                 "Runners 2023 lifelong throughput) | faults (Phase 3 sweeps of crashes, loss "
                 "and latency) | policy (a learned bid adjustment against phi = 0)")
      ->type_name("KIND")
      ->capture_default_str();
  sub.add_option("--out", o.out, "CSV file to write. Default: experiment-<kind>.csv")
      ->type_name("FILE.csv");
  o.seeds_opt = sub.add_option("--seeds", o.seeds,
                               "runs per point (seeds sim.seed, sim.seed + 1, ...); each point "
                               "reports the mean and the 95% confidence interval. Default: 5 "
                               "for density (2 with --quick), 1 for lorr")
                    ->type_name("N")
                    ->check(CLI::Range(1u, 1000u));
  o.threads_opt = sub.add_option("--threads", o.threads,
                                 "worker threads of each run (sim.threads); 0 = one per "
                                 "hardware thread")
                      ->type_name("N")
                      ->check(CLI::Range(0u, 1024u));
  sub.add_flag("--quick", o.quick,
               "small sizes for smoke tests: density 10 and 25 robots per zone, 120 s, 1 task "
               "per robot, 2 seeds; lorr 100 agents, 200 steps");
  sub.add_flag("--quiet", o.quiet, "no progress lines on stderr");
  sub.add_option("--config", o.config_file,
                 "YAML configuration (docs/config.md): the base every run starts from")
      ->type_name("FILE");
  sub.add_option("--set", o.sets,
                 "a configuration key of the base, dotted path and YAML value "
                 "(reservation.window=8); repeatable")
      ->type_name("KEY=VALUE")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  // One value split here rather than by CLI11's delimiter, which drops empty entries ("1,,2"
  // ran two points) and lets "--points ," take the next argument.
  o.points_opt = sub.add_option_function<std::string>(
                        "--points",
                        [&o](const std::string& list) {
                          auto points = parse_points(list);
                          if (!points) throw CLI::ValidationError("--points", points.error());
                          o.points = std::move(*points);
                        },
                        "density: robots per zone, comma-separated. Default: "
                        "10,25,50,100,200,300")
                     ->type_name("LIST");
  o.duration_opt = sub.add_option("--duration", o.duration,
                                  "density: seconds of simulated time per run. Default: 900 "
                                  "(120 with --quick)")
                       ->type_name("S");
  o.tasks_per_robot_opt = sub.add_option("--tasks-per-robot", o.tasks_per_robot,
                                         "density: tasks per robot, arriving until tasks."
                                         "deadline_max before the end (or over the first third "
                                         "of a shorter run). Default: 3 (1 with --quick)")
                              ->type_name("X");
  o.instance_opt =
      sub.add_option("--instance", o.instance,
                     "lorr: the League of Robot Runners 2023 instance .json (required)")
          ->type_name("FILE");
  o.policies_opt = sub.add_option("--policy", o.policies,
                                  "policy: a learned bid adjustment to evaluate against phi = 0, "
                                  "NAME=FILE (a weights file of hacfrl train); repeatable")
                       ->type_name("NAME=FILE")
                       ->expected(1)
                       ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  o.steps_opt = sub.add_option("--steps", o.steps,
                               "lorr: ticks (steps of unit speed) to run. Default: 5000 (200 "
                               "with --quick)")
                    ->type_name("N")
                    ->check(hacfrl_app::unsigned_number())
                    ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{1'000'000'000}));
}

int run_experiment(const ExperimentOptions& o) {
  const bool density = o.kind == "density";
  if (o.kind == "faults") {
    std::optional<FleetConfig> base = base_config(o);
    if (!base) return exit_input;
    if (o.config_file.empty() && o.sets.empty()) {
      base->robots = 200;  // a fleet whose 135 runs take minutes, not hours
      base->tasks.count = 800;
      base->tasks.rate = 4;
    }
    const std::string out_file = o.out.empty() ? "experiment-faults.csv" : o.out;
    if (!out_is_safe(out_file, experiment_inputs(o, *base))) return exit_input;
    return run_faults(o, std::move(*base), out_file);
  }
  if (o.kind == "policy") {
    std::optional<FleetConfig> base = base_config(o);
    if (!base) return exit_input;
    const std::string out_file = o.out.empty() ? "experiment-policy.csv" : o.out;
    if (!out_is_safe(out_file, experiment_inputs(o, *base))) return exit_input;
    return run_policy(o, *base, out_file);
  }
  if (!density && o.kind != "lorr") {
    complain("--kind " + (o.kind.empty() ? std::string("\"\"") : o.kind) +
             ": expected density, lorr, faults or policy");
    return exit_input;
  }
  if (was_given(o.policies_opt)) {
    complain("--policy is an option of --kind policy");
    return exit_input;
  }
  // Options of the other kind are errors rather than silently ignored.
  const std::vector<std::pair<const CLI::Option*, const char*>> density_only = {
      {o.points_opt, "--points"},
      {o.duration_opt, "--duration"},
      {o.tasks_per_robot_opt, "--tasks-per-robot"}};
  const std::vector<std::pair<const CLI::Option*, const char*>> lorr_only = {
      {o.instance_opt, "--instance"}, {o.steps_opt, "--steps"}};
  for (const auto& [opt, name] : density ? lorr_only : density_only)
    if (was_given(opt)) {
      complain(std::string(name) + " is an option of --kind " + (density ? "lorr" : "density"));
      return exit_input;
    }
  if (density) {
    for (double p : o.points)
      if (!std::isfinite(p) || p <= 0 || p > 1e6) {
        complain("--points: robots per zone must be greater than 0 and at most 1e6, got " +
                 (std::isfinite(p) ? short_number(p)
                  : std::isnan(p)  ? std::string("nan")
                                   : std::string("inf")));
        return exit_input;
      }
    if (was_given(o.points_opt) && o.points.empty()) {
      complain("--points: give at least one value");
      return exit_input;
    }
    if (!std::isfinite(o.duration) || o.duration <= 0) {
      complain("--duration: must be greater than 0");
      return exit_input;
    }
    if (!std::isfinite(o.tasks_per_robot) || o.tasks_per_robot <= 0) {
      complain("--tasks-per-robot: must be greater than 0");
      return exit_input;
    }
  } else if (o.steps < 1) {
    complain("--steps: must be at least 1");
    return exit_input;
  }

  std::optional<FleetConfig> base = base_config(o);
  if (!base) return exit_input;
  if (auto ok = hac::fleet::validate_config(*base); !ok && density) {
    complain("the base configuration: " + ok.error().message());
    return exit_input;
  }
  const std::string out_file = o.out.empty() ? "experiment-" + o.kind + ".csv" : o.out;
  if (!out_is_safe(out_file, experiment_inputs(o, *base))) return exit_input;
  return density ? run_density(o, std::move(*base), out_file)
                 : run_lorr(o, std::move(*base), out_file);
}

}  // namespace hacfrl_app
