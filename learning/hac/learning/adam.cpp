#include "hac/learning/adam.hpp"

#include <cmath>

namespace hac::learning {

Adam::Adam(std::size_t size, const AdamConfig& config)
    : config_(config),
      m_(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(size))),
      v_(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(size))) {}

void Adam::step(Eigen::Ref<Eigen::VectorXd> parameters, const Eigen::VectorXd& gradient) noexcept {
  ++steps_;
  const double b1 = config_.beta1;
  const double b2 = config_.beta2;
  m_ = b1 * m_ + (1.0 - b1) * gradient;
  v_ = b2 * v_ + (1.0 - b2) * gradient.cwiseAbs2();
  const double t = static_cast<double>(steps_);
  const double m_correction = 1.0 / (1.0 - std::pow(b1, t));
  const double v_correction = 1.0 / (1.0 - std::pow(b2, t));
  parameters.array() -= config_.learning_rate * (m_.array() * m_correction) /
                        ((v_.array() * v_correction).sqrt() + config_.epsilon);
}

void Adam::reset() noexcept {
  m_.setZero();
  v_.setZero();
  steps_ = 0;
}

}  // namespace hac::learning
