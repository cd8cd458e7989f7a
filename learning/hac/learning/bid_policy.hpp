// phi_theta, the learned bid adjustment of HAC-FRL (paper Eq. 4/9 term phi_theta(s), Eq. 5, the
// sign behaviour of Eq. 8): a Gaussian policy over the adjustment plus a value estimate, over the
// bid state s = [D_ij, V_i, B_i, Q_i, P_j, C_i] and a short recurrent memory of the robot's own
// recent task outcomes (the "recurrent" of Fine-tuned Recurrent Learning).
//
// Network (double precision, written against Eigen; tanh towers, sigmoid/tanh GRU):
//
//   memory   h_t = GRU(h_{t-1}, o_{t-1})   once per completed task (Cho et al. 2014, Eq. 5-8:
//            r = sig(W_r o + U_r h + b_r), z = sig(W_z o + U_z h + b_z),
//            n = tanh(W_n o + U_n (r . h) + b_n), h' = z . h + (1 - z) . n)
//   input    x = [normalise(s); h_t]                               (6 + H)
//   actor    x -> tanh(M) x layers -> mean                         phi_theta(s) = mean
//   log_std  one state-independent parameter (clamped to [log_std_min, log_std_max])
//   critic   x -> tanh(M) x layers -> value                        separate tower, same shape
//
// References: K. Cho et al. 2014, "Learning Phrase Representations using RNN Encoder-Decoder for
// Statistical Machine Translation" (GRU); J. Schulman et al. 2017, "Proximal Policy Optimization
// Algorithms" (Gaussian policy with state-independent log-std, separate value function).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <expected>

#include "hac/learning/error.hpp"
#include "hac/learning/rng.hpp"

