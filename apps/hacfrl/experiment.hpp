#pragma once
/// \file
/// `hacfrl experiment`: sweeps of run_simulation written as a CSV and printed as a table.
///
/// - `--kind density`: the paper's Table 4/6 style sweep. For each density (robots per zone,
///   a zone being `reservation.zone_size`^2 cells) and each variant (`hacfrl`: Phase 2 on;
///   `no-deadlock-handling`: reservation without deadlock detection; `phase1-only`:
///   no reservation), `--seeds` runs of a fixed simulated duration; every metric is reported
///   as the mean and the half-width of its 95% confidence interval (Student t).
/// - `--kind lorr`: the League of Robot Runners 2023 lifelong run on an instance
///   (`--instance`), round-robin assignment, unit speed, `--steps` ticks: errands completed and
///   wall time per step.
/// - `--kind policy`: the evaluation of learned bid adjustments (`--policy NAME=FILE`,
///   repeatable) against phi = 0 on seeds and a layout not used by `hacfrl train`.
///
/// docs/experiment.md describes the options, the configuration each run gets and the columns.

#include <cstdint>
#include <string>
#include <vector>

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace hacfrl_app {

/// What the command line of `hacfrl experiment` said.
struct ExperimentOptions {
  std::string kind = "density";
  std::string out;  ///< CSV; "" = experiment-<kind>.csv
  unsigned seeds = 5;
  unsigned threads = 0;
  bool quick = false;
  bool quiet = false;
  std::string config_file;
  std::vector<std::string> sets;
  // density
  std::vector<double> points;  ///< robots per zone
  double duration = 900;       ///< s of simulated time per run
  double tasks_per_robot = 3;
  // lorr
  std::string instance;
  std::uint64_t steps = 5000;
  // policy
  std::vector<std::string> policies;  ///< NAME=FILE

  // Which options were given (set by add_experiment_options).
  CLI::Option* seeds_opt = nullptr;
  CLI::Option* threads_opt = nullptr;
  CLI::Option* points_opt = nullptr;
  CLI::Option* duration_opt = nullptr;
  CLI::Option* tasks_per_robot_opt = nullptr;
  CLI::Option* instance_opt = nullptr;
  CLI::Option* steps_opt = nullptr;
  CLI::Option* policies_opt = nullptr;
};

/// Declares the options of the `experiment` subcommand on `sub`, bound to `o`.
void add_experiment_options(CLI::App& sub, ExperimentOptions& o);

/// Runs the experiment: prints the table on stdout, one progress line per run on stderr
/// (unless quiet), writes the CSV. Returns the exit code: 0 success, 1 a run failed or the
/// CSV could not be written, 2 bad input (an option, the configuration, the instance).
int run_experiment(const ExperimentOptions& o);

}  // namespace hacfrl_app
