#include "hac/learning/stats.hpp"

#include <array>
#include <cmath>

namespace hac::learning {

// The table for df <= 30; above it the Cornish-Fisher expansion around the normal quantile
// (error < 1e-3).
double t_critical_95(std::size_t df) {
  static constexpr std::array<double, 30> table = {
      12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
      2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
      2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (df == 0) return std::nan("");
  if (df <= table.size()) return table[df - 1];
  const double z = 1.959964, n = static_cast<double>(df);
  const double z3 = z * z * z, z5 = z3 * z * z;
  return z + (z3 + z) / (4 * n) + (5 * z5 + 16 * z3 + 3 * z) / (96 * n * n);
}

Estimate estimate(const std::vector<double>& v) {
  Estimate e;
  e.ci = std::nan("");
  if (v.empty()) {
    e.mean = std::nan("");
    return e;
  }
  double sum = 0;
  for (double x : v) sum += x;
  e.mean = sum / static_cast<double>(v.size());
  if (v.size() < 2) return e;
  double ss = 0;
  for (double x : v) ss += (x - e.mean) * (x - e.mean);
  const double sd = std::sqrt(ss / static_cast<double>(v.size() - 1));
  e.ci = t_critical_95(v.size() - 1) * sd / std::sqrt(static_cast<double>(v.size()));
  return e;
}

}  // namespace hac::learning
