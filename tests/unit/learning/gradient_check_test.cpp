// Hand-written gradients against central finite differences, in double precision.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "hac/learning/bid_policy.hpp"
#include "hac/learning/ppo.hpp"

namespace hac::learning {
namespace {

struct Sample {
  StateVector state;
  OutcomeMemory memory;
  OutputGradient weights;  // loss = sum weights . outputs
};

StateVector random_state(Rng& rng) {
  return BidState{rng.uniform(0, 60), rng.uniform(0.3, 2), rng.uniform(),
                  rng.uniform(0, 5),  rng.uniform(0.1, 1), rng.uniform(0, 12)}
      .as_vector();
}

BidPolicy random_policy(const PolicyConfig& config, std::uint64_t seed) {
  auto policy = BidPolicy::create(config, seed);
  EXPECT_TRUE(policy);
  Rng rng(seed + 100);
  auto p = policy->mutable_parameters();
  for (Eigen::Index i = 0; i < p.size(); ++i)
    p[i] += 0.3 * rng.normal();                                  // leave tanh's linear zone
  p[static_cast<Eigen::Index>(policy->log_std_index())] = -0.4;  // inside the clamp
  return std::move(*policy);
}

/// Euclidean norm of v[from, from + count) (a plain loop: GCC 12 flags Eigen's head().norm()
/// with a false -Wnull-dereference).
double block_norm(const Eigen::VectorXd& v, Eigen::Index from, Eigen::Index count) {
  double sum = 0.0;
  for (Eigen::Index i = from; i < from + count; ++i) sum += v[i] * v[i];
  return std::sqrt(sum);
}

struct Check {
  double max_relative = 0.0;
  double global_relative = 0.0;
  Eigen::VectorXd analytic;
};

/// Compares `analytic` with five-point central differences of `loss` (truncation O(h^4), so h
/// can be large enough that rounding stays ~1e-12 even for the GRU's small gradients).
Check compare(BidPolicy& policy, const std::function<double(const BidPolicy&)>& loss,
              const Eigen::VectorXd& analytic) {
  const double h = 5e-4;
  Eigen::VectorXd numeric(analytic.size());
  for (Eigen::Index i = 0; i < analytic.size(); ++i) {
    auto p = policy.mutable_parameters();
    const double saved = p[i];
    auto at = [&](double offset) {
      p[i] = saved + offset;
      return loss(policy);
    };
    numeric[i] = (-at(2 * h) + 8 * at(h) - 8 * at(-h) + at(-2 * h)) / (12 * h);
    p[i] = saved;
  }
  Check c;
  c.analytic = analytic;
  for (Eigen::Index i = 0; i < analytic.size(); ++i) {
    const double scale = std::max(std::abs(analytic[i]) + std::abs(numeric[i]), 1e-6);
    c.max_relative = std::max(c.max_relative, std::abs(analytic[i] - numeric[i]) / scale);
  }
  c.global_relative = (analytic - numeric).norm() / (analytic.norm() + numeric.norm());
  return c;
}

class PolicyGradient : public ::testing::TestWithParam<int> {};

TEST_P(PolicyGradient, MatchesFiniteDifferences) {
  PolicyConfig config;
  config.gru_hidden = 4;
  config.mlp_hidden = 6;
  config.mlp_layers = GetParam();
  config.zero_output_init = false;
  BidPolicy policy = random_policy(config, 11);

  Rng rng(5);
  std::vector<Sample> samples;
  OutcomeMemory memory = policy.initial_memory();
  for (int i = 0; i < 6; ++i) {
    // Half the samples carry a GRU step (gradient reaches the GRU), half do not.
    if (i % 2 == 1) {
      policy.update_memory(memory, TaskOutcome{rng.uniform(0.5, 2.5), rng.uniform(0, 2), i == 3});
    }
    Sample s{random_state(rng), memory, {rng.normal(), rng.normal(), rng.normal()}};
    if (i % 2 == 0) s.memory.has_step = false;
    samples.push_back(s);
  }

  auto loss = [&samples](const BidPolicy& p) {
    double total = 0.0;
    ForwardCache cache;
    for (const Sample& s : samples) {
      const PolicyOutput out = p.forward(s.state, s.memory, cache);
      total +=
          s.weights.mean * out.mean + s.weights.log_std * out.log_std + s.weights.value * out.value;
    }
    return total;
  };
  Eigen::VectorXd analytic =
      Eigen::VectorXd::Zero(static_cast<Eigen::Index>(policy.parameter_count()));
  ForwardCache cache;
  for (const Sample& s : samples) {
    policy.forward(s.state, s.memory, cache);
    policy.backward(cache, s.weights, analytic);
  }
  const Check c = compare(policy, loss, analytic);
  EXPECT_LT(c.max_relative, 1e-5);
  EXPECT_LT(c.global_relative, 1e-8);
  // The check covered the GRU, both towers and log-std: none of their gradients is zero.
  const auto gru = static_cast<Eigen::Index>(3 * (4 * 3 + 4 * 4 + 4));
  const auto log_std = static_cast<Eigen::Index>(policy.log_std_index());
  EXPECT_GT(block_norm(analytic, 0, gru), 1e-3);
  EXPECT_GT(block_norm(analytic, gru, log_std - gru), 1e-3);
  EXPECT_NE(analytic[log_std], 0.0);
  EXPECT_GT(block_norm(analytic, log_std + 1, analytic.size() - log_std - 1), 1e-3);
}

INSTANTIATE_TEST_SUITE_P(Layers, PolicyGradient, ::testing::Values(1, 2, 3));

TEST(PolicyGradient, NoGruGradientWithoutAStep) {
  PolicyConfig config;
  config.zero_output_init = false;
  BidPolicy policy = random_policy(config, 3);
  OutcomeMemory memory = policy.initial_memory();
  policy.update_memory(memory, TaskOutcome{1.5, 1.0, false});
  memory.has_step = false;  // treat h as a plain input
  Eigen::VectorXd g = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(policy.parameter_count()));
  ForwardCache cache;
  Rng rng(1);
  policy.forward(random_state(rng), memory, cache);
  policy.backward(cache, {1.0, 1.0, 1.0}, g);
  const auto gru = static_cast<Eigen::Index>(3 * (8 * 3 + 8 * 8 + 8));
  EXPECT_EQ(block_norm(g, 0, gru), 0.0);
  EXPECT_GT(block_norm(g, gru, g.size() - gru), 0.0);
}

/// PPO samples whose ratios and value offsets sit clearly inside or outside the clip ranges,
/// so finite differences never straddle a kink.
std::vector<PpoSample> ppo_samples(const BidPolicy& policy, Rng& rng, int n) {
  std::vector<PpoSample> samples;
  OutcomeMemory memory = policy.initial_memory();
  ForwardCache cache;
  const double log_ratios[] = {0.0, 0.08, -0.1, 0.4, -0.5, 0.12};  // clip at log 1.2, log 0.8
  const double value_offsets[] = {0.05, -0.5, 0.6, -0.1};          // value clip 0.2
  for (int i = 0; i < n; ++i) {
    if (i % 3 == 2) policy.update_memory(memory, TaskOutcome{rng.uniform(0.5, 2), 1.0, false});
    PpoSample s;
    s.transition.state = random_state(rng);
    s.transition.memory = memory;
    const PolicyOutput out = policy.forward(s.transition.state, memory, cache);
    s.transition.action = out.mean + std::exp(out.log_std) * rng.normal();
    s.transition.log_prob = BidPolicy::log_prob(out, s.transition.action) - log_ratios[i % 6];
    s.transition.value = out.value + value_offsets[i % 4];
    s.advantage = rng.normal();
    s.target = out.value + rng.normal();
    samples.push_back(s);
  }
  return samples;
}

class PpoGradient : public ::testing::TestWithParam<bool> {};

TEST_P(PpoGradient, LossGradientMatchesFiniteDifferences) {
  PolicyConfig config;
  config.gru_hidden = 3;
  config.mlp_hidden = 5;
  config.zero_output_init = false;
  BidPolicy policy = random_policy(config, 21);
  Rng rng(8);
  const std::vector<PpoSample> samples = ppo_samples(policy, rng, 24);
  std::vector<std::size_t> indices(samples.size());
  for (std::size_t i = 0; i < indices.size(); ++i) indices[i] = i;

  PpoConfig ppo;
  ppo.clip_value_loss = GetParam();
  ppo.entropy_coef = 0.03;
  ppo.value_coef = 0.7;
  Eigen::VectorXd scratch(static_cast<Eigen::Index>(policy.parameter_count()));
  auto loss = [&](const BidPolicy& p) {
    scratch.setZero();
    return ppo_loss(p, samples, indices, ppo, scratch).total;
  };
  Eigen::VectorXd analytic =
      Eigen::VectorXd::Zero(static_cast<Eigen::Index>(policy.parameter_count()));
  const PpoLoss l = ppo_loss(policy, samples, indices, ppo, analytic);
  EXPECT_GT(l.clip_fraction, 0.0);  // some samples exercise the clipped branch
  EXPECT_LT(l.clip_fraction, 1.0);
  const Check c = compare(policy, loss, analytic);
  EXPECT_LT(c.max_relative, 1e-5);
  EXPECT_LT(c.global_relative, 1e-8);
  EXPECT_GT(analytic.norm(), 1e-3);
}

INSTANTIATE_TEST_SUITE_P(ValueClip, PpoGradient, ::testing::Values(false, true));

}  // namespace
}  // namespace hac::learning
