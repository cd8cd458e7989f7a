// Adam, D. P. Kingma and J. Ba 2015, "Adam: A Method for Stochastic Optimization" (Algorithm 1,
// with bias correction). Minimises: parameters -= lr * m_hat / (sqrt(v_hat) + epsilon).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>

namespace hac::learning {

/// Hyper-parameters of Adam.
struct AdamConfig {
  double learning_rate = 3e-4;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double epsilon = 1e-8;
};

/// First- and second-moment state for a parameter vector of fixed size. Owner-only (not
/// thread-safe).
class Adam {
 public:
  Adam(std::size_t size, const AdamConfig& config);

  /// One descent step on `parameters` (size() entries) along `gradient`.
  void step(Eigen::Ref<Eigen::VectorXd> parameters, const Eigen::VectorXd& gradient) noexcept;
  /// Changes the step size (e.g. a linear schedule); the moments are kept.
  void set_learning_rate(double learning_rate) noexcept { config_.learning_rate = learning_rate; }
  /// Forgets the moments and the step count.
  void reset() noexcept;

  std::size_t size() const noexcept { return static_cast<std::size_t>(m_.size()); }
  std::uint64_t steps() const noexcept { return steps_; }
  const AdamConfig& config() const noexcept { return config_; }

 private:
  AdamConfig config_;
  Eigen::VectorXd m_;
  Eigen::VectorXd v_;
  std::uint64_t steps_ = 0;
};

}  // namespace hac::learning
