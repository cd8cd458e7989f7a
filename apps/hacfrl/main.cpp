// hacfrl: the command. `hacfrl run` simulates the warehouse fleet (HAC-FRL Phases 1 and 2) on
// the embedded default layout or a map file and writes the results; `hacfrl experiment` runs
// sweeps of such runs (docs/experiment.md); `hacfrl demo` is the runtime demonstration.
// Exit codes: 0 success, 1 runtime failure, 2 bad input (an option, the configuration file, a
// map or instance file, an output path).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <hac/fleet/config_io.hpp>
#include <hac/fleet/learned_bid.hpp>
#include <hac/fleet/progress.hpp>
#include <hac/fleet/results_io.hpp>
#include <hac/fleet/simulation.hpp>
#include <hac/fleet/telemetry_format.hpp>
#include <hac/learning/policy_file.hpp>
#include <hac/transport/roudi_guard.hpp>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_checks.hpp"
#include "demo.hpp"
#include "experiment.hpp"
#include "procs.hpp"
#include "telemetry.hpp"
#include "train.hpp"

namespace {

using hac::fleet::FleetConfig;

constexpr int exit_ok = 0;
constexpr int exit_runtime = 1;
constexpr int exit_input = 2;
/// Processes of one split run: each has one iceoryx publisher per other process, and iceoryx
/// 2.0 holds 512 per machine (about 506 usable; more aborts the process). 20 use 380 and
/// leave room for telemetry and other programs on the same RouDi.
constexpr std::uint32_t max_members = 20;

/// `hacfrl: message` on stderr.
void complain(const std::string& message) {
  std::fprintf(stderr, "hacfrl: %s\n", message.c_str());
}

/// A named option that is an alias of one configuration key (`--robots N` = `--set
/// robots=N`): its value is read by the configuration parser, so that types, ranges and
/// messages are those of the file (a negative count is an error, not a wrapped-around number).
struct KeyOption {
  std::string name;  ///< "--robots"
  std::string key;   ///< "robots"
  std::string type;  ///< "N"
  std::string help;
  std::string value;  ///< as given
  CLI::Option* option = nullptr;
};

/// What the command line of `hacfrl run` said. Each setting is applied only when given, so
/// that it overrides the configuration file and nothing else.
struct RunOptions {
  FleetConfig defaults;  // shown in --help
  std::string config_file;
  std::string map, map_kind, robot_mix, task_file, output, trace, series;
  std::string policy;  ///< weights file of phi_theta; "" = phi = 0
  std::string telemetry;  ///< iceoryx telemetry topic name; "" = none
  std::vector<KeyOption> keyed = {
      {"--robots", "robots", "N", "robots in the fleet", {}, nullptr},
      {"--tasks",
       "tasks.count",
       "N",
       "tasks to create (Poisson) or to take from --task-file",
       {},
       nullptr},
      {"--rate",
       "tasks.rate",
       "R",
       "task arrivals per second of simulated time (Poisson)",
       {},
       nullptr},
      {"--allocator",
       "allocator",
       "NAME",
       "hacfrl (the distributed auction) | greedy (nearest idle robot) | optimal (minimum-cost "
       "assignment per round, LEMON) | roundrobin (League of Robot Runners 2023: robot i gets "
       "errands i, i + n, ...; needs a LoRR map or --task-file)",
       {},
       nullptr},
      {"--seed",
       "sim.seed",
       "N",
       "random seed; the same seed gives the same results file",
       {},
       nullptr},
      {"--threads", "sim.threads", "N", "worker threads; 0 = one per hardware thread", {}, nullptr},
      {"--duration",
       "sim.duration",
       "S",
       "seconds of simulated time to run; 0 = until every task has ended (at most sim."
       "max_duration)",
       {},
       nullptr},
      {"--window",
       "reservation.window",
       "N",
       "Phase 2: cells reserved ahead of a robot; 0 = the whole path (the paper)",
       {},
       nullptr},
  };
  std::string reservation;  ///< --reservation on|off
  bool no_deadlock_handling = false;
  std::vector<std::string> sets;
  bool print_config = false;
  bool no_progress = false;
  bool force_progress = false;
  std::uint32_t procs = 1;          ///< --procs: processes to split the fleet over
  std::uint32_t member = 0;         ///< --member (hidden): this process's index in the group
  std::string group;                ///< --group: the group's shared-memory name
  std::vector<std::uint32_t> embed;  ///< --embed: robots run by embedded-robot processes
  std::vector<std::string> argv;    ///< the command line, to start the other members with
  std::string freeze_member;        ///< --test-freeze-member M,T,FILE

