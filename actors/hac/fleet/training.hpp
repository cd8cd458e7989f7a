#pragma once
/// \file
/// Algorithm 2 of HAC-FRL on simulator episodes: Mine Blast initialisation of phi_theta's
/// behaviour parameters (each candidate scored by whole fleet runs, deterministic bids),
/// then PPO fine-tuning on rollouts with sampled adjustments. The learning itself is
/// hac::learning's; this file builds episodes, scores and rollouts from fleet runs.

#include <cstdint>
#include <expected>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "hac/fleet/config.hpp"
#include "hac/fleet/simulation.hpp"
#include "hac/learning/bid_policy.hpp"
#include "hac/learning/learning_curve.hpp"
#include "hac/learning/mine_blast.hpp"
#include "hac/learning/ppo.hpp"
#include "hac/learning/reward.hpp"

namespace hac::fleet {

struct TrainConfig {
  FleetConfig episode = training_episode();  ///< map, fleet and tasks of every episode
  /// MBA: each candidate runs these seeds (12: with 3 the search fitted the noise of those runs).
  std::vector<std::uint64_t> score_seeds = score_seeds_for(12);
  learning::PolicyConfig policy;             ///< shape; state scales are set from the map
  bool use_mba = true;
  learning::MineBlastConfig mba = default_mba();
  bool use_ppo = true;
  learning::PpoConfig ppo = default_ppo();
  /// MBA then PPO: both results are scored on these seeds, disjoint from the score seeds and
  /// the evaluation's, and PPO's is the policy only if its paired gain's 95% interval lies
  /// above 0 (PPO can undo what MBA found). Empty: the PPO result, whatever its score.
  std::vector<std::uint64_t> validation_seeds = validation_seeds_for(12);
  std::size_t ppo_iterations = 30;
  std::size_t ppo_episodes = 4;              ///< rollouts per PPO update
  std::uint64_t ppo_seed_base = 1000;        ///< rollout seeds: base, base + 1, ...
  learning::RewardWeights weights;           ///< Eq. 7
  double unfinished_reward = -3.0;           ///< a task not delivered (expired, pending)
  std::uint64_t seed = 1;                    ///< policy initialisation and exploration

  /// A small generated warehouse (8 x 4 blocks of 2 x 10 shelves), 60 robots, 360 tasks at 3 per
  /// second.
  static FleetConfig training_episode();
  static learning::MineBlastConfig default_mba();
  /// `n` score seeds: 101, 102, ... (evaluations use 500 onwards, so `n` < 400).
  static std::vector<std::uint64_t> score_seeds_for(std::size_t n);
  /// `n` validation seeds: 900001, 900002, ...
  static std::vector<std::uint64_t> validation_seeds_for(std::size_t n);
  static learning::PpoConfig default_ppo();
};

struct TrainResult {
  learning::BidPolicy policy;                     ///< the better of MBA and MBA + PPO (or whichever ran)
  std::optional<learning::BidPolicy> after_mba;   ///< the MBA result, before PPO
  std::optional<learning::BidPolicy> after_ppo;   ///< the PPO result (kept or not)
  std::vector<learning::LearningCurveRow> curve;  ///< one row per MBA iteration, then per PPO update
  double initial_score = 0;                       ///< score of phi = 0 on the score seeds
  double mba_score = 0;                           ///< score of the MBA result on the score seeds
  double final_score = 0;                         ///< score of the final policy on the score seeds
  /// With MBA, PPO and validation seeds: the two results' mean scores there, and whether the
  /// MBA result was kept (PPO's gain was not above the noise).
  std::optional<double> validation_start, validation_mba, validation_ppo;  ///< start: the initial policy
  bool kept_mba = false;
};

/// Runs Algorithm 2. `log` receives one line per iteration (may be empty).
std::expected<TrainResult, RunError> train(const TrainConfig& cfg, const std::function<void(const std::string&)>& log);

}  // namespace hac::fleet
