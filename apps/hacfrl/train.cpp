#include "train.hpp"

#include <CLI/CLI.hpp>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <expected>
#include <filesystem>
#include <fstream>
#include <hac/fleet/config_io.hpp>
#include <hac/fleet/results_io.hpp>
#include <hac/fleet/training.hpp>
#include <hac/learning/learning_curve.hpp>
#include <hac/learning/policy_file.hpp>
#include <tuple>

#include "cli_checks.hpp"

namespace hacfrl_app {
namespace {

constexpr int exit_ok = 0;
constexpr int exit_runtime = 1;
constexpr int exit_input = 2;

void complain(const std::string& message) { std::fprintf(stderr, "hacfrl: %s\n", message.c_str()); }

/// "alpha,beta,gamma": three finite numbers >= 0, not all 0.
std::expected<hac::learning::RewardWeights, std::string> parse_reward_weights(const std::string& text) {
  std::array<double, 3> v{};
  std::size_t at = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    const std::size_t end = i < 2 ? text.find(',', at) : text.size();
    if (end == std::string::npos) return std::unexpected("expected three numbers alpha,beta,gamma");
    const std::string part = text.substr(at, end - at);
    const char* first = part.data();
    const char* last = part.data() + part.size();
    auto [ptr, ec] = std::from_chars(first, last, v[i]);
    if (part.empty() || ec != std::errc() || ptr != last || !std::isfinite(v[i]) || v[i] < 0)
      return std::unexpected("\"" + part + "\" is not a number >= 0 (expected alpha,beta,gamma)");
    if (v[i] > 1e6)  // rewards of such weights overflow to infinity in the search
      return std::unexpected("\"" + part + "\" is more than 1e6 (the weights are relative: scale them down)");
    at = end + 1;
  }
  if (v[0] + v[1] + v[2] <= 0) return std::unexpected("the weights are all 0: nothing to learn");
  return hac::learning::RewardWeights{v[0], v[1], v[2]};
}

}  // namespace