  // The text options, to ask whether each was given.
  std::map<std::string, CLI::Option*> given;
};

std::string class_names(const FleetConfig& cfg) {
  std::string s;
  for (const auto& c : cfg.classes) s += (s.empty() ? "" : ", ") + c.name;
  return s;
}

void add_run_options(CLI::App& run, RunOptions& o) {
  const FleetConfig& d = o.defaults;
  auto add = [&](const std::string& name, std::string& var, const std::string& what,
                 const std::string& type) {
    CLI::Option* opt = run.add_option(name, var, what)->type_name(type);
    o.given[name] = opt;
    return opt;
  };
  std::map<std::string, std::string> default_of;
  for (const auto& k : hac::fleet::config_keys()) default_of[k.path] = k.value;

  add("--config", o.config_file,
      "YAML configuration file (docs/config.md); the options below override it", "FILE");
  add("--map", o.map,
      "map file: .map (MovingAI) or .json (League of Robot Runners instance), told apart by "
      "the extension (.gz allowed). Default: the built-in warehouse layout (map.warehouse)",
      "FILE");
  add("--map-kind", o.map_kind,
      "generated | movingai | lorr: overrides the kind told by --map's extension; "
      "generated selects the built-in layout",
      "KIND");
  add(
      "--robot-mix", o.robot_mix,
      "shares of the robot classes, name:share,...; classes left out get 0. Classes: " +
          class_names(d) + " (or those of --config). Default: " +
          [&] {
            std::string s;
            for (const auto& c : d.classes)
              s += (s.empty() ? "" : ",") + c.name + ":" + CLI::detail::to_string(c.share);
            return s;
          }(),
      "MIX");
  for (KeyOption& k : o.keyed)
    k.option = run.add_option(k.name, k.value, k.help + " [" + k.key + "]")
                   ->type_name(k.type)
                   ->default_str(default_of.at(k.key));
  add("--task-file", o.task_file,
      "LoRR instance .json whose tasks file gives the errands, instead of Poisson arrivals",
      "FILE");
  add("--output", o.output,
      "results JSON (deterministic); the wall-clock figures go beside it to <stem>.wall.json; "
      "\"\" = none",
      "FILE")
      ->default_str(d.output);
  add("--trace", o.trace,
      "JSON Lines trace: every robot's cell at every tick, task and reservation events. "
      "Default: none",
      "FILE");
  add("--series", o.series, "per-tick CSV series (moving, idle, open tasks...). Default: none",
      "FILE");
  run.add_option("--telemetry", o.telemetry,
                 "publish one sample per tick (robot cells, task counts, deadlocks, failures) on the "
                 "iceoryx topic {hacfrl, telemetry, NAME} for programs such as examples/fleet_monitor; "
                 "connects to RouDi or starts one. Default: none")
      ->type_name("NAME");
  run.add_option("--policy", o.policy,
                 "learned bid adjustment phi_theta: a weights file of `hacfrl train`. Default: "
                 "phi = 0, the plain auction")
      ->type_name("FILE");
  run.add_option("--set", o.sets,
                 "any configuration key, as a dotted path and a YAML value: "
                 "auction.lambda1=0.7, map.warehouse.chargers=20, robot_classes[3].speed=3 "
                 "(repeatable; applied last). --print-config lists every key")
      ->type_name("KEY=VALUE")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  add("--reservation", o.reservation,
      "Phase 2 cell reservation: on, or off for Phase 1 only (robots ignore each other and "
      "collide) [reservation.enabled]",
      "on|off")
      ->default_str(d.reservation.enabled ? "on" : "off");
  o.given["--no-deadlock-handling"] =
      run.add_flag("--no-deadlock-handling", o.no_deadlock_handling,
                   "reserve cells but never detect or resolve deadlocks (runs may stall) "
                   "[reservation.deadlock_handling=false]");
  run.add_flag("--print-config", o.print_config,
               "print the effective configuration as YAML (the file, then the options) and exit");
  run.add_option("--procs", o.procs,
                 "split the fleet over N processes that share memory (iceoryx; connects to RouDi "
                 "or starts one): zones in blocks, the task source in the first. The results are "
                 "identical to one process. Default: 1")
      ->type_name("N")
      ->check(CLI::Range(1u, max_members));
  run.add_option("--embed", o.embed,
                 "robot R runs in a separate process that joins the run over shared memory "
                 "(examples/embedded_robot, started by you with the command hacfrl prints); the "
                 "run waits up to 60 s for it. Repeatable; needs --group")
      ->type_name("R");
  run.add_option("--group", o.group,
                 "name of the run's shared-memory group (letters, digits, -_.) for --procs and "
                 "--embed. Default: run-<pid>")
      ->type_name("NAME");
  run.add_option("--member", o.member)->group("")->check(CLI::Range(1u, 63u));
  // Tests of a lost member: member M, after tick T, writes its pid to FILE and waits to be
  // killed (at a point where it publishes nothing). Hidden.
  run.add_option("--test-freeze-member", o.freeze_member)->group("");
  run.add_flag("--no-progress", o.no_progress, "never draw the progress bar");
  run.add_flag("--progress", o.force_progress,
               "draw the progress bar on stderr even when it is not a terminal "
               "(by default it is drawn only on a terminal)");
}

bool given(const RunOptions& o, const std::string& name) {
  const auto it = o.given.find(name);
  return it != o.given.end() && it->second->count() > 0;
}

/// The option that sets a configuration field (or an enclosing one), to name it in errors.
std::optional<std::string> option_of(const RunOptions& o, const std::string& field) {
  std::map<std::string, std::string> options = {
      {"map.path", "--map"},           {"map.kind", "--map-kind"}, {"tasks.file", "--task-file"},
      {"output", "--output"},          {"trace", "--trace"},       {"series", "--series"},
      {"robot_classes", "--robot-mix"}, {"reservation.enabled", "--reservation"},
      {"reservation.deadlock_handling", "--no-deadlock-handling"}};
  for (const KeyOption& k : o.keyed) options[k.key] = k.name;
  for (std::string f = field; !f.empty();) {
    if (auto it = options.find(f); it != options.end()) return it->second;
    const auto cut = f.find_last_of(".[");
    if (cut == std::string::npos) break;
    f.resize(cut);
  }
  return std::nullopt;
}

/// True when the option named `name` was given.
bool option_given(const RunOptions& o, const std::string& name) {
  for (const KeyOption& k : o.keyed)
    if (k.name == name) return k.option->count() > 0;
  return given(o, name);
}

/// The file's settings, then the options over them. Errors are printed; nullopt then.
std::optional<FleetConfig> effective_config(const RunOptions& o) {
  FleetConfig cfg;
  if (!o.config_file.empty()) {
    auto loaded = hac::fleet::load_config_yaml(o.config_file);
    if (!loaded) {
      complain(loaded.error().message());
      return std::nullopt;
    }
    cfg = std::move(*loaded);
  }
  auto bad = [&](const std::string& option, const std::string& value, const std::string& what) {
    complain(option + " " + (value.empty() ? "\"\"" : value) + ": " + what);
    return std::nullopt;
  };

  using Kind = hac::fleet::MapSource::Kind;
  std::optional<Kind> kind;
  if (given(o, "--map-kind")) {
    kind = hac::fleet::map_kind_from_name(o.map_kind);
    if (!kind) return bad("--map-kind", o.map_kind, "expected generated, movingai or lorr");
  }
  if (given(o, "--map")) {
    if (kind == Kind::generated)
      return bad("--map", o.map, "--map-kind generated uses the built-in layout, not a file");
    if (!kind) kind = hac::fleet::map_kind_from_extension(o.map);
    if (!kind)
      return bad("--map", o.map,
                 "cannot tell the map kind from the extension (.map is MovingAI, .json a LoRR "
                 "instance); give --map-kind movingai or --map-kind lorr");
    cfg.map.path = o.map;
  }
  if (kind) {
    cfg.map.kind = *kind;
    if (*kind == Kind::generated) cfg.map.path.clear();
  }
  if (given(o, "--robot-mix"))
    if (auto ok = hac::fleet::apply_robot_mix(cfg, o.robot_mix); !ok)
      return bad("--robot-mix", o.robot_mix, ok.error().what);
  for (const KeyOption& k : o.keyed) {
    if (k.option->count() == 0) continue;
    if (auto ok = hac::fleet::apply_config_override(cfg, k.key + "=" + k.value); !ok)
      return bad(k.name, k.value, ok.error().field + ": " + ok.error().what);
  }
  if (given(o, "--reservation")) {
    if (o.reservation == "on")
      cfg.reservation.enabled = true;
    else if (o.reservation == "off")
      cfg.reservation.enabled = false;
    else
      return bad("--reservation", o.reservation, "expected on or off");
  }
  if (o.no_deadlock_handling) cfg.reservation.deadlock_handling = false;
  if (given(o, "--task-file")) cfg.tasks.file = o.task_file;
  if (given(o, "--output")) cfg.output = o.output;
  if (given(o, "--trace")) cfg.trace = o.trace;
  if (given(o, "--series")) cfg.series = o.series;
  for (const std::string& s : o.sets)
    if (auto ok = hac::fleet::apply_config_override(cfg, s); !ok)
      return bad(
          "--set", s,
          ok.error().field.empty() ? ok.error().what : ok.error().field + ": " + ok.error().what);

  if (auto ok = hac::fleet::validate_config(cfg); !ok) {
    const hac::fleet::ConfigError& e = ok.error();
    // The file alone was valid (load_config_yaml checks it), so an option made it invalid.
    const auto option = option_of(o, e.field);
    if (option && option_given(o, *option))
      complain(*option + ": " + e.message());
    else if (!o.sets.empty())
      complain("--set: " + e.message());
    else
      complain(e.message());
    return std::nullopt;
  }
  return cfg;
}

/// Output files that could not be written after a long run are found before it starts.
/// (Map, instance and robot-count errors come from run_simulation itself, as bad input.)
bool check_inputs(const FleetConfig& cfg) {
  std::vector<std::string> outputs;
  if (!cfg.output.empty()) {
    outputs.push_back(cfg.output);
    outputs.push_back(hac::fleet::wall_stats_path(cfg.output).string());
  }
  if (!cfg.trace.empty()) outputs.push_back(cfg.trace);
  if (!cfg.series.empty()) outputs.push_back(cfg.series);
  for (const std::string& f : outputs)
    if (auto ok = hac::fleet::check_writable(f); !ok) {
      complain(ok.error());
      return false;
    }
  return true;
}

template <class Write>
bool write_output(const std::string& file, Write&& write) {
  std::ostringstream text;
  write(text);
  if (auto ok = hac::fleet::write_file_atomic(file, text.str()); !ok) {
    complain(ok.error());
    return false;
  }
  return true;
}

int run_fleet(const RunOptions& o) {
  if (o.no_progress && o.force_progress) {
    complain("--progress and --no-progress exclude each other");
    return exit_input;
  }
  const std::optional<FleetConfig> cfg = effective_config(o);
  if (!cfg) return exit_input;
  {
    const std::vector<hac::fleet::OutputFile> outputs = hac::fleet::output_files(*cfg);
    const hac::fleet::InputFile inputs[] = {{"the --config file", o.config_file},
                                            {"the --policy file", o.policy}};
    if (const auto hit = hac::fleet::overwritten_input(outputs, inputs)) {
      const auto& [i, j] = *hit;  // each key's option is --key
      complain("--" + outputs[i].by + ": " + outputs[i].path.string() + " is " + inputs[j].what +
               ": writing it would destroy it");
      return exit_input;
    }
  }
  if (o.print_config) {
    const std::string yaml = hac::fleet::dump_config_yaml(*cfg);
    // Often redirected into a file: a short write is an error, not a success.
    if (std::fwrite(yaml.data(), 1, yaml.size(), stdout) != yaml.size() ||
        std::fflush(stdout) != 0 || std::ferror(stdout)) {
      complain(std::string("--print-config: cannot write the configuration to standard output: ") +
               std::strerror(errno));
      return exit_runtime;
    }
    return exit_ok;
  }
  const bool member = o.member > 0;  // started by member 0 of a split run
  const auto members_total = static_cast<std::uint32_t>(o.procs + o.embed.size());
  if ((member && o.group.empty()) || (member && o.member >= o.procs)) {
    complain("--member is set by `hacfrl run --procs N` for the processes it starts");
    return exit_input;
  }
  for (std::size_t i = 0; i < o.embed.size(); ++i) {
    if (o.embed[i] >= cfg->robots) {
      complain("--embed " + std::to_string(o.embed[i]) + ": the fleet has robots 0 to " +
               std::to_string(cfg->robots - 1));
      return exit_input;
    }
    if (std::find(o.embed.begin(), o.embed.begin() + static_cast<std::ptrdiff_t>(i), o.embed[i]) !=
        o.embed.begin() + static_cast<std::ptrdiff_t>(i)) {
      complain("--embed " + std::to_string(o.embed[i]) + ": given twice");
      return exit_input;
    }
  }
  if (!o.embed.empty() && o.group.empty()) {
    complain("--embed: name the group with --group NAME, so that the embedded robot can join it");
    return exit_input;
  }
  if (!o.group.empty() && !hacfrl_telemetry::valid_name(o.group)) {
    complain("--group " + o.group + ": a name of 1 to 64 letters, digits, '-', '_' or '.'");
    return exit_input;
  }
  if (members_total > max_members) {
    complain("--procs and --embed: at most " + std::to_string(max_members) +
             " processes in all (iceoryx 2.0 holds 512 publishers per machine, and each process "
             "has one per other process)");
    return exit_input;
  }
  if (members_total > 1 && !cfg->trace.empty()) {
    complain("--trace: a trace file needs the whole fleet in one process (drop --trace, or use --procs 1)");
    return exit_input;
  }
  if (!member && !check_inputs(*cfg)) return exit_input;
  std::shared_ptr<const hac::fleet::BidAdjustment> phi;
  if (!o.policy.empty()) {
    auto policy = hac::learning::load_policy(o.policy);
    if (!policy) {
      complain("--policy: " + policy.error().message);
      return exit_input;
    }
    phi = std::make_shared<hac::fleet::LearnedAdjustment>(
        std::make_shared<hac::learning::BidPolicy>(std::move(*policy)), cfg->robots,
        hac::fleet::LearnedAdjustment::Mode::deploy);
  }

  const auto mode = o.no_progress      ? hac::fleet::ProgressMode::never
                    : o.force_progress ? hac::fleet::ProgressMode::always
                                       : hac::fleet::ProgressMode::automatic;
  // A split run: RouDi, then the other members (they connect to this one's RouDi).
  std::optional<hac::transport::RoudiGuard> roudi;
  hacfrl_app::Members members;
  std::string group = o.group;
  if (members_total > 1 && !member) {
    auto g = hac::transport::RoudiGuard::acquire();
    if (!g) {
      complain("--procs: " + g.error().message());
      return exit_runtime;
    }
    roudi.emplace(std::move(*g));
    if (group.empty()) group = "run-" + std::to_string(::getpid());
    std::string embeds;
    for (std::uint32_t r : o.embed) embeds += " --embed " + std::to_string(r);
    for (std::size_t i = 0; i < o.embed.size(); ++i)
      std::fprintf(stderr,
                   "hacfrl: waiting for embedded robot %u: start examples/embedded_robot --group %s --member %zu "
                   "--procs %u%s and this run's --config/--set\n",
                   o.embed[i], group.c_str(), o.procs + i, o.procs, embeds.c_str());
    auto m = hacfrl_app::Members::start(o.argv, o.procs, group);
    if (!m) {
      complain(m.error());
      return exit_runtime;
    }
    members = std::move(*m);
  }
  // SIGINT and SIGTERM stop the run after the current tick, with a message and exit 1: with
  // shared memory in use, a process killed inside an iceoryx call can leave RouDi deadlocked
  // (iceoryx issue 1711); alone, the run says where it stopped (a trace ends at that tick).
  hacfrl_app::stop_at_a_safe_point_on_signals();
  std::unique_ptr<hacfrl_app::TelemetryPublisher> telemetry;
  if (!o.telemetry.empty() && !member) {
    auto t = hacfrl_app::TelemetryPublisher::open(o.telemetry);
    if (!t) {
      complain(t.error());
      return exit_input;
    }
    telemetry = std::move(*t);
  }
  std::expected<hac::fleet::RunOutput, hac::fleet::RunError> out;
  {
    hac::fleet::ProgressBar bar(mode);
    hac::fleet::RunHooks hooks;
    hooks.phi = phi;
    hooks.stop_requested = &hacfrl_app::stop_requested();
    if (members_total > 1) {
      hacfrl_app::join_over_shm(hooks, members_total, o.member, group);
      if (!o.freeze_member.empty()) {
        unsigned m = 0;
        unsigned long long t = 0;
        char file[512] = {};
        if (std::sscanf(o.freeze_member.c_str(), "%u,%llu,%511s", &m, &t, file) != 3) {
          complain("--test-freeze-member: expected MEMBER,TICK,FILE");
          return exit_input;
        }
        if (m == o.member)
          hooks.after_tick = [t, path = std::string(file)](std::uint64_t tick) {
            if (tick != t) return;
            if (std::FILE* f = std::fopen(path.c_str(), "w")) {
              std::fprintf(f, "%d\n", static_cast<int>(::getpid()));
              std::fclose(f);
            }
            for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));
          };
      }
      hooks.embedded.assign(o.embed.begin(), o.embed.end());
    }
    if (telemetry) hooks.on_tick = [&telemetry](const hac::fleet::TickView& v) { telemetry->publish(v); };
    if (bar.enabled())
      hooks.on_progress = [&bar](std::uint64_t done, std::uint64_t total, double sim_seconds) {
        bar.update(done, total, sim_seconds);
      };
    out = hac::fleet::run_simulation(*cfg, hooks);
    bar.finish();
  }
  if (!out) {
    complain(out.error().message);
    return out.error().bad_input ? exit_input : exit_runtime;
  }
  if (!out->complete) return exit_ok;  // another member: member 0 writes the results

  bool written = true;
  std::vector<std::pair<std::string, std::string>> files;  // what, path (or why it is missing)
  auto put = [&](const char* what, const std::string& path, auto&& write) {
    const bool ok = write_output(path, write);
    written &= ok;
    files.emplace_back(what, ok ? path : path + " NOT WRITTEN (the error above)");
  };
  if (!cfg->output.empty()) {
    put("results", cfg->output,
        [&](std::ostream& s) { hac::fleet::write_results_json(out->results, s); });
    put("wall stats", hac::fleet::wall_stats_path(cfg->output).string(),
        [&](std::ostream& s) { hac::fleet::write_wall_json(out->wall, s); });
  }
  if (!cfg->series.empty())
    put("series", cfg->series,
        [&](std::ostream& s) { hac::fleet::write_series_csv(out->series, s); });
  if (!cfg->trace.empty()) files.emplace_back("trace", cfg->trace);

  std::string summary = hac::fleet::summary_table(out->results, out->wall);
  if (!files.empty()) {
    summary += "Files\n";
    for (const auto& [what, path] : files) summary += "  " + what + ": " + path + "\n";
  }
  std::fwrite(summary.data(), 1, summary.size(), stdout);
  std::fflush(stdout);
  // A run that ended as stalled (tasks open, nothing ending) says why it stopped early.
  // Bodies of flat robots that stay for good are the usual cause (docs/design/phase2.md, "Rescue").
  if (out->stalled) {
    std::string bodies;
    if (const auto flat = out->results.robots_depleted; flat > 0 && cfg->sim.rescue_after <= 0)
      bodies = "; " + std::to_string(flat) +
               (flat == 1 ? " robot ran flat and its body stayed where it stopped"
                          : " robots ran flat and their bodies stayed where they stopped") +
               " (--set sim.rescue_after=S swaps a flat battery S seconds later)";
    std::fprintf(stderr,
                 "hacfrl: note: the run stopped at %.0f s, before sim.max_duration: no task had "
                 "ended for %.0f s "
                 "while %llu were open (pending in the results)%s\n",
                 out->results.sim_seconds, hac::fleet::stall_seconds(*cfg),
                 static_cast<unsigned long long>(out->results.tasks_pending), bodies.c_str());
  }
  // Tasks still to arrive at the horizon are in no count of the results, and a task file may
  // hold fewer than tasks.count: say so. (Round robin deals out errands while the run lasts.)
  const bool from_file =
      cfg->map.kind == hac::fleet::MapSource::Kind::lorr || !cfg->tasks.file.empty();
  if (cfg->allocator != hac::fleet::AllocatorKind::roundrobin &&
      out->results.tasks_created < cfg->tasks.count)
    std::fprintf(stderr,
                 "hacfrl: note: %llu of the %llu tasks %s when the run ended at %.0f s (tasks.rate "
                 "%g per s; "
                 "sim.duration or sim.max_duration ends a run)\n",
                 static_cast<unsigned long long>(cfg->tasks.count - out->results.tasks_created),
                 static_cast<unsigned long long>(cfg->tasks.count),
                 from_file ? "are not in the task file, or had not arrived," : "had not arrived",
                 out->results.sim_seconds, cfg->tasks.rate);

  // The other members sent their totals before member 0's run returned: the results are
  // complete. A member that then fails to exit is still an error.
  std::vector<std::uint32_t> lost;
  for (const auto& m : out->wall.members_lost) lost.push_back(m.member);
  std::vector<std::string> notes;
  if (auto w = members.wait(std::chrono::seconds(30), lost, &notes); !w) {
    complain(w.error());
    return exit_runtime;
  }
  for (const auto& m : out->wall.members_lost)
    std::fprintf(stderr,
                 "hacfrl: warning: member %u was lost after tick %llu; the others took over its zones after tick "
                 "%llu, its robots were declared failed and their tasks reallocated\n",
                 m.member, static_cast<unsigned long long>(m.last_tick), static_cast<unsigned long long>(m.tick));
  for (const std::string& n : notes) std::fprintf(stderr, "hacfrl: %s\n", n.c_str());
  if (!written) return exit_runtime;
  if (!hac::fleet::conservation_holds(out->results)) {
    complain("internal error: task conservation does not hold: " +
             hac::fleet::conservation_equation(out->results));
    return exit_runtime;
  }
  return exit_ok;
}

