// The robot actor: it bids only for what it can carry and has the energy for, re-checks at
// award time, and works its queue by priority.
#include <gtest/gtest.h>

#include "hac/fleet/robot.hpp"
#include "hac/fleet/world.hpp"
#include "hac/runtime/testing/fixture.hpp"

namespace hac::fleet {
namespace {

struct Sink {
  using Handles = hac::Handles<Bid, AwardReply, Delivered>;
  std::vector<Bid> bids;
  std::vector<AwardReply> replies;
  std::vector<Delivered> delivered;
  void on(const Bid& b) { bids.push_back(b); }
  void on(const AwardReply& r) { replies.push_back(r); }
  void on(const Delivered& d) { delivered.push_back(d); }
};

struct Bench {
  std::shared_ptr<mapping::GridMap> map;
  FleetConfig cfg;
  std::unique_ptr<World> world;
  ZeroAdjustment zero;
  testing::Fixture fx;
  ActorRef robot, sink;

  explicit Bench(RobotClass cls) {
    auto m = std::make_shared<mapping::GridMap>(5, 40, "strip");
    m->set_terrain(0, mapping::Terrain::charger);
    map = m;
    cfg.robots = 1;
    cfg.classes = {cls};
    cfg.tasks.handling_time = 1.0;
    world = std::make_unique<World>(map, cfg, std::vector<std::uint32_t>{0}, std::vector<CellIndex>{0});
    for (TaskId t = 0; t < 8; ++t) world->add_task_record(t);
    cfg.reservation.enabled = false;  // Phase 1 here; reservation_test.cpp covers Phase 2
    RobotEnv env{world.get(), &cfg.auction, &cfg.reservation, &cfg.sim, &cfg.tasks, &zero, ActorRef{}};
    robot = fx.spawn<Robot>(env, RobotId{0}, std::make_unique<SimDriver>(*world, 0, 0));
    world->set_robot_ref(0, robot);
    sink = fx.spawn<Sink>();
  }
  TaskInfo task(TaskId id, CellIndex pickup, CellIndex drop, float kg, float priority = 0.5f) {
    TaskInfo t;
    t.id = id;
    t.pickup = pickup;
    t.drop = drop;
    t.payload = kg;
    t.priority = priority;
    t.deadline = 1e6;
    return t;
  }
  Robot& state() { return fx.state<Robot>(robot); }
};

RobotClass agv() {
  RobotClass c;
  c.speed = 1;
  c.payload_capacity = 50;
  c.battery_capacity = 36'000;
  return c;
}

TEST(RobotActor, BidsWithTheEquationAndSilenceWhenTooHeavy) {
  Bench s(agv());
  // Distance 10 cells at 1 cell/s, full battery, empty queue, P = 0.5: 10 - 0.05.
  const std::optional<double> cost = s.state().evaluate(s.task(0, 10, 20, 10), 0.0f);
  ASSERT_TRUE(cost.has_value());
  EXPECT_NEAR(*cost, 10.0 - 0.1 * 0.5, 1e-9);
  EXPECT_FALSE(s.state().evaluate(s.task(1, 10, 20, 60), 0.0f).has_value());  // 60 kg > 50 kg
}

TEST(RobotActor, DeclinesWhatItsBatteryCannotDo) {
  RobotClass weak = agv();
  weak.battery_capacity = 1'000;  // 40 cells at 25 J, minus the 10% reserve
  Bench s(weak);
  EXPECT_TRUE(s.state().evaluate(s.task(0, 5, 10, 1), 0.0f).has_value());
  // 30 cells out, 9 on, 39 back to the charger at cell 0: far beyond 1 kJ.
  EXPECT_FALSE(s.state().evaluate(s.task(1, 30, 39, 1), 0.0f).has_value());
}

/// Sends the robot one Award and keeps what comes back.
struct Asker {
  using Handles = hac::Handles<AwardReply, Delivered>;
  ActorRef robot;
  TaskInfo t;
  std::vector<AwardReply> replies;
  std::vector<Delivered> delivered;
  void on_start(Context& ctx) { ctx.send(robot, Award{t, ctx.self(), 1.0}); }
  void on(const AwardReply& r) { replies.push_back(r); }
  void on(const Delivered& d) { delivered.push_back(d); }
};

TEST(RobotActor, AwardIsRecheckedAndAnswered) {
  Bench s(agv());
  const ActorRef asker = s.fx.spawn<Asker>(s.robot, s.task(0, 5, 8, 70));  // 70 kg: too heavy
  s.fx.expect<Award>().from(asker).to(s.robot);
  s.fx.expect<AwardReply>().from(s.robot).to(asker).with([](const AwardReply& r) { return !r.accepted; });
  EXPECT_EQ(s.state().queued(), 0u);
}

TEST(RobotActor, DeliversAndReportsToTheTask) {
  Bench s(agv());
  const ActorRef asker = s.fx.spawn<Asker>(s.robot, s.task(7, 3, 6, 5));
  s.fx.run();
  ASSERT_EQ(s.fx.state<Asker>(asker).replies.size(), 1u);
  EXPECT_TRUE(s.fx.state<Asker>(asker).replies[0].accepted);
  // 3 cells to the pickup, 1 s handling, 3 cells to the drop, 1 s handling: about 8 s.
  for (int i = 0; i < 40 && s.fx.state<Asker>(asker).delivered.empty(); ++i) {
    s.fx.advance_time(std::chrono::milliseconds(500));
    s.fx.run();
    s.world->commit_tick(static_cast<std::uint64_t>(i + 1));
  }
  ASSERT_EQ(s.fx.state<Asker>(asker).delivered.size(), 1u);
  const Delivered d = s.fx.state<Asker>(asker).delivered[0];
  EXPECT_EQ(d.task, 7u);
  EXPECT_NEAR(d.time, 8.0, 1.0);
  EXPECT_EQ(s.world->position(0), 6u);
  EXPECT_EQ(s.world->robot_record(0).cells_moved, 6u);
  EXPECT_GT(d.energy, 6 * 25.0);  // six moves, loaded for three, plus handling
}

}  // namespace
}  // namespace hac::fleet
