// Per-task reward of HAC-FRL, paper Eq. 7: R = -(alpha * T_comp + beta * E_cons + gamma *
// D_penalty). The paper gives no values for alpha, beta, gamma; the defaults are the reward weights
// of its Table 11 (0.5, 0.3, 0.2). Callers should feed comparable magnitudes (e.g. T in units of
// the task's estimated time, E in a typical per-task energy), so no term drowns the others.
#pragma once

namespace hac::learning {

/// Weights alpha, beta, gamma of Eq. 7.
struct RewardWeights {
  double alpha = 0.5;  ///< weight of the completion time T_comp
  double beta = 0.3;   ///< weight of the consumed energy E_cons
  double gamma = 0.2;  ///< weight of the deadlock penalty D_penalty
};

/// Eq. 7: the (non-positive for non-negative inputs) reward of one completed task.
constexpr double task_reward(const RewardWeights& w, double completion_time, double energy,
                             double deadlock_penalty) noexcept {
  return -(w.alpha * completion_time + w.beta * energy + w.gamma * deadlock_penalty);
}

}  // namespace hac::learning
