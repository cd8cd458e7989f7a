// The world's charger bookings: who holds a charger's booking after each tick's commit, and
// how World::free_charger passes booked chargers (docs/design/phase2.md, "Parking"); and the
// order in which a robot's plan gives up the cells it avoids (World::plan_preferring).
#include "hac/fleet/world.hpp"

#include <gtest/gtest.h>

#include <algorithm>

namespace hac::fleet {
namespace {

/// One row of 40 cells with chargers at columns 0, 5 and 30, and `robots` ground robots (and
/// one drone, the last) along it from column 10.
struct Row {
  std::shared_ptr<mapping::GridMap> map;
  FleetConfig cfg;
  std::unique_ptr<World> world;
  std::uint64_t tick = 0;

  explicit Row(RobotId robots) {
    auto m = std::make_shared<mapping::GridMap>(1, 40, "row");
    for (const std::int32_t col : {0, 5, 30})
      m->set_terrain(m->index({0, col}), mapping::Terrain::charger);
    map = m;
    RobotClass ground, drone;
    drone.name = "drone";
    drone.aerial = true;
    cfg.classes = {ground, drone};
    cfg.robots = robots + 1;
    std::vector<std::uint32_t> classes(robots, 0);
    classes.push_back(1);
    std::vector<CellIndex> starts;
    for (RobotId r = 0; r <= robots; ++r)
      starts.push_back(map->index({0, static_cast<std::int32_t>(10 + r)}));
    world = std::make_unique<World>(map, cfg, classes, starts);
  }
  CellIndex charger(std::int32_t col) const { return map->index({0, col}); }
  /// Robot `r` books charger `col` (on its way there), or gives up its booking (col < 0).
  void book(RobotId r, std::int32_t col, RobotActivity a = RobotActivity::moving) {
    world->robot_record(r).charger = col < 0 ? mapping::invalid_cell : charger(col);
    world->robot_record(r).activity = a;
  }
  void commit() { world->commit_tick(++tick); }
};

TEST(ChargerBookings, AChargerStaysWithItsFirstBookerThenGoesToTheLowestId) {
  Row w(4);
  w.book(2, 5);
  w.commit();
  EXPECT_EQ(w.world->charger_taker(w.charger(5), false), 2u);
  w.book(1, 5);  // later, though of a lower id: the booking stays with robot 2
  w.book(3, 5);
  w.commit();
  EXPECT_EQ(w.world->charger_taker(w.charger(5), false), 2u);
  w.book(2, 5, RobotActivity::charging);  // charging on it: still its booking
  w.commit();
  EXPECT_EQ(w.world->charger_taker(w.charger(5), false), 2u);
  w.book(2, -1, RobotActivity::idle);  // charged and gone: the lowest id that books it
  w.commit();
  EXPECT_EQ(w.world->charger_taker(w.charger(5), false), 1u);
  w.book(1, 5, RobotActivity::dead);  // a robot that ran flat on the way books nothing
  w.commit();
  EXPECT_EQ(w.world->charger_taker(w.charger(5), false), 3u);
  EXPECT_EQ(w.world->charger_taker(w.charger(0), false), no_robot);
  EXPECT_EQ(w.world->charger_taker(w.map->index({0, 20}), false), no_robot);  // no charger
}

TEST(ChargerBookings, DronesAndGroundRobotsBookOnTheirOwnLayers) {
  Row w(2);
  const RobotId drone = 2;
  w.book(drone, 5);
  w.book(1, 5);
  w.commit();
  EXPECT_EQ(w.world->charger_taker(w.charger(5), true), drone);
  EXPECT_EQ(w.world->charger_taker(w.charger(5), false), 1u);
}

TEST(ChargerBookings, FreeChargerPassesBookedChargersAmongItsCandidatesOnly) {
  Row w(3);
  const CellIndex from = w.map->index({0, 2});  // 2 cells from column 0, 3 from 5, 28 from 30
  EXPECT_EQ(w.world->free_charger(from, false, mapping::invalid_cell, 2, 0, 0, 0), w.charger(0));
  w.book(1, 0);
  w.commit();
  EXPECT_EQ(w.world->free_charger(from, false, mapping::invalid_cell, 2, 0, 0, 0), w.charger(5));
  EXPECT_EQ(w.world->free_charger(from, false, mapping::invalid_cell, 2, 0, 0, 1),
            w.charger(0));  // its own
  w.book(2, 5);
  w.commit();
  // Both candidates booked: the farther free charger is beyond them, so the bookings give way.
  EXPECT_EQ(w.world->free_charger(from, false, mapping::invalid_cell, 2, 0, 0, 0), w.charger(0));
  EXPECT_EQ(w.world->free_charger(from, false, mapping::invalid_cell, 3, 0, 0, 0), w.charger(30));
  // The crowd pass (a limit above 0, nobody crowded here) keeps to the same candidates.
  EXPECT_EQ(w.world->free_charger(from, false, mapping::invalid_cell, 2, 5, 2.0, 0), w.charger(0));
  EXPECT_EQ(w.world->free_charger(from, false, mapping::invalid_cell, 3, 5, 2.0, 0), w.charger(30));
}

/// A ring of 16 cells round a 1 x 5 shelf: from the top-left corner to the top-right one,
/// 6 moves along the top, 10 round the bottom.
struct Ring {
  std::shared_ptr<mapping::GridMap> map;
  FleetConfig cfg;
  std::unique_ptr<World> world;
  Ring() {
    auto m = std::make_shared<mapping::GridMap>(3, 7, "ring");
    for (std::int32_t col = 1; col <= 5; ++col)
      m->set_terrain(m->index({1, col}), mapping::Terrain::obstacle);
    map = m;
    cfg.robots = 1;
    world = std::make_unique<World>(map, cfg, std::vector<std::uint32_t>{0},
                                    std::vector<CellIndex>{map->index({0, 0})});
  }
  CellIndex at(std::int32_t row, std::int32_t col) const { return map->index({row, col}); }
  bool passes(const planning::GridPath& p, CellIndex c) const {
    return std::find(p.begin(), p.end(), c) != p.end();
  }
};

// The livelock-memory ordering rule (docs/design/phase2.md, "Livelock"): a robot that yielded
// to a cycle on the top row keeps off it (`keep`) and remembers a cell of the bottom row where
// a livelock stopped it (`prefer`). No way avoids both: the cycle comes first, and the plan
// goes round the bottom, through the remembered cell. Dropping both at once, as before, sent
// the robot back into the cycle along the top (a one-wide ring, every 9 ticks until the
// horizon: ReservationCompletion.TheEighteenCellRingCaseEnds).
TEST(PlanPreferring, WithNoWayRoundBothTheCellsToKeepOffComeFirst) {
  Ring r;
  const CellIndex from = r.at(0, 0), to = r.at(0, 6), cycle = r.at(0, 3), remembered = r.at(2, 3);
  const CellIndex keep[] = {cycle}, prefer[] = {remembered};
  const auto p = r.world->plan_preferring(from, to, false, keep, prefer);
  ASSERT_EQ(p.size(), 11u);  // round the bottom: 10 moves
  EXPECT_TRUE(r.passes(p, remembered));
  EXPECT_FALSE(r.passes(p, cycle));
  // With a way round both (the remembered cell elsewhere), both are kept off.
  const CellIndex elsewhere[] = {r.at(2, 6)};
  EXPECT_EQ(r.world->plan_preferring(from, to, false, keep, {}).size(), 11u);
  EXPECT_FALSE(r.passes(r.world->plan_preferring(from, to, false, {}, prefer), remembered));
  const auto q = r.world->plan_preferring(r.at(0, 1), r.at(2, 5), false, keep, elsewhere);
  EXPECT_FALSE(r.passes(q, cycle));
  EXPECT_FALSE(r.passes(q, r.at(2, 6)));
  // Nothing avoids the cells to keep off (both ways cut): the plain shortest path.
  const CellIndex both_ways[] = {cycle, remembered};
  EXPECT_EQ(r.world->plan_preferring(from, to, false, both_ways, {}).size(), 7u);
  EXPECT_EQ(r.world->plan_preferring(from, to, false, keep, both_ways).size(), 11u);
}

}  // namespace
}  // namespace hac::fleet
