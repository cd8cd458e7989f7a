// The default warehouse with 30% of its free cells occupied by robots (issue 4's density
// guarantee): the run must not stall. Every task ends (none pending when the run stops by
// itself, before sim.max_duration), no battery runs flat, and the validator sees no conflict.
// These runs end (in about 1,000 s) before the robots need to charge; longer ones at this
// density lose robots on their way to the chargers, a known gap (docs/design/phase2.md,
// "What this does not do"), which this test does not cover.
#include <gtest/gtest.h>

#include <cstdint>

#include "hac/fleet/simulation.hpp"

namespace hac::fleet {
namespace {

TEST(HighDensity, TheDefaultWarehouseAtThirtyPercentEndsEveryTask) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    FleetConfig cfg;  // the built-in warehouse: 10,480 free cells
    cfg.robots = 3144;
    cfg.tasks.count = 3000;
    cfg.tasks.rate = 4;
    cfg.sim.seed = seed;
    cfg.sim.threads = 2;
    cfg.output.clear();
    auto out = run_simulation(cfg);
    ASSERT_TRUE(out.has_value()) << out.error().message;
    const Results& r = out->results;
    EXPECT_NEAR(r.robots_per_free_cell, 0.30, 0.001);
    EXPECT_EQ(r.tasks_created, 3000u) << "seed " << seed;
    EXPECT_EQ(r.tasks_pending, 0u) << "seed " << seed;
    EXPECT_LT(static_cast<double>(r.ticks) * r.tick_seconds, cfg.sim.max_duration)
        << "seed " << seed;
    EXPECT_EQ(r.robots_depleted, 0u) << "seed " << seed;
    EXPECT_EQ(r.vertex_conflicts, 0u) << "seed " << seed;
    EXPECT_EQ(r.edge_conflicts, 0u) << "seed " << seed;
    // Not only ended: delivered, most of them on time (97.5% at seed 1 when this was written).
    EXPECT_GE(r.tasks_completed_on_time, 2700u) << "seed " << seed;
  }
}

}  // namespace
}  // namespace hac::fleet
