#include "hac/learning/mine_blast.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <numbers>

namespace hac::learning {
namespace {

double sphere(const Eigen::VectorXd& x, const Eigen::VectorXd& centre) {
  return -(x - centre).squaredNorm();
}

double rastrigin(const Eigen::VectorXd& x) {
  double f = 10.0 * static_cast<double>(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i)
    f += x[i] * x[i] - 10.0 * std::cos(2.0 * std::numbers::pi * x[i]);
  return -f;  // maximise
}

MineBlastConfig sphere_config() {
  MineBlastConfig c;
  c.population = 20;
  c.iterations = 60;
  c.exploration_iterations = 10;
  c.initial_distance = 0.5;
  c.reduction = 60.0;
  c.seed = 4;
  return c;
}

TEST(MineBlast, ConvergesOnSphere) {
  const Eigen::VectorXd centre = Eigen::VectorXd::LinSpaced(10, -1.0, 1.5);
  auto mba = MineBlast::create(sphere_config());
  ASSERT_TRUE(mba) << mba.error().message;
  auto result = mba->maximise(Eigen::VectorXd::Zero(10),
                              [&](const Eigen::VectorXd& x) { return sphere(x, centre); });
  ASSERT_TRUE(result) << result.error().message;
  const double start_score = sphere(Eigen::VectorXd::Zero(10), centre);
  EXPECT_LT(start_score, -6.0);
  EXPECT_GT(result->best_score, -1e-3);
  EXPECT_LT((result->best - centre).norm(), 0.032);
  EXPECT_EQ(result->evaluations, 20U * 61U);
  ASSERT_EQ(result->history.size(), 61U);
  for (std::size_t k = 1; k < result->history.size(); ++k) {
    EXPECT_GE(result->history[k].best_score, result->history[k - 1].best_score);  // monotone
    EXPECT_EQ(result->history[k].exploration, k <= 10);
  }
  // The exploitation distance shrinks (Eq. 9).
  EXPECT_LT(result->history.back().distance, 0.5 * result->history[11].distance);
}

TEST(MineBlast, EscapesLocalOptimaOfRastrigin) {
  // Started beside the local optimum (3, -3) (score about -18), the exploration phase must carry
  // the search across the ridges: most seeds reach the global optimum, all its neighbourhood.
  int global = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    MineBlastConfig c;
    c.population = 30;
    c.iterations = 100;
    c.exploration_iterations = 40;
    c.initial_distance = 1.0;
    c.reduction = 100.0;
    c.lower_bound = -5.12;
    c.upper_bound = 5.12;
    c.seed = seed;
    auto mba = MineBlast::create(c);
    ASSERT_TRUE(mba);
    Eigen::VectorXd start(2);
    start << 3.1, -2.9;
    auto result = mba->maximise(start, [](const Eigen::VectorXd& x) { return rastrigin(x); });
    ASSERT_TRUE(result);
    EXPECT_GT(result->best_score, -1.0) << "seed " << seed;  // (0,0) or a nearest neighbour
    if (result->best_score > -1e-3) {
      ++global;
      EXPECT_LT(result->best.norm(), 0.01);
    }
  }
  EXPECT_GE(global, 6);
}

TEST(MineBlast, DeterministicWithSeedAndSeedMatters) {
  const Eigen::VectorXd centre = Eigen::VectorXd::Constant(5, 0.7);
  auto score = [&](const Eigen::VectorXd& x) { return sphere(x, centre); };
  MineBlastConfig c = sphere_config();
  c.iterations = 15;
  auto a = MineBlast::create(c)->maximise(Eigen::VectorXd::Zero(5), score);
  auto b = MineBlast::create(c)->maximise(Eigen::VectorXd::Zero(5), score);
  c.seed = 5;
  auto d = MineBlast::create(c)->maximise(Eigen::VectorXd::Zero(5), score);
  ASSERT_TRUE(a && b && d);
  EXPECT_EQ(a->best, b->best);
  EXPECT_EQ(a->best_score, b->best_score);
  for (std::size_t k = 0; k < a->history.size(); ++k)
    EXPECT_EQ(a->history[k].iteration_mean, b->history[k].iteration_mean);
  EXPECT_NE(a->best, d->best);
}

TEST(MineBlast, NeverWorseThanStartAndRespectsBounds) {
  MineBlastConfig c;
  c.population = 8;
  c.iterations = 10;
  c.exploration_iterations = 5;
  c.initial_distance = 3.0;
  c.lower_bound = -1.0;
  c.upper_bound = 1.0;
  auto mba = MineBlast::create(c);
  ASSERT_TRUE(mba);
  std::atomic<int> out_of_bounds{0};
  // Peak at the start: every other point is worse.
  auto result = mba->maximise(Eigen::VectorXd::Constant(4, 0.2), [&](const Eigen::VectorXd& x) {
    if (x.maxCoeff() > 1.0 || x.minCoeff() < -1.0) ++out_of_bounds;
    return -(x - Eigen::VectorXd::Constant(4, 0.2)).norm();
  });
  ASSERT_TRUE(result);
  EXPECT_EQ(out_of_bounds.load(), 0);
  EXPECT_EQ(result->best_score, 0.0);
  EXPECT_EQ(result->best, Eigen::VectorXd::Constant(4, 0.2));
}

TEST(MineBlast, BatchScorerSeesEveryIterationOnce) {
  MineBlastConfig c;
  c.population = 6;
  c.iterations = 7;
  c.exploration_iterations = 3;
  auto mba = MineBlast::create(c);
  ASSERT_TRUE(mba);
  std::vector<std::size_t> iterations;
  auto result = mba->maximise(
      Eigen::VectorXd::Zero(3),
      [&](std::span<const Eigen::VectorXd> candidates, std::span<double> scores, std::size_t it) {
        EXPECT_EQ(candidates.size(), 6U);
        EXPECT_EQ(scores.size(), 6U);
        iterations.push_back(it);
        for (std::size_t i = 0; i < candidates.size(); ++i) scores[i] = -candidates[i].norm();
      });
  ASSERT_TRUE(result);
  ASSERT_EQ(iterations.size(), 8U);
  for (std::size_t k = 0; k < iterations.size(); ++k) EXPECT_EQ(iterations[k], k);
}

TEST(MineBlast, NanScoresNeverWin) {
  MineBlastConfig c;
  c.population = 5;
  c.iterations = 4;
  c.exploration_iterations = 2;
  auto mba = MineBlast::create(c);
  ASSERT_TRUE(mba);
  Eigen::VectorXd start = Eigen::VectorXd::Zero(2);
  auto result = mba->maximise(start, [&](const Eigen::VectorXd& x) {
    return x == start ? -1.0 : std::numeric_limits<double>::quiet_NaN();
  });
  ASSERT_TRUE(result);
  EXPECT_EQ(result->best_score, -1.0);
  EXPECT_EQ(result->best, start);
}

TEST(MineBlast, RejectsBadConfigAndInput) {
  MineBlastConfig c;
  c.population = 1;
  auto bad = MineBlast::create(c);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::invalid_config);
  EXPECT_NE(bad.error().message.find("population"), std::string::npos);
  c = MineBlastConfig{};
  c.exploration_iterations = c.iterations + 1;
  EXPECT_FALSE(MineBlast::create(c));
  c = MineBlastConfig{};
  c.lower_bound = 1.0;
  c.upper_bound = 0.0;
  EXPECT_FALSE(MineBlast::create(c));
  auto mba = MineBlast::create(MineBlastConfig{});
  ASSERT_TRUE(mba);
  auto empty = mba->maximise(Eigen::VectorXd(), [](const Eigen::VectorXd&) { return 0.0; });
  ASSERT_FALSE(empty);
  EXPECT_EQ(empty.error().code, ErrorCode::invalid_argument);
}

}  // namespace
}  // namespace hac::learning
