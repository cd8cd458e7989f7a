// The zone's edge server (Phase 2, SYSTEM.md Algorithm 3 step 5), message by message with the
// deterministic fixture: on a DeadlockReport it asks the robots near the task (CostQuery),
// waits out the reply window (CostDeadline), gives the task to the least Eq. 13 cost (ties to
// the lower id), falls back on a decline, then takes the task from the victim (Revoke) and
// tells the task actor (Assigned). Also the robots' side: Robot::reallocation_cost, Eq. 13,
// against hand computations.
#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <memory>
#include <vector>

#include "hac/fleet/cell.hpp"
#include "hac/fleet/edge_server.hpp"
#include "hac/fleet/task_source.hpp"
#include "hac/fleet/robot.hpp"
#include "hac/fleet/world.hpp"
#include "hac/runtime/testing/fixture.hpp"

namespace hac::fleet {
namespace {

using namespace std::chrono_literals;

/// A body that stays where it is put, with the battery it is given (no energy accounting):
/// the battery term of Eq. 13 is then exactly what the test sets.
class FixedDriver final : public Driver {
 public:
  FixedDriver(CellIndex cell, double battery) : cell_(cell), battery_(battery) {}
  CellIndex position() const override { return cell_; }
  double battery() const override { return battery_; }
  Completion move_to(Context&, CellIndex next, double) override {
    cell_ = next;
    return Completion::done;
  }
  Completion handle_load(Context&) override { return Completion::done; }
  Completion charge(Context&, double) override { return Completion::done; }
  void settle(Context&) override {}

 private:
  CellIndex cell_;
  double battery_;
};

/// A robot stand-in: keeps what the edge server (and other robots) send it; the test answers,
/// except Revoke, which it answers itself: dropped (or kept, when `keeps_load`).
struct FakeRobot {
  bool keeps_load = false;
  using Handles = hac::Handles<CostQuery, Award, Revoke, Probe, MakeWay, Granted, Waiting, DeclaredFailed>;
  std::vector<CostQuery> queries;
  std::vector<Award> awards;
  std::vector<Revoke> revokes;
  void on(const CostQuery& q) { queries.push_back(q); }
  void on(const Award& a) { awards.push_back(a); }
  void on(Context& ctx, const Revoke& r) {
    revokes.push_back(r);
    ctx.send(ctx.sender(), RevokeReply{r.task, !keeps_load});
  }
  void on(const Probe&) {}
  void on(const MakeWay&) {}
  void on(const Granted&) {}
  void on(const Waiting&) {}
  void on(const DeclaredFailed&) {}
};

/// The task actor's stand-in: keeps Assigned and Delivered.
struct FakeTask {
  using Handles = hac::Handles<Assigned, Delivered, AwardReply, GiveBack, RobotFailed>;
  std::vector<Assigned> assigned;
  std::vector<Delivered> delivered;
  std::vector<RobotFailed> failed;
  std::vector<GiveBack> given_back;
  void on(const RobotFailed& f) { failed.push_back(f); }
  void on(const Assigned& a) { assigned.push_back(a); }
  void on(const Delivered& d) { delivered.push_back(d); }
  void on(const AwardReply&) {}
  void on(const GiveBack& g) { given_back.push_back(g); }
};

/// Sends `robot` the same Award three times (as a task whose replies were lost would).
struct AwardResender {
  using Handles = hac::Handles<AwardReply, Delivered, GiveBack>;
  ActorRef robot;
  TaskInfo task;
  std::vector<AwardReply> replies;
  void on_start(Context& ctx) {
    for (int i = 0; i < 3; ++i) ctx.send(robot, Award{task, ctx.self(), 1.0});
  }
  void on(const AwardReply& r) { replies.push_back(r); }
  void on(const Delivered&) {}
  void on(const GiveBack&) {}
};

/// Sends `robot` the Revoke of `task` twice (the first answer lost, say) and keeps the answers.
struct RevokeAsker {
  using Handles = hac::Handles<RevokeReply>;
  ActorRef robot;
  TaskId task = 0;
  std::vector<RevokeReply> answers;
  void on_start(Context& ctx) {
    ctx.send(robot, Revoke{task});
    ctx.send(robot, Revoke{task});
  }
  void on(const RevokeReply& r) { answers.push_back(r); }
};

/// Sends one robot one Award at start (to give it a job, so that its queue term is not 0).
/// It is then that job's task actor: it keeps what comes back.
struct Awarder {
  using Handles = hac::Handles<AwardReply, Delivered, Assigned, GiveBack>;
  ActorRef robot;
  TaskInfo task;
  std::vector<AwardReply> replies;
  std::vector<Delivered> delivered;
  std::vector<Assigned> assigned;
  void on_start(Context& ctx) { ctx.send(robot, Award{task, ctx.self(), 1.0}); }
  void on(const AwardReply& r) { replies.push_back(r); }
  void on(const Delivered& d) { delivered.push_back(d); }
  void on(const Assigned& a) { assigned.push_back(a); }
  std::vector<GiveBack> given_back;
  void on(const GiveBack& g) { given_back.push_back(g); }
};

RobotClass agv() {
  RobotClass c;
  c.speed = 1;
  c.payload_capacity = 50;
  c.battery_capacity = 36'000;
  return c;
}

constexpr std::int32_t cols = 40;
constexpr CellIndex at(std::int32_t row, std::int32_t col) { return static_cast<CellIndex>(row * cols + col); }

/// A 5 x 40 strip (charger at the top-left corner), one zone, one edge server. Robot i
/// stands at starts[i]; real robots (with a FixedDriver) where `real[i]`, stand-ins elsewhere.
struct Bench {
  std::shared_ptr<mapping::GridMap> map;
  FleetConfig cfg;
  std::unique_ptr<World> world;
  ZeroAdjustment zero;
  testing::Fixture fx;
  std::vector<ActorRef> robots;
  ActorRef edge, task;