namespace hac::learning {

inline constexpr int state_dim = 6;        ///< s = [D_ij, V_i, B_i, Q_i, P_j, C_i]
inline constexpr int outcome_dim = 3;      ///< o = [completion ratio, energy, deadlock flag]
inline constexpr int max_gru_hidden = 32;  ///< upper bound of PolicyConfig::gru_hidden
inline constexpr int max_mlp_hidden = 64;  ///< upper bound of PolicyConfig::mlp_hidden
inline constexpr int max_mlp_layers = 4;   ///< upper bound of PolicyConfig::mlp_layers

/// Raw (unnormalised) bid state, in the order of the paper: [D, V, B, Q, P, C].
using StateVector = Eigen::Matrix<double, state_dim, 1>;
/// Normalised task outcome fed to the GRU.
using OutcomeVector = Eigen::Matrix<double, outcome_dim, 1>;
/// GRU hidden state; fixed capacity, so copies and evaluations never allocate.
using HiddenVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, max_gru_hidden, 1>;

/// The bid state of robot i for task j in physical units (paper Sec. 3, s_{i,j,t}).
struct BidState {
  double distance = 0.0;      ///< D_ij, metres (path or straight-line, as the caller bids)
  double speed = 0.0;         ///< V_i, metres per second
  double battery = 1.0;       ///< B_i, fraction in [0, 1]
  double queued_tasks = 0.0;  ///< Q_i, tasks already queued on the robot
  double priority = 0.5;      ///< P_j in (0, 1]
  double congestion = 0.0;    ///< C_i, robots within the bidding radius
  /// The state as the vector evaluate() takes.
  StateVector as_vector() const noexcept;
};

/// What a robot learns when it finishes a task; fed to the GRU by update_memory().
struct TaskOutcome {
  double completion_ratio = 1.0;  ///< actual / estimated completion time (1 = as bid)
  double energy = 0.0;            ///< energy consumed by the task (caller's unit, see scales)
  bool deadlock = false;          ///< the task was involved in a deadlock
};

/// Fixed normalisation scales: feature k enters the network as clamp(raw_k / scale_k, +-clip).
/// Defaults suit a ~50 m warehouse; set `distance` to the map diameter and `congestion` to C_max.
struct StateScales {
  double distance = 50.0;     ///< map diameter, metres
  double speed = 2.0;         ///< fastest robot, metres per second
  double battery = 1.0;       ///< battery is already a fraction
  double queued_tasks = 5.0;  ///< a long queue
  double priority = 1.0;      ///< priority is already in (0, 1]
  double congestion = 10.0;   ///< C_max
};

/// Normalisation of task outcomes, as for StateScales; the deadlock flag enters as 0 or 1.
struct OutcomeScales {
  double completion_ratio = 2.0;  ///< a task taking twice its estimate maps to 1
  double energy = 1.0;            ///< a typical per-task energy in the caller's unit
};

/// Shape and normalisation of phi_theta. Saved in the weights file together with the parameters.
struct PolicyConfig {
  int gru_hidden = 8;   ///< H, in [1, max_gru_hidden]
  int mlp_hidden = 16;  ///< M, width of every hidden layer of each tower, in [1, max_mlp_hidden]
  int mlp_layers = 2;   ///< hidden layers per tower, in [1, max_mlp_layers]
  StateScales state_scales{};
  OutcomeScales outcome_scales{};
  double input_clip = 5.0;        ///< normalised inputs are clamped to +-input_clip
  double initial_log_std = -1.0;  ///< log sigma of a fresh policy (sigma ~ 0.37)
  double log_std_min = -5.0;      ///< lower clamp of log sigma
  double log_std_max = 1.0;       ///< upper clamp of log sigma
  bool zero_output_init = true;   ///< zero output layers: fresh phi = 0, value = 0
};

/// Checks every field of `config`; the message names the first field out of range.
std::expected<void, Error> validate(const PolicyConfig& config);
/// Number of scalar parameters of a policy with this shape (config assumed valid).
std::size_t parameter_count(const PolicyConfig& config) noexcept;

/// A robot's outcome memory. `hidden` is what evaluate() reads. `previous` and `input` are what
/// produced it, so training can backpropagate through that last GRU step (see BidPolicy::forward).
/// A default-constructed memory (empty vectors) behaves as BidPolicy::initial_memory().
struct OutcomeMemory {
  HiddenVector hidden;    ///< h_t, after the last completed task (zeros before the first)
  HiddenVector previous;  ///< h_{t-1}
  OutcomeVector input = OutcomeVector::Zero();  ///< normalised o_{t-1}
  bool has_step = false;                        ///< false until the first update_memory()
};

/// The policy's answer for one bid.
struct PolicyOutput {
  double mean = 0.0;     ///< phi_theta(s): the deterministic bid adjustment
  double log_std = 0.0;  ///< log sigma of the Gaussian over the adjustment
  double value = 0.0;    ///< V(s): the critic's estimate of the return
};

/// A stochastic adjustment drawn during training rollouts.
struct PolicySample {
  double action = 0.0;    ///< the adjustment to add to the bid
  double log_prob = 0.0;  ///< log pi(action | s, h) under the sampling policy
  PolicyOutput output;    ///< mean, log-std and value it was drawn from
};

/// Derivative of a scalar loss with respect to each output of one evaluation.
struct OutputGradient {
  double mean = 0.0;
  double log_std = 0.0;
  double value = 0.0;
};

/// A contiguous block of the flat parameter vector.
struct ParameterRange {
  std::size_t offset = 0;
  std::size_t count = 0;
};

/// Activations of one forward pass, kept for backward(). Fixed capacity (~6 KB): lives on the
/// stack.
struct ForwardCache {
  using Layer = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, max_mlp_hidden, 1>;
  using Input = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, state_dim + max_gru_hidden, 1>;
  Input input;                               ///< [normalised s; h_t]
  std::array<Layer, max_mlp_layers> actor;   ///< actor hidden activations
  std::array<Layer, max_mlp_layers> critic;  ///< critic hidden activations
  HiddenVector gru_previous, gru_reset, gru_update, gru_candidate, gru_reset_hidden;
  OutcomeVector gru_input;
  bool has_gru_step = false;
  double raw_log_std = 0.0;
};

/// phi_theta with its parameters as one flat vector (so MBA can search it as a point in R^n).
///
/// Parameter layout, in order: GRU (gates r, z, n: W [H x 3], U [H x H], b [H]), actor tower
/// (per layer W [M x in], b [M]; then output w [M], b [1]), log_std [1], critic tower (same
/// shape as the actor). Matrices are column-major. The GRU and the actor form the prefix
/// behaviour_parameters(): everything that changes bids when actions are the mean.
///
/// Thread contract: const members are safe to call concurrently (they read the parameters only
/// and allocate nothing); mutable_parameters()/set_parameters() need exclusive access.
class BidPolicy {
 public:
  /// A fresh policy: GRU U(-1/sqrt(H), 1/sqrt(H)), hidden layers N(0, 1/fan_in), zero biases,
  /// output layers zero (or N(0, 0.01^2) if !zero_output_init). Same config and seed, same bits.
  static std::expected<BidPolicy, Error> create(const PolicyConfig& config, std::uint64_t seed);
  /// A policy with the given parameters; fails if their count does not fit the config.
  static std::expected<BidPolicy, Error> from_parameters(const PolicyConfig& config,
                                                         Eigen::VectorXd parameters);

