// Mine Blast Algorithm (MBA): A. Sadollah, A. Bahreininejad, H. Eskandar, M. Hamdi 2013, "Mine
// blast algorithm: A new population based algorithm for solving constrained engineering
// optimization problems", Applied Soft Computing 13(5). HAC-FRL uses it to initialise theta
// (paper Algorithm 2, part 1: theta_0 = argmax over candidates of the simulated episode reward).
//
// Our reading of the method, generalised from its 2-D angle theta = 360 / N_s to n dimensions
// by drawing each shrapnel direction g ~ N(0, I) (per-coordinate distance d):
//
//   shot 0        K pieces around `start`: start itself, and start + d_0 g_f            (Eq. 1)
//   exploration   k <= mu: pieces burst from the current explosion point c with
//                 heavy-tailed reach, x_f = c + d_0 |n_f|^2 g_f (n_f ~ N(0,1)); the next
//                 explosion point is this burst's best piece, even if it is worse than the
//                 best so far, so the mine wanders out of local optima             (Eq. 6-7)
//   exploitation  k > mu: pieces burst from the best point x*, x_f = x* + d_k u_f g_f
//                 (u_f ~ U(0,1)), plus exp(-sqrt(m / D)) (x* - x*_prev) when the last
//                 iteration improved x*, pushing on along the improving direction; D and m are
//                 the distance and slope between the two best points               (Eq. 2-5)
//   reduction     d_k = d_{k-1} / exp(j / alpha), j = k - mu the exploitation step, applied
//                 when the previous step did not improve x* (a successful reach is kept, as
//                 in the reference implementation), floored at min_distance         (Eq. 9)
//
// The best point only ever improves (ties keep the older one), so the result scores at least as
// well as `start`: an all-zero output layer (phi = 0, the plain auction) is a safe start.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <expected>
#include <functional>
#include <limits>
#include <span>
#include <vector>

#include "hac/learning/error.hpp"

namespace hac::learning {

/// Parameters of MBA. Evaluations: population x (iterations + 1).
struct MineBlastConfig {
  std::size_t population = 16;              ///< K = N_s, shrapnel pieces per explosion (>= 2)
  std::size_t iterations = 30;              ///< explosions after the first shot
  std::size_t exploration_iterations = 10;  ///< mu: the first mu explosions explore
  double initial_distance = 0.1;            ///< d_0, per-coordinate spread in parameter units
  double reduction = 20.0;                  ///< alpha of d_k = d_{k-1} / exp(j / alpha)
  double min_distance = 1e-6;               ///< floor of d_k
  double lower_bound = -std::numeric_limits<double>::infinity();  ///< per coordinate
  double upper_bound = std::numeric_limits<double>::infinity();   ///< per coordinate
  std::uint64_t seed = 1;  ///< seeds every draw of the search
};

/// One row of the search history (iteration 0 is the first shot).
struct MineBlastIteration {
  std::size_t iteration = 0;
  bool exploration = false;     ///< this iteration belonged to the exploration phase
  double best_score = 0.0;      ///< best score found so far
  double iteration_best = 0.0;  ///< best score of this iteration's pieces
  double iteration_mean = 0.0;  ///< mean score of this iteration's pieces (finite ones)
  double distance = 0.0;        ///< d used for this iteration
  std::size_t evaluations = 0;  ///< evaluations so far
};

/// What MBA found.
struct MineBlastResult {
  Eigen::VectorXd best;                     ///< best candidate
  double best_score = 0.0;                  ///< its score
  std::vector<MineBlastIteration> history;  ///< one row per iteration, starting with the shot
  std::size_t evaluations = 0;
};

/// Score of one candidate; higher is better. NaN counts as -infinity.
using ScoreFunction = std::function<double(const Eigen::VectorXd&)>;
/// Scores a batch: writes scores[i] for candidates[i]. May evaluate in parallel (e.g. one
/// simulated episode per thread). `iteration` (0 = first shot) lets the caller give all the
/// candidates of one iteration the same episode seeds (common random numbers).
using BatchScoreFunction = std::function<void(std::span<const Eigen::VectorXd> candidates,
                                              std::span<double> scores, std::size_t iteration)>;

/// Maximises a score over R^n by MBA. Immutable after create(); maximise() is const and may be
/// called from several threads at once (each call owns its generator).
class MineBlast {
 public:
  /// Checks the config; the message names the first field out of range.
  static std::expected<MineBlast, Error> create(const MineBlastConfig& config);

  /// Runs MBA from `start`, scoring candidates one by one with `score`.
  std::expected<MineBlastResult, Error> maximise(const Eigen::VectorXd& start,
                                                 const ScoreFunction& score) const;
  /// Runs MBA from `start`, scoring each iteration's candidates with one `score` call.
  std::expected<MineBlastResult, Error> maximise(const Eigen::VectorXd& start,
                                                 const BatchScoreFunction& score) const;

  const MineBlastConfig& config() const noexcept { return config_; }

 private:
  explicit MineBlast(const MineBlastConfig& config) : config_(config) {}
  MineBlastConfig config_;
};

}  // namespace hac::learning
