// Phase 2 scenarios with real robot and cell actors: deadlocks are detected across robots
// that do not see each other, every real cycle is found, a chain is not reported, and the
// resolution lets everyone through; the validator sees no conflict at any tick.
#include <gtest/gtest.h>

#include <array>
#include <functional>

#include "harness.hpp"

namespace hac::fleet {
namespace {

using testing::Harness;

// Two robots meet head on in a corridor: a 2-cycle (each waits for the other's cell). The
// lower-priority one yields: it steps back into the side pocket; both deliver.
TEST(Deadlock, HeadOnTwoCycleIsDetectedAndResolved) {
  Harness h({"........",
             "@.@@@@@@"},
            {{0, 0}, {0, 7}});
  h.award(0, {0, 7}, {0, 7}, 0.9f);
  h.award(1, {0, 0}, {0, 0}, 0.2f);
  ASSERT_TRUE(h.run_until_delivered(2, 400));
  EXPECT_GE(h.world->deadlocks(), 1u);
  EXPECT_GE(h.world->resolved_by_yield(), 1u);
  EXPECT_EQ(h.world->vertex_conflicts(), 0u);
  EXPECT_EQ(h.world->edge_conflicts(), 0u);
  EXPECT_EQ(h.at(0), h.map->index({0, 7}));
  EXPECT_EQ(h.at(1), h.map->index({0, 0}));
}

// Four robots on a 2x2 square, each wanting the next corner clockwise: a 4-cycle that no
// single robot sees. Rerouting (a robot would walk round the square) and priority
// inheritance (the strongest would push the weakest out before any probe returns) are
// off, so only the probe can find it: one member steps out, the others turn, all deliver.
TEST(Deadlock, RotationFourCycleIsDetectedAndResolved) {
  Harness h({"....",
             "....",
             "....",
             "...."},
            {{1, 1}, {1, 2}, {2, 2}, {2, 1}}, Harness::unit_class(), 1, 1, [](FleetConfig& c) {
              c.reservation.reroute = false;
              c.reservation.make_way_delay = 1000;
            });
  h.award(0, {1, 2}, {1, 2}, 0.5f);
  h.award(1, {2, 2}, {2, 2}, 0.6f);
  h.award(2, {2, 1}, {2, 1}, 0.7f);
  h.award(3, {1, 1}, {1, 1}, 0.8f);
  ASSERT_TRUE(h.run_until_delivered(4, 400));
  EXPECT_EQ(h.world->deadlocks(), 1u);  // one cycle, counted once though several confirm it
  EXPECT_EQ(h.world->resolved_by_yield(), 1u);
  EXPECT_EQ(h.world->vertex_conflicts(), 0u);
  EXPECT_EQ(h.world->edge_conflicts(), 0u);
}

// The same square with everything on: priority inheritance breaks the cycle first (the
// strongest asks the weakest to make way), so no deadlock needs resolving; all deliver.
TEST(Deadlock, RotationFourCycleWithPriorityInheritanceNeverDeadlocks) {
  Harness h({"....",
             "....",
             "....",
             "...."},
            {{1, 1}, {1, 2}, {2, 2}, {2, 1}}, Harness::unit_class(), 1, 1,
            [](FleetConfig& c) { c.reservation.reroute = false; });
  h.award(0, {1, 2}, {1, 2}, 0.5f);
  h.award(1, {2, 2}, {2, 2}, 0.6f);
  h.award(2, {2, 1}, {2, 1}, 0.7f);
  h.award(3, {1, 1}, {1, 1}, 0.8f);
  ASSERT_TRUE(h.run_until_delivered(4, 100));
  EXPECT_GE(h.world->make_ways(), 1u);
  EXPECT_EQ(h.world->deadlocks(), 0u);
  EXPECT_EQ(h.world->vertex_conflicts(), 0u);
  EXPECT_EQ(h.world->edge_conflicts(), 0u);
}

// A 3-cycle. On a 4-connected grid, robots waiting for the cell next to them can only form
// even cycles (the grid is bipartite); odd ones need cells reserved further ahead. So the
// test builds the wait-for graph directly: each robot's next cell starts held by the next
// robot (a reservation that robot made earlier and keeps). A waits for B, B for C, C for A.
// The probe goes round three robots that never sense each other; the weakest (A) yields.
TEST(Deadlock, ThreeCycleOfReservationsIsDetectedAndTheWeakestYields) {
  Harness h({".......",
             ".......",
             "......."},
            {{0, 0}, {2, 0}, {2, 6}}, Harness::unit_class(), 1, 1,
            [](FleetConfig& c) {
              c.reservation.reroute = false;
              c.reservation.make_way_delay = 1000;
            },
            {{{0, 1}, 1}, {{2, 1}, 2}, {{2, 5}, 0}});
  h.award(0, {0, 6}, {0, 6}, 0.2f);  // A: east along row 0; (0,1) is "B's"
  h.award(1, {2, 3}, {2, 3}, 0.6f);  // B: east along row 2; (2,1) is "C's"
  h.award(2, {2, 3}, {2, 3}, 0.8f);  // C: west along row 2; (2,5) is "A's"
  h.run_ticks(20);

  EXPECT_EQ(h.world->deadlocks(), 1u);
  EXPECT_EQ(h.world->resolved_by_yield(), 1u);
  EXPECT_NE(h.at(0), h.map->index({0, 0}));  // the victim left its place, round the cycle
  EXPECT_EQ(h.at(1), h.map->index({2, 0}));  // the others still wait on the phantom holds
  EXPECT_EQ(h.at(2), h.map->index({2, 6}));
  EXPECT_EQ(h.world->vertex_conflicts(), 0u);
}

// Twenty robots fill a one-wide ring and each wants the next cell clockwise: a 20-cycle
// spanning robots that only know their neighbour. Detected (the probe carries 20 members);
// nobody can step aside, and no robot ever moves into a held cell.
TEST(Deadlock, TwentyCycleOnAFullRingIsDetected) {
  const std::vector<std::string> rows{"......",
                                      ".@@@@.",
                                      ".@@@@.",
                                      ".@@@@.",
                                      ".@@@@.",
                                      "......"};
  std::vector<mapping::Cell> ring;
  for (int c = 0; c < 6; ++c) ring.push_back({0, c});
  for (int r = 1; r < 6; ++r) ring.push_back({r, 5});
  for (int c = 4; c >= 0; --c) ring.push_back({5, c});
  for (int r = 4; r >= 1; --r) ring.push_back({r, 0});
  ASSERT_EQ(ring.size(), 20u);
  Harness h(rows, ring);
  for (RobotId r = 0; r < 20; ++r) h.award(r, ring[(r + 1) % 20], ring[(r + 1) % 20], 0.1f + 0.04f * static_cast<float>(r));
  h.run_ticks(30);
  EXPECT_GE(h.world->deadlocks(), 1u);
  EXPECT_EQ(h.world->vertex_conflicts(), 0u);
  EXPECT_EQ(h.world->edge_conflicts(), 0u);
}

// Forty robots fill a one-wide ring (a cycle longer than a probe can record), and a queue of
// 36 more waits to enter it from a spur. A probe from far down the queue is full before it
// reaches the ring: it could not see when it came round again, and must die instead of
// circling for ever. Probes stay of the order of the ring's own.
TEST(Deadlock, ProbesIntoACycleLongerThanAProbeCanRecordDie) {
  constexpr int queue = 36;
  auto run = [](bool with_queue) {
    std::vector<std::string> rows(11 + queue, std::string(11, '@'));
    for (int c = 0; c < 11; ++c) rows[0][c] = rows[10][c] = '.';
    for (int r = 0; r < 11; ++r) rows[r][0] = rows[r][10] = '.';
    for (int r = 11; r < 11 + queue; ++r) rows[r][5] = '.';
    std::vector<mapping::Cell> ring;
    for (int c = 0; c < 11; ++c) ring.push_back({0, c});
    for (int r = 1; r < 11; ++r) ring.push_back({r, 10});
    for (int c = 9; c >= 0; --c) ring.push_back({10, c});
    for (int r = 9; r >= 1; --r) ring.push_back({r, 0});
    std::vector<mapping::Cell> starts = ring;
    if (with_queue)
      for (int r = 11; r < 11 + queue; ++r) starts.push_back({r, 5});
    Harness h(rows, starts);
    const auto n = static_cast<RobotId>(ring.size());
    for (RobotId r = 0; r < n; ++r) h.award(r, ring[(r + 1) % n], ring[(r + 1) % n], 0.5f);
    if (with_queue)
      for (RobotId r = n; r < n + queue; ++r) h.award(r, {0, 5}, {0, 5}, 0.5f);  // into the ring
    h.run_ticks(60);
    EXPECT_EQ(h.world->vertex_conflicts(), 0u);
    return h.world->probes();
  };
  const std::uint64_t ring_only = run(false), with_queue = run(true);
  EXPECT_GT(ring_only, 0u);
  EXPECT_LT(with_queue, 4 * ring_only);
}

// A chain is not a cycle: robots queue behind an idle robot in a corridor. It is asked to
// step aside (into the pocket) and does; no deadlock is ever reported.
TEST(Deadlock, ChainBehindAnIdleRobotIsNotADeadlock) {
  Harness h({"........",
             "@@@@@.@@"},
            {{0, 0}, {0, 1}, {0, 2}, {0, 5}});
  h.award(0, {0, 7}, {0, 7}, 0.5f);
  h.award(1, {0, 6}, {0, 6}, 0.5f);
  h.award(2, {0, 7}, {0, 7}, 0.5f);  // robot 3 is idle on the way
  ASSERT_TRUE(h.run_until_delivered(3, 400));
  EXPECT_EQ(h.world->deadlocks(), 0u);
  EXPECT_GE(h.world->make_ways(), 1u);
  EXPECT_EQ(h.world->vertex_conflicts(), 0u);
}

// The same head-on scenario at 1 and 2 workers: identical outcome (virtual time).
TEST(Deadlock, ResolutionIsDeterministicAcrossWorkerCounts) {
  auto run = [](unsigned workers) {
    Harness h({"........",
               "@.@@@@@@"},
              {{0, 0}, {0, 7}}, Harness::unit_class(), workers);
    h.award(0, {0, 7}, {0, 7}, 0.9f);
    h.award(1, {0, 0}, {0, 0}, 0.2f);
    h.run_until_delivered(2, 400);
    return std::make_tuple(h.tick, h.sys->trace_hash(), h.world->deadlocks());
  };
  EXPECT_EQ(run(1), run(2));
}

// A robot that crashed in the gap on the shortest way is a body that never moves. After one
// livelock window the loaded robot behind it goes round, and it remembers the cell for ten
// windows (later plans, a re-route round traffic or the next leg, avoid it).
TEST(Livelock, ABodyThatNeverMovesIsRememberedAndPlannedRound) {
  Harness h({"........",
             "@.@@@@.@",
             "........"},
            {{0, 0}, {1, 1}, {0, 4}});
  h.sys->send(h.robots[1], Crash{});
  h.award(0, {0, 0}, {2, 0});  // loaded at once: a livelock report cannot hand it over
  const CellIndex body = h.map->index({1, 1});
  for (int k = 0; k < 200 && h.world->livelocks() == 0; ++k) h.run_ticks(1);
  ASSERT_EQ(h.world->livelocks(), 1u);
  EXPECT_EQ(h.robot(0).remembers_stuck(body), h.tick + 10 * h.cfg.reservation.stuck_ticks);
  // Plans go round it; pushes still would not (a livelock alone does not make a body).
  EXPECT_EQ(h.robot(0).remembers_silent(body), 0u);
  ASSERT_TRUE(h.run_until_delivered(1, 200));
  EXPECT_EQ(h.world->livelocks(), 1u);
  EXPECT_EQ(h.world->vertex_conflicts(), 0u);
  EXPECT_EQ(h.world->edge_conflicts(), 0u);
  // Two livelock windows later, a leg from the drop back past the body: no second livelock.
  h.run_ticks(2 * h.cfg.reservation.stuck_ticks);
  h.award(0, {0, 0}, {0, 0});
  ASSERT_TRUE(h.run_until_delivered(2, 30));
  EXPECT_EQ(h.world->livelocks(), 1u);
}

// Boxed in: robot 1 stands on robot 0's pickup with robots above (2, in a dead-end pocket)
// and to its right (3, with room beside it). It passes the MakeWay on towards the room, to 3,
// not to the first neighbour it finds (2, up, who can go nowhere); 3 steps right, 1 follows,
// and 0 gets in.
TEST(MakeWay, ABoxedInRobotPassesTheRequestOnTowardsFreeRoom) {
  Harness h({"@@@@@@@@@",
             "@@@@.@@@@",
             "@@@@...@@",
             "@@@@.@@@@",
             "@@@@.@@@@"},
            {{4, 4}, {2, 4}, {1, 4}, {2, 5}});
  h.award(0, {2, 4}, {2, 4}, 0.9f);
  ASSERT_TRUE(h.run_until_delivered(1, 30));  // passed to robot 2 instead, it takes a livelock window (40 ticks)
  EXPECT_EQ(h.world->livelocks(), 0u);
  EXPECT_EQ(h.at(2), h.map->index({1, 4}));  // the one in the pocket never had to move
  EXPECT_EQ(h.world->vertex_conflicts(), 0u);
  EXPECT_EQ(h.world->edge_conflicts(), 0u);
}

// Off a charger, a robot parks clear of the chargers (charger_clearance, 10 cells), not on
// the nearest plain cell: there it stood in the way of the next robot coming to charge, and
// in the default warehouse the charged robots filled the lane along the chargers until some
// of those coming to charge ran dry in the crowd (docs/design/phase2.md, "Parking").
TEST(Parking, ARobotThatHasChargedParksClearOfTheChargers) {
  RobotClass cls = Harness::unit_class();
  cls.battery_capacity = 10000;
  cls.energy_per_cell = 1;
  cls.energy_per_load = 300;
  Harness h({"C..............."}, {{0, 1}}, cls, 1, 1, [](FleetConfig& c) { c.sim.battery_low = 0.94; });
  h.award(0, {0, 5}, {0, 1});  // two loads: 6% of the battery, below battery_low
  ASSERT_TRUE(h.run_until_delivered(1, 20));
  bool charged = false;
  for (int k = 0; k < 200 && !(charged && h.robot(0).mode() == Robot::Mode::idle); ++k) {
    h.run_ticks(1);
    charged = charged || h.robot(0).mode() == Robot::Mode::charging;
  }
  ASSERT_TRUE(charged);
  ASSERT_EQ(h.robot(0).mode(), Robot::Mode::idle);
  EXPECT_EQ(h.at(0), h.map->index({0, 10}));
}

// A robot on its way to charge with less than twice the battery reserve left outranks every
// other robot (Robot::low_battery_rank). Robot 0 has been on its way east for 25
// ticks and ranks above robot 1 by age when robot 1, short of energy, sets out west for the
// charger: they meet head on past the pocket, and robot 0 is the one that backs into it.
// Without the rank, robot 1 backed off east instead. At 30% of the default warehouse's free cells,
// robots on the way to charge were pushed about and re-routed through the crowd until they
// ran flat (docs/design/phase2.md, "Charging is urgent").
TEST(MakeWay, ARobotShortOfEnergyOnItsWayToChargeOutranksEveryOther) {
  RobotClass cls = Harness::unit_class();
  cls.battery_capacity = 10000;
  cls.energy_per_cell = 1;
  cls.energy_idle = 0;
  Harness h(
      {"C.......................................", "@@@@@@@@@@@@@@@@@@@@@@@@@@@@@.@@@@@@@@@@"},
      {{0, 1}, {0, 38}}, cls);
  const CellIndex pocket = h.map->index({1, 29});
  h.award(0, {0, 39}, {0, 39}, 0.9f);
  h.run_ticks(25);                        // robot 0 at (0, 26), aged 25 ticks (+0.5)
  h.sys->send(h.robots[1], Drain{0.15});  // 1,500 J: short of 2 x reserve (0.1) = 2,000 J
  h.award(1, {0, 39}, {0, 39}, 0.9f);     // cannot afford it: gives it back, goes to charge
  bool zero_in_pocket = false, one_in_pocket = false, one_charged = false;
  for (int k = 0; k < 200 && !one_charged; ++k) {
    h.run_ticks(1);
    zero_in_pocket = zero_in_pocket || h.at(0) == pocket;
    one_in_pocket = one_in_pocket || h.at(1) == pocket;
    one_charged = h.robot(1).mode() == Robot::Mode::charging;
  }
  EXPECT_TRUE(one_charged);
  EXPECT_TRUE(zero_in_pocket);
  EXPECT_FALSE(one_in_pocket);
  EXPECT_EQ(h.world->vertex_conflicts(), 0u);
  EXPECT_EQ(h.world->edge_conflicts(), 0u);
}

// An idle robot whose battery idle drain takes below battery_low goes to charge by itself.
// Before, an idle robot looked at its battery only when something moved it, and one that
// stood idle long enough could run flat where it stood.
TEST(Parking, AnIdleRobotThatDrainsBelowBatteryLowGoesToCharge) {
  RobotClass cls = Harness::unit_class();
  cls.battery_capacity = 1000;
  cls.energy_idle = 1;
  Harness h({"C.........."}, {{0, 10}}, cls);  // battery_low 0.25: 750 s of standing idle
  h.award(0, {0, 10}, {0, 10});
  ASSERT_TRUE(h.run_until_delivered(1, 20));
  bool charging = false;
  while (!charging && static_cast<double>(h.tick) * h.world->tick_seconds() < 900) {
    h.run_ticks(1);
    charging = h.robot(0).mode() == Robot::Mode::charging;
  }
  EXPECT_TRUE(charging);
  // Not before the drain took it below 25%: 920 J after the two loads, 670 s to 250 J.
  EXPECT_GT(static_cast<double>(h.tick) * h.world->tick_seconds(), 670.0);
}

/// A robot that, after one task, has 200 J of 1,000 left (below battery_low) and goes to charge.
RobotClass one_task_then_charge() {
  RobotClass cls = Harness::unit_class();
  cls.battery_capacity = 1000;
  cls.energy_per_cell = 1;
  cls.energy_per_cell_per_kg = 0;
  cls.energy_idle = 0;
  cls.energy_per_load = 400;
  return cls;
}

// A robot that must charge passes the nearer charger, crowded by four idle robots, for the
// farther one (sim.charger_crowd_limit, here 3 within 2 cells): at 30% of the free cells,
// robots on their way to a charger in a jam ran flat there. With the limit off it takes the
// nearer one.
TEST(Parking, ARobotGoingToChargePassesACrowdedCharger) {
  const RobotClass cls = one_task_then_charge();
  for (const std::uint32_t limit : {3u, 0u}) {
    const auto crowd = [&](FleetConfig& c) {
      c.sim.charger_crowd_limit = limit;
      c.sim.charger_crowd_radius = 2;
    };
    // clang-format off
    Harness h({"...........",
               "C.........C",
               "..........."},
              {{1, 4}, {0, 0}, {0, 1}, {2, 0}, {2, 1}}, cls, 1, 1, crowd);
    // clang-format on
    h.award(0, {1, 4}, {1, 4});
    ASSERT_TRUE(h.run_until_delivered(1, 20));
    for (int k = 0; k < 40 && h.robot(0).mode() != Robot::Mode::charging; ++k) h.run_ticks(1);
    ASSERT_EQ(h.robot(0).mode(), Robot::Mode::charging) << "limit " << limit;
    EXPECT_EQ(h.at(0), h.map->index({1, limit > 0 ? 10 : 0})) << "limit " << limit;
    for (RobotId r = 1; r < 5; ++r) EXPECT_NE(h.at(r), h.at(0));
    EXPECT_EQ(h.world->vertex_conflicts() + h.world->edge_conflicts(), 0u);
  }
}

/// The cells where robots 0 and 1 first charge, run for up to `limit` ticks (invalid_cell for
/// one that does not); `each_tick` runs after every tick.
std::array<CellIndex, 2> where_both_charge(Harness& h, int limit,
                                           const std::function<void()>& each_tick = {}) {
  std::array<CellIndex, 2> at{mapping::invalid_cell, mapping::invalid_cell};
  for (int k = 0; k < limit && (at[0] == mapping::invalid_cell || at[1] == mapping::invalid_cell);
       ++k) {
    h.run_ticks(1);
    if (each_tick) each_tick();
    for (RobotId r = 0; r < 2; ++r)
      if (at[r] == mapping::invalid_cell && h.robot(r).mode() == Robot::Mode::charging)
        at[r] = h.at(r);
  }
  return at;
}

/// A 3 x 11 room with a charger in each top corner: the booking scenarios below.
std::vector<std::string> two_chargers_room() {
  // clang-format off
  return {"C.........C",
          "...........",
          "..........."};
  // clang-format on
}

// A robot going to charge books its charger (RobotRecord::charger, World::charger_taker), and
// another passes a charger that is booked, though nobody stands on it yet. Robot 0 sets out
// for the charger on the left (6 cells; the right one is 8); robot 1, a few ticks later, is 3
// cells from it and 9 from the other, and takes the other. Before, robot 1 took the nearer
// one and got there first, and robot 0 waited behind it, then went on to the other. At 30% of
// the free cells, robots that chose one charger together queued at it, and went on from one
// taken charger to the next along the edge until they ran flat (docs/design/phase2.md).
TEST(Parking, ARobotGoingToChargePassesAChargerAnotherHasBooked) {
  Harness h(two_chargers_room(), {{2, 4}, {1, 2}}, one_task_then_charge());
  h.award(0, {2, 4}, {2, 4});
  ASSERT_TRUE(h.run_until_delivered(1, 10));
  h.run_ticks(2);
  ASSERT_EQ(h.robot(0).mode(), Robot::Mode::to_charger);
  ASSERT_NE(h.at(0), h.map->index({0, 0}));  // not there yet: only booked
  EXPECT_EQ(h.world->charger_taker(h.map->index({0, 0}), false), 0u);
  h.award(1, {1, 2}, {1, 2});
  RobotId right_taker = no_robot;
  const auto at = where_both_charge(h, 60, [&] {
    if (right_taker == no_robot) right_taker = h.world->charger_taker(h.map->index({0, 10}), false);
  });
  EXPECT_EQ(at[0], h.map->index({0, 0}));
  EXPECT_EQ(at[1], h.map->index({0, 10}));
  EXPECT_EQ(right_taker, 1u);
  EXPECT_EQ(h.world->vertex_conflicts() + h.world->edge_conflicts(), 0u);
}

// Two robots that choose one charger in the same tick: the booking goes to the lower id,
// and the other chooses again at its next step, before it has moved towards the first. Both
// are 5 cells from the charger on the left; robot 1 is 7 from the one on the right.
TEST(Parking, TwoRobotsThatChooseOneChargerInOneTickTakeTwo) {
  Harness h(two_chargers_room(), {{2, 3}, {1, 4}}, one_task_then_charge());
  h.award(0, {2, 3}, {2, 3});
  h.award(1, {1, 4}, {1, 4});
  bool one_went_west = false;
  const auto at = where_both_charge(
      h, 60, [&] { one_went_west = one_went_west || h.map->cell(h.at(1)).col < 4; });
  EXPECT_EQ(at[0], h.map->index({0, 0}));
  EXPECT_EQ(at[1], h.map->index({0, 10}));
  EXPECT_FALSE(one_went_west);
  EXPECT_EQ(h.world->vertex_conflicts() + h.world->edge_conflicts(), 0u);
}

// On its way to a free charger it has booked, a robot stopped for a livelock window waits
// on (the way is jammed, and going on to the next charger costs energy that waiting does
// not); stopped a second time at the same cell, it goes to another charger. Here the cell is
// a crashed robot's, in a one-wide corridor: the robot charges at the far charger, but not
// before two windows (2 x 40 ticks). Before, it went on to the next charger at the first
// livelock; at 30% of the free cells, robots went from charger to charger along the edge,
// through the jam, until they ran flat.
TEST(Parking, ARobotStoppedOnItsWayToItsChargerWaitsOneLivelockWindowThenGoesToAnother) {
  Harness h({"C...........C"}, {{0, 4}, {0, 2}}, one_task_then_charge());
  h.sys->send(h.robots[1], Crash{});
  h.award(0, {0, 4}, {0, 4});  // then 200 J: to the charger on the left (4 cells; 8 to the right)
  const std::uint64_t window = h.cfg.reservation.stuck_ticks;
  std::uint64_t charging_at = 0;
  for (std::uint64_t k = 0; k < 6 * window && charging_at == 0; ++k) {
    h.run_ticks(1);
    if (h.robot(0).mode() == Robot::Mode::charging) charging_at = h.tick;
  }
  ASSERT_GT(charging_at, 0u);
  EXPECT_EQ(h.at(0), h.map->index({0, 12}));
  EXPECT_GT(charging_at, 2 * window);
  EXPECT_GE(h.world->livelocks(), 2u);
  EXPECT_EQ(h.world->vertex_conflicts() + h.world->edge_conflicts(), 0u);
}

// A boxed-in robot passes a MakeWay on towards the nearest room, here through a robot that
// crashed (2, on the right). The crashed one never moves; after three tries (relay_patience)
// robot 1 remembers its cell, pushes down through 3 and 4 instead, and robot 0 gets in
// before its livelock window (40 ticks). Before, every request went to the body, for ever.
TEST(MakeWay, APushThatABodyNeverAnswersGoesRoundIt) {
  Harness h({"@@@@@",
             "....@",
             "@.@@@",
             "@.@@@",
             "@.@@@"},
            {{1, 0}, {1, 1}, {1, 2}, {2, 1}, {3, 1}});
  h.sys->send(h.robots[2], Crash{});
  h.award(0, {1, 1}, {1, 1}, 0.9f);
  ASSERT_TRUE(h.run_until_delivered(1, 39));
  EXPECT_EQ(h.world->livelocks(), 0u);
  EXPECT_GT(h.robot(1).remembers_stuck(h.map->index({1, 2})), h.tick);
  EXPECT_GT(h.robot(1).remembers_silent(h.map->index({1, 2})), h.tick);  // pushes go round it too
  EXPECT_EQ(h.at(2), h.map->index({1, 2}));
  EXPECT_EQ(h.world->vertex_conflicts(), 0u);
  EXPECT_EQ(h.world->edge_conflicts(), 0u);
}

// The other side of the rule above: a live robot that cannot move yet is not a body. In a
// one-wide corridor robot 0 pushes idle robot 1, which passes the push on to idle robot 2,
// which passes it on to robot 3, loaded and on its way, itself waiting behind robot 4,
// crashed. Nobody moves, but 1 and 2 pass the push on and 3 is on its way, so each answers
// (MakeWayHeard) and none is taken for a body. Judged by position alone, robot 1 took robot
// 2 for a body after three pushes, and robot 2 took robot 3 (in generated warehouses,
// whole chains of idle robots were taken for bodies that way, and pushes stopped there).
TEST(MakeWay, ALiveChainThatCannotMoveYetIsNotTakenForBodies) {
  Harness h({"@@@@@@@@",
             "........",
             "@@@@@@@@"},
            {{1, 0}, {1, 1}, {1, 2}, {1, 3}, {1, 4}});
  h.sys->send(h.robots[4], Crash{});
  h.award(0, {1, 7}, {1, 7}, 0.3f);
  h.award(3, {1, 7}, {1, 7}, 0.9f);
  h.run_ticks(30);
  for (RobotId r = 0; r < 5; ++r) EXPECT_EQ(h.at(r), h.map->index({1, static_cast<std::int32_t>(r)}));
  EXPECT_LE(h.robot(1).remembers_stuck(h.map->index({1, 2})), h.tick);
  EXPECT_LE(h.robot(2).remembers_stuck(h.map->index({1, 3})), h.tick);
  EXPECT_LE(h.robot(1).remembers_silent(h.map->index({1, 2})), h.tick);
  EXPECT_LE(h.robot(2).remembers_silent(h.map->index({1, 3})), h.tick);
  EXPECT_EQ(h.world->vertex_conflicts(), 0u);
  EXPECT_EQ(h.world->edge_conflicts(), 0u);
}

// A push that reaches a robot after it has left the requester's way (it stands on none of
// the cells sent, and holds none) is ignored: stepping aside again could only take it back
// into the way. One that finds it on the way moves it.
TEST(MakeWay, APushThatFindsItsRobotOffTheWayIsIgnored) {
  Harness h({"@@@@@@",
             "......",
             "@@@@@@"},
            {{1, 0}, {1, 2}});
  MakeWay stale;
  stale.from = 0;
  stale.priority = 1;
  stale.from_cell = h.map->index({1, 0});
  stale.avoid[0] = h.map->index({1, 1});
  stale.avoid_count = 1;
  h.sys->send(h.robots[1], stale);
  h.run_ticks(6);
  EXPECT_EQ(h.at(1), h.map->index({1, 2}));
  MakeWay fresh = stale;
  fresh.avoid[1] = h.map->index({1, 2});
  fresh.avoid[2] = h.map->index({1, 3});
  fresh.avoid_count = 3;
  h.sys->send(h.robots[1], fresh);
  h.run_ticks(6);
  EXPECT_EQ(h.at(1), h.map->index({1, 4}));
}

// Pushed along a one-wide corridor with no refuge off the requester's way, a robot moves on
// ahead along the way, never back towards the requester. Robot 0 (the requester, at the
// right) sends its way, the four cells to its left; robot 1 stands on the third, robot 2 on
// the fourth. Robot 1 passes the push on to robot 2, which steps on to the end, and follows
// it. Before, robot 1's fallback was any free cell but the requester's: the one between them.
TEST(MakeWay, APushedRobotMovesOnAheadNotBackTowardsTheRequester) {
  Harness h({"@@@@@@@",
             ".......",
             "@@@@@@@"},
            {{1, 5}, {1, 2}, {1, 1}});
  MakeWay push;
  push.from = 0;
  push.priority = 1;
  push.from_cell = h.map->index({1, 5});
  for (std::int32_t k = 0; k < 4; ++k) push.avoid[k] = h.map->index({1, 4 - k});
  push.avoid_count = 4;
  h.sys->send(h.robots[1], push);
  bool went_back = false;
  for (int k = 0; k < 12; ++k) {
    h.run_ticks(1);
    went_back = went_back || h.at(1) == h.map->index({1, 3});
  }
  EXPECT_FALSE(went_back);
  EXPECT_EQ(h.at(2), h.map->index({1, 0}));
  EXPECT_EQ(h.at(1), h.map->index({1, 1}));
  EXPECT_EQ(h.at(0), h.map->index({1, 5}));
  EXPECT_EQ(h.world->vertex_conflicts(), 0u);
}

// Priority ages from the start of a leg, as in PIBT, not only while blocked. Robot 0 (task
// priority 0.3) has been on its way along a one-wide corridor for 50 ticks when robot
// 1 (0.9) leaves the pocket near the far end, heading the other way. They meet head on.
// Robot 0 now outranks robot 1 (0.3 + 0.02 per tick on its way), so robot 1 backs into its
// pocket and robot 0 delivers first. Ageing only while blocked, robot 1 outranked it, and
// robot 0 was pushed back the length of the corridor.
TEST(MakeWay, ARobotLongOnItsWayOutranksOneThatHasJustSetOut) {
  Harness h({std::string(80, '.'), std::string(74, '@') + "." + std::string(5, '@')}, {{0, 0}, {1, 74}});
  h.award(0, {0, 79}, {0, 79}, 0.3f);
  h.run_ticks(50);
  ASSERT_GT(h.map->cell(h.at(0)).col, 30);
  ASSERT_LT(h.map->cell(h.at(0)).col, 60);
  h.award(1, {0, 0}, {0, 0}, 0.9f);
  const std::vector<RobotId> order = h.run_until_robots_delivered(2, 300);
  ASSERT_EQ(order.size(), 2u);
  EXPECT_EQ(order[0], 0u);
  EXPECT_EQ(h.world->vertex_conflicts(), 0u);
  EXPECT_EQ(h.world->edge_conflicts(), 0u);
}

// Ahead along the way can be a dead end. Robot 0 comes down to its pickup, a dead end below
// robot 1 (idle, at the junction); robot 1 has no refuge off robot 0's way, but robot 2
// beside it has room behind it. Robot 1 passes the push on to robot 2, which moves over, and
// steps aside after it; robot 0 gets in. Going ahead, robot 1 stepped into the dead end,
// onto robot 0's pickup, and had to be pushed out again the way robot 0 came.
TEST(MakeWay, APushedRobotAsksANeighbourWithRoomBeforeGoingAheadIntoADeadEnd) {
  Harness h({"@@@@.@",
             ".....@",
             "@@@@.@"},
            {{0, 4}, {1, 4}, {1, 3}});
  h.award(0, {2, 4}, {2, 4}, 0.5f);
  bool into_dead_end = false;
  for (int k = 0; k < 40 && h.delivered.empty(); ++k) {
    h.run_ticks(1);
    into_dead_end = into_dead_end || h.at(1) == h.map->index({2, 4});
  }
  ASSERT_EQ(h.delivered.size(), 1u);
  EXPECT_FALSE(into_dead_end);
  EXPECT_EQ(h.world->vertex_conflicts(), 0u);
  EXPECT_EQ(h.world->edge_conflicts(), 0u);
}

// A queue: robot 1 waits on robot 2 (idle) for the cell before the pickup; robot 0, of
// higher priority and bound for the same pickup, waits on robot 1. Stepping aside into the
// pocket above would not let robot 0 through (it would wait on robot 2 next, and the two
// took turns at the head of the queue, pushing each other back, in one warehouse until the
// horizon). So robot 1 passes robot 0's push on to robot 2, keeps its place, and delivers
// first (then steps on, out of robot 0's way).
TEST(MakeWay, ARobotInAQueuePassesAPushFromBehindOnToTheOneAhead) {
  Harness h({"@@@@.@.@@",
             "........."},
            {{1, 2}, {1, 4}, {1, 5}});
  h.award(0, {1, 6}, {1, 6}, 0.9f);
  h.award(1, {1, 6}, {1, 6}, 0.2f);
  bool robot1_stepped_aside = false;
  const std::vector<RobotId> order = h.run_until_robots_delivered(
      2, 60, [&] { robot1_stepped_aside = robot1_stepped_aside || h.at(1) == h.map->index({0, 4}); });
  ASSERT_EQ(order.size(), 2u);
  EXPECT_FALSE(robot1_stepped_aside);
  EXPECT_EQ(order[0], 1u);
  EXPECT_EQ(h.at(2), h.map->index({0, 6}));  // robot 2 made way into its pocket
  EXPECT_EQ(h.world->vertex_conflicts(), 0u);
  EXPECT_EQ(h.world->edge_conflicts(), 0u);
}

/// Runs until robot 0 gives its job back (at most 6 livelock windows), and checks that it
/// gave it up as blocked: nothing delivered, nothing queued, the load set down, no conflict.
void run_until_given_up_as_blocked(Harness& h) {
  for (std::uint64_t i = 0; i < 6 * h.cfg.reservation.stuck_ticks && h.given_back.empty(); ++i) h.run_ticks(1);
  ASSERT_EQ(h.given_back.size(), 1u);
  EXPECT_TRUE(h.given_back[0].blocked);
  EXPECT_TRUE(h.delivered.empty());
  EXPECT_EQ(h.robot(0).queued(), 0u);
  EXPECT_EQ(h.world->robot_record(0).carrying, no_task);
  EXPECT_EQ(h.world->vertex_conflicts() + h.world->edge_conflicts(), 0u);
}

// A drop held by a body: robot 1 crashed on it. Robot 0, loaded, waits in front of it.
// Once robot 1's monitor has declared it failed (its heartbeats stopped), the drop's cell
// tells robot 0 a body holds it (Waiting::holder_failed), and robot 0 gives the job up as
// blocked (its task expires: TaskActor.GivenBackAsBlockedItExpires), sets the load down and
// is free for the next job, before its first livelock window. Before, it waited there
// until the horizon; then, until three windows had passed (the rule of the next test).
TEST(Livelock, ADropHeldByABodyIsGivenUpAsBlocked) {
  Harness h({"......D"}, {{0, 0}, {0, 6}}, Harness::unit_class(), 1, 1,
            [](FleetConfig& c) { c.faults.heartbeats = true; });
  h.sys->send(h.robots[1], Crash{});
  h.award(0, {0, 1}, {0, 6});
  run_until_given_up_as_blocked(h);
  EXPECT_LT(h.tick, h.cfg.reservation.stuck_ticks);
  EXPECT_EQ(h.world->livelocks(), 0u);
}

// The same drop, with a second body in front of it (robot 2), so robot 0 never asks the
// drop's cell. At each livelock window it sees the same robot on its drop, 1 cell beyond
// the body it waits for; after three (3 K ticks) it asks robot 1's monitor, which has
// declared it failed, and gives the job up as blocked (BodyQuery, BodyReply).
TEST(Livelock, ADropHeldByABodyOutOfReachIsGivenUpAfterThreeWindows) {
  Harness h({"......D"}, {{0, 0}, {0, 6}, {0, 5}}, Harness::unit_class(), 1, 1,
            [](FleetConfig& c) { c.faults.heartbeats = true; });
  h.sys->send(h.robots[1], Crash{});
  h.sys->send(h.robots[2], Crash{});
  h.award(0, {0, 1}, {0, 6});
  run_until_given_up_as_blocked(h);
  EXPECT_GE(h.tick, 4 * h.cfg.reservation.stuck_ticks);  // the first sighting is at the first livelock, K ticks in
  EXPECT_TRUE(h.robot(0).knows_body(h.map->index({0, 5})));
}

// A body in the short way: robot 1 crashed in the top row, between robot 0 and its drop.
// The way round is 6 cells longer, more than the 4 a reroute adds for a robot it senses, so
// a reroute keeps robot 0 waiting in front of it. Once robot 1's monitor declares it failed
// (its heartbeats stopped), its cell tells robot 0 it is a body (Waiting::holder_failed):
// robot 0 plans round it at once, well inside its livelock window (before, it waited K
// ticks, and forgot the cell ten windows later). It keeps knowing it: far more than ten
// windows later, its next trip that way plans round the body from the start.
TEST(Livelock, ABodyTheMonitorDeclaredFailedIsPlannedRoundAtOnceAndNotForgotten) {
  // clang-format off
  Harness h({"........D",
             ".@@@@@@@.",
             ".@@@@@@@.",
             "........."},
            {{0, 0}, {0, 4}}, Harness::unit_class(), 1, 1, [](FleetConfig& c) { c.faults.heartbeats = true; });
  // clang-format on
  h.sys->send(h.robots[1], Crash{});
  const CellIndex body = h.map->index({0, 4});
  const std::uint64_t k = h.cfg.reservation.stuck_ticks;
  h.award(0, {0, 0}, {0, 8});
  ASSERT_TRUE(h.run_until_delivered(1, k));
  EXPECT_EQ(h.world->livelocks(), 0u);
  EXPECT_TRUE(h.robot(0).knows_body(body));
  EXPECT_EQ(h.robot(0).remembers_stuck(body), 0u);  // no livelock told it
  h.run_ticks(12 * k);
  EXPECT_TRUE(h.robot(0).knows_body(body));
  // Back to the left end and again to the drop: round the body both ways, never waiting.
  h.award(0, {0, 0}, {0, 8});
  bool next_to_body = false;
  for (std::uint64_t i = 0; i < 3 * k && h.delivered.size() < 2; ++i) {
    h.run_ticks(1);
    const mapping::Cell at = h.map->cell(h.at(0));
    next_to_body = next_to_body || (at.row == 0 && (at.col == 3 || at.col == 5));
  }
  ASSERT_EQ(h.delivered.size(), 2u);
  EXPECT_FALSE(next_to_body);
  EXPECT_EQ(h.world->livelocks(), 0u);
  EXPECT_EQ(h.world->vertex_conflicts() + h.world->edge_conflicts(), 0u);
}

// Without a failure detector (no heartbeats) a robot cannot tell a body from a robot that
// is merely boxed in: it never gives the job up.
TEST(Livelock, WithoutAFailureDetectorADropHeldByABodyIsNotGivenUp) {
  Harness h({"......D"}, {{0, 0}, {0, 6}});
  h.sys->send(h.robots[1], Crash{});
  h.award(0, {0, 1}, {0, 6});
  h.run_ticks(10 * h.cfg.reservation.stuck_ticks);
  EXPECT_TRUE(h.given_back.empty());
  EXPECT_EQ(h.world->robot_record(0).carrying, 0u);  // task 0 still on board
}

// Not a body: the drop is held by a robot handling a load there for 100 ticks (more than two
// livelock windows). The loaded robot waiting in front of it reports a livelock and sees it
// there, but it leaves (into the pocket below) before three windows have passed; the loaded
// robot delivers, and gives nothing back.
TEST(Livelock, ADropHeldByARobotHandlingThereIsNotGivenUp) {
  Harness h({".......D",
             "@@@@@@@."},
            {{0, 0}, {0, 6}}, Harness::unit_class(), 1, 1, [](FleetConfig& c) {
              c.tasks.handling_time = 100;
              c.faults.heartbeats = true;
            });
  h.award(0, {0, 1}, {0, 7});
  h.award(1, {0, 6}, {0, 7});
  ASSERT_TRUE(h.run_until_delivered(2, 400));
  EXPECT_TRUE(h.given_back.empty());
  EXPECT_GE(h.world->livelocks(), 1u);  // so it did look
  EXPECT_EQ(h.world->vertex_conflicts() + h.world->edge_conflicts(), 0u);
}


// Robot 6, loaded, stands at the right end of the aisle, between two ways to its drop at the
// left end: over the top, held by robots 2 and 0, and along the bottom, held by robots 5, 4
// and 3, all idle. From (1, 8) the bottom looked cheaper (the robots it senses cost extra),
// from (2, 8) the top. With a reroute allowed once per wait, every step began a new wait, so
// it turned back and forth a cell each way, and rerouted before it had waited long enough to
// push (it delivered at tick 213, after 67 moves, once livelock handling stepped in). With
// at most three reroutes until it comes a step closer to the drop, it then waits, pushes,
// and makes its way along.
TEST(Reroute, ARobotBetweenTwoBlockedWaysPushesInsteadOfTurningBackAndForth) {
  Harness h({".........",
             "D@@@@@@..",
             "........."},
            {{0, 7}, {0, 8}, {1, 7}, {2, 0}, {2, 2}, {2, 7}, {1, 8}});
  h.award(6, {1, 8}, {1, 0}, 0.5f);
  int moves = 0;
  mapping::CellIndex last = h.at(6);
  const std::vector<RobotId> order = h.run_until_robots_delivered(1, 80, [&] {
    if (h.at(6) != last) {
      ++moves;
      last = h.at(6);
    }
  });
  ASSERT_EQ(order.size(), 1u);
  EXPECT_LE(moves, 20);  // the way is 10 cells
  EXPECT_EQ(h.world->vertex_conflicts(), 0u);
  EXPECT_EQ(h.world->edge_conflicts(), 0u);
}

}  // namespace
}  // namespace hac::fleet
