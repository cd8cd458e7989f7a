// bench_grid_planning [map] [queries] [rrt_seconds]
//
// Draws `queries` random pairs of distinct free cells (fixed seed) on a MovingAI map
// (default: shared/maps/warehouse_large.map, 140x500) and answers each one with
//   - GridAStar through the plain OMPL interface (fresh ProblemDefinition, solve, PathGeometric),
//   - GridPlanner, the fleet's front-end (the same search plus path validation),
//   - OMPL's RRTConnect on the same SpaceInformation (grid-exact GridMotionValidator), with a
//     time limit of `rrt_seconds` per query (default 1 s).
// RRTConnect paths are measured as the 4-connected cell chains they sweep (what a grid robot
// would drive), raw and after OMPL's PathSimplifier (kept only if it re-checks valid).
// Prints one JSON line on stdout; with HAC_BENCH_VERBOSE set, one line per query on stderr.
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "hac/mapping/movingai.hpp"
#include "hac/planning/grid_planner.hpp"
#include "hac/planning/grid_segment.hpp"
#include "hac/planning/ompl/grid_astar.hpp"
#include "hac/planning/ompl/grid_space.hpp"

namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using hac::mapping::CellIndex;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(pos);
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

ob::PlannerTerminationCondition deadline_in(double seconds) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(seconds));
  return ob::PlannerTerminationCondition([deadline] { return Clock::now() >= deadline; });
}

