// The task actor, message by message (the deterministic fixture): announce to the robots in
// range, award the lowest bid once, fall back on a decline, back off when nobody bids.
#include <gtest/gtest.h>

#include "hac/fleet/task.hpp"
#include "hac/fleet/world.hpp"
#include "hac/runtime/testing/fixture.hpp"

namespace hac::fleet {
namespace {

using namespace std::chrono_literals;

/// A robot stand-in that does nothing: the test speaks for it.
struct Silent {
  using Handles = hac::Handles<Announce, Award>;
  void on(const Announce&) {}
  void on(const Award&) {}
};

struct Bench {
  std::shared_ptr<mapping::GridMap> map = std::make_shared<mapping::GridMap>(10, 30, "strip");
  FleetConfig cfg;
  std::unique_ptr<World> world;
  testing::Fixture fx;
  std::vector<ActorRef> robots;

  explicit Bench(std::vector<CellIndex> starts) {
    cfg.robots = starts.size();
    cfg.auction.r_max = 10;
    cfg.auction.c_max = 100;
    cfg.auction.r_min = 0;
    cfg.auction.bid_window = 0.02;
    cfg.auction.backoff_initial = 0.5;
    world = std::make_unique<World>(map, cfg, std::vector<std::uint32_t>(starts.size(), 0), starts);
    world->add_task_record(0);
    for (RobotId r = 0; r < starts.size(); ++r) {
      robots.push_back(fx.spawn<Silent>());
      world->set_robot_ref(r, robots.back());
    }
  }
  /// A task actor of `t`, awarded to robot 0 (its only bid), as the auction leaves it.
  ActorRef awarded(const TaskInfo& t) {
    const ActorRef task = fx.spawn<Task>(world.get(), &cfg.auction, ActorRef{}, t);
    fx.run();
    fx.sys.send(task, Bid{0, 0, 1, 1.0});
    fx.run();
    fx.advance_time(std::chrono::milliseconds(20));
    fx.run();
    fx.sys.send(task, AwardReply{0, 0, true});
    fx.run();
    return task;
  }
  TaskInfo task(CellIndex pickup) {
    TaskInfo t;
    t.id = 0;
    t.pickup = pickup;
    t.drop = pickup + 1;
    t.priority = 0.5;
    t.deadline = 100;
    return t;
  }
};

TEST(TaskActor, AnnouncesToRobotsInRangeOnlyAndAwardsTheLowestBidOnce) {
  // Robots at columns 2, 5 and 25 of row 0; the task at column 0: 25 is out of range (10).
  Bench s({2, 5, 25});
  const ActorRef task = s.fx.spawn<Task>(s.world.get(), &s.cfg.auction, ActorRef{}, s.task(0));
  s.fx.expect<Announce>().from(task).to(s.robots[0]);
  s.fx.expect<Announce>().from(task).to(s.robots[1]);
  s.fx.disallow<Announce>().to(s.robots[2]);
  EXPECT_TRUE(s.fx.no_mail_left());

  s.fx.sys.send(task, Bid{0, 1, 1, 3.0});
  s.fx.sys.send(task, Bid{0, 0, 1, 2.5});
  s.fx.run();
  s.fx.advance_time(20ms);  // the bid window closes
  s.fx.expect<BidDeadline>().to(task);
  s.fx.expect<Award>().from(task).to(s.robots[0]).with([](const Award& a) { return a.cost == 2.5; });

  s.fx.sys.send(task, AwardReply{0, 0, true});
  s.fx.run();
  const TaskRecord& rec = s.world->task_record(0);
  EXPECT_EQ(rec.state, TaskRecord::State::awarded);
  EXPECT_EQ(rec.robot, 0u);

  // Late bids, duplicate replies and a reply from another robot change nothing.
  s.fx.sys.send(task, Bid{0, 1, 1, 0.1});
  s.fx.sys.send(task, AwardReply{0, 0, true});
  s.fx.sys.send(task, AwardReply{0, 1, true});
  s.fx.run();
  s.fx.advance_time(10s);
  s.fx.disallow<Award>();
  EXPECT_EQ(s.world->task_record(0).robot, 0u);
}

TEST(TaskActor, DeclinedAwardGoesToTheNextBid) {
  Bench s({2, 5});
  const ActorRef task = s.fx.spawn<Task>(s.world.get(), &s.cfg.auction, ActorRef{}, s.task(0));
  s.fx.run();
  s.fx.sys.send(task, Bid{0, 0, 1, 1.0});
  s.fx.sys.send(task, Bid{0, 1, 1, 2.0});
  s.fx.run();
  s.fx.advance_time(20ms);
  s.fx.expect<BidDeadline>();
  s.fx.expect<Award>().to(s.robots[0]);
  s.fx.sys.send(task, AwardReply{0, 0, false});
  s.fx.expect<AwardReply>();
  s.fx.expect<Award>().to(s.robots[1]);
  s.fx.sys.send(task, AwardReply{0, 1, true});
  s.fx.run();
  EXPECT_EQ(s.world->task_record(0).robot, 1u);
  EXPECT_EQ(s.world->task_record(0).rejections, 1u);
}

TEST(TaskActor, NoBidMeansReannounceWithDoublingBackoff) {
  Bench s({2});
  const ActorRef task = s.fx.spawn<Task>(s.world.get(), &s.cfg.auction, ActorRef{}, s.task(0));
  s.fx.expect<Announce>().to(s.robots[0]);
  s.fx.advance_time(20ms);
  s.fx.expect<BidDeadline>().to(task);
  s.fx.advance_time(499ms);
  EXPECT_TRUE(s.fx.no_mail_left());  // not before the backoff
  s.fx.advance_time(1ms);
  s.fx.expect<Reannounce>().to(task);
  s.fx.expect<Announce>().to(s.robots[0]).with([](const Announce& a) { return a.round == 2; });
  s.fx.advance_time(20ms);
  s.fx.expect<BidDeadline>();
  s.fx.advance_time(999ms);  // second backoff: 1 s
  EXPECT_TRUE(s.fx.no_mail_left());
  s.fx.advance_time(1ms);
  s.fx.expect<Reannounce>();
  EXPECT_EQ(s.world->task_record(0).announcements, 3u);
}

// Admission (auction.crowd_limit): with more robots than the limit near its pickup or drop, a
// task is not announced; it looks again every crowd_wait seconds, and is announced once the
// crowd has thinned. At 30% of the default warehouse's free cells, tasks kept sending robots
// into a jam along the left edge that never cleared (docs/design/phase2.md, "Admission").
TEST(TaskActor, ACrowdedPickupHoldsTheAnnouncementUntilTheCrowdThins) {
  Bench s({1, 2, 3});  // three robots within 3 cells of the pickup (0) and the drop (1)
  s.cfg.auction.crowd_limit = 2;
  s.cfg.auction.crowd_radius = 3;
  s.cfg.auction.crowd_wait = 2.0;
  const ActorRef task = s.fx.spawn<Task>(s.world.get(), &s.cfg.auction, ActorRef{}, s.task(0));
  s.fx.run();
  EXPECT_TRUE(s.fx.no_mail_left());  // no Announce
  EXPECT_EQ(s.world->task_record(0).crowd_holds, 1u);
  s.fx.advance_time(2s);
  s.fx.expect<Reannounce>().to(task);
  EXPECT_TRUE(s.fx.no_mail_left());  // still three: held again
  EXPECT_EQ(s.world->task_record(0).crowd_holds, 2u);
  s.world->move_body(2, 25);  // one leaves
  s.world->commit_tick(1);
  s.fx.advance_time(2s);
  s.fx.expect<Reannounce>().to(task);
  s.fx.expect<Announce>().from(task).to(s.robots[0]).with([](const Announce& a) {
    return a.round == 3;
  });
  s.fx.expect<Announce>().from(task).to(s.robots[1]);
  EXPECT_EQ(s.world->task_record(0).crowd_holds, 2u);
  EXPECT_EQ(s.world->task_record(0).announcements, 1u);
}

// The limit is "more than": as many robots as the limit do not hold a task back.
TEST(TaskActor, AsManyRobotsAsTheCrowdLimitDoNotHoldATask) {
  Bench s({1, 2, 3});
  s.cfg.auction.crowd_limit = 3;
  s.cfg.auction.crowd_radius = 3;
  const ActorRef task = s.fx.spawn<Task>(s.world.get(), &s.cfg.auction, ActorRef{}, s.task(0));
  for (RobotId r = 0; r < 3; ++r) s.fx.expect<Announce>().from(task).to(s.robots[r]);
  EXPECT_EQ(s.world->task_record(0).crowd_holds, 0u);
}

TEST(TaskActor, ExpiresAtTheDeadlineWhenUnassigned) {
  Bench s({25});  // nobody in range
  TaskInfo t = s.task(0);
  t.deadline = 2.0;
  s.fx.spawn<Task>(s.world.get(), &s.cfg.auction, ActorRef{}, t);
  for (int i = 0; i < 40; ++i) {
    s.fx.advance_time(100ms);
    s.fx.run();
  }
  EXPECT_EQ(s.world->task_record(0).state, TaskRecord::State::expired);
  EXPECT_EQ(s.world->tasks_expired(), 1u);
}

// A task given back after its deadline has passed expires there and then. Before, it went
// back to the market with its deadline already spent, and one that nobody bid for (robots in
// range that cannot carry it) was announced until the horizon: pending for ever.
TEST(TaskActor, GivenBackAfterItsDeadlineItExpires) {
  Bench s({2});
  TaskInfo t = s.task(0);
  t.deadline = 2.0;
  const ActorRef task = s.awarded(t);
  ASSERT_EQ(s.world->task_record(0).robot, 0u);
  for (int i = 0; i < 30; ++i) {  // past the deadline, still held: it waits for a late delivery
    s.fx.advance_time(100ms);
    s.fx.run();
  }
  EXPECT_NE(s.world->task_record(0).state, TaskRecord::State::expired);
  s.fx.sys.send(task, GiveBack{0, 0});
  s.fx.run();
  EXPECT_EQ(s.world->task_record(0).state, TaskRecord::State::expired);
  EXPECT_EQ(s.world->tasks_expired(), 1u);
}

// Given back as blocked (its pickup or drop is held by a body), a task expires at once, before
// its deadline, and says why: every robot would find the same body there.
TEST(TaskActor, GivenBackAsBlockedItExpires) {
  Bench s({2});
  const ActorRef task = s.awarded(s.task(0));
  ASSERT_EQ(s.world->task_record(0).robot, 0u);
  GiveBack g{0, 0};
  g.blocked = true;
  s.fx.sys.send(task, g);
  s.fx.run();
  EXPECT_EQ(s.world->task_record(0).state, TaskRecord::State::expired);
  EXPECT_TRUE(s.world->task_record(0).blocked);
  EXPECT_EQ(s.world->tasks_expired(), 1u);
}

}  // namespace
}  // namespace hac::fleet
