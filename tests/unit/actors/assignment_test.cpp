// Unit tests of hac/fleet/assignment.hpp: the LEMON-based optimum against hand-computed
// instances and brute force, the greedy baseline, determinism, errors.
#include "hac/fleet/assignment.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <vector>

namespace {

using hac::fleet::Assignment;
using hac::fleet::assignment_cost;
using hac::fleet::AssignmentError;
using hac::fleet::CostMatrix;
using hac::fleet::greedy_assignment;
using hac::fleet::optimal_assignment;
using hac::fleet::OptimalOptions;
using hac::fleet::OptimalStats;
using hac::fleet::tasks_of_robot;

constexpr double inf = std::numeric_limits<double>::infinity();  // infeasible, in tables

/// A matrix from rows of costs (inf = infeasible).
CostMatrix matrix(const std::vector<std::vector<double>>& rows) {
  CostMatrix m(rows.size(), rows.empty() ? 0 : rows[0].size());
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (std::size_t t = 0; t < rows[r].size(); ++t) {
      if (rows[r][t] < inf) {
        EXPECT_TRUE(m.set(r, t, rows[r][t]));
      }
    }
  }
  return m;
}

/// Checks everything an Assignment promises, whoever made it: sizes, feasibility,
/// capacities, derived fields consistent with robot_of_task, total_cost recomputed.
void expect_consistent(const CostMatrix& m, const Assignment& a,
                       const std::vector<std::uint32_t>& capacity = {}) {
  ASSERT_EQ(a.robot_of_task.size(), m.tasks());
  ASSERT_EQ(a.task_of_robot.size(), m.robots());
  ASSERT_EQ(a.load_of_robot.size(), m.robots());
  std::vector<std::uint32_t> load(m.robots(), 0);
  std::vector<std::int32_t> first(m.robots(), -1);
  std::size_t assigned = 0;
  double total = 0.0;
  for (std::size_t t = 0; t < m.tasks(); ++t) {
    const std::int32_t r = a.robot_of_task[t];
    if (r < 0) {
      EXPECT_EQ(r, -1);
      continue;
    }
    ASSERT_LT(static_cast<std::size_t>(r), m.robots());
    EXPECT_TRUE(m.feasible(static_cast<std::size_t>(r), t))
        << "infeasible pair r" << r << " t" << t;
    ++load[static_cast<std::size_t>(r)];
    if (first[static_cast<std::size_t>(r)] < 0)
      first[static_cast<std::size_t>(r)] = static_cast<std::int32_t>(t);
    ++assigned;
    total += m.cost(static_cast<std::size_t>(r), t);
  }
  for (std::size_t r = 0; r < m.robots(); ++r) {
    const std::uint32_t cap = capacity.empty() ? 1 : capacity[r];
    EXPECT_LE(load[r], cap) << "robot " << r << " over capacity";
    EXPECT_EQ(a.load_of_robot[r], load[r]);
    EXPECT_EQ(a.task_of_robot[r], first[r]);
  }
  EXPECT_EQ(a.assigned, assigned);
  EXPECT_DOUBLE_EQ(a.total_cost, total);
  EXPECT_DOUBLE_EQ(assignment_cost(m, a), total);
}

/// The lexicographic optimum (most tasks, then least cost) by trying every robot-or-none
/// choice for every task: (robots + 1)^tasks candidates.
struct Brute {
  std::size_t assigned = 0;
  double cost = 0.0;
};
Brute brute_force(const CostMatrix& m, const std::vector<std::uint32_t>& capacity) {
  Brute best;
  std::vector<std::uint32_t> left(m.robots());
  for (std::size_t r = 0; r < m.robots(); ++r) left[r] = capacity.empty() ? 1 : capacity[r];
  std::function<void(std::size_t, std::size_t, double)> go = [&](std::size_t t, std::size_t n,
                                                                 double c) {
    if (t == m.tasks()) {
      if (n > best.assigned || (n == best.assigned && c < best.cost)) best = {n, c};
      return;
    }
    go(t + 1, n, c);  // task t unassigned
    for (std::size_t r = 0; r < m.robots(); ++r) {
      if (left[r] == 0 || !m.feasible(r, t)) continue;
      --left[r];
      go(t + 1, n + 1, c + m.cost(r, t));
      ++left[r];
    }
  };
  go(0, 0, 0.0);
  return best;
}

// --- CostMatrix ---------------------------------------------------------------------------

