#include "hac/fleet/training.hpp"

#include <cmath>
#include <memory>
#include <sstream>

#include "hac/fleet/learned_bid.hpp"
#include "hac/learning/stats.hpp"

namespace hac::fleet {

FleetConfig TrainConfig::training_episode() {
  FleetConfig c;
  c.map.kind = MapSource::Kind::generated;
  c.map.warehouse.shelf_block_rows = 8;
  c.map.warehouse.shelf_block_cols = 4;
  c.map.warehouse.shelf_block_height = 2;
  c.map.warehouse.shelf_block_width = 10;
  c.map.warehouse.aisle_width = 2;
  c.map.warehouse.border_width = 3;
  c.map.warehouse.pick_stations = 60;
  c.map.warehouse.drop_stations = 12;
  c.map.warehouse.chargers = 20;
  c.map.warehouse.charger_bays = false;  // the layout of docs/learning.md's trainings:
  c.map.warehouse.charger_edges = 1;     // the top edge
  c.map.warehouse.name = "hac_training";
  c.robots = 60;
  c.tasks.count = 360;
  c.tasks.rate = 3.0;
  c.sim.threads = 1;
  c.output.clear();
  return c;
}

std::vector<std::uint64_t> TrainConfig::score_seeds_for(std::size_t n) {
  std::vector<std::uint64_t> seeds(n);
  for (std::size_t i = 0; i < n; ++i) seeds[i] = 101 + i;
  return seeds;
}

std::vector<std::uint64_t> TrainConfig::validation_seeds_for(std::size_t n) {
  std::vector<std::uint64_t> seeds(n);
  for (std::size_t i = 0; i < n; ++i) seeds[i] = 900001 + i;
  return seeds;
}

learning::MineBlastConfig TrainConfig::default_mba() {
  learning::MineBlastConfig m;
  m.population = 12;
  m.iterations = 20;
  m.exploration_iterations = 6;
  m.initial_distance = 0.3;
  return m;
}

learning::PpoConfig TrainConfig::default_ppo() {
  learning::PpoConfig p;
  p.epochs = 6;
  p.minibatch_size = 64;
  p.learning_rate = 3e-4;
  p.entropy_coef = 0.001;
  return p;
}

namespace {

/// The map's size, for the state and reward scales: the map the episodes run on.
std::expected<std::pair<std::int32_t, std::int32_t>, RunError> map_size(const FleetConfig& cfg) {
  auto m = load_run_map(cfg);
  if (!m) return std::unexpected(RunError{true, m.error()});
  return std::pair{(*m)->rows(), (*m)->cols()};
}

struct EpisodeOutcome {
  double score = 0;
  std::vector<learning::Trajectory> trajectories;
};

/// One fleet run with phi from `policy`. Its score, what MBA maximises: the mean Eq. 7 reward
/// per created task, a task not delivered earning tc.unfinished_reward.
std::expected<EpisodeOutcome, RunError> run_episode(FleetConfig cfg, std::uint64_t seed,
                                                    std::shared_ptr<const learning::BidPolicy> policy,
                                                    LearnedAdjustment::Mode mode, const TrainConfig& tc,
                                                    RewardScales scales) {
  cfg.sim.seed = seed;
  cfg.output.clear();
  cfg.trace.clear();
  cfg.series.clear();
  auto phi = std::make_shared<LearnedAdjustment>(policy, cfg.robots, mode, tc.seed ^ (seed * 0x9E3779B97F4A7C15ull),
                                                 tc.weights, tc.unfinished_reward, scales);
  RunHooks hooks;
  hooks.phi = phi;
  auto out = run_simulation(cfg, hooks);
  if (!out) return std::unexpected(out.error());
  const Results& r = out->results;
  EpisodeOutcome e;
  const double created = std::max<double>(1.0, static_cast<double>(r.tasks_created));
  const double delivered = static_cast<double>(phi->delivered());
  e.score = (phi->reward_sum() + std::max(0.0, created - delivered) * tc.unfinished_reward) / created;
  if (mode == LearnedAdjustment::Mode::explore) e.trajectories = phi->trajectories();
  return e;
}

std::string fixed(double v, int digits = 4) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(digits);
  os << v;
  return os.str();
}

}  // namespace