void add_train_options(CLI::App& sub, TrainOptions& o) {
  sub.add_option("--out", o.out,
                 "weights file to write; the MBA-only result goes to <stem>.mba.bin and MBA + PPO to <stem>.mba-ppo.bin")
      ->type_name("FILE")
      ->capture_default_str();
  sub.add_option("--curve", o.curve, "learning curve CSV (a PNG plot beside it). Default: <stem>.curve.csv")
      ->type_name("FILE.csv")
      ->check(hacfrl_app::non_empty());
  sub.add_option("--log", o.log, "progress log (also printed on stderr). Default: <stem>.log")
      ->type_name("FILE")
      ->check(hacfrl_app::non_empty());
  sub.add_option("--config", o.config,
                 "the training episode as a `hacfrl run` configuration (map, fleet, tasks, Phase 2 settings; "
                 "docs/config.md). Default: a generated 8 x 4-block warehouse, 60 robots, 360 tasks")
      ->type_name("FILE.yaml");
  sub.add_option("--reward", o.reward, "Eq. 7 weights alpha,beta,gamma of time, energy and deadlocks (default 0.5,0.3,0.2)")
      ->type_name("A,B,G")
      ->check(hacfrl_app::non_empty());
  sub.add_option("--seed", o.seed, "seed of the initialisation, the search and the exploration")
      ->capture_default_str()
      ->check(hacfrl_app::unsigned_number());
  sub.add_option("--robots", o.robots, "robots per training episode (default 60)")->check(CLI::Range(1, 100000));
  sub.add_option("--tasks", o.tasks, "tasks per training episode (default 360)")->check(CLI::Range(1, 10000000));
  sub.add_option("--mba-population", o.mba_population, "MBA: candidates per explosion K (default 12)")
      ->check(CLI::Range(2, 1000));
  sub.add_option("--mba-iterations", o.mba_iterations, "MBA: explosions after the first shot (default 20)")
      ->check(CLI::Range(1, 10000));
  sub.add_option("--ppo-iterations", o.ppo_iterations, "PPO: updates (default 30)")->check(CLI::Range(1, 100000));
  sub.add_option("--score-episodes", o.score_episodes,
                 "MBA: episodes (seeds 101, 102, ...) that score each candidate (default 12; at most 399, "
                 "so that no score seed is an evaluation seed, 500 onwards)")
      ->check(CLI::Range(1, 399));
  sub.add_option("--validation-episodes", o.validation_episodes,
                 "episodes (seeds 900001, 900002, ...) on which the MBA result and MBA + PPO are compared; "
                 "the better is the policy, the other is written too (0: keep MBA + PPO)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000));
  sub.add_option("--ppo-episodes", o.ppo_episodes, "PPO: rollouts per update (default 4)")->check(CLI::Range(1, 1000));
  sub.add_flag("--no-mba", o.no_mba, "skip the Mine Blast initialisation (PPO from phi = 0)");
  sub.add_flag("--no-ppo", o.no_ppo, "skip PPO (the MBA result is the policy)");
  sub.add_flag("--quick", o.quick,
               "tiny sizes for smoke tests (K 4, 2 + 2 iterations, one score and one validation episode; without "
               "--config 20 robots and 60 tasks)");
}

int run_train(const TrainOptions& o) {
  if (o.no_mba && o.no_ppo) {
    complain("--no-mba and --no-ppo together leave nothing to train");
    return exit_input;
  }
  const std::filesystem::path out = o.out;
  const std::filesystem::path curve = o.curve.empty() ? hac::fleet::beside(out, ".curve.csv") : std::filesystem::path(o.curve);
  const std::filesystem::path png = hac::fleet::beside(curve, ".png");
  const std::filesystem::path log_path = o.log.empty() ? hac::fleet::beside(out, ".log") : std::filesystem::path(o.log);
  const std::filesystem::path mba_out = hac::fleet::beside(out, ".mba.bin");
  const std::filesystem::path both_out = hac::fleet::beside(out, ".mba-ppo.bin");
  for (const auto& f : {out, curve, log_path})
    if (auto ok = hac::fleet::check_writable(f.string()); !ok) {
      complain(ok.error());
      return exit_input;
    }
  const hac::fleet::OutputFile outputs[] = {{"--out", out},
                                             {"--curve", curve},
                                             {"the plot beside --curve", png},
                                             {"--log", log_path},
                                             {"the MBA weights beside --out", mba_out},
                                             {"the MBA+PPO weights beside --out", both_out}};
  if (const auto clash = hac::fleet::clashing_outputs(outputs)) {
    const auto& [i, j] = *clash;
    complain(outputs[i].by + ": " + outputs[i].path.string() + " is also where " + outputs[j].by + " is written");
    return exit_input;
  }
  const hac::fleet::InputFile inputs[] = {{"the --config file", o.config}};
  if (const auto hit = hac::fleet::overwritten_input(outputs, inputs)) {
    const auto& [i, j] = *hit;
    complain(outputs[i].by + ": " + outputs[i].path.string() + " is " + inputs[j].what +
             ": writing it would destroy it");
    return exit_input;
  }

  hac::fleet::TrainConfig tc;
  if (!o.config.empty()) {
    auto loaded = hac::fleet::load_config_yaml(o.config);
    if (!loaded) {
      complain(loaded.error().message());
      return exit_input;
    }
    tc.episode = std::move(*loaded);
    tc.episode.sim.threads = 1;  // episodes are small: one worker each (results are the same at any count)
    if (tc.episode.allocator != hac::fleet::AllocatorKind::hacfrl) {
      complain(o.config + ": allocator: training learns the bid adjustment of the hacfrl auction; set allocator: hacfrl");
      return exit_input;
    }
    const hac::fleet::FleetConfig defaults;
    for (const auto& [key, value, unset] :
         {std::tuple{"output", tc.episode.output, defaults.output}, std::tuple{"trace", tc.episode.trace, defaults.trace},
          std::tuple{"series", tc.episode.series, defaults.series}})
      if (value != unset) {
        complain(o.config + ": " + key + ": training writes no run files (use --out, --curve and --log); remove it");
        return exit_input;
      }
  }
  if (!o.reward.empty()) {
    auto w = parse_reward_weights(o.reward);
    if (!w) {
      complain("--reward " + o.reward + ": " + w.error());
      return exit_input;
    }
    tc.weights = *w;
  }
  tc.seed = o.seed;
  tc.use_mba = !o.no_mba;
  tc.use_ppo = !o.no_ppo;
  if (o.quick) {
    if (o.config.empty()) {  // a configuration keeps its own fleet
      tc.episode.robots = 20;
      tc.episode.tasks.count = 60;
    }
    tc.mba.population = 4;
    tc.mba.iterations = 2;
    tc.mba.exploration_iterations = 1;
    tc.ppo_iterations = 2;
    tc.ppo_episodes = 1;
    tc.score_seeds = hac::fleet::TrainConfig::score_seeds_for(1);
  }
  tc.validation_seeds = hac::fleet::TrainConfig::validation_seeds_for(o.quick ? std::min<std::size_t>(1, o.validation_episodes) : o.validation_episodes);
  if (o.robots) tc.episode.robots = o.robots;
  if (o.tasks) tc.episode.tasks.count = o.tasks;
  if (o.mba_population) tc.mba.population = o.mba_population;
  if (o.mba_iterations) {
    tc.mba.iterations = o.mba_iterations;
    tc.mba.exploration_iterations = std::min(tc.mba.exploration_iterations, o.mba_iterations);
  }
  if (o.ppo_iterations) tc.ppo_iterations = o.ppo_iterations;
  if (o.ppo_episodes) tc.ppo_episodes = o.ppo_episodes;
  if (o.score_episodes) tc.score_seeds = hac::fleet::TrainConfig::score_seeds_for(o.score_episodes);
  tc.mba.seed = o.seed;
  tc.ppo.seed = o.seed;

  std::ofstream log(log_path);
  if (!log) {
    complain(log_path.string() + ": cannot be written");
    return exit_input;
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto say = [&](const std::string& line) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    char stamp[32];
    std::snprintf(stamp, sizeof stamp, "[%7.1f s] ", s);
    log << stamp << line << '\n';
    log.flush();
    std::fprintf(stderr, "%s%s\n", stamp, line.c_str());
  };
  say("training episode: " + std::to_string(tc.episode.robots) + " robots, " + std::to_string(tc.episode.tasks.count) +
      " tasks at " + std::to_string(tc.episode.tasks.rate) + "/s on " +
      (tc.episode.map.kind == hac::fleet::MapSource::Kind::generated
           ? "the generated layout " + tc.episode.map.warehouse.name
           : tc.episode.map.path) +
      "; Eq. 7 weights " + std::to_string(tc.weights.alpha) + ", " + std::to_string(tc.weights.beta) + ", " +
      std::to_string(tc.weights.gamma) + "; MBA " + (tc.use_mba ? "K " + std::to_string(tc.mba.population) + ", " +
                                                                  std::to_string(tc.mba.iterations) + " iterations"
                                                            : std::string("off")) +
      "; PPO " + (tc.use_ppo ? std::to_string(tc.ppo_iterations) + " updates of " + std::to_string(tc.ppo_episodes) +
                                   " rollouts"
                             : std::string("off")));
  auto result = hac::fleet::train(tc, say);
  if (!result) {
    complain(result.error().message);
    return result.error().bad_input ? exit_input : exit_runtime;
  }
  if (auto ok = hac::learning::save_policy(result->policy, out); !ok) {
    complain(ok.error().message);
    return exit_runtime;
  }
  say("weights: " + out.string());
  if (result->after_mba && tc.use_ppo) {
    if (auto ok = hac::learning::save_policy(*result->after_mba, mba_out); !ok) {
      complain(ok.error().message);
      return exit_runtime;
    }
    say("MBA-only weights: " + mba_out.string());
  }
  if (result->after_ppo && result->after_mba) {
    if (auto ok = hac::learning::save_policy(*result->after_ppo, both_out); !ok) {
      complain(ok.error().message);
      return exit_runtime;
    }
    say("MBA + PPO weights: " + both_out.string() + (result->kept_mba ? " (not kept: the MBA result validated better)" : ""));
  }
  if (auto ok = hac::learning::write_learning_curve(curve, png, result->curve); !ok) {
    // The CSV is written even when gnuplot fails; say so and carry on.
    say("learning curve: " + ok.error().message);
  } else {
    say("learning curve: " + curve.string() + ", " + png.string());
  }
  say("score (mean Eq. 7 reward per task, training seeds): phi = 0 " + std::to_string(result->initial_score) +
      ", after MBA " + std::to_string(result->mba_score) + ", final " + std::to_string(result->final_score));
  return exit_ok;
}

}  // namespace hacfrl_app