TEST(CostMatrix, StartsInfeasibleAndRejectsOutOfRange) {
  CostMatrix m(2, 3);
  EXPECT_EQ(m.robots(), 2U);
  EXPECT_EQ(m.tasks(), 3U);
  EXPECT_FALSE(m.feasible(0, 0));
  EXPECT_TRUE(m.set(1, 2, -4.5));
  EXPECT_TRUE(m.feasible(1, 2));
  EXPECT_EQ(m.cost(1, 2), -4.5);
  EXPECT_FALSE(m.set(2, 0, 1.0));
  EXPECT_FALSE(m.set(0, 3, 1.0));
  EXPECT_FALSE(m.feasible(2, 0));
  EXPECT_EQ(m.cost(5, 5), CostMatrix::infeasible);
  EXPECT_TRUE(m.set(0, 0, std::nan("")));  // not finite: infeasible
  EXPECT_FALSE(m.feasible(0, 0));
  EXPECT_TRUE(m.set(0, 1, 1.0));
  EXPECT_TRUE(m.forbid(0, 1));
  EXPECT_FALSE(m.feasible(0, 1));
  EXPECT_FALSE(m.forbid(9, 0));
}

// --- hand-computed instances ----------------------------------------------------------------

// cost(r, t) = (r + 1)(t + 1). By the rearrangement inequality the unique optimum pairs the
// smallest robot factor with the largest task factor: r0-t2, r1-t1, r2-t0 = 3 + 4 + 3 = 10
// (the other five permutations cost 14, 13, 13, 11, 11). Greedy in task order takes the
// cheapest robot for t0 (r0, 1), then for t1 (r1, 4), leaving r2 for t2 (9): 14, the worst.
TEST(OptimalAssignment, HandComputed3x3) {
  const CostMatrix m = matrix({{1, 2, 3}, {2, 4, 6}, {3, 6, 9}});
  const auto a = optimal_assignment(m);
  ASSERT_TRUE(a) << to_string(a.error());
  expect_consistent(m, *a);
  EXPECT_EQ(a->robot_of_task, (std::vector<std::int32_t>{2, 1, 0}));
  EXPECT_EQ(a->task_of_robot, (std::vector<std::int32_t>{2, 1, 0}));
  EXPECT_EQ(a->assigned, 3U);
  EXPECT_DOUBLE_EQ(a->total_cost, 10.0);

  const auto g = greedy_assignment(m);
  ASSERT_TRUE(g);
  expect_consistent(m, *g);
  EXPECT_EQ(g->robot_of_task, (std::vector<std::int32_t>{0, 1, 2}));
  EXPECT_DOUBLE_EQ(g->total_cost, 14.0);

  // In the order t2, t1, t0 greedy finds the optimum: t2 -> r0 (3), t1 -> r1 (4), t0 -> r2.
  const std::vector<std::uint32_t> order{2, 1, 0};
  const auto g2 = greedy_assignment(m, order);
  ASSERT_TRUE(g2);
  EXPECT_EQ(g2->robot_of_task, (std::vector<std::int32_t>{2, 1, 0}));
  EXPECT_DOUBLE_EQ(g2->total_cost, 10.0);
}

// 4 robots, 3 tasks, forbidden pairs. r3 is cheapest for t0 and t2; it can take one.
//   r3-t0 (1): t1 r2 (2), t2 r0 (4)        = 7
//   r3-t2 (1): t0 r1 (3), t1 r2 (2)        = 6   <- the unique optimum, r0 idle
//   r3-t1 (2): t0 r1 (3), t2 r0 (4)        = 9
//   r3 idle:   r1-t0, r2-t1, r0-t2          = 9
// Greedy: t0 -> r3 (1), t1 -> r2 (2), t2 -> r0 (4, r2 taken): 7.
TEST(OptimalAssignment, HandComputed4x3WithForbiddenPairs) {
  const CostMatrix m = matrix({{5, inf, 4}, {3, 7, inf}, {inf, 2, 6}, {1, 2, 1}});
  const auto a = optimal_assignment(m);
  ASSERT_TRUE(a) << to_string(a.error());
  expect_consistent(m, *a);
  EXPECT_EQ(a->robot_of_task, (std::vector<std::int32_t>{1, 2, 3}));
  EXPECT_EQ(a->task_of_robot, (std::vector<std::int32_t>{-1, 0, 1, 2}));
  EXPECT_DOUBLE_EQ(a->total_cost, 6.0);

  const auto g = greedy_assignment(m);
  ASSERT_TRUE(g);
  expect_consistent(m, *g);
  EXPECT_EQ(g->robot_of_task, (std::vector<std::int32_t>{3, 2, 0}));
  EXPECT_DOUBLE_EQ(g->total_cost, 7.0);
}

