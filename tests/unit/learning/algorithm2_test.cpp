// Algorithm 2 end to end on a toy: Mine Blast initialisation of the behaviour parameters, then
// PPO fine-tuning from the MBA result, the way the simulator drives the two phases.
#include <gtest/gtest.h>

#include "hac/learning/bid_policy.hpp"
#include "hac/learning/learning_curve.hpp"
#include "hac/learning/mine_blast.hpp"
#include "hac/learning/ppo.hpp"

namespace hac::learning {
namespace {

/// The "episode": a fixed set of bids whose best adjustment is known; reward -(a - f(s))^2.
struct Toy {
  std::vector<StateVector> states;
  explicit Toy(std::uint64_t seed) {
    Rng rng(seed);
    for (int i = 0; i < 64; ++i) {
      states.push_back(BidState{rng.uniform(0, 50), rng.uniform(0.5, 2), rng.uniform(),
                                rng.uniform(0, 5), rng.uniform(0.1, 1), rng.uniform(0, 10)}
                           .as_vector());
    }
  }
  static double best_adjustment(const BidPolicy& p, const StateVector& s) {
    const StateVector x = p.normalise_state(s);
    return 0.6 * x[5] - 0.4 * x[2];  // congested: raise the bid; low battery: ... (toy)
  }
  /// Deterministic episode score of a policy (mean actions), as MBA sees it.
  double score(const BidPolicy& p) const {
    const OutcomeMemory m = p.initial_memory();
    double total = 0.0;
    for (const auto& s : states) {
      const double e = p.adjustment(s, m) - best_adjustment(p, s);
      total -= e * e;
    }
    return total / static_cast<double>(states.size());
  }
};

TEST(Algorithm2, MineBlastThenPpoImprovesOnThePlainAuction) {
  auto fresh = BidPolicy::create(PolicyConfig{}, 1);
  ASSERT_TRUE(fresh);
  BidPolicy policy = *fresh;
  const Toy toy(3);
  const double plain_auction = toy.score(policy);  // phi = 0

  // Phase 1: MBA over the behaviour parameters (GRU + actor), from the zero-output start.
  const ParameterRange behaviour = policy.behaviour_parameters();
  const auto n = static_cast<Eigen::Index>(behaviour.count);
  MineBlastConfig mba_config;
  mba_config.population = 12;
  mba_config.iterations = 25;
  mba_config.exploration_iterations = 8;
  mba_config.initial_distance = 0.05;
  mba_config.lower_bound = -3.0;
  mba_config.upper_bound = 3.0;
  auto mba = MineBlast::create(mba_config);
  ASSERT_TRUE(mba);
  auto found = mba->maximise(policy.parameters().head(n), [&](const Eigen::VectorXd& theta) {
    BidPolicy candidate = policy;
    candidate.mutable_parameters().head(n) = theta;
    return toy.score(candidate);
  });
  ASSERT_TRUE(found);
  policy.mutable_parameters().head(n) = found->best;
  const double after_mba = toy.score(policy);
  EXPECT_EQ(after_mba, found->best_score);
  EXPECT_GT(after_mba, plain_auction);

  // Phase 2: PPO from theta_MBA on stochastic rollouts of the same toy.
  PpoConfig ppo;
  ppo.learning_rate = 1e-3;
  ppo.epochs = 5;
  auto trainer = PpoTrainer::create(ppo, policy.parameter_count());
  ASSERT_TRUE(trainer);
  Rng rng(9);
  std::vector<LearningCurveRow> curve;
  for (const auto& h : found->history) {
    LearningCurveRow row;
    row.iteration = h.iteration;
    row.mean_reward = h.iteration_mean;
    row.best_reward = h.best_score;
    curve.push_back(row);
  }
  for (int it = 0; it < 25; ++it) {
    RolloutBuffer buffer;
    for (int e = 0; e < 8; ++e) {
      for (const auto& s : toy.states) {
        Transition t;
        t.state = s;
        t.memory = policy.initial_memory();
        const PolicySample a = policy.sample(s, t.memory, rng);
        t.action = a.action;
        t.log_prob = a.log_prob;
        t.value = a.output.value;
        const double err = a.action - Toy::best_adjustment(policy, s);
        t.reward = -err * err;
        t.done = true;
        buffer.add(Trajectory{{t}, 0.0});
      }
    }
    auto stats = trainer->update(policy, buffer);
    ASSERT_TRUE(stats) << stats.error().message;
    LearningCurveRow row;
    row.iteration = found->history.size() + static_cast<std::size_t>(it);
    row.phase = TrainingPhase::ppo;
    row.mean_reward = stats->mean_reward;
    row.approx_kl = stats->approx_kl;
    curve.push_back(row);
  }
  const double after_ppo = toy.score(policy);
  EXPECT_GT(after_ppo, after_mba);
  EXPECT_GT(after_ppo, -0.005) << "plain " << plain_auction << " mba " << after_mba;
  EXPECT_EQ(curve.size(), 26U + 25U);
}

}  // namespace
}  // namespace hac::learning
