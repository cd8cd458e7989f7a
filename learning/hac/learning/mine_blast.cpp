// Mine Blast Algorithm (Sadollah et al. 2013); the mapping of its equations is in mine_blast.hpp.
#include "hac/learning/mine_blast.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "hac/learning/rng.hpp"

namespace hac::learning {
namespace {

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

Error mba_config_error(const std::string& what) {
  return Error{ErrorCode::invalid_config, "mine blast config: " + what};
}

double sanitise(double score) {
  return std::isnan(score) ? -std::numeric_limits<double>::infinity() : score;
}

}  // namespace

std::expected<MineBlast, Error> MineBlast::create(const MineBlastConfig& c) {
  if (c.population < 2)
    return std::unexpected(
        mba_config_error("population = " + std::to_string(c.population) + " must be >= 2"));
  if (c.exploration_iterations > c.iterations)
    return std::unexpected(
        mba_config_error("exploration_iterations = " + std::to_string(c.exploration_iterations) +
                         " exceeds iterations = " + std::to_string(c.iterations)));
  if (!(std::isfinite(c.initial_distance) && c.initial_distance > 0.0))
    return std::unexpected(mba_config_error("initial_distance = " + number(c.initial_distance) +
                                            " must be finite and > 0"));
  if (!(std::isfinite(c.reduction) && c.reduction > 0.0))
    return std::unexpected(
        mba_config_error("reduction = " + number(c.reduction) + " must be finite and > 0"));
  if (!(c.min_distance >= 0.0 && c.min_distance <= c.initial_distance))
    return std::unexpected(mba_config_error("min_distance = " + number(c.min_distance) +
                                            " must be in [0, initial_distance]"));
  if (std::isnan(c.lower_bound) || std::isnan(c.upper_bound) || !(c.lower_bound < c.upper_bound))
    return std::unexpected(mba_config_error("lower_bound = " + number(c.lower_bound) +
                                            " must be < upper_bound = " + number(c.upper_bound)));
  return MineBlast(c);
}

std::expected<MineBlastResult, Error> MineBlast::maximise(const Eigen::VectorXd& start,
                                                          const ScoreFunction& score) const {
  if (!score) return std::unexpected(Error{ErrorCode::invalid_argument, "mine blast: no score"});
  return maximise(start, BatchScoreFunction([&score](std::span<const Eigen::VectorXd> candidates,
                                                     std::span<double> scores, std::size_t) {
                    for (std::size_t i = 0; i < candidates.size(); ++i)
                      scores[i] = score(candidates[i]);
                  }));
}

std::expected<MineBlastResult, Error> MineBlast::maximise(const Eigen::VectorXd& start,
                                                          const BatchScoreFunction& score) const {
  if (!score) return std::unexpected(Error{ErrorCode::invalid_argument, "mine blast: no score"});
  if (start.size() == 0 || !start.allFinite()) {
    return std::unexpected(
        Error{ErrorCode::invalid_argument, "mine blast: start must be non-empty and finite"});
  }
  const MineBlastConfig& c = config_;
  const Eigen::Index n = start.size();
  const std::size_t k_pieces = c.population;
  Rng rng(c.seed);

  auto clamp = [&c](Eigen::VectorXd& x) { x = x.cwiseMax(c.lower_bound).cwiseMin(c.upper_bound); };
  auto direction = [&rng, n]() {
    Eigen::VectorXd g(n);
    for (Eigen::Index j = 0; j < n; ++j) g[j] = rng.normal();
    return g;
  };

  std::vector<Eigen::VectorXd> pieces(k_pieces);
  std::vector<double> scores(k_pieces);
  MineBlastResult result;

  // Scores one burst and folds it into the result; returns the index of the burst's best piece.
  auto evaluate = [&](std::size_t iteration, bool exploring, double distance) {
    std::fill(scores.begin(), scores.end(), -std::numeric_limits<double>::infinity());
    score(pieces, scores, iteration);
    result.evaluations += k_pieces;
    std::size_t best_piece = 0;
    double sum = 0.0;
    std::size_t finite = 0;
    for (std::size_t f = 0; f < k_pieces; ++f) {
      scores[f] = sanitise(scores[f]);
      if (scores[f] > scores[best_piece]) best_piece = f;
      if (std::isfinite(scores[f])) {
        sum += scores[f];
        ++finite;
      }
    }
    MineBlastIteration row;
    row.iteration = iteration;
    row.exploration = exploring;
    row.iteration_best = scores[best_piece];
    row.iteration_mean = finite > 0 ? sum / static_cast<double>(finite) : scores[best_piece];
    row.distance = distance;
    row.evaluations = result.evaluations;
    const bool first = iteration == 0;
    if (first || scores[best_piece] > result.best_score) {
      result.best = pieces[best_piece];
      result.best_score = scores[best_piece];
    }
    row.best_score = result.best_score;
    result.history.push_back(row);
    return best_piece;
  };

  // Shot 0 (Eq. 1): the start and pieces scattered around it. Piece 0 is the start itself, so
  // ties keep it and the result never scores below the start.
  pieces[0] = start;
  clamp(pieces[0]);
  for (std::size_t f = 1; f < k_pieces; ++f) {
    pieces[f] = start + c.initial_distance * direction();
    clamp(pieces[f]);
  }
  std::size_t best_piece = evaluate(0, true, c.initial_distance);
  Eigen::VectorXd explosion = pieces[best_piece];
  Eigen::VectorXd previous_best = result.best;
  double previous_best_score = result.best_score;
  bool improved_last = false;
  double distance = c.initial_distance;

  for (std::size_t k = 1; k <= c.iterations; ++k) {
    const bool exploring = k <= c.exploration_iterations;
    if (exploring) {
      // Eq. 6-7: heavy-tailed reach |n|^2 from the wandering explosion point.
      for (std::size_t f = 0; f < k_pieces; ++f) {
        const double reach = rng.normal();
        pieces[f] = explosion + (c.initial_distance * reach * reach) * direction();
        clamp(pieces[f]);
      }
    } else {
      // Eq. 9: shrink the distance after an exploitation step that did not improve the best
      // (as in the reference implementation: a successful step keeps its reach).
      const auto j = static_cast<double>(k - c.exploration_iterations);
      if (!improved_last || k == c.exploration_iterations + 1) {
        distance = std::max(distance / std::exp(j / c.reduction), c.min_distance);
      }
      // Eq. 3-5: keep moving along the last improvement, damped by exp(-sqrt(m / D)).
      Eigen::VectorXd push = Eigen::VectorXd::Zero(n);
      if (improved_last) {
        const Eigen::VectorXd step = result.best - previous_best;
        const double dx = step.norm();
        const double df = result.best_score - previous_best_score;
        if (dx > 0.0 && std::isfinite(df)) {
          const double span = std::sqrt(dx * dx + df * df);  // Eq. 4
          const double slope = std::abs(df) / dx;            // Eq. 5
          push = std::exp(-std::sqrt(slope / span)) * step;  // Eq. 3
        }
      }
      for (std::size_t f = 0; f < k_pieces; ++f) {
        pieces[f] = result.best + push + (distance * rng.uniform()) * direction();  // Eq. 2
        clamp(pieces[f]);
      }
    }
    const Eigen::VectorXd best_before = result.best;
    const double best_score_before = result.best_score;
    best_piece = evaluate(k, exploring, exploring ? c.initial_distance : distance);
    improved_last = result.best_score > best_score_before;
    if (improved_last) {
      previous_best = best_before;
      previous_best_score = best_score_before;
    }
    if (exploring) explosion = pieces[best_piece];
  }
  return result;
}

}  // namespace hac::learning
