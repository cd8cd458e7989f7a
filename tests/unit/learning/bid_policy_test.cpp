#include "hac/learning/bid_policy.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace hac::learning {
namespace {

StateVector some_state(Rng& rng) {
  BidState s;
  s.distance = rng.uniform(0.0, 60.0);
  s.speed = rng.uniform(0.3, 2.0);
  s.battery = rng.uniform();
  s.queued_tasks = static_cast<double>(rng.below(6));
  s.priority = rng.uniform(0.05, 1.0);
  s.congestion = rng.uniform(0.0, 12.0);
  return s.as_vector();
}

PolicyConfig random_output_config() {
  PolicyConfig c;
  c.zero_output_init = false;
  return c;
}

TEST(BidPolicy, ParameterCountMatchesLayout) {
  PolicyConfig c;  // H = 8, M = 16, 2 layers
  // GRU 3 (8*3 + 8*8 + 8) = 288; tower (16*14 + 16) + (16*16 + 16) + (16 + 1) = 529; + log_std
  EXPECT_EQ(parameter_count(c), 288U + 529U + 1U + 529U);
  auto policy = BidPolicy::create(c, 1);
  ASSERT_TRUE(policy.has_value()) << policy.error().message;
  EXPECT_EQ(policy->parameter_count(), parameter_count(c));
  EXPECT_EQ(policy->behaviour_parameters().offset, 0U);
  EXPECT_EQ(policy->behaviour_parameters().count, 288U + 529U);
  EXPECT_EQ(policy->log_std_index(), 288U + 529U);
  EXPECT_DOUBLE_EQ(policy->parameters()[static_cast<Eigen::Index>(policy->log_std_index())],
                   c.initial_log_std);
}

TEST(BidPolicy, ZeroOutputLayerGivesExactlyZeroAdjustment) {
  auto policy = BidPolicy::create(PolicyConfig{}, 123);
  ASSERT_TRUE(policy);
  Rng rng(1);
  OutcomeMemory memory = policy->initial_memory();
  for (int i = 0; i < 50; ++i) {
    if (i % 5 == 4)
      policy->update_memory(memory, TaskOutcome{rng.uniform(0.5, 3.0), 2.0, i % 2 == 0});
    const StateVector s = some_state(rng);
    const PolicyOutput out = policy->evaluate(s, memory);
    EXPECT_EQ(out.mean, 0.0);  // exactly: an untrained policy bids as the plain auction
    EXPECT_EQ(out.value, 0.0);
    EXPECT_EQ(policy->adjustment(s, memory), 0.0);
  }
  // ...but the hidden layers are not zero, so training has something to start from.
  EXPECT_GT(policy->parameters().head(100).norm(), 0.1);
}

TEST(BidPolicy, SameSeedSameParametersDifferentSeedDifferent) {
  auto a = BidPolicy::create(random_output_config(), 5);
  auto b = BidPolicy::create(random_output_config(), 5);
  auto c = BidPolicy::create(random_output_config(), 6);
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(a->parameters(), b->parameters());
  EXPECT_NE(a->parameters(), c->parameters());
}

TEST(BidPolicy, AdjustmentDependsOnStateAndMemory) {
  auto policy = BidPolicy::create(random_output_config(), 3);
  ASSERT_TRUE(policy);
  Rng rng(2);
  OutcomeMemory memory = policy->initial_memory();
  const StateVector s1 = some_state(rng);
  const StateVector s2 = some_state(rng);
  const double a1 = policy->adjustment(s1, memory);
  EXPECT_NE(a1, policy->adjustment(s2, memory));
  policy->update_memory(memory, TaskOutcome{2.5, 3.0, true});
  EXPECT_TRUE(memory.has_step);
  EXPECT_GT(memory.hidden.norm(), 0.0);
  EXPECT_EQ(memory.previous.norm(), 0.0);
  EXPECT_NE(a1, policy->adjustment(s1, memory));
  EXPECT_EQ(policy->adjustment(s1, memory), policy->evaluate(s1, memory).mean);
}

TEST(BidPolicy, ForwardEqualsEvaluateBitForBit) {
  auto policy = BidPolicy::create(random_output_config(), 8);
  ASSERT_TRUE(policy);
  Rng rng(4);
  OutcomeMemory memory = policy->initial_memory();
  ForwardCache cache;
  for (int i = 0; i < 20; ++i) {
    const StateVector s = some_state(rng);
    const PolicyOutput e = policy->evaluate(s, memory);
    const PolicyOutput f = policy->forward(s, memory, cache);
    EXPECT_EQ(e.mean, f.mean);
    EXPECT_EQ(e.log_std, f.log_std);
    EXPECT_EQ(e.value, f.value);
    policy->update_memory(memory, TaskOutcome{rng.uniform(0.5, 2.0), rng.uniform(), false});
  }
}

TEST(BidPolicy, GruStateStaysBoundedOverManyTasks) {
  auto policy = BidPolicy::create(random_output_config(), 9);
  ASSERT_TRUE(policy);
  OutcomeMemory memory = policy->initial_memory();
  for (int i = 0; i < 1000; ++i) policy->update_memory(memory, TaskOutcome{10.0, 50.0, true});
  // h' is a convex mix of h and tanh(.), so |h_k| <= 1 whatever the inputs.
  EXPECT_LE(memory.hidden.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_TRUE(memory.hidden.allFinite());
}

TEST(BidPolicy, NormalisationUsesConfiguredScalesAndClip) {
  PolicyConfig c;
  c.state_scales.distance = 100.0;
  c.state_scales.congestion = 4.0;
  c.input_clip = 3.0;
  auto policy = BidPolicy::create(c, 1);
  ASSERT_TRUE(policy);
  BidState s{50.0, 1.0, 0.25, 2.0, 0.5, 40.0};
  const StateVector x = policy->normalise_state(s.as_vector());
  EXPECT_DOUBLE_EQ(x[0], 0.5);
  EXPECT_DOUBLE_EQ(x[1], 0.5);  // speed 1 / 2
  EXPECT_DOUBLE_EQ(x[2], 0.25);
  EXPECT_DOUBLE_EQ(x[3], 0.4);  // queue 2 / 5
  EXPECT_DOUBLE_EQ(x[4], 0.5);
  EXPECT_DOUBLE_EQ(x[5], 3.0);  // 40 / 4 = 10, clipped to 3
  const OutcomeVector o = policy->normalise_outcome(TaskOutcome{1.0, 0.5, true});
  EXPECT_DOUBLE_EQ(o[0], 0.5);
  EXPECT_DOUBLE_EQ(o[1], 0.5);
  EXPECT_DOUBLE_EQ(o[2], 1.0);
}

TEST(BidPolicy, SampleIsDeterministicAndLogProbMatchesGaussian) {
  auto policy = BidPolicy::create(random_output_config(), 2);
  ASSERT_TRUE(policy);
  Rng r1(77);
  Rng r2(77);
  Rng states(1);
  const OutcomeMemory memory = policy->initial_memory();
  double sum = 0.0;
  double sum_sq = 0.0;
  const StateVector s = some_state(states);
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const PolicySample a = policy->sample(s, memory, r1);
    const PolicySample b = policy->sample(s, memory, r2);
    ASSERT_EQ(a.action, b.action);
    const double sigma = std::exp(a.output.log_std);
    const double z = (a.action - a.output.mean) / sigma;
    const double expected = -0.5 * z * z - std::log(sigma) - 0.5 * std::log(2.0 * std::numbers::pi);
    ASSERT_NEAR(a.log_prob, expected, 1e-12);
    sum += z;
    sum_sq += z * z;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.03);
  EXPECT_NEAR(sum_sq / n, 1.0, 0.04);
}

TEST(BidPolicy, LogStdIsClampedOnEvaluation) {
  PolicyConfig c;
  auto policy = BidPolicy::create(c, 1);
  ASSERT_TRUE(policy);
  policy->mutable_parameters()[static_cast<Eigen::Index>(policy->log_std_index())] = 50.0;
  const PolicyOutput out = policy->evaluate(StateVector::Zero(), policy->initial_memory());
  EXPECT_EQ(out.log_std, c.log_std_max);
}

TEST(BidPolicy, EntropyOfGaussian) {
  EXPECT_NEAR(BidPolicy::entropy(0.0), 0.5 * std::log(2.0 * std::numbers::pi * std::numbers::e),
              1e-12);
  EXPECT_NEAR(BidPolicy::entropy(std::log(2.0)) - BidPolicy::entropy(0.0), std::log(2.0), 1e-12);
}

TEST(BidPolicy, RejectsBadConfigNamingTheField) {
  PolicyConfig c;
  c.gru_hidden = 40;
  auto policy = BidPolicy::create(c, 1);
  ASSERT_FALSE(policy);
  EXPECT_EQ(policy.error().code, ErrorCode::invalid_config);
  EXPECT_NE(policy.error().message.find("gru_hidden = 40"), std::string::npos)
      << policy.error().message;

  PolicyConfig d;
  d.state_scales.speed = 0.0;
  auto other = BidPolicy::create(d, 1);
  ASSERT_FALSE(other);
  EXPECT_NE(other.error().message.find("state_scales.speed"), std::string::npos);

  PolicyConfig e;
  e.initial_log_std = 3.0;
  EXPECT_FALSE(BidPolicy::create(e, 1));
}

TEST(BidPolicy, FromParametersChecksCount) {
  PolicyConfig c;
  auto bad = BidPolicy::from_parameters(c, Eigen::VectorXd::Zero(10));
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::parameter_count_mismatch);
  EXPECT_NE(bad.error().message.find("expected 1347"), std::string::npos) << bad.error().message;
  auto good = BidPolicy::from_parameters(c, Eigen::VectorXd::Ones(1347));
  ASSERT_TRUE(good);
  EXPECT_FALSE(good->set_parameters(Eigen::VectorXd::Zero(3)));
  EXPECT_TRUE(good->set_parameters(Eigen::VectorXd::Zero(1347)));
  EXPECT_EQ(good->parameters().norm(), 0.0);
}

TEST(BidPolicy, DefaultConstructedMemoryActsAsInitialMemory) {
  auto policy = BidPolicy::create(random_output_config(), 4);
  ASSERT_TRUE(policy);
  const StateVector s = BidState{20, 1, 0.5, 1, 0.4, 2}.as_vector();
  OutcomeMemory blank;
  OutcomeMemory initial = policy->initial_memory();
  EXPECT_EQ(policy->adjustment(s, blank), policy->adjustment(s, initial));
  policy->update_memory(blank, TaskOutcome{1.4, 0.2, false});
  policy->update_memory(initial, TaskOutcome{1.4, 0.2, false});
  EXPECT_EQ(blank.hidden, initial.hidden);
  EXPECT_EQ(policy->adjustment(s, blank), policy->adjustment(s, initial));
}

}  // namespace
}  // namespace hac::learning
