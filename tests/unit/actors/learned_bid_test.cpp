// The learned bid adjustment in the fleet (LearnedAdjustment) and Algorithm 2 on simulator
// episodes (hac::fleet::train): a zero policy is the plain auction, rollouts are
// deterministic and give rewards of Eq. 7, training is deterministic with its seed.
#include "hac/fleet/learned_bid.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <sstream>

#include "hac/fleet/results_io.hpp"
#include "hac/fleet/simulation.hpp"
#include "hac/fleet/training.hpp"

namespace hac::fleet {
namespace {

FleetConfig episode(unsigned threads = 1) {
  FleetConfig cfg = TrainConfig::training_episode();
  cfg.robots = 24;
  cfg.tasks.count = 80;
  cfg.sim.threads = threads;
  cfg.sim.seed = 7;
  return cfg;
}

std::shared_ptr<learning::BidPolicy> fresh_policy(std::uint64_t seed = 1, bool zero = true) {
  learning::PolicyConfig pc;
  pc.zero_output_init = zero;
  return std::make_shared<learning::BidPolicy>(learning::BidPolicy::create(pc, seed).value());
}

std::string results_json(const RunOutput& out) {
  std::ostringstream os;
  write_results_json(out.results, os);
  return os.str();
}

TEST(LearnedAdjustment, ZeroPolicyIsThePlainAuction) {
  const FleetConfig cfg = episode();
  auto plain = run_simulation(cfg);
  ASSERT_TRUE(plain.has_value());
  RunHooks hooks;
  hooks.phi = std::make_shared<LearnedAdjustment>(fresh_policy(), cfg.robots, LearnedAdjustment::Mode::deploy);
  auto learned = run_simulation(cfg, hooks);
  ASSERT_TRUE(learned.has_value());
  EXPECT_EQ(results_json(*plain), results_json(*learned));
}

/// Records the bid state of every bid (one worker: no locking needed).
struct StateRecorder final : BidAdjustment {
  mutable std::map<std::uint64_t, std::vector<double>> congestion;  ///< task -> C of each bid
  double adjustment(const BidState&, std::uint32_t) const override { return 0.0; }
  std::uint64_t fingerprint() const override { return 0; }
  double bid_adjustment(const BidState& s, std::uint32_t, std::uint64_t task) const override {
    congestion[task].push_back(s.congestion);
    return 0.0;
  }
};

TEST(LearnedAdjustment, TheCongestionInABidIsTheBiddersOwnAndVaries) {
  const FleetConfig cfg = episode();
  auto rec = std::make_shared<StateRecorder>();
  RunHooks hooks;
  hooks.phi = rec;
  ASSERT_TRUE(run_simulation(cfg, hooks).has_value());
  std::size_t bids = 0, tasks_with_different = 0;
  double lo = 1, hi = 0;
  for (const auto& [task, cs] : rec->congestion) {
    bids += cs.size();
    for (double c : cs) {
      EXPECT_GE(c, 0.0);
      EXPECT_LE(c, 1.0);
      lo = std::min(lo, c);
      hi = std::max(hi, c);
    }
    if (std::adjacent_find(cs.begin(), cs.end(), std::not_equal_to<>()) != cs.end()) ++tasks_with_different;
  }
  ASSERT_GT(bids, 50u);
  EXPECT_LT(lo, hi);                  // it is not saturated: it varies over the run
  EXPECT_GT(tasks_with_different, 0u);  // bidders for one task see different congestion
}

TEST(LearnedAdjustment, TheRewardOfADeliveryIsEq7InTheRunsFixedUnits) {
  const RewardScales scales{50.0, 400.0};
  const learning::RewardWeights w{0.5, 0.3, 0.2};
  LearnedAdjustment phi(fresh_policy(), 2, LearnedAdjustment::Mode::deploy, 1, w, -3.0, scales);
  BidOutcome o;
  o.time_s = 75.0;
  o.energy_j = 200.0;
  o.deadlock = true;
  o.completion_ratio = 9.0;  // the ratios feed the memory, not the reward
  o.energy_ratio = 9.0;
  phi.completed(1, 42, o);
  EXPECT_NEAR(phi.reward_sum(), -(0.5 * 1.5 + 0.3 * 0.5 + 0.2 * 1.0), 1e-12);
  EXPECT_EQ(phi.delivered(), 1u);
  const RewardScales fleet = reward_scales_for(40, 60, default_robot_classes());
  double fastest = 0;
  for (const RobotClass& c : default_robot_classes()) fastest = std::max(fastest, c.speed);
  EXPECT_NEAR(fleet.time_s, 100.0 / fastest, 1e-12);
  EXPECT_GT(fleet.energy_j, 0.0);
}

TEST(LearnedAdjustment, ANonZeroPolicyChangesBids) {
  const FleetConfig cfg = episode();
  auto plain = run_simulation(cfg);
  ASSERT_TRUE(plain.has_value());
  auto policy = fresh_policy(3, /*zero=*/false);
  policy->mutable_parameters().array() *= 200.0;  // large weights: adjustments of seconds
  RunHooks hooks;
  hooks.phi = std::make_shared<LearnedAdjustment>(policy, cfg.robots, LearnedAdjustment::Mode::deploy);
  auto learned = run_simulation(cfg, hooks);
  ASSERT_TRUE(learned.has_value());
  EXPECT_NE(results_json(*plain), results_json(*learned));
  EXPECT_TRUE(conservation_holds(learned->results));
}

TEST(LearnedAdjustment, RolloutsRecordWonBidsWithEq7RewardsDeterministically) {
  std::vector<std::vector<learning::Trajectory>> runs;
  for (unsigned threads : {1u, 2u}) {
    const FleetConfig cfg = episode(threads);
    auto phi = std::make_shared<LearnedAdjustment>(fresh_policy(), cfg.robots, LearnedAdjustment::Mode::explore, 11);
    RunHooks hooks;
    hooks.phi = phi;
    auto out = run_simulation(cfg, hooks);
    ASSERT_TRUE(out.has_value());
    auto t = phi->trajectories();
    std::size_t steps = 0;
    for (const auto& tr : t) {
      ASSERT_FALSE(tr.steps.empty());
      EXPECT_TRUE(tr.steps.back().done);
      for (const auto& s : tr.steps) {
        ++steps;
        EXPECT_TRUE(std::isfinite(s.reward));
        EXPECT_LE(s.reward, 0.0);  // Eq. 7 of non-negative terms, or the unfinished penalty
        EXPECT_TRUE(std::isfinite(s.log_prob));
      }
    }
    // Every delivered task was won by a bid or given by the edge server; won bids <= tasks.
    EXPECT_GT(steps, 0u);
    EXPECT_LE(steps, out->results.tasks_created);
    EXPECT_EQ(phi->delivered(), out->results.tasks_completed_on_time + out->results.tasks_completed_late);
    runs.push_back(std::move(t));
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  for (std::size_t i = 0; i < runs[0].size(); ++i) {
    ASSERT_EQ(runs[0][i].steps.size(), runs[1][i].steps.size());
    for (std::size_t k = 0; k < runs[0][i].steps.size(); ++k) {
      EXPECT_EQ(runs[0][i].steps[k].action, runs[1][i].steps[k].action);
      EXPECT_EQ(runs[0][i].steps[k].reward, runs[1][i].steps[k].reward);
    }
  }
}

TEST(LearnedAdjustment, Eq8ProbeIsZeroForTheZeroPolicyAndMeasuresOthers) {
  const Eq8Probe zero = probe_eq8(*fresh_policy());
  EXPECT_EQ(zero.congested_minus_empty, 0.0);
  EXPECT_EQ(zero.closest_idle_minus_typical, 0.0);
  EXPECT_EQ(zero.typical_abs, 0.0);
  auto q = fresh_policy(5, /*zero=*/false);
  q->mutable_parameters().array() *= 50.0;
  const Eq8Probe e = probe_eq8(*q);
  EXPECT_TRUE(std::isfinite(e.congested_minus_empty));
  EXPECT_NE(e.congested_minus_empty, 0.0);
  EXPECT_GT(e.typical_abs, 0.0);
}

TrainConfig tiny() {
  TrainConfig tc;
  tc.episode = episode();
  tc.score_seeds = {101};
  tc.mba.population = 3;
  tc.mba.iterations = 2;
  tc.mba.exploration_iterations = 1;
  tc.ppo_iterations = 2;
  tc.ppo_episodes = 1;
  return tc;
}

TEST(Training, IsDeterministicWithItsSeedAndNeverWorseThanItsStartOnTheScoreSeeds) {
  auto a = train(tiny(), {});
  auto b = train(tiny(), {});
  ASSERT_TRUE(a.has_value()) << a.error().message;
  ASSERT_TRUE(b.has_value());
  EXPECT_EQ(a->policy.parameters(), b->policy.parameters());
  EXPECT_EQ(a->curve.size(), b->curve.size());
  ASSERT_TRUE(a->after_mba.has_value());
  // MBA keeps its best point, which starts at phi = 0 (the score of the MBA result is never
  // below that of phi = 0 on the seeds it was scored on).
  EXPECT_GE(a->mba_score, a->initial_score);
  EXPECT_EQ(a->curve.size(), 3u + 2u);  // MBA shot + 2 iterations, 2 PPO updates
  TrainConfig other = tiny();
  other.seed = 2;
  other.mba.seed = 2;
  auto c = train(other, {});
  ASSERT_TRUE(c.has_value());
  EXPECT_NE(a->policy.parameters(), c->policy.parameters());
}

// The policy is the result the validation chose (whichever it was), and with no validation
// seeds the PPO result, as before the validation step existed.
TEST(Training, ThePolicyIsTheResultTheValidationKeeps) {
  TrainConfig tc = tiny();
  tc.validation_seeds = {101, 102};
  auto r = train(tc, {});
  ASSERT_TRUE(r.has_value());
  ASSERT_TRUE(r->after_mba && r->after_ppo);
  EXPECT_EQ(r->policy.parameters(), r->kept_mba ? r->after_mba->parameters() : r->after_ppo->parameters());
  tc.validation_seeds.clear();  // no validation: the PPO result, whatever its score
  auto all = train(tc, {});
  ASSERT_TRUE(all.has_value());
  EXPECT_FALSE(all->kept_mba);
  EXPECT_EQ(all->policy.parameters(), all->after_ppo->parameters());
}

TEST(Training, EmptyScoreSeedsIsBadInput) {
  TrainConfig tc = tiny();
  tc.score_seeds.clear();
  auto r = train(tc, {});
  ASSERT_FALSE(r.has_value());
  EXPECT_TRUE(r.error().bad_input);
}

}  // namespace
}  // namespace hac::fleet
