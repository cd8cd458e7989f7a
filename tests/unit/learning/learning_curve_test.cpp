#include "hac/learning/learning_curve.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

namespace hac::learning {
namespace {

namespace fs = std::filesystem;

class LearningCurve : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("hac_learning_curve_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static std::vector<LearningCurveRow> rows() {
    std::vector<LearningCurveRow> out;
    for (std::size_t i = 0; i < 5; ++i) {
      LearningCurveRow r;
      r.iteration = i;
      r.phase = TrainingPhase::mba;
      r.mean_reward = -10.0 + static_cast<double>(i);
      r.best_reward = -8.0 + static_cast<double>(i);
      out.push_back(r);
    }
    for (std::size_t i = 5; i < 9; ++i) {
      LearningCurveRow r;
      r.iteration = i;
      r.phase = TrainingPhase::ppo;
      r.mean_reward = -4.0 + 0.5 * static_cast<double>(i);
      r.policy_loss = -0.01;
      r.value_loss = 0.25;
      r.entropy = 0.9;
      r.approx_kl = 0.004;
      r.clip_fraction = 0.1;
      out.push_back(r);
    }
    return out;
  }
  static std::string read(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  static bool have_gnuplot() { return std::system("gnuplot --version > /dev/null 2>&1") == 0; }

  fs::path dir_;
};

TEST_F(LearningCurve, CsvHasHeaderRowsAndEmptyCellsForMissingFields) {
  const auto r = rows();
  auto ok = write_learning_curve(dir_ / "curve.csv", {}, r);
  ASSERT_TRUE(ok) << ok.error().message;
  const std::string csv = read(dir_ / "curve.csv");
  std::istringstream lines(csv);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line,
            "iteration,phase,mean_reward,best_reward,policy_loss,value_loss,entropy,approx_kl,"
            "clip_fraction");
  std::getline(lines, line);
  EXPECT_EQ(line, "0,mba,-10,-8,,,,,");
  for (int i = 0; i < 5; ++i) std::getline(lines, line);
  EXPECT_EQ(line, "5,ppo,-1.5,,-0.01,0.25,0.9,0.004,0.1");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 10);  // header + 9 rows
}

TEST_F(LearningCurve, PlotsAPng) {
  if (!have_gnuplot()) GTEST_SKIP() << "gnuplot not installed";
  const auto r = rows();
  auto ok = write_learning_curve(dir_ / "curve.csv", dir_ / "curve.png", r);
  ASSERT_TRUE(ok) << ok.error().message;
  std::ifstream png(dir_ / "curve.png", std::ios::binary);
  std::array<unsigned char, 8> head{};
  png.read(reinterpret_cast<char*>(head.data()), 8);
  const std::array<unsigned char, 8> signature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  EXPECT_EQ(head, signature);
  EXPECT_GT(fs::file_size(dir_ / "curve.png"), 1000U);
  EXPECT_FALSE(fs::exists(dir_ / "curve.png.gp"));  // temporary script removed
}

TEST_F(LearningCurve, MissingGnuplotIsAClearErrorAndTheCsvStillExists) {
  const auto r = rows();
  LearningCurveOptions options;
  options.gnuplot = "/nonexistent/bin/gnuplot";
  auto result = write_learning_curve(dir_ / "curve.csv", dir_ / "curve.png", r, options);
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().code, ErrorCode::gnuplot_not_found);
  EXPECT_NE(result.error().message.find("gnuplot not found"), std::string::npos);
  EXPECT_NE(result.error().message.find("curve.csv written"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir_ / "curve.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "curve.png"));

  options.gnuplot = "hac-no-such-plotter";  // searched in PATH
  result = write_learning_curve(dir_ / "curve.csv", dir_ / "curve.png", r, options);
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().code, ErrorCode::gnuplot_not_found);
}

TEST_F(LearningCurve, FailingPlotterIsReported) {
  const auto r = rows();
  LearningCurveOptions options;
  options.gnuplot = "false";  // exits 1, writes no PNG
  auto result = write_learning_curve(dir_ / "curve.csv", dir_ / "curve.png", r, options);
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().code, ErrorCode::gnuplot_failed);
  EXPECT_TRUE(fs::exists(dir_ / "curve.csv"));
}

TEST_F(LearningCurve, UnwritableCsvIsAnIoError) {
  auto result = write_learning_curve(dir_ / "missing" / "curve.csv", {}, rows());
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().code, ErrorCode::io_error);
}

}  // namespace
}  // namespace hac::learning
