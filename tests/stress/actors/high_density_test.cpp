// The default warehouse with 30% of its free cells occupied by robots (issue 4's density
// guarantee): the run must not stall. Every task ends (none pending when the run stops by
// itself, before sim.max_duration), and the validator sees no conflict. The first test ends
// (in about 1,000 s) before the robots need to charge, and no battery may run flat; the
// second goes on for about an hour, through the fleet's first rush to the chargers; the
// third to fifth are overloaded: one ends because flat batteries are swapped
// (sim.rescue_after), the others without that.
#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>

#include "hac/fleet/simulation.hpp"

namespace hac::fleet {
namespace {

/// 3,180 robots on the built-in warehouse (10,600 free cells, the chargers in bays), `tasks`
/// at `rate` per second; flat batteries swapped after `rescue_after` s (0: never).
Results thirty_percent(std::size_t tasks, std::uint64_t seed, double rate = 4,
                       double rescue_after = 0) {
  FleetConfig cfg;
  cfg.robots = 3180;
  cfg.tasks.count = tasks;
  cfg.tasks.rate = rate;
  cfg.sim.rescue_after = rescue_after;
  cfg.sim.seed = seed;
  cfg.sim.threads = 2;
  cfg.output.clear();
  auto out = run_simulation(cfg);
  EXPECT_TRUE(out.has_value()) << out.error().message;
  return out ? out->results : Results{};
}

TEST(HighDensity, TheDefaultWarehouseAtThirtyPercentEndsEveryTask) {
  const FleetConfig defaults;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const Results r = thirty_percent(3000, seed);
    EXPECT_NEAR(r.robots_per_free_cell, 0.30, 0.001);
    EXPECT_EQ(r.tasks_created, 3000u) << "seed " << seed;
    EXPECT_EQ(r.tasks_pending, 0u) << "seed " << seed;
    EXPECT_LT(static_cast<double>(r.ticks) * r.tick_seconds, defaults.sim.max_duration)
        << "seed " << seed;
    EXPECT_EQ(r.robots_depleted, 0u) << "seed " << seed;
    EXPECT_EQ(r.vertex_conflicts, 0u) << "seed " << seed;
    EXPECT_EQ(r.edge_conflicts, 0u) << "seed " << seed;
    // Not only ended: delivered, most of them on time (97.5% at seed 1 when this was written).
    EXPECT_GE(r.tasks_completed_on_time, 2700u) << "seed " << seed;
  }
}

// 10,000 tasks at 4 per second (about what the fleet delivers at this density): about 1,000
// to 1,200 charging trips. Seeds 5 and 6 are the two of 1 to 10 that stalled before the crowd
// limit on announcements (7 and 2 tasks open, 75 and 104 batteries flat). When this was
// written, at seeds 1, 5 and 6: no battery ran flat, every task ended by 3,211, 4,295 and
// 3,672 s, 9,477, 8,834 and 9,011 on time. With the chargers on the top and bottom edges
// (3,144 robots, 30% of that layout's 10,480 free cells): 2, 3 and 2 flat, and 9,267, 8,907
// and 9,070 on time; with all of them on the top edge, and before a robot short of energy
// outranked the others, seed 1 stalled at 23,372 s with 317 flat and 19 tasks open
// (docs/design/phase2.md, "Parking", "Admission" and "Charger bays"). Up to 10 flat are
// allowed here (up to 3 a run over seeds 1 to 40 when this was written, 18 in all).
TEST(HighDensity, TheDefaultWarehouseAtThirtyPercentEndsEveryTaskThroughCharging) {
  for (std::uint64_t seed : {1u, 5u, 6u}) {
    const Results r = thirty_percent(10000, seed);
    EXPECT_EQ(r.tasks_created, 10000u) << "seed " << seed;
    EXPECT_EQ(r.tasks_pending, 0u) << "seed " << seed;
    EXPECT_LT(static_cast<double>(r.ticks) * r.tick_seconds, 3 * 3600.0) << "seed " << seed;
    EXPECT_GT(r.charging_trips, 500u) << "seed " << seed;  // the fleet did charge
    EXPECT_LE(r.robots_depleted, 10u) << "seed " << seed;
    EXPECT_EQ(r.vertex_conflicts, 0u) << "seed " << seed;
    EXPECT_EQ(r.edge_conflicts, 0u) << "seed " << seed;
    EXPECT_GE(r.tasks_completed_on_time, 8800u) << "seed " << seed;
  }
}

// Three times the rate the fleet delivers: 12 tasks per second. Without rescue, with the
// chargers on the top and bottom edges, seed 2 once ran 679 batteries flat, nearly all in one
// quadrant, and stalled with 69 tasks open; the bodies walled off the drops and chargers there
// (docs/design/phase2.md, "Rescue"). With staff swapping each flat battery 300 s later, when
// this was written: every task ended by 6,716 s; 42 robots ran flat, and each was swapped
// once (on the edge layout: 35, ended by 5,498 s).
TEST(HighDensity, AnOverloadedWarehouseEndsEveryTaskWhenFlatBatteriesAreSwapped) {
  const Results r = thirty_percent(10000, 2, 12, 300);
  EXPECT_EQ(r.tasks_created, 10000u);
  EXPECT_EQ(r.tasks_pending, 0u);
  EXPECT_LT(static_cast<double>(r.ticks) * r.tick_seconds, 3 * 3600.0);
  EXPECT_GT(r.robots_rescued, 0u);  // the case is one where batteries do run flat
  EXPECT_EQ(r.vertex_conflicts, 0u);
  EXPECT_EQ(r.edge_conflicts, 0u);
}

/// An overloaded run of 10,000 tasks without rescue: every task ended within 3 hours, with
/// at most `max_flat` batteries run flat and no conflict.
void expect_every_task_ends_without_swaps(const Results& r, std::size_t max_flat) {
  EXPECT_EQ(r.tasks_created, 10000u);
  EXPECT_EQ(r.tasks_pending, 0u);
  EXPECT_LT(static_cast<double>(r.ticks) * r.tick_seconds, 3 * 3600.0);
  EXPECT_EQ(r.robots_rescued, 0u);
  EXPECT_LE(r.robots_depleted, max_flat);
  EXPECT_EQ(r.vertex_conflicts, 0u);
  EXPECT_EQ(r.edge_conflicts, 0u);
}

// Five times the rate the fleet delivers, and no battery swapped: robots that ran flat are
// bodies for good. On the edge layout, seed 2 stalled at 11,465 s with 10 tasks open and 104
// batteries flat before robots booked their chargers and waited for a booked one through a
// livelock window (docs/design/phase2.md, "Booked chargers, and waiting for one"); when this
// was written it ended every task by 4,833 s, with 3 flat (on the edge layout: 5,619 s, 17).
TEST(HighDensity, AnOverloadedWarehouseEndsEveryTaskWithoutSwapsOnceChargersAreBooked) {
  expect_every_task_ends_without_swaps(thirty_percent(10000, 2, 20), 60);
}

// Three times the rate the fleet delivers, no battery swapped. With the chargers on the top
// and bottom edges (3,144 robots), seed 4 stalled at 15,511 s with 20 tasks open and 281
// batteries flat, the worst of seeds 1 to 6, 4 of which stalled. With the chargers in bays,
// when this was written, it ended every task by 4,080 s with 4 flat, and each of seeds 1 to
// 6 ended every task (4 to 54 flat; docs/benchmarks.md, "30% of the free cells", and docs/design/phase2.md,
// "Charger bays").
TEST(HighDensity, AnOverloadedWarehouseEndsEveryTaskWithoutSwapsWithChargersInBays) {
  expect_every_task_ends_without_swaps(thirty_percent(10000, 4, 12), 30);
}

}  // namespace
}  // namespace hac::fleet
