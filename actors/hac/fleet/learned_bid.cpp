#include "hac/fleet/learned_bid.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

#include "hac/fleet/robot.hpp"
#include "hac/learning/rng.hpp"

namespace hac::fleet {

learning::StateScales state_scales_for(std::int32_t rows, std::int32_t cols, const std::vector<RobotClass>& classes) {
  learning::StateScales s;
  s.distance = std::max(1.0, static_cast<double>(rows + cols));
  double fastest = 0;
  for (const RobotClass& c : classes) fastest = std::max(fastest, c.speed);
  s.speed = fastest > 0 ? fastest : 1.0;
  s.congestion = 1.0;  // BidState::congestion is C / C_max already
  return s;
}

RewardScales reward_scales_for(std::int32_t rows, std::int32_t cols, const std::vector<RobotClass>& classes) {
  const learning::StateScales s = state_scales_for(rows, cols, classes);  // diameter, fastest speed
  RewardScales r;
  r.time_s = s.distance / s.speed;
  if (!classes.empty()) r.energy_j = std::max(1e-6, move_energy(classes.front(), s.distance, 0.0));
  return r;
}

learning::StateVector to_policy_state(const BidState& s) {
  learning::StateVector v;
  v << s.distance, s.speed, s.battery, s.queued, s.priority, s.congestion;
  return v;
}

Eq8Probe probe_eq8(const learning::BidPolicy& policy) {
  const learning::OutcomeMemory m = policy.initial_memory();
  auto phi = [&](double d, double v, double b, double q, double p, double c) {
    learning::StateVector s;
    s << d, v, b, q, p, c;
    return policy.adjustment(s, m);
  };
  Eq8Probe r;
  std::size_t n = 0;
  for (double d : {2.0, 10.0, 20.0, 40.0})
    for (double b : {0.3, 0.6, 1.0})
      for (double q : {0.0, 1.0, 3.0})
        for (double p : {0.2, 0.6, 1.0})
          for (double v : {1.0, 2.0}) {
            const double typical = phi(d, v, b, q, p, 0.2);
            r.congested_minus_empty += phi(d, v, b, q, p, 0.8) - phi(d, v, b, q, p, 0.0);
            r.closest_idle_minus_typical += phi(1.0, v, b, 0.0, p, 0.2) - typical;
            r.low_battery_abs += std::abs(phi(d, v, 0.1, q, p, 0.2));
            r.typical_abs += std::abs(typical);
            ++n;
          }
  const double k = static_cast<double>(n);
  r.congested_minus_empty /= k;
  r.closest_idle_minus_typical /= k;
  r.low_battery_abs /= k;
  r.typical_abs /= k;
  return r;
}

LearnedAdjustment::LearnedAdjustment(std::shared_ptr<const learning::BidPolicy> policy, std::size_t robots, Mode mode,
                                     std::uint64_t seed, learning::RewardWeights weights, double unfinished_reward,
                                     RewardScales scales)
    : policy_(std::move(policy)),
      mode_(mode),
      seed_(seed),
      weights_(weights),
      unfinished_reward_(unfinished_reward),
      scales_(scales),
      slots_(robots) {
  for (Slot& s : slots_) s.memory = policy_->initial_memory();
}

std::uint64_t LearnedAdjustment::fingerprint() const {
  std::uint64_t h = 0x6C6561726E6564ull;  // "learned": never 0, the plain auction's
  auto add = [&h](double v) { h = detail::mix64(h ^ std::bit_cast<std::uint64_t>(v)); };
  const learning::PolicyConfig& c = policy_->config();
  for (double v : {static_cast<double>(c.gru_hidden), static_cast<double>(c.mlp_hidden),
                   static_cast<double>(c.mlp_layers), c.state_scales.distance, c.state_scales.speed,
                   c.state_scales.battery, c.state_scales.queued_tasks, c.state_scales.priority,
                   c.state_scales.congestion, c.outcome_scales.completion_ratio,
                   c.outcome_scales.energy, c.input_clip, c.log_std_min, c.log_std_max})
    add(v);
  for (double p : policy_->parameters()) add(p);
  add(static_cast<double>(mode_));
  if (mode_ == Mode::explore) h = detail::mix64(h ^ seed_);
  return h;
}

double LearnedAdjustment::adjustment(const BidState& s, std::uint32_t robot) const {
  const learning::OutcomeMemory& m = robot < slots_.size() ? slots_[robot].memory : slots_.front().memory;
  return policy_->adjustment(to_policy_state(s), m);
}

double LearnedAdjustment::bid_adjustment(const BidState& s, std::uint32_t robot, std::uint64_t task) const {
  if (mode_ == Mode::deploy || robot >= slots_.size()) return adjustment(s, robot);
  Slot& slot = slots_[robot];
  // A draw of its own for every bid, from (seed, robot, task, draw count): the same run
  // draws the same adjustments at any worker count.
  learning::Rng rng(seed_ ^ (0x9E3779B97F4A7C15ull * (robot + 1)) ^ (0xC2B2AE3D27D4EB4Full * (task + 1)) ^
                    (0x165667B19E3779F9ull * ++slot.draws));
  const learning::StateVector state = to_policy_state(s);
  const learning::PolicySample sample = policy_->sample(state, slot.memory, rng);
  Pending& p = slot.bids[task];
  p.transition.state = state;
  p.transition.memory = slot.memory;
  p.transition.action = sample.action;
  p.transition.log_prob = sample.log_prob;
  p.transition.value = sample.output.value;
  p.awarded = false;
  return sample.action;
}

void LearnedAdjustment::awarded(std::uint32_t robot, std::uint64_t task) const {
  if (mode_ == Mode::deploy || robot >= slots_.size()) return;
  Slot& slot = slots_[robot];
  const auto it = slot.bids.find(task);
  if (it == slot.bids.end() || it->second.awarded) return;  // an edge-server award: no bid of ours
  it->second.awarded = true;
  slot.won.push_back(task);
}

void LearnedAdjustment::completed(std::uint32_t robot, std::uint64_t task, const BidOutcome& outcome) const {
  if (robot >= slots_.size()) return;
  Slot& slot = slots_[robot];
  learning::TaskOutcome o;
  o.completion_ratio = outcome.completion_ratio;
  o.energy = outcome.energy_ratio;
  o.deadlock = outcome.deadlock;
  policy_->update_memory(slot.memory, o);
  const double r = learning::task_reward(weights_, outcome.time_s / scales_.time_s, outcome.energy_j / scales_.energy_j,
                                         outcome.deadlock ? 1.0 : 0.0);
  slot.reward_sum += r;
  ++slot.delivered;
  if (mode_ == Mode::deploy) return;
  const auto it = slot.bids.find(task);
  if (it == slot.bids.end() || !it->second.awarded) return;
  it->second.transition.reward = r;
  it->second.delivered = true;
}

std::vector<learning::Trajectory> LearnedAdjustment::trajectories() const {
  std::vector<learning::Trajectory> out;
  for (const Slot& slot : slots_) {
    learning::Trajectory t;
    for (std::uint64_t task : slot.won) {
      const Pending& p = slot.bids.at(task);
      learning::Transition tr = p.transition;
      if (!p.delivered) tr.reward = unfinished_reward_;
      tr.done = false;
      t.steps.push_back(tr);
    }
    if (t.steps.empty()) continue;
    t.steps.back().done = true;
    out.push_back(std::move(t));
  }
  return out;
}

double LearnedAdjustment::reward_sum() const {
  double s = 0;
  for (const Slot& slot : slots_) s += slot.reward_sum;
  return s;
}

std::size_t LearnedAdjustment::delivered() const {
  std::size_t n = 0;
  for (const Slot& slot : slots_) n += slot.delivered;
  return n;
}

std::size_t LearnedAdjustment::undelivered() const {
  std::size_t n = 0;
  for (const Slot& slot : slots_)
    for (std::uint64_t task : slot.won)
      if (!slot.bids.at(task).delivered) ++n;
  return n;
}

}  // namespace hac::fleet
