// PPO fine-tuning of phi_theta (paper Eq. 6 and Algorithm 2, part 2): the clipped surrogate of
// J. Schulman et al. 2017, "Proximal Policy Optimization Algorithms" (Eq. 7 clipped objective,
// Eq. 9 combined with a value loss and an entropy bonus), advantages by GAE, J. Schulman et al.
// 2016, "High-Dimensional Continuous Control Using Generalized Advantage Estimation" (Eq. 16),
// minimised with Adam over shuffled minibatches for several epochs.
//
// How a simulator feeds it: for each robot and episode, one Trajectory whose steps are that
// robot's decisions in time order. A step holds the raw bid state, the robot's OutcomeMemory at
// decision time, the sampled adjustment with its log-prob and value (BidPolicy::sample), the
// reward the decision earned (Eq. 7, see reward.hpp) and whether the episode ended there.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <expected>
#include <span>
#include <vector>

#include "hac/learning/adam.hpp"
#include "hac/learning/bid_policy.hpp"
#include "hac/learning/error.hpp"
#include "hac/learning/rng.hpp"

namespace hac::learning {

/// One decision of one robot, as collected by a rollout.
struct Transition {
  StateVector state = StateVector::Zero();  ///< raw bid state s
  OutcomeMemory memory;                     ///< the robot's memory when it bid
  double action = 0.0;                      ///< sampled adjustment a
  double log_prob = 0.0;                    ///< log pi_old(a | s, h)
  double value = 0.0;                       ///< V_old(s, h)
  double reward = 0.0;                      ///< reward earned by this decision (Eq. 7)
  bool done = false;                        ///< the episode ended after this step
};

/// Time-ordered decisions of one robot. If the last step is not done (the rollout was cut),
/// its return is bootstrapped from `bootstrap_value` = V(s_next).
struct Trajectory {
  std::vector<Transition> steps;
  double bootstrap_value = 0.0;
};

/// Advantages A_t and value targets A_t + V(s_t), one per step.
struct AdvantageEstimate {
  std::vector<double> advantages;
  std::vector<double> targets;
};

/// GAE(gamma, lambda): delta_t = r_t + gamma V_{t+1} (1 - done_t) - V_t,
/// A_t = delta_t + gamma lambda (1 - done_t) A_{t+1}.
AdvantageEstimate compute_gae(const Trajectory& trajectory, double gamma, double lambda);

/// The trajectories of one PPO iteration. Owner-only.
class RolloutBuffer {
 public:
  /// Appends a trajectory (empty ones are ignored).
  void add(Trajectory trajectory);
  void clear() noexcept;
  /// Number of transitions over all trajectories.
  std::size_t size() const noexcept { return transitions_; }
  bool empty() const noexcept { return transitions_ == 0; }
  std::span<const Trajectory> trajectories() const noexcept { return trajectories_; }
  /// Mean reward per transition (0 when empty).
  double mean_reward() const noexcept;

