// assignment_bench [robots] [tasks] [repeats]
//
// Wall time of the centralised allocators of hac/fleet/assignment.hpp on one snapshot-like
// instance: robots and tasks at random cells (fixed seed) of a 140 x 500 floor (the size of
// warehouse_large.map), cost = Manhattan travel time at the robot's speed (0.5..1.5 cells/s)
// plus a battery term, 10% of the pairs infeasible (payload), one task per robot.
// Solvers: optimal_assignment dense, optimal_assignment with sparse starts of 8 and 32
// candidates per task (exact too, by column generation), greedy_assignment.
// Defaults: 1000 x 1000, 5 repeats. Prints one JSON line on stdout (medians in ms).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "hac/fleet/assignment.hpp"

namespace {

using hac::fleet::CostMatrix;
using Clock = std::chrono::steady_clock;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

CostMatrix travel_times(std::size_t robots, std::size_t tasks, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> row(0, 139);
  std::uniform_int_distribution<int> col(0, 499);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<int> rx(robots), ry(robots), tx(tasks), ty(tasks);
  std::vector<double> speed(robots), battery(robots);
  for (std::size_t r = 0; r < robots; ++r) {
    rx[r] = row(rng);
    ry[r] = col(rng);
    speed[r] = 0.5 + unit(rng);
    battery[r] = unit(rng);
  }
  for (std::size_t t = 0; t < tasks; ++t) {
    tx[t] = row(rng);
    ty[t] = col(rng);
  }
  CostMatrix m(robots, tasks);
  for (std::size_t r = 0; r < robots; ++r) {
    for (std::size_t t = 0; t < tasks; ++t) {
      if (unit(rng) < 0.1) continue;
      const double d = std::abs(rx[r] - tx[t]) + std::abs(ry[r] - ty[t]);
      m.set(r, t, d / speed[r] + 0.5 * (1.0 - battery[r]));
    }
  }
  return m;
}

struct Run {
  double ms = 0.0;
  double cost = 0.0;
  std::size_t assigned = 0;
  hac::fleet::OptimalStats stats;
};

}  // namespace

int main(int argc, char** argv) {
  const std::size_t robots = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 1000;
  const std::size_t tasks = argc > 2 ? std::strtoul(argv[2], nullptr, 10) : 1000;
  const int repeats = argc > 3 ? std::atoi(argv[3]) : 5;
  const CostMatrix m = travel_times(robots, tasks, 42);

  auto measure = [&](auto&& solve) {
    std::vector<double> times;
    Run last;
    for (int i = 0; i < std::max(repeats, 1); ++i) {
      const auto t0 = Clock::now();
      last = solve();
      times.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    }
    last.ms = median(times);
    return last;
  };
  auto optimal = [&](std::size_t k) {
    return measure([&, k] {
      hac::fleet::OptimalOptions options;
      options.candidates_per_task = k;
      Run run;
      const auto a = hac::fleet::optimal_assignment(m, {}, options, &run.stats);
      if (!a) {
        std::fprintf(stderr, "assignment_bench: %s\n", to_string(a.error()).data());
        std::exit(1);
      }
      run.cost = a->total_cost;
      run.assigned = a->assigned;
      return run;
    });
  };
  const Run dense = optimal(0);
  const Run k8 = optimal(8);
  const Run k32 = optimal(32);
  const Run greedy = measure([&] {
    Run run;
    const auto a = hac::fleet::greedy_assignment(m);
    run.cost = a ? a->total_cost : 0.0;
    run.assigned = a ? a->assigned : 0;
    return run;
  });

  std::printf(
      "{\"bench\":\"assignment\",\"robots\":%zu,\"tasks\":%zu,\"repeats\":%d,"
      "\"dense_ms\":%.2f,\"dense_arcs\":%zu,\"assigned\":%zu,\"optimal_cost\":%.6f,"
      "\"sparse8_ms\":%.2f,\"sparse8_arcs\":%zu,\"sparse8_rounds\":%zu,\"sparse8_cost\":%.6f,"
      "\"sparse32_ms\":%.2f,\"sparse32_arcs\":%zu,\"sparse32_rounds\":%zu,"
      "\"sparse32_cost\":%.6f,\"greedy_ms\":%.2f,\"greedy_assigned\":%zu,"
      "\"greedy_cost\":%.6f,\"greedy_over_optimal\":%.4f}\n",
      robots, tasks, repeats, dense.ms, dense.stats.arcs, dense.assigned, dense.cost, k8.ms,
      k8.stats.arcs, k8.stats.pricing_rounds, k8.cost, k32.ms, k32.stats.arcs,
      k32.stats.pricing_rounds, k32.cost, greedy.ms, greedy.assigned, greedy.cost,
      dense.cost != 0.0 ? greedy.cost / dense.cost : 0.0);
  return 0;
}
