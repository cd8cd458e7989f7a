#pragma once
/// \file
/// phi_theta in the fleet: a trained hac::learning::BidPolicy behind the BidAdjustment
/// interface, with one outcome memory (the GRU state) per robot. In `explore` mode (training
/// rollouts) each bid's adjustment is drawn from the policy's Gaussian and recorded; a won
/// bid becomes a PPO transition whose reward is Eq. 7 of the task it won:
///
///     r = -(alpha T + beta E + gamma D),
///     T = time from the task's creation to its delivery / RewardScales::time_s,
///     E = energy used on it / RewardScales::energy_j,  D = 1 if it met a deadlock,
///
/// and a task won but not delivered by the end of the episode earns `unfinished_reward`.
/// See docs/learning.md.

#include <cstdint>
#include <memory>
#include <unordered_map>
#include <vector>

#include "hac/fleet/bid.hpp"
#include "hac/fleet/config.hpp"
#include "hac/learning/bid_policy.hpp"
#include "hac/learning/ppo.hpp"
#include "hac/learning/reward.hpp"

namespace hac::fleet {

/// Normalisation of the bid state for a fleet: distance by the map's diameter (rows + cols),
/// speed by the fastest class, congestion is already C / C_max.
learning::StateScales state_scales_for(std::int32_t rows, std::int32_t cols, const std::vector<RobotClass>& classes);

/// The bid state as the policy takes it: [D, V, B, Q, P, C].
learning::StateVector to_policy_state(const BidState& s);

/// The signs SYSTEM.md asks of phi_theta (Eq. 8), measured on a policy with a fresh memory,
/// averaged over a grid of the other state variables (distance 2 to 40 cells, battery 0.3 to
/// 1, queue 0 to 3, priority 0.2 to 1, speed 1 to 2):
struct Eq8Probe {
  double congested_minus_empty = 0;      ///< phi(C = 0.8) - phi(C = 0); the paper: > 0
  double closest_idle_minus_typical = 0; ///< phi(D = 1, Q = 0) - phi(D, Q of the grid); < 0
  double low_battery_abs = 0;            ///< |phi| at B = 0.1; the paper: near 0
  double typical_abs = 0;                ///< |phi| over the grid, for scale
};
Eq8Probe probe_eq8(const learning::BidPolicy& policy);

/// The fixed units of Eq. 7's T and E: the same for every task of a run, so a policy that gets
/// tasks delivered sooner with less energy earns more (a ratio to each task's own estimate would
/// not see a task given to a robot far away).
struct RewardScales {
  double time_s = 1;
  double energy_j = 1;
};

/// Scales for a fleet: a trip across the map's diameter (rows + cols cells) by the fastest
/// class, and the energy the first class spends on it unloaded.
RewardScales reward_scales_for(std::int32_t rows, std::int32_t cols, const std::vector<RobotClass>& classes);

class LearnedAdjustment final : public BidAdjustment {
 public:
  enum class Mode : std::uint8_t {
    deploy,  ///< phi = the policy's mean: what `hacfrl run --policy` uses
    explore  ///< phi drawn from N(mean, sigma^2), transitions recorded (PPO rollouts)
  };
  /// `robots` slots; `seed` seeds the exploration draws (each from (seed, robot, task, bid)).
  LearnedAdjustment(std::shared_ptr<const learning::BidPolicy> policy, std::size_t robots, Mode mode,
                    std::uint64_t seed = 1, learning::RewardWeights weights = {}, double unfinished_reward = -3.0,
                    RewardScales scales = {});

  double adjustment(const BidState& s, std::uint32_t robot) const override;
  double bid_adjustment(const BidState& s, std::uint32_t robot, std::uint64_t task) const override;
  void awarded(std::uint32_t robot, std::uint64_t task) const override;
  void completed(std::uint32_t robot, std::uint64_t task, const BidOutcome& outcome) const override;
  /// The policy's parameters and the mode (explore also: the seed).
  std::uint64_t fingerprint() const override;

  /// After the run (single-threaded): one trajectory per robot, its won bids in award order,
  /// the last one `done`. Explore mode only.
  std::vector<learning::Trajectory> trajectories() const;
  /// After the run: Eq. 7 rewards of the delivered tasks (sum, count) and of won tasks not
  /// delivered (count).
  double reward_sum() const;
  std::size_t delivered() const;
  std::size_t undelivered() const;
  double unfinished_reward() const { return unfinished_reward_; }

 private:
  struct Pending {
    learning::Transition transition;
    bool awarded = false;
    bool delivered = false;
    std::uint64_t order = 0;
  };
  struct Slot {
    learning::OutcomeMemory memory;
    std::unordered_map<std::uint64_t, Pending> bids;  ///< task -> its last bid (explore)
    std::vector<std::uint64_t> won;                   ///< tasks won, in award order
    std::uint32_t draws = 0;
    double reward_sum = 0;
    std::size_t delivered = 0;
  };

  std::shared_ptr<const learning::BidPolicy> policy_;
  Mode mode_;
  std::uint64_t seed_;
  learning::RewardWeights weights_;
  double unfinished_reward_;
  RewardScales scales_;
  mutable std::vector<Slot> slots_;  ///< slot r: only robot r's calls touch it
};

}  // namespace hac::fleet