  const PolicyConfig& config() const noexcept { return config_; }
  std::size_t parameter_count() const noexcept { return static_cast<std::size_t>(params_.size()); }
  /// The flat parameter vector (layout in the class comment).
  const Eigen::VectorXd& parameters() const noexcept { return params_; }
  /// Writable view of the parameters; it cannot resize them.
  Eigen::Map<Eigen::VectorXd> mutable_parameters() noexcept;
  /// Replaces all parameters; fails on a size mismatch.
  std::expected<void, Error> set_parameters(const Eigen::VectorXd& parameters);
  /// GRU + actor: the parameters that decide the deterministic adjustment (what MBA searches).
  ParameterRange behaviour_parameters() const noexcept;
  /// Index of the log-std parameter in the flat vector.
  std::size_t log_std_index() const noexcept { return log_std_offset_; }

  /// Memory of a robot that has completed no task yet: zeros.
  OutcomeMemory initial_memory() const;
  /// One GRU step, run once per completed task (not per bid).
  void update_memory(OutcomeMemory& memory, const TaskOutcome& outcome) const noexcept;
  /// clamp(raw_k / scale_k, -input_clip, input_clip) for each of the six features.
  StateVector normalise_state(const StateVector& raw) const noexcept;
  /// Outcome as the GRU sees it: [ratio / scale, energy / scale, deadlock ? 1 : 0], clamped.
  OutcomeVector normalise_outcome(const TaskOutcome& outcome) const noexcept;

  /// Mean, log-std and value for one bid, from the raw state and memory.hidden. No allocation.
  PolicyOutput evaluate(const StateVector& raw_state, const OutcomeMemory& memory) const noexcept;
  /// phi_theta(s) alone (actor tower only): what a deployed robot adds to its bid.
  double adjustment(const StateVector& raw_state, const OutcomeMemory& memory) const noexcept;
  /// Draws an adjustment a ~ N(mean, sigma^2) for a training rollout.
  PolicySample sample(const StateVector& raw_state, const OutcomeMemory& memory,
                      Rng& rng) const noexcept;

  /// log N(action; mean, exp(log_std)^2).
  static double log_prob(const PolicyOutput& output, double action) noexcept;
  /// Differential entropy of N(., exp(log_std)^2): 0.5 + 0.5 log(2 pi) + log_std.
  static double entropy(double log_std) noexcept;

  /// Training forward pass. Memory handling (truncated BPTT of length one, with stored state):
  /// if memory.has_step, h_t is recomputed as GRU(memory.previous, memory.input) with the
  /// current parameters, so gradients reach the GRU through that one step; memory.previous is
  /// a constant (it was computed by the policy of its time, as in stored-state recurrent RL).
  /// Without a step, h_t = memory.hidden and the GRU gets no gradient from this sample. With
  /// unchanged parameters the outputs equal evaluate() bit for bit.
  PolicyOutput forward(const StateVector& raw_state, const OutcomeMemory& memory,
                       ForwardCache& cache) const noexcept;
  /// Adds d(loss)/d(parameters) for one forward pass to `gradient` (size parameter_count()).
  /// The log-std gradient is that of the unclamped parameter (trainers project it into bounds).
  void backward(const ForwardCache& cache, const OutputGradient& upstream,
                Eigen::Ref<Eigen::VectorXd> gradient) const noexcept;

 private:
  struct Dense {  // one affine map inside the flat vector
    std::size_t weights = 0;
    std::size_t bias = 0;
    int rows = 0;
    int cols = 0;
  };
  struct Tower {
    std::array<Dense, max_mlp_layers> hidden{};
    Dense output{};
    int layers = 0;
  };
  struct Gru {
    std::array<Dense, 3> input{};            // W_r, W_z, W_n with b_r, b_z, b_n
    std::array<std::size_t, 3> recurrent{};  // offsets of U_r, U_z, U_n (H x H)
    int hidden = 0;
  };

  BidPolicy(const PolicyConfig& config, Eigen::VectorXd parameters);

  void gru_step(const HiddenVector& previous, const OutcomeVector& input, HiddenVector& next,
                ForwardCache* cache) const noexcept;
  void fill_input(const StateVector& raw_state, const HiddenVector& hidden,
                  ForwardCache::Input& input) const noexcept;
  double tower_forward(const Tower& tower, const ForwardCache::Input& input,
                       std::array<ForwardCache::Layer, max_mlp_layers>& layers) const noexcept;
  void tower_backward(const Tower& tower, const ForwardCache::Input& input,
                      const std::array<ForwardCache::Layer, max_mlp_layers>& layers, double d_out,
                      double* gradient, ForwardCache::Input& d_input) const noexcept;
  double clamp_log_std(double raw) const noexcept;

  PolicyConfig config_;
  Eigen::VectorXd params_;
  Gru gru_{};
  Tower actor_{};
  Tower critic_{};
  std::size_t log_std_offset_ = 0;
};

}  // namespace hac::learning