// Cardinality first: r1 can only do t0, so assigning both tasks needs r1-t0 (100) and
// r0-t1 (1) = 101, although r0-t0 alone would cost 1.
TEST(OptimalAssignment, MaximisesTheCountBeforeTheCost) {
  const CostMatrix m = matrix({{1, 1}, {100, inf}});
  const auto a = optimal_assignment(m);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->assigned, 2U);
  EXPECT_EQ(a->robot_of_task, (std::vector<std::int32_t>{1, 0}));
  EXPECT_DOUBLE_EQ(a->total_cost, 101.0);
  // Greedy takes r0 for t0 (1 < 100) and then finds nobody for t1.
  const auto g = greedy_assignment(m);
  ASSERT_TRUE(g);
  EXPECT_EQ(g->assigned, 1U);
  EXPECT_EQ(g->robot_of_task, (std::vector<std::int32_t>{0, -1}));
}

// Capacities [2, 1]: r0 takes t0 and t1 (1 + 1), r1 takes t2 (1): 3.
TEST(OptimalAssignment, HandComputedWithCapacity) {
  const CostMatrix m = matrix({{1, 1, 5}, {2, 9, 1}});
  const std::vector<std::uint32_t> cap{2, 1};
  const auto a = optimal_assignment(m, cap);
  ASSERT_TRUE(a);
  expect_consistent(m, *a, cap);
  EXPECT_EQ(a->robot_of_task, (std::vector<std::int32_t>{0, 0, 1}));
  EXPECT_EQ(a->load_of_robot, (std::vector<std::uint32_t>{2, 1}));
  EXPECT_EQ(tasks_of_robot(*a, 0), (std::vector<std::uint32_t>{0, 1}));
  EXPECT_EQ(tasks_of_robot(*a, 1), (std::vector<std::uint32_t>{2}));
  EXPECT_TRUE(tasks_of_robot(*a, 7).empty());
  EXPECT_DOUBLE_EQ(a->total_cost, 3.0);
  // With the default capacity of 1 only two tasks fit: r0-t0 or r0-t1 (1) with r1-t2 (1).
  const auto one = optimal_assignment(m);
  ASSERT_TRUE(one);
  EXPECT_EQ(one->assigned, 2U);
  EXPECT_DOUBLE_EQ(one->total_cost, 2.0);
}

// Negative costs (bids may be negative) do not tempt the solver to exceed the maximum, and
// are minimised like any others: r0-t0 (-5) + r1-t1 (-1) = -6 beats r0-t1 + r1-t0 = -4.
TEST(OptimalAssignment, NegativeCosts) {
  const CostMatrix m = matrix({{-5, -2}, {-2, -1}});
  const auto a = optimal_assignment(m);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->robot_of_task, (std::vector<std::int32_t>{0, 1}));
  EXPECT_DOUBLE_EQ(a->total_cost, -6.0);
}

// --- shapes and degenerate inputs ---------------------------------------------------------------

TEST(OptimalAssignment, ZeroRobotsOrTasks) {
  for (const auto& [robots, tasks] :
       std::vector<std::pair<std::size_t, std::size_t>>{{0, 0}, {0, 4}, {3, 0}}) {
    const CostMatrix m(robots, tasks);
    for (const auto& a : {optimal_assignment(m), greedy_assignment(m)}) {
      ASSERT_TRUE(a);
      EXPECT_EQ(a->robot_of_task, std::vector<std::int32_t>(tasks, -1));
      EXPECT_EQ(a->task_of_robot, std::vector<std::int32_t>(robots, -1));
      EXPECT_EQ(a->assigned, 0U);
      EXPECT_EQ(a->total_cost, 0.0);
    }
  }
}

TEST(OptimalAssignment, AllInfeasibleOrZeroCapacity) {
  const CostMatrix none(3, 4);
  const auto a = optimal_assignment(none);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->assigned, 0U);
  EXPECT_EQ(a->robot_of_task, std::vector<std::int32_t>(4, -1));

  const CostMatrix m = matrix({{1, 2}, {3, 4}});
  const std::vector<std::uint32_t> zero{0, 0};
  EXPECT_EQ(optimal_assignment(m, zero)->assigned, 0U);
  EXPECT_EQ(greedy_assignment(m, {}, zero)->assigned, 0U);
  const std::vector<std::uint32_t> only_r1{0, 5};
  const auto b = optimal_assignment(m, only_r1);
  ASSERT_TRUE(b);
  EXPECT_EQ(b->robot_of_task, (std::vector<std::int32_t>{1, 1}));
}

