#include "hac/learning/stats.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace hac::learning {
namespace {

TEST(Stats, TCriticalValuesAreTheTablesAndTendToTheNormal) {
  EXPECT_DOUBLE_EQ(t_critical_95(1), 12.706);
  EXPECT_DOUBLE_EQ(t_critical_95(19), 2.093);
  EXPECT_NEAR(t_critical_95(60), 2.000, 1e-3);
  EXPECT_NEAR(t_critical_95(100000), 1.960, 1e-3);
  EXPECT_TRUE(std::isnan(t_critical_95(0)));
}

TEST(Stats, EstimateIsTheMeanAndTheHalfWidthOfItsInterval) {
  const Estimate e = estimate({1.0, 2.0, 3.0});  // sd 1
  EXPECT_DOUBLE_EQ(e.mean, 2.0);
  EXPECT_NEAR(e.ci, 4.303 / std::sqrt(3.0), 1e-12);
  const Estimate one = estimate({5.0});
  EXPECT_DOUBLE_EQ(one.mean, 5.0);
  EXPECT_TRUE(std::isnan(one.ci));
  EXPECT_TRUE(std::isnan(estimate({}).mean));
}

}  // namespace
}  // namespace hac::learning