int hacfrl_main(int argc, char** argv) {
  CLI::App app{"hacfrl: actor runtime and HAC-FRL warehouse fleet"};
  app.require_subcommand(1);

  RunOptions run_options;
  auto* run = app.add_subcommand(
      "run",
      "simulate the warehouse fleet (HAC-FRL Phases 1 and 2) and write the results; with no "
      "options: "
      "the built-in warehouse, " +
          std::to_string(run_options.defaults.robots) + " robots, " +
          std::to_string(run_options.defaults.tasks.count) + " tasks, seed " +
          std::to_string(run_options.defaults.sim.seed));
  add_run_options(*run, run_options);
  run->footer(
      "Units: cells, seconds (simulated unless said), kilograms, joules.\n"
      "Exit codes: 0 success, 1 runtime failure, 2 bad input (an option, the configuration\n"
      "file, a map or instance file, an output path).");

  hacfrl_app::ExperimentOptions experiment_options;
  auto* experiment = app.add_subcommand(
      "experiment",
      "sweeps of runs written as a CSV and a table: --kind density (robots per zone 10 to 300, "
      "with and without deadlock handling and reservation) or --kind lorr (League of Robot "
      "Runners 2023 lifelong throughput)");
  hacfrl_app::add_experiment_options(*experiment, experiment_options);
  experiment->footer(
      "docs/experiment.md describes the runs and the CSV columns.\n"
      "Exit codes: 0 success, 1 a run failed or the CSV could not be written, 2 bad input.");

  hacfrl_app::TrainOptions train_options;
  auto* train = app.add_subcommand(
      "train",
      "train the learned bid adjustment phi_theta (Mine Blast initialisation, then PPO) on "
      "simulator episodes; writes a weights file for `hacfrl run --policy`");
  hacfrl_app::add_train_options(*train, train_options);
  train->footer("docs/learning.md describes the training and its outputs.\n"
                "Exit codes: 0 success, 1 a run or a file failed, 2 bad input.");

  unsigned actors = 10000, workers = 2;
  std::uint64_t seed = 1;
  auto* demo =
      app.add_subcommand("demo", "runtime demonstration: gossiping actors in virtual time");
  demo->add_option("--actors", actors, "number of actors")
      ->check(CLI::Range(1u, 10'000'000u))
      ->capture_default_str();
  demo->add_option("--threads", workers, "worker threads")
      ->check(CLI::Range(1u, 64u))
      ->capture_default_str();
  demo->add_option("--seed", seed, "random seed")
      ->capture_default_str()
      ->check(hacfrl_app::unsigned_number());

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help, or the error and a hint
    return code == 0 ? exit_ok : exit_input;
  }
  if (run->parsed()) {
    run_options.argv.assign(argv, argv + argc);
    return run_fleet(run_options);
  }
  if (experiment->parsed()) return hacfrl_app::run_experiment(experiment_options);
  if (train->parsed()) return hacfrl_app::run_train(train_options);
  return hacfrl_app::run_demo(actors, workers, seed);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return hacfrl_main(argc, argv);
  } catch (const std::exception& e) {
    complain(std::string("internal error: ") + e.what());
    return exit_runtime;
  }
}