TEST(OptimalAssignment, MoreTasksThanRobotsAndViceVersa) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> cost(0.0, 10.0);
  for (const auto& [robots, tasks] :
       std::vector<std::pair<std::size_t, std::size_t>>{{3, 40}, {40, 3}, {1, 9}, {9, 1}}) {
    CostMatrix m(robots, tasks);
    for (std::size_t r = 0; r < robots; ++r)
      for (std::size_t t = 0; t < tasks; ++t) m.set(r, t, cost(rng));
    const auto a = optimal_assignment(m);
    ASSERT_TRUE(a);
    expect_consistent(m, *a);
    EXPECT_EQ(a->assigned, std::min(robots, tasks));
    if (robots > tasks) {
      // No assignment beats every task getting its cheapest robot.
      double lower = 0.0;
      for (std::size_t t = 0; t < tasks; ++t) {
        double best = inf;
        for (std::size_t r = 0; r < robots; ++r) best = std::min(best, m.cost(r, t));
        lower += best;
      }
      EXPECT_GE(a->total_cost, lower - 1e-9);
    }
  }
}

// --- against brute force ------------------------------------------------------------------------

/// A random instance: up to 6 x 6, about a quarter of the pairs forbidden, costs either
/// continuous, or small integers (many ties), sometimes negative; capacities 0..2 in a third
/// of the instances.
struct Instance {
  CostMatrix m;
  std::vector<std::uint32_t> capacity;
};
Instance random_instance(std::mt19937_64& rng) {
  std::uniform_int_distribution<std::size_t> size(1, 6);
  const std::size_t robots = size(rng);
  const std::size_t tasks = size(rng);
  const int kind = static_cast<int>(rng() % 3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> small(0, 4);
  const double forbid = unit(rng) * 0.5;
  Instance inst{CostMatrix(robots, tasks), {}};
  for (std::size_t r = 0; r < robots; ++r) {
    for (std::size_t t = 0; t < tasks; ++t) {
      if (unit(rng) < forbid) continue;
      const double c = kind == 0   ? unit(rng) * 100.0
                       : kind == 1 ? static_cast<double>(small(rng))
                                   : unit(rng) * 20.0 - 10.0;
      inst.m.set(r, t, c);
    }
  }
  if (rng() % 3 == 0) {
    std::uniform_int_distribution<std::uint32_t> cap(0, 2);
    for (std::size_t r = 0; r < robots; ++r) inst.capacity.push_back(cap(rng));
  }
  return inst;
}

TEST(OptimalAssignment, MatchesBruteForceOn300RandomInstances) {
  std::mt19937_64 rng(20240611);
  const double resolution = OptimalOptions{}.resolution;
  for (int i = 0; i < 300; ++i) {
    SCOPED_TRACE("instance " + std::to_string(i));
    const Instance inst = random_instance(rng);
    const Brute best = brute_force(inst.m, inst.capacity);
    const double tolerance = static_cast<double>(best.assigned) * resolution + 1e-9;
    // Dense, and sparse starts of 1 and 2 candidates per task (column generation and,
    // when the candidates cannot carry the maximum, the full maximum flow).
    for (const std::size_t k : {std::size_t{0}, std::size_t{1}, std::size_t{2}}) {
      SCOPED_TRACE("candidates_per_task " + std::to_string(k));
      OptimalOptions options;
      options.candidates_per_task = k;
      const auto a = optimal_assignment(inst.m, inst.capacity, options);
      ASSERT_TRUE(a) << to_string(a.error());
      expect_consistent(inst.m, *a, inst.capacity);
      EXPECT_EQ(a->assigned, best.assigned);
      EXPECT_NEAR(a->total_cost, best.cost, tolerance);
    }
    // Greedy is never better: fewer tasks, or as many at no lower cost.
    const auto g = greedy_assignment(inst.m, {}, inst.capacity);
    ASSERT_TRUE(g);
    expect_consistent(inst.m, *g, inst.capacity);
    EXPECT_LE(g->assigned, best.assigned);
    if (g->assigned == best.assigned) {
      EXPECT_GE(g->total_cost, best.cost - tolerance);
    }
  }
}

// --- larger instances: sparse starts reach the dense optimum ------------------------------------

TEST(OptimalAssignment, SparseStartEqualsDenseOnTravelTimes) {
  // Robots and tasks at random cells of a 60 x 60 floor, cost = Manhattan distance / speed,
  // 10% of pairs infeasible, capacities 1..2.
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int> cell(0, 59);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const std::size_t robots = 300;
  const std::size_t tasks = 400;
  std::vector<int> rx(robots), ry(robots), tx(tasks), ty(tasks);
  std::vector<double> speed(robots);
  for (std::size_t r = 0; r < robots; ++r) {
    rx[r] = cell(rng);
    ry[r] = cell(rng);
    speed[r] = 0.5 + unit(rng);
  }
  for (std::size_t t = 0; t < tasks; ++t) {
    tx[t] = cell(rng);
    ty[t] = cell(rng);
  }
  CostMatrix m(robots, tasks);
  std::vector<std::uint32_t> cap(robots);
  for (std::size_t r = 0; r < robots; ++r) {
    cap[r] = 1 + static_cast<std::uint32_t>(rng() % 2);
    for (std::size_t t = 0; t < tasks; ++t) {
      if (unit(rng) < 0.1) continue;
      m.set(r, t, std::abs(rx[r] - tx[t]) / speed[r] + std::abs(ry[r] - ty[t]) / speed[r]);
    }
  }
  const auto dense = optimal_assignment(m, cap);
  ASSERT_TRUE(dense);
  expect_consistent(m, *dense, cap);
  EXPECT_EQ(dense->assigned, tasks);
  for (const std::size_t k : {std::size_t{1}, std::size_t{4}, std::size_t{16}}) {
    OptimalOptions options;
    options.candidates_per_task = k;
    OptimalStats stats;
    const auto sparse = optimal_assignment(m, cap, options, &stats);
    ASSERT_TRUE(sparse);
    expect_consistent(m, *sparse, cap);
    EXPECT_EQ(sparse->assigned, dense->assigned);
    EXPECT_NEAR(sparse->total_cost, dense->total_cost, 2.0 * tasks * options.resolution);
    EXPECT_GE(stats.pricing_rounds, 1U);
    EXPECT_LT(stats.arcs, m.robots() * m.tasks());
  }
  const auto g = greedy_assignment(m, {}, cap);
  ASSERT_TRUE(g);
  EXPECT_GT(g->total_cost, dense->total_cost);  // strictly worse on this instance
}

// --- determinism --------------------------------------------------------------------------------

TEST(OptimalAssignment, Deterministic) {
  // All costs equal (every assignment optimal) and a tie-rich integer instance: the same
  // input, built twice, gives the same assignment every time.
  auto build = [](int kind) {
    CostMatrix m(50, 60);
    std::mt19937_64 rng(99);
    for (std::size_t r = 0; r < 50; ++r)
      for (std::size_t t = 0; t < 60; ++t)
        m.set(r, t, kind == 0 ? 1.0 : static_cast<double>(rng() % 3));
    return m;
  };
  for (int kind = 0; kind < 2; ++kind) {
    const auto first = optimal_assignment(build(kind));
    ASSERT_TRUE(first);
    EXPECT_EQ(first->assigned, 50U);
    for (int again = 0; again < 5; ++again) {
      const auto next = optimal_assignment(build(kind));
      ASSERT_TRUE(next);
      EXPECT_EQ(next->robot_of_task, first->robot_of_task);
      EXPECT_EQ(*next, *first);
    }
    OptimalOptions sparse;
    sparse.candidates_per_task = 3;
    const auto s1 = optimal_assignment(build(kind), {}, sparse);
    const auto s2 = optimal_assignment(build(kind), {}, sparse);
    ASSERT_TRUE(s1 && s2);
    EXPECT_EQ(*s1, *s2);
    EXPECT_NEAR(s1->total_cost, first->total_cost, 1e-9);
  }
}

TEST(GreedyAssignment, TiesGoToTheLowerRobotIndex) {
  CostMatrix m(3, 3);
  for (std::size_t r = 0; r < 3; ++r)
    for (std::size_t t = 0; t < 3; ++t) m.set(r, t, 2.0);
  const auto g = greedy_assignment(m);
  ASSERT_TRUE(g);
  EXPECT_EQ(g->robot_of_task, (std::vector<std::int32_t>{0, 1, 2}));
  const std::vector<std::uint32_t> order{1, 2, 0};
  EXPECT_EQ(greedy_assignment(m, order)->robot_of_task, (std::vector<std::int32_t>{2, 0, 1}));
  // A task missing from the order stays unassigned.
  const std::vector<std::uint32_t> partial{2};
  EXPECT_EQ(greedy_assignment(m, partial)->robot_of_task, (std::vector<std::int32_t>{-1, -1, 0}));
}

// --- rounding and errors ------------------------------------------------------------------------

TEST(OptimalAssignment, RoundingIsWithinTheResolution) {
  // r0 costs nothing anywhere; r1 costs 6e-7 or 9e-7. At the default resolution of 1e-6
  // both round to 1e-6, a tie, and either answer is within 2 * 1e-6 of the optimum; at 1e-9
  // they differ and r1 must take its cheaper task, in both mirror images of the instance.
  for (const bool mirrored : {false, true}) {
    SCOPED_TRACE(mirrored ? "mirrored" : "plain");
    const double a = mirrored ? 9e-7 : 6e-7;
    const double b = mirrored ? 6e-7 : 9e-7;
    const CostMatrix m = matrix({{0.0, 0.0}, {a, b}});
    const auto coarse = optimal_assignment(m);
    ASSERT_TRUE(coarse);
    EXPECT_NEAR(coarse->total_cost, 6e-7, 2e-6);
    OptimalOptions fine;
    fine.resolution = 1e-9;
    const auto exact = optimal_assignment(m, {}, fine);
    ASSERT_TRUE(exact);
    EXPECT_EQ(exact->robot_of_task[mirrored ? 1 : 0], 1);
    EXPECT_DOUBLE_EQ(exact->total_cost, 6e-7);
  }
}

TEST(OptimalAssignment, Errors) {
  const CostMatrix m = matrix({{1, 2}, {3, 4}});
  const std::vector<std::uint32_t> wrong{1, 1, 1};
  EXPECT_EQ(optimal_assignment(m, wrong).error(), AssignmentError::capacity_size);
  EXPECT_EQ(greedy_assignment(m, {}, wrong).error(), AssignmentError::capacity_size);
  const std::vector<std::uint32_t> twice{0, 0};
  const std::vector<std::uint32_t> outside{0, 2};
  EXPECT_EQ(greedy_assignment(m, twice).error(), AssignmentError::task_order);
  EXPECT_EQ(greedy_assignment(m, outside).error(), AssignmentError::task_order);
  for (const double bad : {0.0, -1.0, std::nan(""), inf}) {
    OptimalOptions options;
    options.resolution = bad;
    EXPECT_EQ(optimal_assignment(m, {}, options).error(), AssignmentError::bad_options);
  }
  // 1e300 cannot be an int64 multiple of 1e-6; a range of 2e13 at 1e-6 is 2e19 units.
  EXPECT_EQ(optimal_assignment(matrix({{1e300}})).error(), AssignmentError::cost_out_of_range);
  EXPECT_EQ(optimal_assignment(matrix({{1e13, -1e13}})).error(),
            AssignmentError::cost_out_of_range);
  // The same costs at a coarser resolution are fine.
  OptimalOptions coarse;
  coarse.resolution = 1e3;
  const auto ok = optimal_assignment(matrix({{1e13, -1e13}}), {}, coarse);
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->robot_of_task, (std::vector<std::int32_t>{-1, 0}));
  EXPECT_EQ(to_string(AssignmentError::cost_out_of_range), "cost_out_of_range");
}

TEST(AssignmentCost, ScoresAnOutsideAssignment) {
  const CostMatrix m = matrix({{5, inf, 4}, {3, 7, inf}, {inf, 2, 6}, {1, 2, 1}});
  Assignment auction;  // only robot_of_task filled, as an auction's awards would be
  auction.robot_of_task = {3, 2, 0};
  EXPECT_DOUBLE_EQ(assignment_cost(m, auction), 7.0);
  auction.robot_of_task = {3, -1, -1};
  EXPECT_DOUBLE_EQ(assignment_cost(m, auction), 1.0);
  auction.robot_of_task = {3, 0, -1};  // r0-t1 is infeasible
  EXPECT_EQ(assignment_cost(m, auction), inf);
  auction.robot_of_task = {4, -1, -1};  // no robot 4
  EXPECT_EQ(assignment_cost(m, auction), inf);
  auction.robot_of_task = {3, 2};  // wrong size
  EXPECT_EQ(assignment_cost(m, auction), inf);
}

}  // namespace
