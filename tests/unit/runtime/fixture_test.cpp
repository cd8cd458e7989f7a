#include "hac/runtime/testing/fixture.hpp"

#include <gtest/gtest.h>

namespace hac {
namespace {

using namespace std::chrono_literals;

struct Ping {
  int n;
};
struct Pong {
  int n;
};

struct Ponger {
  using Handles = hac::Handles<Ping>;
  void on(Context& ctx, const Ping& p) { ctx.send(ctx.sender(), Pong{p.n}); }
};

struct Pinger {
  using Handles = hac::Handles<Pong>;
  ActorRef peer;
  int rounds;
  int last = 0;
  void on_start(Context& ctx) { ctx.send(peer, Ping{1}); }
  void on(Context& ctx, const Pong& p) {
    last = p.n;
    if (p.n < rounds) ctx.send(peer, Ping{p.n + 1});
  }
};

TEST(Fixture, StepsMessagesOneByOneAndChecksSenderAndReceiver) {
  testing::Fixture fx;
  auto ponger = fx.spawn<Ponger>();
  auto pinger = fx.spawn<Pinger>(ponger, 2);
  fx.expect<Ping>().from(pinger).to(ponger).with([](const Ping& p) { return p.n == 1; });
  fx.expect<Pong>().from(ponger).to(pinger);
  fx.expect<Ping>().from(pinger).to(ponger).with([](const Ping& p) { return p.n == 2; });
  fx.disallow<Ping>();
  fx.expect<Pong>().from(ponger).to(pinger);
  EXPECT_TRUE(fx.no_mail_left());
  EXPECT_EQ(fx.state<Pinger>(pinger).last, 2);
}

struct Gate {
  using Handles = hac::Handles<Ping>;
  std::vector<int> order;
  void on(const Ping& p) { order.push_back(p.n); }
};

TEST(Fixture, PreponeDeliversAMessageOutOfOrder) {
  testing::Fixture fx;
  auto gate = fx.spawn<Gate>();
  fx.sys.send(gate, Ping{1});
  fx.sys.send(gate, Ping{2});
  fx.prepone<Ping>().with([](const Ping& p) { return p.n == 2; });
  fx.expect<Ping>();
  EXPECT_EQ(fx.state<Gate>(gate).order, (std::vector<int>{2, 1}));
}

TEST(Fixture, TimersWaitForAdvanceTime) {
  testing::Fixture fx;
  auto gate = fx.spawn<Gate>();
  fx.sys.send_after(10ms, gate, Ping{7});
  EXPECT_TRUE(fx.no_mail_left());
  fx.advance_time(9ms);
  EXPECT_TRUE(fx.no_mail_left());
  fx.advance_time(1ms);
  fx.expect<Ping>().to(gate);
  EXPECT_EQ(fx.sys.now(), Time{10ms});
}

TEST(Fixture, CaptureReadsThePayload) {
  testing::Fixture fx;
  auto ponger = fx.spawn<Ponger>();
  auto pinger = fx.spawn<Pinger>(ponger, 1);
  Ping seen{};
  fx.expect<Ping>().to(ponger).capture(seen);
  EXPECT_EQ(seen.n, 1);
  fx.run();
  EXPECT_EQ(fx.state<Pinger>(pinger).last, 1);
}

}  // namespace
}  // namespace hac
