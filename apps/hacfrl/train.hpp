#pragma once
/// \file
/// `hacfrl train`: Algorithm 2 of HAC-FRL (Mine Blast initialisation, then PPO) on simulator
/// episodes; writes the weights file, the MBA-only weights beside it, the learning curve (CSV
/// and PNG) and a log. docs/learning.md describes the options and the outputs.

#include <cstdint>
#include <string>

namespace CLI {
class App;
}  // namespace CLI

namespace hacfrl_app {

struct TrainOptions {
  std::string out = "policy.bin";  ///< weights; the MBA result goes to <stem>.mba.bin
  std::string curve;               ///< CSV; "" = <stem>.curve.csv (PNG beside it)
  std::string log;                 ///< "" = <stem>.log
  std::string config;              ///< "" = the built-in training episode; else a `hacfrl run` YAML
  std::string reward;              ///< "" = Eq. 7's defaults; else "alpha,beta,gamma"
  std::uint64_t seed = 1;
  std::size_t robots = 0;          ///< 0 = the training episode's default
  std::size_t tasks = 0;
  std::size_t mba_population = 0;  ///< 0 = defaults
  std::size_t mba_iterations = 0;
  std::size_t ppo_iterations = 0;
  std::size_t ppo_episodes = 0;
  std::size_t score_episodes = 0;
  std::size_t validation_episodes = 12;  // 0: keep MBA + PPO whatever its score
  bool no_mba = false;
  bool no_ppo = false;
  bool quick = false;
};

void add_train_options(CLI::App& sub, TrainOptions& o);
/// Exit code: 0 success, 1 a run or a file failed, 2 bad input.
int run_train(const TrainOptions& o);

}  // namespace hacfrl_app