/// Moves of the 4-connected chain of cells a geometric path sweeps.
std::size_t grid_moves(const hac::mapping::GridMap& map, const og::PathGeometric& path) {
  std::size_t moves = 0;
  for (std::size_t i = 0; i + 1 < path.getStateCount(); ++i) {
    const double* a = path.getState(i)->as<ob::RealVectorStateSpace::StateType>()->values;
    const double* b = path.getState(i + 1)->as<ob::RealVectorStateSpace::StateType>()->values;
    std::size_t cells = 0;
    hac::planning::for_each_segment_cell(map.rows(), map.cols(), a[0], a[1], b[0], b[1],
                                         [&](CellIndex, double, hac::planning::SegmentCell kind) {
                                           cells += kind == hac::planning::SegmentCell::on_path;
                                           return true;
                                         });
    moves += cells - 1;
  }
  return moves;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string file =
      argc > 1 ? argv[1] : std::string(HAC_SHARED_DIR) + "/maps/warehouse_large.map";
  const std::size_t queries = argc > 2 ? std::strtoul(argv[2], nullptr, 10) : 200;
  const double rrt_seconds = argc > 3 ? std::strtod(argv[3], nullptr) : 1.0;
  const bool verbose = std::getenv("HAC_BENCH_VERBOSE") != nullptr;  // per-query lines on stderr

  ompl::RNG::setSeed(7);  // before any OMPL RNG exists: RRTConnect runs are repeatable
  auto loaded = hac::mapping::load_movingai_map(file);
  if (!loaded) {
    std::fprintf(stderr, "bench_grid_planning: %s\n", loaded.error().message().c_str());
    return 1;
  }
  auto map = std::make_shared<const hac::mapping::GridMap>(std::move(*loaded));

  // Random distinct free start/goal pairs, fixed seed.
  std::vector<CellIndex> free;
  for (CellIndex c = 0; c < map->size(); ++c)
    if (map->passable(c)) free.push_back(c);
  std::mt19937 rng(20240601u);
  std::uniform_int_distribution<std::size_t> pick(0, free.size() - 1);
  std::vector<std::pair<CellIndex, CellIndex>> pairs;
  while (pairs.size() < queries) {
    const CellIndex a = free[pick(rng)], b = free[pick(rng)];
    if (a != b) pairs.emplace_back(a, b);
  }

  hac::planning::GridSpace g = hac::planning::make_grid_space(map);
  ob::ScopedState<> start(g.space), goal(g.space);
  const auto make_pdef = [&](std::pair<CellIndex, CellIndex> q) {
    auto pdef = std::make_shared<ob::ProblemDefinition>(g.si);
    g.space->set_cell(start.get(), q.first);
    g.space->set_cell(goal.get(), q.second);
    pdef->setStartAndGoalStates(start, goal);
    return pdef;
  };

  // GridAStar through OMPL. A short warm-up pass first (page faults of the scratch arrays).
  auto astar = std::make_shared<hac::planning::GridAStar>(g.si);
  astar->setup();
  for (std::size_t i = 0; i < std::min<std::size_t>(10, pairs.size()); ++i) {
    astar->setProblemDefinition(make_pdef(pairs[i]));
    astar->solve(deadline_in(1.0));
  }
  std::vector<double> astar_ms;
  std::vector<std::size_t> astar_moves;
  double expanded_sum = 0.0;
  std::size_t astar_solved = 0;
  for (const auto& q : pairs) {
    const auto t0 = Clock::now();
    auto pdef = make_pdef(q);
    astar->setProblemDefinition(pdef);
    const ob::PlannerStatus status = astar->solve(deadline_in(1.0));
    const auto path = pdef->getSolutionPath();
    astar_ms.push_back(ms_since(t0));
    expanded_sum += static_cast<double>(astar->expanded_count());
    if (status == ob::PlannerStatus::EXACT_SOLUTION && path) {
      ++astar_solved;
      astar_moves.push_back(path->as<og::PathGeometric>()->getStateCount() - 1);
    } else {
      astar_moves.push_back(0);
    }
  }

  // The fleet's front-end on the same queries.
  hac::planning::GridPlanner front(map);
  std::vector<double> front_ms;
  std::size_t front_agree = 0;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const auto t0 = Clock::now();
    const auto path = front.plan(pairs[i].first, pairs[i].second);
    front_ms.push_back(ms_since(t0));
    front_agree += path && path->size() - 1 == astar_moves[i];
  }

  // RRTConnect on the same SpaceInformation.
  og::RRTConnect rrt(g.si);
  rrt.setup();
  og::PathSimplifier simplifier(g.si);
  std::vector<double> rrt_ms, simplify_ms, raw_ratio, simplified_ratio;
  std::size_t rrt_solved = 0;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    rrt.clear();
    const auto t0 = Clock::now();
    auto pdef = make_pdef(pairs[i]);
    rrt.setProblemDefinition(pdef);
    rrt.solve(deadline_in(rrt_seconds));
    const bool solved = pdef->hasExactSolution();
    rrt_ms.push_back(ms_since(t0));
    if (!solved || astar_moves[i] == 0) continue;
    ++rrt_solved;
    const og::PathGeometric raw = *pdef->getSolutionPath()->as<og::PathGeometric>();
    raw_ratio.push_back(static_cast<double>(grid_moves(*map, raw)) /
                        static_cast<double>(astar_moves[i]));
    og::PathGeometric shorter(raw);
    const auto t1 = Clock::now();
    simplifier.simplify(shorter, deadline_in(rrt_seconds));
    simplify_ms.push_back(ms_since(t1));
    const bool shorter_ok = shorter.check();
    const og::PathGeometric& kept = shorter_ok ? shorter : raw;
    simplified_ratio.push_back(static_cast<double>(grid_moves(*map, kept)) /
                               static_cast<double>(astar_moves[i]));
    if (verbose)
      std::fprintf(stderr,
                   "query %zu: astar %zu moves %.3f ms; rrt %.3f ms, raw %zu moves (%zu states, "
                   "len %.1f), simplified %zu moves (%zu states, len %.1f)%s\n",
                   i, astar_moves[i], astar_ms[i], rrt_ms.back(), grid_moves(*map, raw),
                   raw.getStateCount(), raw.length(), grid_moves(*map, shorter),
                   shorter.getStateCount(), shorter.length(),
                   shorter_ok ? "" : " INVALID, raw kept");
  }

  const std::string name = map->name().empty() ? file : map->name();
  const double astar_median = quantile(astar_ms, 0.5), rrt_median = quantile(rrt_ms, 0.5);
  std::printf(
      "{\"bench\":\"grid_planning\",\"map\":\"%s\",\"rows\":%d,\"cols\":%d,\"queries\":%zu,"
      "\"astar_median_ms\":%.4f,\"astar_p95_ms\":%.4f,\"astar_max_ms\":%.4f,\"astar_solved\":%zu,"
      "\"astar_mean_expanded\":%.0f,\"frontend_median_ms\":%.4f,\"frontend_p95_ms\":%.4f,"
      "\"frontend_agrees\":%zu,\"rrtconnect_median_ms\":%.4f,\"rrtconnect_p95_ms\":%.4f,"
      "\"rrtconnect_solved\":%zu,\"rrt_time_limit_s\":%.2f,\"rrt_over_astar_length\":%.3f,"
      "\"rrt_simplified_over_astar_length\":%.3f,\"rrt_simplify_median_ms\":%.3f,"
      "\"speedup_median\":%.1f}\n",
      name.c_str(), map->rows(), map->cols(), pairs.size(), astar_median, quantile(astar_ms, 0.95),
      quantile(astar_ms, 1.0), astar_solved, expanded_sum / static_cast<double>(pairs.size()),
      quantile(front_ms, 0.5), quantile(front_ms, 0.95), front_agree, rrt_median,
      quantile(rrt_ms, 0.95), rrt_solved, rrt_seconds, quantile(raw_ratio, 0.5),
      quantile(simplified_ratio, 0.5), quantile(simplify_ms, 0.5),
      astar_median > 0 ? rrt_median / astar_median : 0.0);
  return astar_solved == pairs.size() && front_agree == pairs.size() ? 0 : 2;
}
