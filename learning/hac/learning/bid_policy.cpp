// phi_theta forward and hand-written backward passes (paper Eq. 4/5/9; GRU of Cho et al. 2014).
// Every buffer is an Eigen vector of fixed capacity on the stack, so evaluate(), forward() and
// backward() never touch the heap (tests/unit/learning checks this with a counting malloc).
#include "hac/learning/bid_policy.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <string>
#include <utility>

namespace hac::learning {
namespace {

using ConstMatrixMap = Eigen::Map<const Eigen::MatrixXd>;
using MatrixMap = Eigen::Map<Eigen::MatrixXd>;
using ConstVectorMap = Eigen::Map<const Eigen::VectorXd>;
using VectorMap = Eigen::Map<Eigen::VectorXd>;

constexpr double half_log_two_pi = 0.91893853320467274178;  // 0.5 * log(2 pi)

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

Error config_error(const std::string& what) {
  return Error{ErrorCode::invalid_config, "policy config: " + what};
}

std::expected<void, Error> check_int(const char* field, int value, int lo, int hi) {
  if (value >= lo && value <= hi) return {};
  return std::unexpected(config_error(std::string(field) + " = " + std::to_string(value) +
                                      " is out of range [" + std::to_string(lo) + ", " +
                                      std::to_string(hi) + "]"));
}

std::expected<void, Error> check_scale(const char* field, double value) {
  if (std::isfinite(value) && value > 0.0) return {};
  return std::unexpected(
      config_error(std::string(field) + " = " + number(value) + " must be finite and > 0"));
}

// tanh over a block, written so the compiler vectorises it (libm's scalar tanh is ~3x slower
// and costs most of an evaluation): tanh(x) = 1 - 2 / (1 + e^{2x}), with e^y by Cody-Waite
// reduction y = k ln2 + r, |r| <= ln2 / 2, a degree-11 Taylor polynomial and 2^k from the
// exponent bits. Absolute error < 1e-14 against std::tanh over the whole line; the same bits on
// every libm, since it calls none. The select-style clamps vectorise under -fno-trapping-math
// (set for this file in learning/CMakeLists.txt); without it the code is still correct.
void tanh_block(double* __restrict v, Eigen::Index n) noexcept {
  constexpr double log2e = 1.4426950408889634;
  constexpr double ln2_hi = 0.6931471803691238;  // ln 2 split so k * ln2_hi is exact
  constexpr double ln2_lo = 1.9082149292705877e-10;
  constexpr double shifter = 6755399441055744.0;  // 1.5 * 2^52: rounds k into the low bits
  constexpr std::uint64_t shifter_bits = 0x4338000000000000ULL;
  for (Eigen::Index i = 0; i < n; ++i) {
    double y = 2.0 * v[i];
    y = y < -700.0 ? -700.0 : y;  // e^{+-700} saturates tanh long before overflow
    y = y > 700.0 ? 700.0 : y;
    const double t = y * log2e + shifter;
    const double k = t - shifter;
    const double r = (y - k * ln2_hi) - k * ln2_lo;
    // e^r to degree 11 by Estrin's scheme (short dependency chains, unlike Horner's).
    const double r2 = r * r;
    const double r4 = r2 * r2;
    const double r8 = r4 * r4;
    const double b0 = (1.0 + r) + r2 * (1.0 / 2.0 + r * (1.0 / 6.0));
    const double b1 = (1.0 / 24.0 + r * (1.0 / 120.0)) + r2 * (1.0 / 720.0 + r * (1.0 / 5040.0));
    const double b2 =
        (1.0 / 40320.0 + r * (1.0 / 362880.0)) + r2 * (1.0 / 3628800.0 + r * (1.0 / 39916800.0));
    const double p = b0 + r4 * b1 + r8 * b2;
    const std::uint64_t scale_bits = (std::bit_cast<std::uint64_t>(t) - shifter_bits + 1023U) << 52;
    v[i] = 1.0 - 2.0 / (1.0 + p * std::bit_cast<double>(scale_bits));
  }
}

template <typename Vector>
void tanh_in_place(Vector& v) noexcept {
  tanh_block(v.data(), v.size());
}

// sigmoid(x) = (1 + tanh(x / 2)) / 2, so the GRU gates share the vectorised kernel.
template <typename Vector>
void sigmoid_in_place(Vector& v) noexcept {
  v *= 0.5;
  tanh_block(v.data(), v.size());
  v = (0.5 * v.array() + 0.5).matrix();
}

// y += W x for a column-major W [rows x cols]: for each block of 8 rows, 8 accumulators stay in
// registers while the columns stream past (one axpy per column, vectorised). At these sizes
// (rows <= 64) this beats Eigen's general GEMV, whose dispatch costs more than the arithmetic.
void multiply_add(const double* __restrict w, const double* __restrict x, int rows, int cols,
                  double* __restrict y) noexcept {
  constexpr int block = 8;
  int r0 = 0;
  for (; r0 + block <= rows; r0 += block) {
    double acc[block];
    for (int k = 0; k < block; ++k) acc[k] = y[r0 + k];
    for (int c = 0; c < cols; ++c) {
      const double xc = x[c];
      const double* __restrict column = w + static_cast<std::ptrdiff_t>(c) * rows + r0;
      for (int k = 0; k < block; ++k) acc[k] += column[k] * xc;
    }
    for (int k = 0; k < block; ++k) y[r0 + k] = acc[k];
  }
  for (int c = 0; c < cols && r0 < rows; ++c) {
    const double xc = x[c];
    const double* __restrict column = w + static_cast<std::ptrdiff_t>(c) * rows;
    for (int r = r0; r < rows; ++r) y[r] += column[r] * xc;
  }
}

}  // namespace

StateVector BidState::as_vector() const noexcept {
  StateVector s;
  s << distance, speed, battery, queued_tasks, priority, congestion;
  return s;
}

std::expected<void, Error> validate(const PolicyConfig& c) {
  if (auto ok = check_int("gru_hidden", c.gru_hidden, 1, max_gru_hidden); !ok) return ok;
  if (auto ok = check_int("mlp_hidden", c.mlp_hidden, 1, max_mlp_hidden); !ok) return ok;
  if (auto ok = check_int("mlp_layers", c.mlp_layers, 1, max_mlp_layers); !ok) return ok;
  const std::pair<const char*, double> scales[] = {
      {"state_scales.distance", c.state_scales.distance},
      {"state_scales.speed", c.state_scales.speed},
      {"state_scales.battery", c.state_scales.battery},
      {"state_scales.queued_tasks", c.state_scales.queued_tasks},
      {"state_scales.priority", c.state_scales.priority},
      {"state_scales.congestion", c.state_scales.congestion},
      {"outcome_scales.completion_ratio", c.outcome_scales.completion_ratio},
      {"outcome_scales.energy", c.outcome_scales.energy},
      {"input_clip", c.input_clip},
  };
  for (const auto& [field, value] : scales) {
    if (auto ok = check_scale(field, value); !ok) return ok;
  }
  if (!std::isfinite(c.log_std_min) || !std::isfinite(c.log_std_max) ||
      !(c.log_std_min < c.log_std_max)) {
    return std::unexpected(config_error("log_std_min = " + number(c.log_std_min) +
                                        " must be < log_std_max = " + number(c.log_std_max)));
  }
  if (!(c.initial_log_std >= c.log_std_min && c.initial_log_std <= c.log_std_max)) {
    return std::unexpected(config_error("initial_log_std = " + number(c.initial_log_std) +
                                        " is outside [log_std_min, log_std_max]"));
  }
  return {};
}

std::size_t parameter_count(const PolicyConfig& c) noexcept {
  const auto h = static_cast<std::size_t>(c.gru_hidden);
  const auto m = static_cast<std::size_t>(c.mlp_hidden);
  const auto layers = static_cast<std::size_t>(c.mlp_layers);
  const std::size_t gru = 3 * (h * outcome_dim + h * h + h);
  const std::size_t tower = (m * (state_dim + h) + m) + (layers - 1) * (m * m + m) + (m + 1);
  return gru + tower + 1 + tower;
}

BidPolicy::BidPolicy(const PolicyConfig& config, Eigen::VectorXd parameters)
    : config_(config), params_(std::move(parameters)) {
  std::size_t cursor = 0;
  const int h = config_.gru_hidden;
  const int m = config_.mlp_hidden;
  auto dense = [&cursor](int rows, int cols) {
    Dense d;
    d.rows = rows;
    d.cols = cols;
    d.weights = cursor;
    d.bias = cursor + static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
    cursor = d.bias + static_cast<std::size_t>(rows);
    return d;
  };
  gru_.hidden = h;
  for (int gate = 0; gate < 3; ++gate) {
    Dense d;
    d.rows = h;
    d.cols = outcome_dim;
    d.weights = cursor;
    gru_.recurrent[gate] = cursor + static_cast<std::size_t>(h) * outcome_dim;
    d.bias = gru_.recurrent[gate] + static_cast<std::size_t>(h) * static_cast<std::size_t>(h);
    cursor = d.bias + static_cast<std::size_t>(h);
    gru_.input[gate] = d;
  }
  auto tower = [&](Tower& t) {
    t.layers = config_.mlp_layers;
    for (int l = 0; l < t.layers; ++l) t.hidden[l] = dense(m, l == 0 ? state_dim + h : m);
    t.output = dense(1, m);
  };
  tower(actor_);
  log_std_offset_ = cursor++;
  tower(critic_);
}

std::expected<BidPolicy, Error> BidPolicy::create(const PolicyConfig& config, std::uint64_t seed) {
  if (auto ok = validate(config); !ok) return std::unexpected(ok.error());
  BidPolicy policy(
      config, Eigen::VectorXd::Zero(static_cast<Eigen::Index>(learning::parameter_count(config))));
  Rng rng(seed);
  double* p = policy.params_.data();
  const int h = config.gru_hidden;
  const double gru_bound = 1.0 / std::sqrt(static_cast<double>(h));
  for (int gate = 0; gate < 3; ++gate) {
    const Dense& d = policy.gru_.input[gate];
    for (std::size_t i = d.weights; i < d.bias; ++i) p[i] = rng.uniform(-gru_bound, gru_bound);
  }
  auto init_tower = [&](const Tower& t) {
    for (int l = 0; l < t.layers; ++l) {
      const Dense& d = t.hidden[l];
      const double scale = 1.0 / std::sqrt(static_cast<double>(d.cols));
      for (std::size_t i = d.weights; i < d.bias; ++i) p[i] = scale * rng.normal();
    }
    if (!config.zero_output_init) {
      for (std::size_t i = t.output.weights; i < t.output.bias; ++i) p[i] = 0.01 * rng.normal();
    }
  };
  init_tower(policy.actor_);
  init_tower(policy.critic_);
  p[policy.log_std_offset_] = config.initial_log_std;
  return policy;
}

std::expected<BidPolicy, Error> BidPolicy::from_parameters(const PolicyConfig& config,
                                                           Eigen::VectorXd parameters) {
  if (auto ok = validate(config); !ok) return std::unexpected(ok.error());
  const std::size_t expected = learning::parameter_count(config);
  if (static_cast<std::size_t>(parameters.size()) != expected) {
    return std::unexpected(Error{ErrorCode::parameter_count_mismatch,
                                 "parameter count " + std::to_string(parameters.size()) +
                                     " does not match config (expected " +
                                     std::to_string(expected) + ")"});
  }
  return BidPolicy(config, std::move(parameters));
}

Eigen::Map<Eigen::VectorXd> BidPolicy::mutable_parameters() noexcept {
  return {params_.data(), params_.size()};
}

std::expected<void, Error> BidPolicy::set_parameters(const Eigen::VectorXd& parameters) {
  if (parameters.size() != params_.size()) {
    return std::unexpected(Error{ErrorCode::invalid_argument,
                                 "set_parameters: got " + std::to_string(parameters.size()) +
                                     " parameters, the policy has " +
                                     std::to_string(params_.size())});
  }
  params_ = parameters;
  return {};
}

ParameterRange BidPolicy::behaviour_parameters() const noexcept {
  return ParameterRange{0, log_std_offset_};
}

OutcomeMemory BidPolicy::initial_memory() const {
  OutcomeMemory memory;
  memory.hidden = HiddenVector::Zero(gru_.hidden);
  memory.previous = HiddenVector::Zero(gru_.hidden);
  return memory;
}

StateVector BidPolicy::normalise_state(const StateVector& raw) const noexcept {
  const StateScales& s = config_.state_scales;
  StateVector scale;
  scale << s.distance, s.speed, s.battery, s.queued_tasks, s.priority, s.congestion;
  const double clip = config_.input_clip;
  return raw.cwiseQuotient(scale).cwiseMax(-clip).cwiseMin(clip);
}

OutcomeVector BidPolicy::normalise_outcome(const TaskOutcome& outcome) const noexcept {
  const double clip = config_.input_clip;
  OutcomeVector o;
  o << outcome.completion_ratio / config_.outcome_scales.completion_ratio,
      outcome.energy / config_.outcome_scales.energy, outcome.deadlock ? 1.0 : 0.0;
  return o.cwiseMax(-clip).cwiseMin(clip);
}

void BidPolicy::update_memory(OutcomeMemory& memory, const TaskOutcome& outcome) const noexcept {
  if (memory.hidden.size() != gru_.hidden) memory = initial_memory();  // default-constructed
  memory.previous = memory.hidden;
  memory.input = normalise_outcome(outcome);
  gru_step(memory.previous, memory.input, memory.hidden, nullptr);
  memory.has_step = true;
}

void BidPolicy::gru_step(const HiddenVector& previous, const OutcomeVector& input,
                         HiddenVector& next, ForwardCache* cache) const noexcept {
  const int h = gru_.hidden;
  const double* p = params_.data();
  auto gate = [&](int g, const HiddenVector& recurrent_input, HiddenVector& out) {
    const Dense& d = gru_.input[g];
    out = ConstVectorMap(p + d.bias, h);
    multiply_add(p + d.weights, input.data(), h, outcome_dim, out.data());
    multiply_add(p + gru_.recurrent[g], recurrent_input.data(), h, h, out.data());
  };
  HiddenVector reset, update, candidate;
  gate(0, previous, reset);
  sigmoid_in_place(reset);
  gate(1, previous, update);
  sigmoid_in_place(update);
  const HiddenVector reset_hidden = reset.cwiseProduct(previous);
  gate(2, reset_hidden, candidate);
  tanh_in_place(candidate);
  next = (update.array() * previous.array() + (1.0 - update.array()) * candidate.array()).matrix();
  if (cache != nullptr) {
    cache->gru_previous = previous;
    cache->gru_input = input;
    cache->gru_reset = reset;
    cache->gru_update = update;
    cache->gru_candidate = candidate;
    cache->gru_reset_hidden = reset_hidden;
  }
}

void BidPolicy::fill_input(const StateVector& raw_state, const HiddenVector& hidden,
                           ForwardCache::Input& input) const noexcept {
  input.resize(state_dim + gru_.hidden);
  input.head<state_dim>() = normalise_state(raw_state);
  if (hidden.size() == gru_.hidden) {
    input.tail(gru_.hidden) = hidden;
  } else {
    input.tail(gru_.hidden).setZero();  // a default-constructed memory is the initial one
  }
}

double BidPolicy::tower_forward(
    const Tower& tower, const ForwardCache::Input& input,
    std::array<ForwardCache::Layer, max_mlp_layers>& layers) const noexcept {
  const double* p = params_.data();
  for (int l = 0; l < tower.layers; ++l) {
    const Dense& d = tower.hidden[l];
    ForwardCache::Layer& y = layers[l];
    y = ConstVectorMap(p + d.bias, d.rows);
    multiply_add(p + d.weights, l == 0 ? input.data() : layers[l - 1].data(), d.rows, d.cols,
                 y.data());
    tanh_in_place(y);
  }
  const Dense& out = tower.output;
  const double* top = layers[tower.layers - 1].data();
  double sum = p[out.bias];
  for (int c = 0; c < out.cols; ++c) sum += p[out.weights + static_cast<std::size_t>(c)] * top[c];
  return sum;
}

void BidPolicy::tower_backward(const Tower& tower, const ForwardCache::Input& input,
                               const std::array<ForwardCache::Layer, max_mlp_layers>& layers,
                               double d_out, double* gradient,
                               ForwardCache::Input& d_input) const noexcept {
  const double* p = params_.data();
  const Dense& out = tower.output;
  const int top = tower.layers - 1;
  VectorMap(gradient + out.weights, out.cols) += d_out * layers[top];
  gradient[out.bias] += d_out;
  ForwardCache::Layer delta = d_out * ConstVectorMap(p + out.weights, out.cols);  // dL/dy_top
  for (int l = top; l >= 0; --l) {
    const Dense& d = tower.hidden[l];
    delta.array() *= 1.0 - layers[l].array().square();  // through tanh: dL/da_l
    const ConstMatrixMap w(p + d.weights, d.rows, d.cols);
    MatrixMap d_w(gradient + d.weights, d.rows, d.cols);
    VectorMap(gradient + d.bias, d.rows) += delta;
    if (l == 0) {
      d_w.noalias() += delta * input.transpose();
      d_input.resize(d.cols);
      d_input.noalias() = w.transpose() * delta;
    } else {
      d_w.noalias() += delta * layers[l - 1].transpose();
      ForwardCache::Layer below(d.cols);
      below.noalias() = w.transpose() * delta;
      delta = below;
    }
  }
}

double BidPolicy::clamp_log_std(double raw) const noexcept {
  return std::clamp(raw, config_.log_std_min, config_.log_std_max);
}

PolicyOutput BidPolicy::evaluate(const StateVector& raw_state,
                                 const OutcomeMemory& memory) const noexcept {
  ForwardCache::Input input;
  std::array<ForwardCache::Layer, max_mlp_layers> scratch;
  fill_input(raw_state, memory.hidden, input);
  PolicyOutput out;
  out.mean = tower_forward(actor_, input, scratch);
  out.log_std = clamp_log_std(params_[static_cast<Eigen::Index>(log_std_offset_)]);
  out.value = tower_forward(critic_, input, scratch);
  return out;
}

double BidPolicy::adjustment(const StateVector& raw_state,
                             const OutcomeMemory& memory) const noexcept {
  ForwardCache::Input input;
  std::array<ForwardCache::Layer, max_mlp_layers> scratch;
  fill_input(raw_state, memory.hidden, input);
  return tower_forward(actor_, input, scratch);
}

PolicySample BidPolicy::sample(const StateVector& raw_state, const OutcomeMemory& memory,
                               Rng& rng) const noexcept {
  PolicySample s;
  s.output = evaluate(raw_state, memory);
  s.action = s.output.mean + std::exp(s.output.log_std) * rng.normal();
  s.log_prob = log_prob(s.output, s.action);
  return s;
}

double BidPolicy::log_prob(const PolicyOutput& output, double action) noexcept {
  const double z = (action - output.mean) * std::exp(-output.log_std);
  return -0.5 * z * z - output.log_std - half_log_two_pi;
}

double BidPolicy::entropy(double log_std) noexcept {
  return 0.5 + half_log_two_pi + log_std;
}

PolicyOutput BidPolicy::forward(const StateVector& raw_state, const OutcomeMemory& memory,
                                ForwardCache& cache) const noexcept {
  cache.has_gru_step = memory.has_step && memory.previous.size() == gru_.hidden;
  if (cache.has_gru_step) {
    HiddenVector hidden;
    gru_step(memory.previous, memory.input, hidden, &cache);
    fill_input(raw_state, hidden, cache.input);
  } else {
    fill_input(raw_state, memory.hidden, cache.input);
  }
  PolicyOutput out;
  out.mean = tower_forward(actor_, cache.input, cache.actor);
  cache.raw_log_std = params_[static_cast<Eigen::Index>(log_std_offset_)];
  out.log_std = clamp_log_std(cache.raw_log_std);
  out.value = tower_forward(critic_, cache.input, cache.critic);
  return out;
}

void BidPolicy::backward(const ForwardCache& cache, const OutputGradient& upstream,
                         Eigen::Ref<Eigen::VectorXd> gradient) const noexcept {
  double* g = gradient.data();
  const double* p = params_.data();
  ForwardCache::Input d_actor, d_critic;
  tower_backward(actor_, cache.input, cache.actor, upstream.mean, g, d_actor);
  g[log_std_offset_] += upstream.log_std;
  tower_backward(critic_, cache.input, cache.critic, upstream.value, g, d_critic);
  if (!cache.has_gru_step) return;

  // One GRU step, h' = z.h + (1 - z).n with n = tanh(W_n o + U_n (r.h) + b_n).
  const int h = gru_.hidden;
  const HiddenVector d_next = d_actor.tail(h) + d_critic.tail(h);
  const auto& prev = cache.gru_previous.array();
  const auto& r = cache.gru_reset.array();
  const auto& z = cache.gru_update.array();
  const auto& n = cache.gru_candidate.array();
  const HiddenVector d_cand_pre =
      (d_next.array() * (1.0 - z) * (1.0 - n.square())).matrix();  // dL/d(pre-tanh n)
  const HiddenVector d_update_pre = (d_next.array() * (prev - n) * z * (1.0 - z)).matrix();
  HiddenVector d_reset_hidden(h);
  d_reset_hidden.noalias() = ConstMatrixMap(p + gru_.recurrent[2], h, h).transpose() * d_cand_pre;
  const HiddenVector d_reset_pre = (d_reset_hidden.array() * prev * r * (1.0 - r)).matrix();

  auto accumulate = [&](int gate, const HiddenVector& d_pre, const HiddenVector& recurrent_input) {
    const Dense& d = gru_.input[gate];
    MatrixMap(g + d.weights, h, outcome_dim).noalias() += d_pre * cache.gru_input.transpose();
    MatrixMap(g + gru_.recurrent[gate], h, h).noalias() += d_pre * recurrent_input.transpose();
    VectorMap(g + d.bias, h) += d_pre;
  };
  accumulate(0, d_reset_pre, cache.gru_previous);
  accumulate(1, d_update_pre, cache.gru_previous);
  accumulate(2, d_cand_pre, cache.gru_reset_hidden);
}

}  // namespace hac::learning