  Bench(std::vector<CellIndex> starts, std::vector<double> battery, std::vector<bool> real,
        bool reservation = false, double speed = 1.0) {
    auto m = std::make_shared<mapping::GridMap>(5, cols, "strip");
    m->set_terrain(0, mapping::Terrain::charger);
    map = m;
    cfg.robots = starts.size();
    cfg.classes = {agv()};
    cfg.classes[0].speed = speed;
    cfg.tasks.handling_time = 1.0;
    cfg.auction.r_max = 10;
    cfg.auction.bid_window = 0.02;
    // Weights large enough that the battery and queue terms change the choice.
    cfg.reservation.omega1 = 4.0;
    cfg.reservation.omega2 = 3.0;
    cfg.reservation.enabled = reservation;
    cfg.reservation.zone_size = 64;  // one zone
    world = std::make_unique<World>(map, cfg, std::vector<std::uint32_t>(starts.size(), 0), starts);
    if (reservation) {
      // A cell actor per cell; a robot starts holding its cell.
      for (std::size_t i = 0; i < map->size(); ++i) {
        const auto c = static_cast<CellIndex>(i);
        RobotId holder = no_robot;
        for (RobotId r = 0; r < starts.size(); ++r)
          if (starts[r] == c) holder = r;
        world->set_cell_ref(c, false, fx.spawn<Cell>(c, holder));
      }
    }
    edge = fx.spawn<EdgeServer>(world.get(), 0u);
    world->set_edge_ref(0, edge);
    task = fx.spawn<FakeTask>();
    RobotEnv env{world.get(), &cfg.auction, &cfg.reservation, &cfg.sim, &cfg.tasks, &zero, ActorRef{}};
    for (RobotId r = 0; r < starts.size(); ++r) {
      if (real[r]) {
        std::unique_ptr<Driver> d;
        if (reservation)
          d = std::make_unique<SimDriver>(*world, r, starts[r]);
        else
          d = std::make_unique<FixedDriver>(starts[r], battery[r] * cfg.classes[0].battery_capacity);
        robots.push_back(fx.spawn<Robot>(env, r, std::move(d)));
      } else {
        robots.push_back(fx.spawn<FakeRobot>());
      }
      world->set_robot_ref(r, robots.back());
    }
  }
  static TaskInfo make_task(TaskId id, CellIndex pickup, CellIndex drop, float kg = 5) {
    TaskInfo t;
    t.id = id;
    t.pickup = pickup;
    t.drop = drop;
    t.payload = kg;
    t.priority = 0.5f;
    t.deadline = 1e6;
    return t;
  }
  void report(RobotId victim, const TaskInfo& t) { fx.sys.send(edge, DeadlockReport{victim, t, task, 6}); }
  Robot& robot(RobotId r) { return fx.state<Robot>(robots[r]); }
  FakeRobot& fake(RobotId r) { return fx.state<FakeRobot>(robots[r]); }
  FakeTask& fake_task() { return fx.state<FakeTask>(task); }
  EdgeServer& server() { return fx.state<EdgeServer>(edge); }
};

// ---- Robot::reallocation_cost (Eq. 13) ---------------------------------------------------

/// Eq. 13 by hand, Cost = D/V + omega1 (1 - B) + omega2 Q with omega1 = 4, omega2 = 3, for a
/// task picked up at (0, 12): D is measured from where the robot will be when its queue is
/// done (the last drop), Q counts the job in hand.
TEST(ReallocationCost, MatchesEquation13ByHand) {
  // r0 at (0, 9), full battery; r1 at (0, 11), a quarter full; r2 at (0, 16) with one job.
  Bench b({at(0, 9), at(0, 11), at(0, 16)}, {1.0, 0.25, 1.0}, {true, true, true});
  const ActorRef giver = b.fx.spawn<Awarder>(b.robots[2], Bench::make_task(50, at(0, 15), at(0, 14)));
  b.fx.run();
  ASSERT_EQ(b.fx.state<Awarder>(giver).replies.size(), 1u);
  ASSERT_TRUE(b.fx.state<Awarder>(giver).replies[0].accepted);
  ASSERT_EQ(b.robot(2).queued(), 1u);

  const TaskInfo t = Bench::make_task(1, at(0, 12), at(0, 20));
  const auto c0 = b.robot(0).reallocation_cost(t);
  const auto c1 = b.robot(1).reallocation_cost(t);
  const auto c2 = b.robot(2).reallocation_cost(t);
  ASSERT_TRUE(c0 && c1 && c2);
  EXPECT_DOUBLE_EQ(*c0, 3.0 / 1.0 + 4.0 * (1 - 1.0) + 3.0 * 0);   // 3
  EXPECT_DOUBLE_EQ(*c1, 1.0 / 1.0 + 4.0 * (1 - 0.25) + 3.0 * 0);  // 4
  EXPECT_DOUBLE_EQ(*c2, 2.0 / 1.0 + 4.0 * (1 - 1.0) + 3.0 * 1);   // 5: from its drop at (0, 14)
}

/// Distance is divided by the robot's speed (cells/s): a robot twice as fast counts half.
TEST(ReallocationCost, DistanceTermIsTravelTime) {
  Bench b({at(0, 2)}, {0.5}, {true}, /*reservation=*/false, /*speed=*/2.0);
  const auto c = b.robot(0).reallocation_cost(Bench::make_task(1, at(2, 12), at(0, 20)));
  ASSERT_TRUE(c.has_value());
  EXPECT_DOUBLE_EQ(*c, 12.0 / 2.0 + 4.0 * 0.5);  // 10 + 2 cells at 2 cells/s, half a battery
}

/// No cost (no CostReply) for a task the robot cannot take: too heavy, or beyond its battery.
TEST(ReallocationCost, InfeasibleTaskHasNoCost) {
  Bench b({at(0, 2), at(0, 3)}, {1.0, 0.11}, {true, true});
  EXPECT_FALSE(b.robot(0).reallocation_cost(Bench::make_task(1, at(0, 12), at(0, 20), 60)).has_value());  // 60 > 50 kg
  // 11% of 36 kJ is 3,960 J; the 10% reserve alone is 3,600 J and the trip needs more.
  EXPECT_FALSE(b.robot(1).reallocation_cost(Bench::make_task(2, at(4, 39), at(0, 39))).has_value());
  EXPECT_TRUE(b.robot(0).reallocation_cost(Bench::make_task(3, at(4, 39), at(0, 39))).has_value());
}

/// A robot answers the edge server's CostQuery with its Eq. 13 cost and the query's round;
/// it stays silent when it cannot take the task.
TEST(ReallocationCost, RobotAnswersCostQueryWithItsCostAndRound) {
  Bench b({at(0, 9), at(0, 30)}, {0.5, 1.0}, {true, false});
  b.report(1, Bench::make_task(4, at(0, 12), at(0, 20)));  // robot 1 is the victim: not asked
  b.fx.expect<DeadlockReport>().to(b.edge);
  b.fx.expect<CostQuery>().from(b.edge).to(b.robots[0]);
  CostReply r;
  b.fx.expect<CostReply>().from(b.robots[0]).to(b.edge).capture(r);
  EXPECT_EQ(r.task, 4u);
  EXPECT_EQ(r.robot, 0u);
  EXPECT_EQ(r.round, 1u);
  EXPECT_DOUBLE_EQ(r.cost, 3.0 + 4.0 * 0.5);
  b.fx.advance_time(20ms);
  b.fx.run();  // robot 0 takes it
  // Too heavy: the query, and no reply at all.
  b.report(1, Bench::make_task(5, at(0, 12), at(0, 20), 80));
  b.fx.expect<DeadlockReport>().to(b.edge);
  b.fx.expect<CostQuery>().from(b.edge).to(b.robots[0]).with([](const CostQuery& q) { return q.round == 2; });
  b.fx.disallow<CostReply>();
  EXPECT_TRUE(b.fx.no_mail_left());
}

// ---- EdgeServer --------------------------------------------------------------------------

/// The query goes to every robot within R_max of the pickup except the victim, once, with
/// the task and round 1; the decision waits for the reply window (bid_window = 20 ms).
TEST(EdgeServer, QueriesRobotsInRangeOfThePickupButNotTheVictim) {
  // Pickup (0, 12), R_max = 10: robots at columns 3, 12 (the victim) and 20 are in range,
  // the one at (4, 25) is not (13.6 cells away).
  Bench b({at(0, 3), at(0, 12), at(0, 20), at(4, 25)}, {1, 1, 1, 1}, {false, false, false, false});
  const TaskInfo t = Bench::make_task(9, at(0, 12), at(0, 14));
  b.report(1, t);
  b.fx.expect<DeadlockReport>().to(b.edge);
  b.fx.expect<CostQuery>().from(b.edge).to(b.robots[0]).with([](const CostQuery& q) { return q.round == 1 && q.task.id == 9; });
  b.fx.expect<CostQuery>().from(b.edge).to(b.robots[2]);
  EXPECT_TRUE(b.fx.no_mail_left());
  EXPECT_TRUE(b.fake(1).queries.empty());
  EXPECT_TRUE(b.fake(3).queries.empty());
  b.fx.advance_time(19ms);
  EXPECT_TRUE(b.fx.no_mail_left()) << "decided before the reply window closed";
  b.fx.advance_time(1ms);
  b.fx.expect<CostDeadline>().to(b.edge);
  EXPECT_TRUE(b.fx.no_mail_left());  // no reply: nobody to offer it to
}

/// The full flow with real robots: their CostReplies are Eq. 13 costs (3, 4, 5 as computed by
/// hand above), the cheapest, robot 0, gets the Award with its cost although robots 1 and 2
/// are nearer; once it accepts, the victim gets Revoke and the task actor Assigned.
TEST(EdgeServer, AwardsTheLeastEquation13CostThenRevokesAndAssigns) {
  // r0 (0, 9) full; r1 (0, 11) a quarter full; r2 (0, 16) with a job ending at (0, 14);
  // r3 the victim (a stand-in) at (0, 13); r4 out of range at (0, 30).
  Bench b({at(0, 9), at(0, 11), at(0, 16), at(0, 13), at(0, 30)}, {1.0, 0.25, 1.0, 1.0, 1.0},
          {true, true, true, false, true});
  b.fx.spawn<Awarder>(b.robots[2], Bench::make_task(50, at(0, 15), at(0, 14)));
  b.fx.run();
  const TaskInfo t = Bench::make_task(1, at(0, 12), at(0, 20));
  b.report(3, t);
  b.fx.expect<DeadlockReport>().to(b.edge);
  b.fx.expect<CostQuery>().to(b.robots[0]);
  b.fx.expect<CostQuery>().to(b.robots[1]);
  b.fx.expect<CostQuery>().to(b.robots[2]);
  b.fx.expect<CostReply>().from(b.robots[0]).to(b.edge).with([](const CostReply& c) { return c.cost == 3.0; });
  b.fx.expect<CostReply>().from(b.robots[1]).to(b.edge).with([](const CostReply& c) { return c.cost == 4.0; });
  b.fx.expect<CostReply>().from(b.robots[2]).to(b.edge).with([](const CostReply& c) { return c.cost == 5.0; });
  EXPECT_TRUE(b.fx.no_mail_left());
  b.fx.advance_time(20ms);
  b.fx.expect<CostDeadline>().to(b.edge);
  b.fx.expect<Award>().from(b.edge).to(b.robots[0]).with([&](const Award& a) {
    return a.task.id == 1 && a.cost == 3.0 && a.task_actor == b.task;
  });
  b.fx.expect<AwardReply>().from(b.robots[0]).to(b.edge).with([](const AwardReply& r) { return r.accepted; });
  b.fx.expect<Revoke>().from(b.edge).to(b.robots[3]).with([](const Revoke& r) { return r.task == 1; });
  b.fx.expect<RevokeReply>().from(b.robots[3]).to(b.edge).with([](const RevokeReply& r) { return r.dropped; });
  b.fx.expect<Assigned>().from(b.edge).to(b.task).with([](const Assigned& a) {
    return a.task == 1 && a.robot == 0 && a.cost == 3.0;
  });
  b.fx.disallow<Award>();
  EXPECT_EQ(b.server().reallocated(), 1u);
  EXPECT_EQ(b.world->reallocations(), 1u);
  EXPECT_EQ(b.robot(0).queued(), 1u);  // the new robot carries it
  EXPECT_EQ(b.robot(1).queued(), 0u);
}

/// Missing replies: the server decides at the deadline on what came in; a robot that never
/// answers is simply not considered.
TEST(EdgeServer, DecidesAtTheDeadlineOnTheRepliesThatCameIn) {
  Bench b({at(0, 8), at(0, 10), at(0, 14), at(0, 12)}, {1, 1, 1, 1}, {false, false, false, false});
  const TaskInfo t = Bench::make_task(2, at(0, 12), at(0, 20));
  b.report(3, t);
  b.fx.run();
  ASSERT_EQ(b.fake(0).queries.size(), 1u);
  const std::uint32_t round = b.fake(0).queries[0].round;
  // Only robot 2 answers (robot 0 and 1 are silent: busy, out of battery, or lost).
  b.fx.sys.send(b.edge, CostReply{2, 2, round, 7.5});
  b.fx.run();
  b.fx.advance_time(10ms);
  b.fx.disallow<Award>();
  b.fx.advance_time(10ms);
  b.fx.expect<CostDeadline>();
  b.fx.expect<Award>().to(b.robots[2]).with([](const Award& a) { return a.cost == 7.5; });
  b.fx.sys.send(b.edge, AwardReply{2, 2, true});
  b.fx.run();
  ASSERT_EQ(b.fake(3).revokes.size(), 1u);
  ASSERT_EQ(b.fake_task().assigned.size(), 1u);
  EXPECT_EQ(b.fake_task().assigned[0].robot, 2u);
  EXPECT_EQ(b.fake_task().assigned[0].cost, 7.5);
  EXPECT_TRUE(b.fake(0).awards.empty());
  EXPECT_TRUE(b.fake(1).awards.empty());
}

/// No reply at all: nobody can take the task, the victim keeps it (no Revoke, no Assigned),
/// and the server moves on to the next report, which waited in order.
TEST(EdgeServer, NoReplyLeavesTheTaskWithTheVictimAndServesTheNextReport) {
  Bench b({at(0, 8), at(0, 10), at(0, 12)}, {1, 1, 1}, {false, false, false});
  b.report(2, Bench::make_task(3, at(0, 12), at(0, 20)));
  b.report(2, Bench::make_task(4, at(0, 9), at(0, 20)));  // waits: one reallocation at a time
  b.fx.run();
  ASSERT_EQ(b.fake(0).queries.size(), 1u);
  EXPECT_EQ(b.fake(0).queries[0].task.id, 3u);
  b.fx.advance_time(20ms);
  b.fx.run();
  EXPECT_TRUE(b.fake(2).revokes.empty());
  EXPECT_TRUE(b.fake_task().assigned.empty());
  EXPECT_EQ(b.server().reallocated(), 0u);
  // The second report, now in round 2.
  ASSERT_EQ(b.fake(0).queries.size(), 2u);
  EXPECT_EQ(b.fake(0).queries[1].task.id, 4u);
  EXPECT_EQ(b.fake(0).queries[1].round, 2u);
  b.fx.sys.send(b.edge, CostReply{4, 1, 2, 1.0});
  b.fx.run();
  b.fx.advance_time(20ms);
  b.fx.run();
  ASSERT_EQ(b.fake(1).awards.size(), 1u);
  EXPECT_EQ(b.fake(1).awards[0].task.id, 4u);
}

/// A decline passes the task to the next cheapest; equal costs go to the lower id; a reply
/// from a robot that was not offered the task changes nothing.
TEST(EdgeServer, DeclineFallsToTheNextCheapestAndTiesGoToTheLowerId) {
  Bench b({at(0, 8), at(0, 10), at(0, 14), at(0, 12)}, {1, 1, 1, 1}, {false, false, false, false});
  b.report(3, Bench::make_task(5, at(0, 12), at(0, 20)));
  b.fx.run();
  b.fx.sys.send(b.edge, CostReply{5, 2, 1, 5.0});
  b.fx.sys.send(b.edge, CostReply{5, 0, 1, 9.0});
  b.fx.sys.send(b.edge, CostReply{5, 1, 1, 5.0});
  b.fx.run();
  b.fx.advance_time(20ms);
  b.fx.expect<CostDeadline>();
  b.fx.expect<Award>().to(b.robots[1]);  // 5.0, the lower id of the tie
  b.fx.sys.send(b.edge, AwardReply{5, 0, true});  // robot 0 was not asked: ignored
  b.fx.expect<AwardReply>();
  EXPECT_TRUE(b.fx.no_mail_left());
  b.fx.sys.send(b.edge, AwardReply{5, 1, false});
  b.fx.expect<AwardReply>();
  b.fx.expect<Award>().to(b.robots[2]).with([](const Award& a) { return a.cost == 5.0; });
  b.fx.sys.send(b.edge, AwardReply{5, 2, false});
  b.fx.expect<AwardReply>();
  b.fx.expect<Award>().to(b.robots[0]).with([](const Award& a) { return a.cost == 9.0; });
  b.fx.sys.send(b.edge, AwardReply{5, 0, true});
  b.fx.run();
  ASSERT_EQ(b.fake_task().assigned.size(), 1u);
  EXPECT_EQ(b.fake_task().assigned[0].robot, 0u);
  EXPECT_EQ(b.fake_task().assigned[0].cost, 9.0);
  EXPECT_EQ(b.fake(3).revokes.size(), 1u);
}

/// The victim loaded the task before the Revoke came (RevokeReply, not dropped): it delivers
/// it, so the task actor is not told of a new robot and the new robot gets a Revoke itself.
TEST(EdgeServer, VictimThatLoadedTheTaskKeepsItAndTheNewRobotIsRevoked) {
  Bench b({at(0, 8), at(0, 10), at(0, 12)}, {1, 1, 1}, {false, false, false});
  b.fake(2).keeps_load = true;
  b.report(2, Bench::make_task(7, at(0, 12), at(0, 20)));
  b.fx.run();
  b.fx.sys.send(b.edge, CostReply{7, 0, 1, 2.0});
  b.fx.run();
  b.fx.advance_time(20ms);
  b.fx.expect<CostDeadline>();
  b.fx.expect<Award>().to(b.robots[0]);
  b.fx.sys.send(b.edge, AwardReply{7, 0, true});
  b.fx.expect<AwardReply>();
  b.fx.expect<Revoke>().from(b.edge).to(b.robots[2]);
  b.fx.expect<RevokeReply>().from(b.robots[2]).to(b.edge).with([](const RevokeReply& r) { return !r.dropped; });
  b.fx.expect<Revoke>().from(b.edge).to(b.robots[0]).with([](const Revoke& r) { return r.task == 7; });
  b.fx.run();
  EXPECT_TRUE(b.fake_task().assigned.empty());
  EXPECT_EQ(b.server().reallocated(), 0u);
  EXPECT_EQ(b.server().undone(), 1u);
  EXPECT_EQ(b.fake(0).revokes.size(), 1u);
}

// ---- Phase 3: the monitor ------------------------------------------------------------------

/// Virtual time on by `d` in 100 ms steps, every message of each step handled.
void pass(Bench& b, std::chrono::milliseconds d) {
  for (auto t = std::chrono::milliseconds(0); t < d; t += std::chrono::milliseconds(100)) {
    b.fx.advance_time(std::chrono::milliseconds(100));
    b.fx.run();
  }
}

Heartbeat beat(RobotId robot, CellIndex cell, std::vector<HeldTask> tasks) {
  Heartbeat h;
  h.robot = robot;
  h.cell = cell;
  for (const HeldTask& t : tasks) h.tasks[h.task_count++] = t;
  return h;
}

/// Heartbeats at 0, 2 and 4 s, then silence: with W = 6 s the robot is declared failed at the
/// first check after 10 s and not before; its unloaded task goes to the robot of least
/// Eq. 13 cost (r1, 2 cells away, beats r0, 4 away) without a Revoke to the victim.
TEST(Monitor, DeclaresARobotFailedAfterTheWindowAndNotBeforeThenReallocates) {
  Bench b({at(0, 8), at(0, 10), at(0, 12)}, {1, 1, 1}, {true, true, false});
  ASSERT_EQ(b.cfg.faults.heartbeat_window, 6.0);
  const TaskInfo t = Bench::make_task(9, at(0, 12), at(0, 20));
  for (int s = 0; s <= 4; s += 2) {
    b.fx.sys.send(b.edge, beat(2, at(0, 12), {HeldTask{t, b.task, false}}));
    b.fx.run();
    pass(b, std::chrono::milliseconds(2000));
  }
  // Now t = 6 s; the last beat was at 4 s.
  pass(b, std::chrono::milliseconds(4000));  // t = 10: silent for exactly W
  EXPECT_EQ(b.world->failure_record(2).failures, 0u) << "declared failed before the window passed";
  EXPECT_EQ(b.robot(0).queued() + b.robot(1).queued(), 0u);
  pass(b, std::chrono::milliseconds(1000));  // the check at 11 s
  ASSERT_EQ(b.world->failure_record(2).failures, 1u);
  EXPECT_DOUBLE_EQ(b.world->failure_record(2).failed_since, 4.0);
  pass(b, std::chrono::milliseconds(100));  // cost replies, the deadline, the award, the acceptance
  ASSERT_EQ(b.fake_task().assigned.size(), 1u);
  EXPECT_EQ(b.fake_task().assigned[0].robot, 1u);
  EXPECT_DOUBLE_EQ(b.fake_task().assigned[0].cost, 2.0);  // D/V = 2, full battery, empty queue
  EXPECT_TRUE(b.fake(2).revokes.empty());
  EXPECT_EQ(b.robot(1).queued(), 1u);
  EXPECT_EQ(b.world->failure_record(2).tasks_reallocated, 1u);
  EXPECT_GT(b.world->failure_record(2).reassigned_at, 11.0);
}

/// A task the robot accepted after its last heartbeat (that beat was lost) is not in what the
/// monitor knows: on the verdict the monitor asks the task source (HeldBy), whose records
/// give it to the robot, and that task is reallocated by the same Eq. 13 round.
TEST(Monitor, ATaskTheLastHeartbeatMissedIsFoundInTheTaskRecordsAndReallocated) {
  Bench b({at(0, 8), at(0, 10), at(0, 12)}, {1, 1, 1}, {true, true, false});
  const ActorRef source = b.fx.spawn<TaskSource>(b.world.get(), &b.cfg.auction, ActorRef{}, std::vector<TaskInfo>{});
  b.world->set_task_source_ref(source);
  const TaskInfo known = Bench::make_task(0, at(0, 12), at(0, 20));
  const TaskInfo missed = Bench::make_task(1, at(0, 13), at(0, 21));
  for (const TaskInfo& t : {known, missed}) {
    TaskRecord& rec = b.world->add_task_record(t.id);
    rec.info = t;
    rec.state = TaskRecord::State::awarded;
    rec.robot = 2;
    rec.actor = b.task;
  }
  b.world->update_held();  // a tick boundary: the task source answers from these
  b.fx.sys.send(b.edge, beat(2, at(0, 12), {HeldTask{known, b.task, false}}));
  b.fx.run();
  pass(b, std::chrono::milliseconds(8000));  // silent past W: the verdict
  ASSERT_EQ(b.world->failure_record(2).failures, 1u);
  pass(b, std::chrono::milliseconds(2000));  // HeldBy, AlsoHeld, two Eq. 13 rounds one after the other
  ASSERT_EQ(b.fake_task().assigned.size(), 2u);
  std::vector<TaskId> ids{b.fake_task().assigned[0].task, b.fake_task().assigned[1].task};
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(ids, (std::vector<TaskId>{0, 1}));
  EXPECT_EQ(b.world->failure_record(2).tasks_reallocated, 2u);
  EXPECT_EQ(b.robot(0).queued() + b.robot(1).queued(), 2u);
}

/// A loaded task cannot move to another robot: its task actor is told (RobotFailed) instead;
/// a task nobody nearby can take goes back to the auction (GiveBack).
TEST(Monitor, LoadedTasksAreReportedLostAndUntakeableOnesGoBackToTheAuction) {
  Bench b({at(0, 2), at(0, 30)}, {1, 1}, {false, false});  // nobody answers cost queries
  const TaskInfo loaded = Bench::make_task(3, at(0, 30), at(0, 35));
  const TaskInfo queued = Bench::make_task(4, at(0, 31), at(0, 36));
  b.fx.sys.send(b.edge, beat(1, at(0, 30), {HeldTask{loaded, b.task, true}, HeldTask{queued, b.task, false}}));
  b.fx.run();
  pass(b, std::chrono::milliseconds(8000));
  ASSERT_EQ(b.world->failure_record(1).failures, 1u);
  pass(b, std::chrono::milliseconds(100));
  ASSERT_EQ(b.fake_task().failed.size(), 1u);
  EXPECT_EQ(b.fake_task().failed[0].task, 3u);
  ASSERT_EQ(b.fake_task().given_back.size(), 1u);
  EXPECT_EQ(b.fake_task().given_back[0].task, 4u);
  EXPECT_EQ(b.world->failure_record(1).tasks_lost, 1u);
  EXPECT_EQ(b.world->failure_record(1).tasks_requeued, 1u);
  // Robot 0 never sent a heartbeat: it is on the roster all the same, and silent for W.
  EXPECT_EQ(b.world->failure_record(0).failures, 1u);
}

/// A robot heard again after its verdict: in a new incarnation it is simply alive again; in
/// the same one it was cut off, and is told so (DeclaredFailed), counted as a false alarm.
TEST(Monitor, ARobotHeardAgainIsAliveInANewIncarnationAndToldInTheSameOne) {
  Bench b({at(0, 2), at(0, 30)}, {1, 1}, {false, false});
  b.fx.sys.send(b.edge, beat(1, at(0, 30), {}));
  b.fx.run();
  pass(b, std::chrono::milliseconds(8000));
  ASSERT_EQ(b.world->failure_record(1).failures, 1u);
  b.fx.sys.send(b.edge, beat(1, at(0, 30), {}));  // same incarnation
  b.fx.expect<Heartbeat>().to(b.edge);
  b.fx.expect<DeclaredFailed>().from(b.edge).to(b.robots[1]);
  EXPECT_EQ(b.world->failure_record(1).false_alarms, 1u);
  Heartbeat back = beat(1, at(0, 30), {});
  back.incarnation = 1;
  b.fx.sys.send(b.edge, back);
  b.fx.run();
  pass(b, std::chrono::milliseconds(4000));  // beats again within the window: no second verdict
  b.fx.sys.send(b.edge, back);
  b.fx.run();
  pass(b, std::chrono::milliseconds(4000));
  EXPECT_EQ(b.world->failure_record(1).failures, 1u);
}

// ---- Phase 3: resent messages are idempotent -----------------------------------------------

/// Over a lossy radio a task resends its Award when the reply is lost: the robot answers the
/// same and holds the task once (no double booking).
TEST(Resend, ADuplicateAwardIsAcceptedAgainAndQueuedOnce) {
  Bench b({at(0, 8)}, {1}, {true});
  const TaskInfo t = Bench::make_task(21, at(0, 12), at(0, 20));
  const ActorRef giver = b.fx.spawn<AwardResender>(b.robots[0], t);
  b.fx.run();
  EXPECT_EQ(b.robot(0).queued(), 1u);
  const auto& replies = b.fx.state<AwardResender>(giver).replies;
  ASSERT_EQ(replies.size(), 3u);
  for (const AwardReply& r : replies) EXPECT_TRUE(r.accepted);
}

/// Robot 0 of `b` takes tasks 22 and 23 (23 queued behind 22); returns task 23.
TaskInfo give_two_jobs(Bench& b) {
  const TaskInfo t = Bench::make_task(22, at(0, 12), at(0, 20));
  const TaskInfo other = Bench::make_task(23, at(0, 14), at(0, 20));
  b.fx.spawn<Awarder>(b.robots[0], t);
  b.fx.spawn<Awarder>(b.robots[0], other);
  b.fx.run();
  EXPECT_EQ(b.robot(0).queued(), 2u);
  return other;
}

/// Robot 0 of `b` gets the Revoke of `task` twice: both answers say dropped, and it is gone
/// from the robot's jobs (one of two left).
void expect_dropped_twice(Bench& b, TaskId task) {
  const ActorRef asker = b.fx.spawn<RevokeAsker>(b.robots[0], task);
  b.fx.run();
  const auto& answers = b.fx.state<RevokeAsker>(asker).answers;
  ASSERT_EQ(answers.size(), 2u);
  EXPECT_TRUE(answers[0].dropped);
  EXPECT_TRUE(answers[1].dropped);
  EXPECT_EQ(b.robot(0).queued(), 1u) << "answered dropped, yet still holds the task";
}

/// A resent Revoke (the RevokeReply was lost) gets the same answer: dropped.
TEST(Resend, ADuplicateRevokeGetsTheSameAnswer) {
  Bench b({at(0, 8), at(0, 30)}, {1, 1}, {true, false});
  give_two_jobs(b);
  expect_dropped_twice(b, 23);
}

/// A task taken from a robot (Revoke) and later awarded to it again: a Revoke of the new
/// award is obeyed, not answered from the memory of the old one (the robot would keep the
/// task while the edge server gives it to another: two robots on one task).
TEST(Resend, ATaskAwardedAgainAfterARevokeIsRevokedAgain) {
  Bench b({at(0, 8), at(0, 30)}, {1, 1}, {true, false});
  const TaskInfo other = give_two_jobs(b);
  b.fx.spawn<RevokeAsker>(b.robots[0], TaskId{23});
  b.fx.run();
  ASSERT_EQ(b.robot(0).queued(), 1u);
  const ActorRef again = b.fx.spawn<Awarder>(b.robots[0], other);
  b.fx.run();
  ASSERT_TRUE(b.fx.state<Awarder>(again).replies.at(0).accepted);
  ASSERT_EQ(b.robot(0).queued(), 2u);
  expect_dropped_twice(b, 23);
}

/// A candidate that never answers its Award (it crashed after its cost reply) must not keep
/// the server busy: after ten timeouts it counts as a decline and the next one is offered.
TEST(EdgeServer, ASilentCandidateIsSkippedAfterItsTimeouts) {
  Bench b({at(0, 8), at(0, 10), at(0, 12)}, {1, 1, 1}, {false, false, false});
  b.report(2, Bench::make_task(31, at(0, 12), at(0, 20)));
  b.fx.run();
  b.fx.sys.send(b.edge, CostReply{31, 0, 1, 1.0});
  b.fx.sys.send(b.edge, CostReply{31, 1, 1, 2.0});
  b.fx.run();
  pass(b, std::chrono::milliseconds(100));
  ASSERT_EQ(b.fake(0).awards.size(), 1u);
  pass(b, std::chrono::milliseconds(6000));  // ten timeouts of 0.5 s (radio off)
  EXPECT_EQ(b.fake(0).awards.size(), 10u);   // resent, then given up
  ASSERT_GE(b.fake(1).awards.size(), 1u);  // and resent while it does not answer either
  b.fx.sys.send(b.edge, AwardReply{31, 1, true});
  b.fx.run();
  EXPECT_EQ(b.fake(2).revokes.size(), 1u);  // the round goes on as usual
}

/// A robot told it was declared failed gives back what it drops, so that a task the monitor
/// did not know about goes back to the auction instead of staying with it.
TEST(Resend, ARobotDeclaredFailedGivesBackTheTasksItDrops) {
  Bench b({at(0, 8)}, {1}, {true});
  const ActorRef a = b.fx.spawn<Awarder>(b.robots[0], Bench::make_task(41, at(0, 12), at(0, 20)));
  const ActorRef c = b.fx.spawn<Awarder>(b.robots[0], Bench::make_task(42, at(0, 14), at(0, 20)));
  b.fx.run();
  ASSERT_EQ(b.robot(0).queued(), 2u);
  b.fx.sys.send(b.robots[0], DeclaredFailed{0});
  b.fx.run();
  EXPECT_EQ(b.robot(0).queued(), 0u);
  ASSERT_EQ(b.fx.state<Awarder>(a).given_back.size(), 1u);
  ASSERT_EQ(b.fx.state<Awarder>(c).given_back.size(), 1u);
  EXPECT_EQ(b.world->robot_record(0).incarnation, 1u);
}

/// Everybody declines: the victim keeps the task.
TEST(EdgeServer, AllDeclinedLeavesTheTaskWithTheVictim) {
  Bench b({at(0, 8), at(0, 10), at(0, 12)}, {1, 1, 1}, {false, false, false});
  b.report(2, Bench::make_task(6, at(0, 12), at(0, 20)));
  b.fx.run();
  b.fx.sys.send(b.edge, CostReply{6, 0, 1, 2.0});
  b.fx.sys.send(b.edge, CostReply{6, 1, 1, 3.0});
  b.fx.run();
  b.fx.advance_time(20ms);
  b.fx.run();
  b.fx.sys.send(b.edge, AwardReply{6, 0, false});
  b.fx.run();
  b.fx.sys.send(b.edge, AwardReply{6, 1, false});
  b.fx.run();
  EXPECT_EQ(b.fake(0).awards.size(), 1u);
  EXPECT_EQ(b.fake(1).awards.size(), 1u);
  EXPECT_TRUE(b.fake(2).revokes.empty());
  EXPECT_TRUE(b.fake_task().assigned.empty());
  EXPECT_EQ(b.server().reallocated(), 0u);
}

/// Replies of another round, for another task, or from the victim itself are not considered.
TEST(EdgeServer, IgnoresRepliesOfOtherRoundsOtherTasksAndTheVictim) {
  Bench b({at(0, 8), at(0, 10), at(0, 14), at(0, 12)}, {1, 1, 1, 1}, {false, false, false, false});
  b.report(3, Bench::make_task(7, at(0, 12), at(0, 20)));
  b.fx.run();
  b.fx.sys.send(b.edge, CostReply{7, 0, 2, 1.0});   // wrong round
  b.fx.sys.send(b.edge, CostReply{99, 1, 1, 1.0});  // wrong task
  b.fx.sys.send(b.edge, CostReply{7, 3, 1, 0.0});   // the victim
  b.fx.sys.send(b.edge, CostReply{7, 2, 1, 10.0});
  b.fx.run();
  b.fx.advance_time(20ms);
  b.fx.expect<CostDeadline>();
  b.fx.expect<Award>().to(b.robots[2]).with([](const Award& a) { return a.cost == 10.0; });
  // And a stale deadline of another round changes nothing.
  b.fx.sys.send(b.edge, CostDeadline{5});
  b.fx.expect<CostDeadline>();
  EXPECT_TRUE(b.fx.no_mail_left());
}

/// The same task reported twice (two resolvers of one cycle, or a stuck report after a
/// cycle) is reallocated once, whether the first report is in progress or still waiting.
TEST(EdgeServer, DuplicateReportsOfOneTaskAreHandledOnce) {
  Bench b({at(0, 8), at(0, 12)}, {1, 1}, {false, false});
  b.report(1, Bench::make_task(8, at(0, 12), at(0, 20)));
  b.report(1, Bench::make_task(8, at(0, 12), at(0, 20)));  // while in progress
  b.report(1, Bench::make_task(10, at(0, 12), at(0, 20)));
  b.report(0, Bench::make_task(10, at(0, 12), at(0, 20)));  // while waiting
  b.fx.run();
  EXPECT_EQ(b.fake(0).queries.size(), 1u);
  for (int i = 0; i < 4; ++i) {
    b.fx.advance_time(20ms);
    b.fx.run();
  }
  // Rounds: task 8, then task 10 once; nothing after.
  ASSERT_EQ(b.fake(0).queries.size(), 2u);
  EXPECT_EQ(b.fake(0).queries[1].task.id, 10u);
  EXPECT_EQ(b.fake(0).queries[1].round, 2u);
}

/// The reply window is a deadline: a reply that comes after it (the decision made, the task
/// offered) is late, as a bid after the bid window is for the task actor.
TEST(EdgeServer, ReplyAfterTheDeadlineIsNotConsidered) {
  Bench b({at(0, 8), at(0, 10), at(0, 12)}, {1, 1, 1}, {false, false, false});
  b.report(2, Bench::make_task(11, at(0, 12), at(0, 20)));
  b.fx.run();
  b.fx.sys.send(b.edge, CostReply{11, 1, 1, 3.0});
  b.fx.run();
  b.fx.advance_time(20ms);
  b.fx.expect<CostDeadline>();
  b.fx.expect<Award>().to(b.robots[1]);
  b.fx.sys.send(b.edge, CostReply{11, 0, 1, 1.0});  // late (and cheaper)
  b.fx.sys.send(b.edge, AwardReply{11, 1, false});
  b.fx.run();
  EXPECT_TRUE(b.fake(0).awards.empty()) << "a reply after the deadline was offered the task";
  EXPECT_TRUE(b.fake(2).revokes.empty());
}

/// A real victim: a robot on its way to a pickup, blocked for K ticks by a robot that never
/// moves, reports itself stuck to the edge server and steps aside; the server gives the task
/// to the other robot (Award, accepted) and revokes it from the victim. The victim must drop
/// the task: only the new robot delivers it.
TEST(EdgeServer, RevokedVictimDropsTheTaskAndOnlyTheNewRobotDelivers) {
  // Row 2 is the victim's corridor: r0 at (2, 5) wants (2, 10) through (2, 6), where r1 (a
  // stand-in that never moves) stands. r2 at (0, 12) is free to take the task.
  Bench b({at(2, 5), at(2, 6), at(0, 12)}, {1, 1, 1}, {true, false, true}, /*reservation=*/true);
  b.cfg.reservation.reroute = false;     // wait behind r1 instead of planning around it
  b.cfg.reservation.stuck_ticks = 3;     // K
  b.cfg.reservation.make_way_delay = 100;
  b.cfg.reservation.probe_delay = 100;
  const TaskInfo t = Bench::make_task(12, at(2, 10), at(2, 20));
  const ActorRef giver = b.fx.spawn<Awarder>(b.robots[0], t);
  b.fx.run();
  ASSERT_TRUE(b.fx.state<Awarder>(giver).replies.at(0).accepted);
  // Virtual time in 10 ms steps (the reply window is 20 ms), a tick committed every second.
  bool revoked = false;
  for (int ms = 10; ms <= 30'000 && !revoked; ms += 10) {
    b.fx.advance_time(10ms);
    b.fx.run();
    if (ms % 1000 == 0) b.world->commit_tick(static_cast<std::uint64_t>(ms / 1000));
    revoked = b.world->reallocations() > 0;
  }
  ASSERT_TRUE(revoked) << "no reallocation happened";
  ASSERT_EQ(b.fx.state<Awarder>(giver).assigned.size(), 1u);
  EXPECT_EQ(b.fx.state<Awarder>(giver).assigned[0].robot, 2u);
  EXPECT_EQ(b.world->livelocks(), 1u);
  EXPECT_EQ(b.robot(0).queued(), 0u) << "the victim still holds the revoked task; mode " << static_cast<int>(b.robot(0).mode());
  // Run on: the new robot delivers to the task actor; the victim never does.
  for (int s = 0; s < 200; ++s) {
    b.fx.advance_time(1s);
    b.fx.run();
    b.world->commit_tick(b.world->tick() + 1);
  }
  EXPECT_EQ(b.robot(0).queued(), 0u) << "mode " << static_cast<int>(b.robot(0).mode());
  EXPECT_EQ(b.world->robot_record(0).tasks_done, 0u) << "the victim delivered the revoked task";
  EXPECT_EQ(b.world->robot_record(2).tasks_done, 1u);
  ASSERT_FALSE(b.fx.state<Awarder>(giver).delivered.empty());
  EXPECT_EQ(b.fx.state<Awarder>(giver).delivered[0].robot, 2u);
}

}  // namespace
}  // namespace hac::fleet