 private:
  std::vector<Trajectory> trajectories_;
  std::size_t transitions_ = 0;
};

/// Hyper-parameters of PPO. Defaults follow Schulman et al. 2017 (MuJoCo settings) with the
/// paper's epsilon = 0.2.
struct PpoConfig {
  double clip_epsilon = 0.2;        ///< epsilon of the clipped surrogate (paper Eq. 6)
  double gamma = 0.99;              ///< discount
  double gae_lambda = 0.95;         ///< GAE lambda
  int epochs = 10;                  ///< passes over the buffer per update
  std::size_t minibatch_size = 64;  ///< transitions per gradient step (last one may be smaller)
  double learning_rate = 3e-4;      ///< Adam step size
  double adam_beta1 = 0.9;
  double adam_beta2 = 0.999;
  double adam_epsilon = 1e-8;
  double value_coef = 0.5;           ///< c1: weight of the value loss
  double entropy_coef = 0.0;         ///< c2: weight of the entropy bonus
  double max_grad_norm = 0.5;        ///< global L2 gradient clip (<= 0: off)
  bool clip_value_loss = false;      ///< clip V around V_old as in OpenAI baselines
  double value_clip = 0.2;           ///< half-width of that clip
  bool normalise_advantages = true;  ///< per-minibatch zero mean, unit variance
  double target_kl = 0.0;  ///< stop the update once a minibatch's KL > 1.5 x this (0: off)
  std::uint64_t seed = 1;  ///< seeds the minibatch shuffles
};

/// Rollout data prepared for the loss: a transition with its advantage and value target.
struct PpoSample {
  Transition transition;
  double advantage = 0.0;
  double target = 0.0;
};

/// Loss terms of one minibatch (means over its samples).
struct PpoLoss {
  double total = 0.0;          ///< policy + c1 value - c2 entropy, the minimised quantity
  double policy = 0.0;         ///< -min(r A, clip(r, 1 - eps, 1 + eps) A)
  double value = 0.0;          ///< 0.5 (V - target)^2 (or its clipped maximum)
  double entropy = 0.0;        ///< Gaussian entropy
  double approx_kl = 0.0;      ///< E[(r - 1) - log r] >= 0, the "k3" estimator of KL(old || new)
  double clip_fraction = 0.0;  ///< share of samples with |r - 1| > eps
};

/// PPO loss on samples[indices] at the policy's current parameters; adds its gradient (of
/// `total`) into `gradient`. Exposed for gradient checks; PpoTrainer::update is the usual entry.
PpoLoss ppo_loss(const BidPolicy& policy, std::span<const PpoSample> samples,
                 std::span<const std::size_t> indices, const PpoConfig& config,
                 Eigen::Ref<Eigen::VectorXd> gradient);

/// Averages over one update: losses, KL and clip fraction over every evaluated minibatch
/// (weighted by size, including one that triggered early stopping), grad_norm over steps taken.
struct PpoStats {
  double policy_loss = 0.0;
  double value_loss = 0.0;
  double entropy = 0.0;
  double approx_kl = 0.0;
  double clip_fraction = 0.0;
  double explained_variance = 0.0;  ///< 1 - Var(target - V_old) / Var(target) over the buffer
  double grad_norm = 0.0;           ///< mean global gradient norm before clipping
  double mean_reward = 0.0;         ///< mean reward per transition of the buffer
  std::size_t samples = 0;
  std::size_t minibatches = 0;  ///< gradient steps taken
  int epochs = 0;               ///< epochs started (fewer than configured if stopped early)
  bool early_stopped = false;   ///< target_kl stopped the update
};

/// Runs PPO updates, keeping the Adam moments and the shuffle generator between them.
/// Owner-only. Deterministic: same config, policy and buffers, same parameters bit for bit.
class PpoTrainer {
 public:
  /// Checks the config; `parameter_count` sizes the optimiser (policy.parameter_count()).
  static std::expected<PpoTrainer, Error> create(const PpoConfig& config,
                                                 std::size_t parameter_count);

  /// One PPO update of `policy` from `buffer` (Algorithm 2, part 2: GAE, then `epochs` passes
  /// of shuffled minibatches, each an Adam step on the clipped loss; log-std is projected into
  /// its bounds after each step). Fails on an empty buffer or data that does not fit the policy.
  std::expected<PpoStats, Error> update(BidPolicy& policy, const RolloutBuffer& buffer);

  const PpoConfig& config() const noexcept { return config_; }
  /// Sets the Adam step size for later updates (annealing schedules).
  void set_learning_rate(double learning_rate) noexcept;

 private:
  PpoTrainer(const PpoConfig& config, std::size_t parameter_count);

  PpoConfig config_;
  Adam adam_;
  Rng rng_;
};

/// Checks every field of `config`; the message names the first field out of range.
std::expected<void, Error> validate(const PpoConfig& config);

}  // namespace hac::learning
