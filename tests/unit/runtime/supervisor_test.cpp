#include "hac/runtime/supervisor.hpp"

#include <gtest/gtest.h>

#include "hac/runtime/testing/fixture.hpp"

namespace hac {
namespace {

using namespace std::chrono_literals;

struct Crash {};
struct Quit {};
struct Hello {};

struct Fragile {
  using Handles = hac::Handles<Crash, Quit, Hello>;
  int* starts;
  void on_start(Context&) { ++*starts; }
  void on(const Crash&) { throw std::runtime_error("crash"); }
  void on(Context& ctx, const Quit&) { ctx.stop(); }
  int on(const Hello&) { return 1; }
};

std::vector<ChildSpec> one(int* starts, Restart policy) {
  std::vector<ChildSpec> kids;
  kids.push_back({"fragile", [starts](Context& c) { return c.spawn<Fragile>(starts); }, policy});
  return kids;
}

struct Overseer {  // watches the supervisor itself
  using Handles = hac::Handles<Down>;
  ActorRef target;
  std::vector<Down> downs;
  void on_start(Context& ctx) { ctx.monitor(target); }
  void on(const Down& d) { downs.push_back(d); }
};

ActorRef current(testing::Fixture& fx, ActorRef sup) {
  return fx.state<Supervisor>(sup).on(WhichChild{0});
}

TEST(Supervisor, RestartsAFailedChildWithANewRef) {
  testing::Fixture fx;
  int starts = 0;
  const ActorRef sup = fx.spawn<Supervisor>(one(&starts, Restart::permanent));
  fx.run();
  EXPECT_EQ(starts, 1);
  const ActorRef first = current(fx, sup);
  ASSERT_TRUE(first.valid());
  fx.sys.send(first, Crash{});
  fx.run();
  EXPECT_EQ(starts, 2);
  const ActorRef second = current(fx, sup);
  EXPECT_TRUE(second.valid());
  EXPECT_NE(second, first);
  EXPECT_EQ(fx.state<Supervisor>(sup).restarted(), 1u);
}

TEST(Supervisor, TransientChildIsNotRestartedAfterANormalStop) {
  testing::Fixture fx;
  int starts = 0;
  const ActorRef sup = fx.spawn<Supervisor>(one(&starts, Restart::transient));
  fx.run();
  fx.sys.send(current(fx, sup), Quit{});
  fx.run();
  EXPECT_EQ(starts, 1);
  EXPECT_FALSE(current(fx, sup).valid());
}

TEST(Supervisor, TooManyRestartsStopTheSupervisorWithAnError) {
  testing::Fixture fx;
  int starts = 0;
  const ActorRef sup = fx.spawn<Supervisor>(one(&starts, Restart::permanent), 2u, 10s);
  const ActorRef overseer = fx.spawn<Overseer>(sup);
  fx.run();
  for (int i = 0; i < 3; ++i) {
    fx.sys.send(current(fx, sup), Crash{});
    fx.run();
  }
  EXPECT_EQ(starts, 3);  // the first start and two restarts; the third crash escalates
  const auto& downs = fx.state<Overseer>(overseer).downs;
  ASSERT_EQ(downs.size(), 1u);
  EXPECT_EQ(downs[0].source, sup);
  EXPECT_TRUE(downs[0].reason.is_error());
}

TEST(Supervisor, RestartsOutsideTheWindowDoNotCount) {
  testing::Fixture fx;
  int starts = 0;
  const ActorRef sup = fx.spawn<Supervisor>(one(&starts, Restart::permanent), 1u, 1s);
  fx.run();
  for (int i = 0; i < 4; ++i) {
    fx.sys.send(current(fx, sup), Crash{});
    fx.run();
    fx.advance_time(2s);  // each crash is alone in its window
  }
  EXPECT_EQ(starts, 5);
  EXPECT_TRUE(current(fx, sup).valid());
}

TEST(Supervisor, WorksInWallTimeWithRequests) {
  ActorSystem sys(SystemConfig{.mode = ClockMode::wall, .workers = 2});
  int starts = 0;  // written by the child's on_start, read after the requests below
  const ActorRef sup = sys.spawn<Supervisor>(one(&starts, Restart::permanent));
  auto child = sys.request<ActorRef>(sup, WhichChild{0}, 5s);
  ASSERT_TRUE(child.has_value() && child->valid());
  sys.send(*child, Crash{});
  ActorRef again;
  for (int i = 0; i < 200 && (!again.valid() || again == *child); ++i) {
    std::this_thread::sleep_for(5ms);
    again = sys.request<ActorRef>(sup, WhichChild{0}, 5s).value_or(ActorRef{});
  }
  ASSERT_TRUE(again.valid());
  EXPECT_NE(again, *child);
  auto hello = sys.request<int>(again, Hello{}, 5s);
  ASSERT_TRUE(hello.has_value());
  EXPECT_EQ(*hello, 1);
}

}  // namespace
}  // namespace hac