std::expected<TrainResult, RunError> train(const TrainConfig& tc, const std::function<void(const std::string&)>& log) {
  auto say = [&](const std::string& s) {
    if (log) log(s);
  };
  if (tc.score_seeds.empty()) return std::unexpected(RunError{true, "train: score_seeds is empty"});
  auto size = map_size(tc.episode);
  if (!size) return std::unexpected(size.error());
  learning::PolicyConfig pc = tc.policy;
  pc.state_scales = state_scales_for(size->first, size->second, tc.episode.classes);
  pc.state_scales.congestion = 1.0;
  const RewardScales scales = reward_scales_for(size->first, size->second, tc.episode.classes);
  auto created = learning::BidPolicy::create(pc, tc.seed);
  if (!created) return std::unexpected(RunError{true, "policy: " + created.error().message});
  learning::BidPolicy policy = std::move(*created);

  // A policy's score on each of some seeds, bids deterministic.
  auto scores = [&](const learning::BidPolicy& p,
                    const std::vector<std::uint64_t>& seeds) -> std::expected<std::vector<double>, RunError> {
    auto shared = std::make_shared<learning::BidPolicy>(p);
    std::vector<double> out;
    for (std::uint64_t s : seeds) {
      auto e = run_episode(tc.episode, s, shared, LearnedAdjustment::Mode::deploy, tc, scales);
      if (!e) return std::unexpected(e.error());
      out.push_back(e->score);
    }
    return out;
  };
  // The score of a policy: its mean over the score seeds.
  auto score = [&](const learning::BidPolicy& p) -> std::expected<double, RunError> {
    auto s = scores(p, tc.score_seeds);
    if (!s) return std::unexpected(s.error());
    return learning::estimate(*s).mean;
  };

  TrainResult result{policy, std::nullopt, std::nullopt, {}, 0, 0, 0, std::nullopt, std::nullopt, std::nullopt, false};
  auto initial = score(policy);
  if (!initial) return std::unexpected(initial.error());
  result.initial_score = *initial;
  result.mba_score = *initial;
  say("phi = 0: score " + fixed(*initial) + " (mean Eq. 7 reward per task on the score seeds)");
  std::size_t row = 0;

  if (tc.use_mba) {
    auto mba = learning::MineBlast::create(tc.mba);
    if (!mba) return std::unexpected(RunError{true, "mba: " + mba.error().message});
    const learning::ParameterRange range = policy.behaviour_parameters();
    const auto n = static_cast<Eigen::Index>(range.count);
    const auto offset = static_cast<Eigen::Index>(range.offset);
    std::optional<RunError> failure;
    std::size_t evaluated = 0;
    learning::ScoreFunction f = [&](const Eigen::VectorXd& theta) -> double {
      if (failure) return -1e9;
      learning::BidPolicy candidate = policy;
      candidate.mutable_parameters().segment(offset, n) = theta;
      auto s = score(candidate);
      if (!s) {
        failure = s.error();
        return -1e9;
      }
      ++evaluated;
      return *s;
    };
    auto found = mba->maximise(policy.parameters().segment(offset, n), f);
    if (failure) return std::unexpected(*failure);
    if (!found) return std::unexpected(RunError{false, "mba: " + found.error().message});
    for (const learning::MineBlastIteration& it : found->history) {
      learning::LearningCurveRow r;
      r.iteration = row++;
      r.phase = learning::TrainingPhase::mba;
      r.mean_reward = it.iteration_mean;
      r.best_reward = it.best_score;
      result.curve.push_back(r);
      say("mba " + std::to_string(it.iteration) + (it.exploration ? " explore" : " exploit") + ": best " +
          fixed(it.best_score) + ", iteration mean " + fixed(it.iteration_mean) + ", d " + fixed(it.distance, 6) +
          ", " + std::to_string(it.evaluations) + " candidates");
    }
    policy.mutable_parameters().segment(offset, n) = found->best;
    result.mba_score = found->best_score;
    result.after_mba = policy;
  }

  if (tc.use_ppo) {
    auto trainer = learning::PpoTrainer::create(tc.ppo, policy.parameter_count());
    if (!trainer) return std::unexpected(RunError{true, "ppo: " + trainer.error().message});
    for (std::size_t it = 0; it < tc.ppo_iterations; ++it) {
      auto shared = std::make_shared<learning::BidPolicy>(policy);
      learning::RolloutBuffer buffer;
      double episode_scores = 0;
      for (std::size_t k = 0; k < tc.ppo_episodes; ++k) {
        const std::uint64_t seed = tc.ppo_seed_base + it * tc.ppo_episodes + k;
        auto e = run_episode(tc.episode, seed, shared, LearnedAdjustment::Mode::explore, tc, scales);
        if (!e) return std::unexpected(e.error());
        episode_scores += e->score;
        for (learning::Trajectory& t : e->trajectories) buffer.add(std::move(t));
      }
      if (buffer.empty()) return std::unexpected(RunError{false, "ppo: a rollout produced no won bid"});
      auto stats = trainer->update(policy, buffer);
      if (!stats) return std::unexpected(RunError{false, "ppo: " + stats.error().message});
      learning::LearningCurveRow r;
      r.iteration = row++;
      r.phase = learning::TrainingPhase::ppo;
      r.mean_reward = episode_scores / static_cast<double>(tc.ppo_episodes);
      r.policy_loss = stats->policy_loss;
      r.value_loss = stats->value_loss;
      r.entropy = stats->entropy;
      r.approx_kl = stats->approx_kl;
      r.clip_fraction = stats->clip_fraction;
      result.curve.push_back(r);
      say("ppo " + std::to_string(it) + ": rollout score " + fixed(r.mean_reward) + ", " +
          std::to_string(stats->samples) + " transitions, policy loss " + fixed(stats->policy_loss) +
          ", value loss " + fixed(stats->value_loss) + ", kl " + fixed(stats->approx_kl, 5));
    }
  }
  // Model selection. PPO learns from the bids a robot won, with rewards as noisy as one
  // task's outcome, and can undo what MBA found (docs/learning.md). So PPO's result is kept
  // only if it beats the MBA result on seeds neither has seen, by more than the noise: the
  // 95% interval of the paired difference lies above 0.
  if (tc.use_ppo) result.after_ppo = policy;
  if (result.after_mba && tc.use_ppo && !tc.validation_seeds.empty()) {
    auto with_ppo = scores(policy, tc.validation_seeds);
    if (!with_ppo) return std::unexpected(with_ppo.error());
    auto mba_only = scores(*result.after_mba, tc.validation_seeds);
    if (!mba_only) return std::unexpected(mba_only.error());
    auto start = scores(result.policy, tc.validation_seeds);  // still the starting point (phi = 0)
    if (!start) return std::unexpected(start.error());
    result.validation_start = learning::estimate(*start).mean;
    std::vector<double> gain(with_ppo->size());
    for (std::size_t i = 0; i < gain.size(); ++i) gain[i] = (*with_ppo)[i] - (*mba_only)[i];
    const learning::Estimate g = learning::estimate(gain);
    result.validation_ppo = learning::estimate(*with_ppo).mean;
    result.validation_mba = learning::estimate(*mba_only).mean;
    result.kept_mba = !(gain.size() >= 2 && g.mean - g.ci > 0);
    say("validation (" + std::to_string(tc.validation_seeds.size()) + " unseen seeds): start " +
        fixed(*result.validation_start) + ", MBA " +
        fixed(*result.validation_mba) + ", MBA + PPO " + fixed(*result.validation_ppo) + ", PPO's gain " +
        fixed(g.mean) + " +- " + fixed(g.ci) + "; keeping " + (result.kept_mba ? "the MBA result" : "MBA + PPO"));
    if (result.kept_mba) policy = *result.after_mba;
  }
  auto final_score = score(policy);
  if (!final_score) return std::unexpected(final_score.error());
  result.final_score = *final_score;
  say("final: score " + fixed(*final_score) + " (phi = 0: " + fixed(result.initial_score) + ")");
  result.policy = std::move(policy);
  return result;
}

}  // namespace hac::fleet
