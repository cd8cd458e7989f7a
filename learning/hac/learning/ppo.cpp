// PPO (Schulman et al. 2017, Eq. 7 and 9) with GAE (Schulman et al. 2016, Eq. 16).
#include "hac/learning/ppo.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>
#include <utility>

namespace hac::learning {
namespace {

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

Error ppo_config_error(const std::string& what) {
  return Error{ErrorCode::invalid_config, "ppo config: " + what};
}

}  // namespace

AdvantageEstimate compute_gae(const Trajectory& trajectory, double gamma, double lambda) {
  const std::size_t n = trajectory.steps.size();
  AdvantageEstimate out;
  out.advantages.assign(n, 0.0);
  out.targets.assign(n, 0.0);
  double next_advantage = 0.0;
  double next_value = trajectory.bootstrap_value;
  for (std::size_t k = n; k-- > 0;) {
    const Transition& t = trajectory.steps[k];
    const double live = t.done ? 0.0 : 1.0;
    const double delta = t.reward + gamma * next_value * live - t.value;
    const double advantage = delta + gamma * lambda * live * next_advantage;
    out.advantages[k] = advantage;
    out.targets[k] = advantage + t.value;
    next_advantage = advantage;
    next_value = t.value;
  }
  return out;
}

void RolloutBuffer::add(Trajectory trajectory) {
  if (trajectory.steps.empty()) return;
  transitions_ += trajectory.steps.size();
  trajectories_.push_back(std::move(trajectory));
}

void RolloutBuffer::clear() noexcept {
  trajectories_.clear();
  transitions_ = 0;
}

double RolloutBuffer::mean_reward() const noexcept {
  if (transitions_ == 0) return 0.0;
  double sum = 0.0;
  for (const auto& trajectory : trajectories_) {
    for (const auto& step : trajectory.steps) sum += step.reward;
  }
  return sum / static_cast<double>(transitions_);
}

std::expected<void, Error> validate(const PpoConfig& c) {
  auto in_open_unit = [](double x) { return x > 0.0 && x < 1.0; };
  if (!in_open_unit(c.clip_epsilon))
    return std::unexpected(
        ppo_config_error("clip_epsilon = " + number(c.clip_epsilon) + " must be in (0, 1)"));
  if (!(c.gamma >= 0.0 && c.gamma <= 1.0))
    return std::unexpected(ppo_config_error("gamma = " + number(c.gamma) + " must be in [0, 1]"));
  if (!(c.gae_lambda >= 0.0 && c.gae_lambda <= 1.0))
    return std::unexpected(
        ppo_config_error("gae_lambda = " + number(c.gae_lambda) + " must be in [0, 1]"));
  if (c.epochs < 1)
    return std::unexpected(
        ppo_config_error("epochs = " + std::to_string(c.epochs) + " must be >= 1"));
  if (c.minibatch_size < 1) return std::unexpected(ppo_config_error("minibatch_size must be >= 1"));
  if (!(std::isfinite(c.learning_rate) && c.learning_rate >= 0.0))
    return std::unexpected(ppo_config_error("learning_rate = " + number(c.learning_rate) +
                                            " must be finite and >= 0"));
  if (!(c.adam_beta1 >= 0.0 && c.adam_beta1 < 1.0) || !(c.adam_beta2 >= 0.0 && c.adam_beta2 < 1.0))
    return std::unexpected(ppo_config_error("adam_beta1 and adam_beta2 must be in [0, 1)"));
  if (!(c.adam_epsilon > 0.0)) return std::unexpected(ppo_config_error("adam_epsilon must be > 0"));
  if (!(c.value_coef >= 0.0) || !(c.entropy_coef >= 0.0))
    return std::unexpected(ppo_config_error("value_coef and entropy_coef must be >= 0"));
  if (!std::isfinite(c.max_grad_norm))
    return std::unexpected(ppo_config_error("max_grad_norm must be finite"));
  if (c.clip_value_loss && !(c.value_clip > 0.0))
    return std::unexpected(
        ppo_config_error("value_clip = " + number(c.value_clip) + " must be > 0"));
  if (!(c.target_kl >= 0.0))
    return std::unexpected(
        ppo_config_error("target_kl = " + number(c.target_kl) + " must be >= 0"));
  return {};
}

PpoLoss ppo_loss(const BidPolicy& policy, std::span<const PpoSample> samples,
                 std::span<const std::size_t> indices, const PpoConfig& config,
                 Eigen::Ref<Eigen::VectorXd> gradient) {
  PpoLoss loss;
  const std::size_t n = indices.size();
  if (n == 0) return loss;

  double adv_mean = 0.0;
  double adv_scale = 1.0;
  if (config.normalise_advantages && n > 1) {
    for (std::size_t i : indices) adv_mean += samples[i].advantage;
    adv_mean /= static_cast<double>(n);
    double var = 0.0;
    for (std::size_t i : indices) {
      const double d = samples[i].advantage - adv_mean;
      var += d * d;
    }
    var /= static_cast<double>(n);
    adv_scale = 1.0 / (std::sqrt(var) + 1e-8);
  }

  const double eps = config.clip_epsilon;
  const double inv_n = 1.0 / static_cast<double>(n);
  std::size_t clipped = 0;
  ForwardCache cache;
  for (std::size_t i : indices) {
    const PpoSample& s = samples[i];
    const Transition& t = s.transition;
    const PolicyOutput out = policy.forward(t.state, t.memory, cache);

    // Clipped surrogate, Schulman 2017 Eq. 7 (negated: we minimise).
    const double advantage = (s.advantage - adv_mean) * adv_scale;
    const double log_prob = BidPolicy::log_prob(out, t.action);
    const double log_ratio = log_prob - t.log_prob;
    const double ratio = std::exp(log_ratio);
    const double unclipped = ratio * advantage;
    const double clipped_term = std::clamp(ratio, 1.0 - eps, 1.0 + eps) * advantage;
    loss.policy += -std::min(unclipped, clipped_term);
    // The min takes the unclipped branch (and its gradient) unless the ratio left the trust
    // region in the direction the advantage favours.
    const double d_policy_d_logp = unclipped <= clipped_term ? -advantage * ratio : 0.0;
    if (std::abs(ratio - 1.0) > eps) ++clipped;
    loss.approx_kl += (ratio - 1.0) - log_ratio;

    // Value loss (optionally clipped around V_old, as in OpenAI baselines' ppo2).
    double value_loss = 0.0;
    double d_value = 0.0;
    const double error = out.value - s.target;
    if (config.clip_value_loss) {
      const double delta = std::clamp(out.value - t.value, -config.value_clip, config.value_clip);
      const double clipped_error = t.value + delta - s.target;
      if (error * error >= clipped_error * clipped_error) {
        value_loss = 0.5 * error * error;
        d_value = error;
      } else {
        value_loss = 0.5 * clipped_error * clipped_error;
        const bool inside = std::abs(out.value - t.value) < config.value_clip;
        d_value = inside ? clipped_error : 0.0;
      }
    } else {
      value_loss = 0.5 * error * error;
      d_value = error;
    }
    loss.value += value_loss;
    loss.entropy += BidPolicy::entropy(out.log_std);

    // d log N(a; mu, sigma) / d mu = (a - mu) / sigma^2, / d log_sigma = z^2 - 1.
    const double inv_sigma = std::exp(-out.log_std);
    const double z = (t.action - out.mean) * inv_sigma;
    OutputGradient up;
    up.mean = inv_n * d_policy_d_logp * z * inv_sigma;
    up.log_std = inv_n * (d_policy_d_logp * (z * z - 1.0) - config.entropy_coef);
    up.value = inv_n * config.value_coef * d_value;
    policy.backward(cache, up, gradient);
  }
  loss.policy *= inv_n;
  loss.value *= inv_n;
  loss.entropy *= inv_n;
  loss.approx_kl *= inv_n;
  loss.clip_fraction = static_cast<double>(clipped) * inv_n;
  loss.total = loss.policy + config.value_coef * loss.value - config.entropy_coef * loss.entropy;
  return loss;
}

PpoTrainer::PpoTrainer(const PpoConfig& config, std::size_t parameter_count)
    : config_(config),
      adam_(parameter_count, AdamConfig{config.learning_rate, config.adam_beta1, config.adam_beta2,
                                        config.adam_epsilon}),
      rng_(config.seed) {}

std::expected<PpoTrainer, Error> PpoTrainer::create(const PpoConfig& config,
                                                    std::size_t parameter_count) {
  if (auto ok = validate(config); !ok) return std::unexpected(ok.error());
  if (parameter_count == 0) {
    return std::unexpected(Error{ErrorCode::invalid_argument, "ppo: parameter_count is 0"});
  }
  return PpoTrainer(config, parameter_count);
}

void PpoTrainer::set_learning_rate(double learning_rate) noexcept {
  config_.learning_rate = learning_rate;
  adam_.set_learning_rate(learning_rate);
}

std::expected<PpoStats, Error> PpoTrainer::update(BidPolicy& policy, const RolloutBuffer& buffer) {
  if (policy.parameter_count() != adam_.size()) {
    return std::unexpected(Error{ErrorCode::invalid_argument,
                                 "ppo: policy has " + std::to_string(policy.parameter_count()) +
                                     " parameters, the trainer was made for " +
                                     std::to_string(adam_.size())});
  }
  if (buffer.empty()) {
    return std::unexpected(Error{ErrorCode::invalid_argument, "ppo: empty rollout buffer"});
  }

  // Flatten the trajectories with their GAE advantages, checking that they fit the policy.
  std::vector<PpoSample> samples;
  samples.reserve(buffer.size());
  const auto hidden = static_cast<Eigen::Index>(policy.config().gru_hidden);
  for (std::size_t k = 0; k < buffer.trajectories().size(); ++k) {
    const Trajectory& trajectory = buffer.trajectories()[k];
    const AdvantageEstimate gae = compute_gae(trajectory, config_.gamma, config_.gae_lambda);
    for (std::size_t i = 0; i < trajectory.steps.size(); ++i) {
      const Transition& t = trajectory.steps[i];
      const bool initial = t.memory.hidden.size() == 0 && !t.memory.has_step;  // default memory
      const bool memory_fits =
          initial || (t.memory.hidden.size() == hidden &&
                      (!t.memory.has_step || t.memory.previous.size() == hidden));
      if (!memory_fits) {
        return std::unexpected(
            Error{ErrorCode::invalid_argument,
                  "ppo: trajectory " + std::to_string(k) + " step " + std::to_string(i) +
                      ": memory size " + std::to_string(t.memory.hidden.size()) +
                      " does not match the policy's GRU (" + std::to_string(hidden) + ")"});
      }
      if (!std::isfinite(gae.advantages[i]) || !std::isfinite(t.log_prob) || !t.state.allFinite()) {
        return std::unexpected(
            Error{ErrorCode::invalid_argument, "ppo: trajectory " + std::to_string(k) + " step " +
                                                   std::to_string(i) + " has a non-finite value"});
      }
      samples.push_back(PpoSample{t, gae.advantages[i], gae.targets[i]});
    }
  }

  PpoStats stats;
  stats.samples = samples.size();
  stats.mean_reward = buffer.mean_reward();
  {
    double mean = 0.0;
    for (const auto& s : samples) mean += s.target;
    mean /= static_cast<double>(samples.size());
    double var_target = 0.0;
    double var_residual = 0.0;
    double mean_residual = 0.0;
    for (const auto& s : samples) mean_residual += s.target - s.transition.value;
    mean_residual /= static_cast<double>(samples.size());
    for (const auto& s : samples) {
      var_target += (s.target - mean) * (s.target - mean);
      const double r = s.target - s.transition.value - mean_residual;
      var_residual += r * r;
    }
    stats.explained_variance = var_target > 0.0 ? 1.0 - var_residual / var_target : 0.0;
  }

  std::vector<std::size_t> order(samples.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  Eigen::VectorXd gradient(static_cast<Eigen::Index>(policy.parameter_count()));
  const auto log_std_index = static_cast<Eigen::Index>(policy.log_std_index());
  const double log_std_min = policy.config().log_std_min;
  const double log_std_max = policy.config().log_std_max;
  double sample_weight = 0.0;

  for (int epoch = 0; epoch < config_.epochs && !stats.early_stopped; ++epoch) {
    ++stats.epochs;
    rng_.shuffle(order);
    for (std::size_t start = 0; start < order.size(); start += config_.minibatch_size) {
      const std::size_t count = std::min(config_.minibatch_size, order.size() - start);
      const std::span<const std::size_t> batch(order.data() + start, count);
      gradient.setZero();
      const PpoLoss loss = ppo_loss(policy, samples, batch, config_, gradient);
      // Statistics cover every evaluated minibatch, including one that stops the update.
      const auto w = static_cast<double>(count);
      stats.policy_loss += w * loss.policy;
      stats.value_loss += w * loss.value;
      stats.entropy += w * loss.entropy;
      stats.approx_kl += w * loss.approx_kl;
      stats.clip_fraction += w * loss.clip_fraction;
      sample_weight += w;
      if (config_.target_kl > 0.0 && loss.approx_kl > 1.5 * config_.target_kl) {
        stats.early_stopped = true;
        break;
      }
      const double norm = gradient.norm();
      if (config_.max_grad_norm > 0.0 && norm > config_.max_grad_norm) {
        gradient *= config_.max_grad_norm / norm;
      }
      adam_.step(policy.mutable_parameters(), gradient);
      auto params = policy.mutable_parameters();
      params[log_std_index] = std::clamp(params[log_std_index], log_std_min, log_std_max);
      stats.grad_norm += norm;
      ++stats.minibatches;
    }
  }
  if (sample_weight > 0.0) {
    stats.policy_loss /= sample_weight;
    stats.value_loss /= sample_weight;
    stats.entropy /= sample_weight;
    stats.approx_kl /= sample_weight;
    stats.clip_fraction /= sample_weight;
    if (stats.minibatches > 0) stats.grad_norm /= static_cast<double>(stats.minibatches);
  }
  return stats;
}

}  // namespace hac::learning
