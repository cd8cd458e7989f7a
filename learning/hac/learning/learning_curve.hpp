// Learning curves of the two training phases of Algorithm 2 (MBA initialisation, then PPO): a CSV
// with one row per iteration and a PNG drawn by gnuplot (gnuplot-nox's pngcairo terminal).
#pragma once

#include <cstddef>
#include <expected>
#include <filesystem>
#include <limits>
#include <span>
#include <string>

#include "hac/learning/error.hpp"

namespace hac::learning {

/// Which part of Algorithm 2 a row belongs to.
enum class TrainingPhase { mba, ppo };

/// One iteration of training. Fields that do not apply stay NaN and are written as empty cells.
struct LearningCurveRow {
  static constexpr double none = std::numeric_limits<double>::quiet_NaN();
  std::size_t iteration = 0;  ///< global index, increasing across both phases
  TrainingPhase phase = TrainingPhase::mba;
  double mean_reward = none;  ///< MBA: mean score of the iteration; PPO: mean rollout reward
  double best_reward = none;  ///< MBA: best score so far
  double policy_loss = none;  ///< PPO statistics (PpoStats)
  double value_loss = none;
  double entropy = none;
  double approx_kl = none;
  double clip_fraction = none;
};

/// How the plot is drawn.
struct LearningCurveOptions {
  std::string gnuplot = "gnuplot";  ///< program name (searched in PATH) or path
  std::string title = "HAC-FRL training: MBA initialisation, then PPO";
};

/// Writes `rows` to `csv_path` (columns: iteration, phase, mean_reward, best_reward, policy_loss,
/// value_loss, entropy, approx_kl, clip_fraction), then, unless `png_path` is empty, plots mean
/// reward (and MBA best) against iteration into `png_path`. If gnuplot is missing or fails the
/// CSV is still written and the error says so.
std::expected<void, Error> write_learning_curve(const std::filesystem::path& csv_path,
                                                const std::filesystem::path& png_path,
                                                std::span<const LearningCurveRow> rows,
                                                const LearningCurveOptions& options = {});

}  // namespace hac::learning
