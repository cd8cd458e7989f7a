#include "hac/learning/ppo.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "hac/learning/reward.hpp"

namespace hac::learning {
namespace {

Transition step(double reward, double value, bool done) {
  Transition t;
  t.reward = reward;
  t.value = value;
  t.done = done;
  return t;
}

TEST(Gae, MatchesHandComputedValues) {
  Trajectory tr;
  tr.steps = {step(1.0, 0.5, false), step(0.0, 0.2, false), step(2.0, 1.0, true)};
  tr.bootstrap_value = 100.0;  // ignored: the last step is terminal
  const double g = 0.9;
  const double l = 0.8;
  const AdvantageEstimate e = compute_gae(tr, g, l);
  const double d2 = 2.0 - 1.0;
  const double d1 = 0.0 + g * 1.0 - 0.2;
  const double d0 = 1.0 + g * 0.2 - 0.5;
  const double a2 = d2;
  const double a1 = d1 + g * l * a2;
  const double a0 = d0 + g * l * a1;
  EXPECT_NEAR(e.advantages[2], a2, 1e-12);
  EXPECT_NEAR(e.advantages[1], a1, 1e-12);
  EXPECT_NEAR(e.advantages[0], a0, 1e-12);
  EXPECT_NEAR(e.targets[0], a0 + 0.5, 1e-12);
}

TEST(Gae, BootstrapsTruncatedAndStopsAtEpisodeEnds) {
  Trajectory tr;
  tr.steps = {step(1.0, 0.0, true), step(1.0, 0.0, false)};
  tr.bootstrap_value = 10.0;
  const AdvantageEstimate e = compute_gae(tr, 0.5, 1.0);
  EXPECT_NEAR(e.advantages[1], 1.0 + 0.5 * 10.0, 1e-12);
  EXPECT_NEAR(e.advantages[0], 1.0, 1e-12);  // the done flag cuts the sum
  // lambda = 1, no values: plain discounted return.
  Trajectory mc;
  mc.steps = {step(1.0, 0.0, false), step(2.0, 0.0, false), step(3.0, 0.0, true)};
  EXPECT_NEAR(compute_gae(mc, 0.5, 1.0).advantages[0], 1.0 + 0.5 * 2.0 + 0.25 * 3.0, 1e-12);
  // lambda = 0: one-step TD error.
  mc.steps[1].value = 4.0;
  EXPECT_NEAR(compute_gae(mc, 0.5, 0.0).advantages[0], 1.0 + 0.5 * 4.0, 1e-12);
}

TEST(Reward, Eq7) {
  const RewardWeights w{0.5, 0.3, 0.2};
  EXPECT_DOUBLE_EQ(task_reward(w, 10.0, 2.0, 1.0), -(5.0 + 0.6 + 0.2));
  EXPECT_DOUBLE_EQ(task_reward(RewardWeights{1.0, 0.0, 0.0}, 3.0, 100.0, 100.0), -3.0);
}

/// The toy problem: one-step contextual bandit, reward -(a - f(s))^2.
struct Bandit {
  static double target(const BidPolicy& policy, const StateVector& s) {
    const StateVector x = policy.normalise_state(s);
    return 0.8 * x[0] - 0.6 * x[2] + 0.2;
  }
  static StateVector state(Rng& rng) {
    return BidState{rng.uniform(0, 50), rng.uniform(0.5, 2), rng.uniform(),
                    rng.uniform(0, 5),  rng.uniform(0.1, 1), rng.uniform(0, 10)}
        .as_vector();
  }
  static RolloutBuffer rollout(const BidPolicy& policy, Rng& rng, int n, bool with_memory) {
    RolloutBuffer buffer;
    for (int i = 0; i < n; ++i) {
      Trajectory tr;
      Transition t;
      t.state = state(rng);
      t.memory = policy.initial_memory();
      if (with_memory) policy.update_memory(t.memory, TaskOutcome{rng.uniform(0.5, 2), 1.0, false});
      const PolicySample s = policy.sample(t.state, t.memory, rng);
      t.action = s.action;
      t.log_prob = s.log_prob;
      t.value = s.output.value;
      const double err = s.action - target(policy, t.state);
      t.reward = -err * err;
      t.done = true;
      tr.steps.push_back(t);
      buffer.add(std::move(tr));
    }
    return buffer;
  }
  static double mean_abs_error(const BidPolicy& policy, bool with_memory) {
    Rng rng(999);
    double sum = 0.0;
    for (int i = 0; i < 300; ++i) {
      const StateVector s = state(rng);
      OutcomeMemory m = policy.initial_memory();
      if (with_memory) policy.update_memory(m, TaskOutcome{rng.uniform(0.5, 2), 1.0, false});
      sum += std::abs(policy.adjustment(s, m) - target(policy, s));
    }
    return sum / 300.0;
  }
};

PpoConfig bandit_ppo() {
  PpoConfig c;
  c.learning_rate = 1e-3;
  c.epochs = 5;
  c.minibatch_size = 64;
  c.max_grad_norm = 1.0;
  c.seed = 3;
  return c;
}

class PpoBandit : public ::testing::TestWithParam<bool> {};

TEST_P(PpoBandit, LearnsTheContextualMean) {
  const bool with_memory = GetParam();
  auto policy = BidPolicy::create(PolicyConfig{}, 1);
  ASSERT_TRUE(policy);
  auto trainer = PpoTrainer::create(bandit_ppo(), policy->parameter_count());
  ASSERT_TRUE(trainer) << trainer.error().message;
  Rng rng(12);
  const double error_before = Bandit::mean_abs_error(*policy, with_memory);
  double first_reward = 0.0;
  double last_reward = 0.0;
  for (int it = 0; it < 30; ++it) {
    const RolloutBuffer buffer = Bandit::rollout(*policy, rng, 512, with_memory);
    auto stats = trainer->update(*policy, buffer);
    ASSERT_TRUE(stats) << stats.error().message;
    // Sane trust-region statistics on every update.
    EXPECT_GE(stats->approx_kl, 0.0);
    EXPECT_LT(stats->approx_kl, 0.05);
    EXPECT_GE(stats->clip_fraction, 0.0);
    EXPECT_LT(stats->clip_fraction, 0.4);
    EXPECT_EQ(stats->samples, 512U);
    EXPECT_EQ(stats->minibatches, 8U * 5U);
    EXPECT_EQ(stats->epochs, 5);
    if (it == 0) first_reward = stats->mean_reward;
    last_reward = stats->mean_reward;
  }
  const double error_after = Bandit::mean_abs_error(*policy, with_memory);
  EXPECT_GT(error_before, 0.3);
  EXPECT_LT(error_after, 0.03) << "before " << error_before;
  EXPECT_GT(last_reward, first_reward * 0.1);  // rewards are negative: |reward| shrank 10x
  const PolicyOutput out = policy->evaluate(StateVector::Zero(), policy->initial_memory());
  EXPECT_LT(out.log_std, PolicyConfig{}.initial_log_std);  // it became more certain
}

INSTANTIATE_TEST_SUITE_P(Memory, PpoBandit, ::testing::Values(false, true));

TEST(PpoTrainer, DeterministicWithSeed) {
  auto run = [](std::uint64_t ppo_seed) {
    auto policy = BidPolicy::create(PolicyConfig{}, 1);
    PpoConfig c = bandit_ppo();
    c.seed = ppo_seed;
    auto trainer = PpoTrainer::create(c, policy->parameter_count());
    Rng rng(12);
    for (int it = 0; it < 3; ++it) {
      const RolloutBuffer buffer = Bandit::rollout(*policy, rng, 256, true);
      EXPECT_TRUE(trainer->update(*policy, buffer));
    }
    return policy->parameters();
  };
  const Eigen::VectorXd a = run(3);
  const Eigen::VectorXd b = run(3);
  const Eigen::VectorXd c = run(4);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);  // the shuffle seed matters
}

TEST(PpoTrainer, ZeroLearningRateLeavesRatiosAtOne) {
  auto policy = BidPolicy::create(PolicyConfig{}, 1);
  PpoConfig c = bandit_ppo();
  c.learning_rate = 0.0;
  auto trainer = PpoTrainer::create(c, policy->parameter_count());
  ASSERT_TRUE(trainer);
  Rng rng(1);
  const Eigen::VectorXd before = policy->parameters();
  const RolloutBuffer buffer = Bandit::rollout(*policy, rng, 200, true);
  auto stats = trainer->update(*policy, buffer);
  ASSERT_TRUE(stats);
  EXPECT_EQ(policy->parameters(), before);
  EXPECT_EQ(stats->approx_kl, 0.0);  // stored log-probs reproduce exactly
  EXPECT_EQ(stats->clip_fraction, 0.0);
  EXPECT_NEAR(stats->policy_loss, 0.0, 1e-12);  // -mean of normalised advantages
  EXPECT_GT(stats->value_loss, 0.0);
  EXPECT_GT(stats->grad_norm, 0.0);
}

TEST(PpoTrainer, HighLearningRateClipsAndTargetKlStops) {
  auto policy = BidPolicy::create(PolicyConfig{}, 1);
  PpoConfig c = bandit_ppo();
  c.learning_rate = 0.05;
  c.max_grad_norm = 0.0;
  c.target_kl = 0.01;
  auto trainer = PpoTrainer::create(c, policy->parameter_count());
  ASSERT_TRUE(trainer);
  Rng rng(2);
  const RolloutBuffer buffer = Bandit::rollout(*policy, rng, 512, false);
  auto stats = trainer->update(*policy, buffer);
  ASSERT_TRUE(stats);
  EXPECT_TRUE(stats->early_stopped);
  EXPECT_LT(stats->minibatches, 40U);
  EXPECT_GT(stats->clip_fraction + stats->approx_kl, 0.0);
}

TEST(PpoTrainer, RejectsBadInput) {
  auto policy = BidPolicy::create(PolicyConfig{}, 1);
  auto trainer = PpoTrainer::create(PpoConfig{}, policy->parameter_count());
  ASSERT_TRUE(trainer);
  auto empty = trainer->update(*policy, RolloutBuffer{});
  ASSERT_FALSE(empty);
  EXPECT_EQ(empty.error().code, ErrorCode::invalid_argument);

  PolicyConfig small;
  small.gru_hidden = 2;
  auto other = BidPolicy::create(small, 1);
  auto mismatched = trainer->update(*other, RolloutBuffer{});
  ASSERT_FALSE(mismatched);
  EXPECT_NE(mismatched.error().message.find("parameters"), std::string::npos);

  RolloutBuffer wrong_memory;
  Trajectory tr;
  Transition t;
  t.memory = other->initial_memory();  // H = 2, the policy has H = 8
  tr.steps.push_back(t);
  wrong_memory.add(tr);
  auto bad = trainer->update(*policy, wrong_memory);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("memory size 2"), std::string::npos) << bad.error().message;

  PpoConfig c;
  c.clip_epsilon = 1.5;
  auto invalid = PpoTrainer::create(c, 10);
  ASSERT_FALSE(invalid);
  EXPECT_NE(invalid.error().message.find("clip_epsilon"), std::string::npos);
}

}  // namespace
}  // namespace hac::learning
