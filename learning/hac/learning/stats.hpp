#pragma once
// Small-sample statistics for comparing runs: a mean with its 95% confidence interval.
#include <cstddef>
#include <vector>

namespace hac::learning {

/// Two-sided 95% critical value of Student's t with `df` degrees of freedom (NaN for 0).
double t_critical_95(std::size_t df);

/// A mean and the half-width of the 95% confidence interval of the mean (Student t; NaN for
/// fewer than two values, and the mean NaN for none).
struct Estimate {
  double mean = 0;
  double ci = 0;
};
Estimate estimate(const std::vector<double>& v);

}  // namespace hac::learning
