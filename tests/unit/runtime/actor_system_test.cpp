#include "hac/runtime/actor_system.hpp"

#include <gtest/gtest.h>

#include <latch>
#include <set>
#include <stdexcept>
#include <thread>

namespace hac {
namespace {

using namespace std::chrono_literals;

struct Add {
  int n;
};
struct Get {};
struct Boom {};

struct Counter {
  using Handles = hac::Handles<Add, Get, Boom>;
  int value = 0;
  void on(const Add& a) { value += a.n; }
  int on(Context&, const Get&) { return value; }
  void on(const Boom&) { throw std::runtime_error("boom"); }
};

struct Deaf {
  using Handles = hac::Handles<>;
};
struct Sleepy {
  using Handles = hac::Handles<Get>;
  int on(const Get&) {
    std::this_thread::sleep_for(300ms);
    return 1;
  }
};
struct Slow {
  using Handles = hac::Handles<Add>;
  std::atomic<int>* handled;
  void on(const Add&) {
    handled->fetch_add(1);
    std::this_thread::sleep_for(std::chrono::microseconds(20));
  }
};
struct Sink {
  using Handles = hac::Handles<Add>;
  std::atomic<long>* total;
  void on(const Add& a) { total->fetch_add(a.n); }
};
SystemConfig wall(unsigned workers = 2) { return {.mode = ClockMode::wall, .workers = workers}; }

TEST(ActorSystem, AnIdleWorkerPollsAndRunsWhatThePollDelivers) {
  // A stand-in for a transport's inbox: each poll delivers one waiting Add, from the worker
  // that polls (no other thread delivers them).
  ActorSystem sys(wall(1));
  std::atomic<long> total{0};
  const ActorRef sink = sys.spawn<Sink>(&total);
  std::atomic<int> waiting{0};
  std::atomic<bool> off_worker{false};
  const auto main_thread = std::this_thread::get_id();
  sys.set_idle_poll(
      [&] {
        if (std::this_thread::get_id() == main_thread) off_worker = true;
        int w = waiting.load();
        while (w > 0 && !waiting.compare_exchange_weak(w, w - 1)) {
        }
        if (w <= 0) return false;
        sys.send(sink, Add{10});
        return true;
      },
      50ms);
  waiting = 5;
  sys.send(sink, Add{1});  // wakes the worker; after it, the worker polls
  for (int i = 0; i < 500 && total.load() != 51; ++i) std::this_thread::sleep_for(1ms);
  EXPECT_EQ(total.load(), 51);
  EXPECT_FALSE(off_worker.load());
  sys.set_idle_poll({}, Duration::zero());  // off: what is left waits
  std::this_thread::sleep_for(60ms);        // any spin in progress has ended
  waiting = 3;
  sys.send(sink, Add{1});
  ASSERT_TRUE(sys.await_idle(5s));
  std::this_thread::sleep_for(20ms);
  EXPECT_EQ(total.load(), 52);
  EXPECT_EQ(waiting.load(), 3);
}

TEST(ActorSystem, SendThenRequestSeesAllEarlierMessages) {
  ActorSystem sys(wall());
  auto c = sys.spawn<Counter>();
  for (int i = 1; i <= 100; ++i) sys.send(c, Add{i});
  auto r = sys.request<int>(c, Get{}, 5s);
  ASSERT_TRUE(r.has_value()) << r.error().what;
  EXPECT_EQ(*r, 5050);  // FIFO from one sender: every Add precedes the Get
}

// Actor-to-actor request with a continuation.
struct Asker {
  using Handles = hac::Handles<Get>;
  ActorRef counter;
  std::promise<int>* out;
  void on_start(Context& ctx) {
    ctx.send(counter, Add{7});
    ctx.request(counter, Get{}).then([this](Context& c, int& v) {
      out->set_value(v);
      c.stop();
    });
  }
  int on(const Get&) { return -1; }
};

TEST(ActorSystem, RequestThenDeliversReply) {
  ActorSystem sys(wall());
  auto c = sys.spawn<Counter>();
  std::promise<int> p;
  auto f = p.get_future();
  sys.spawn<Asker>(c, &p);
  ASSERT_EQ(f.wait_for(5s), std::future_status::ready);
  EXPECT_EQ(f.get(), 7);
}

// A watcher sees Down with the reason; an exception stops only the failing actor.
struct Watcher {
  using Handles = hac::Handles<Down>;
  ActorRef target;
  std::promise<Down>* out;
  void on_start(Context& ctx) { ctx.monitor(target); }
  void on(const Down& d) { out->set_value(d); }
};

TEST(ActorSystem, ExceptionStopsActorWithErrorAndWatcherIsTold) {
  ActorSystem sys(wall());
  auto victim = sys.spawn<Counter>();
  auto bystander = sys.spawn<Counter>();
  std::promise<Down> p;
  auto f = p.get_future();
  sys.spawn<Watcher>(victim, &p);
  // Make sure the monitor is in place before the failure: a request round trip to the
  // victim after spawning the watcher does not guarantee it, so wait for the watcher's
  // MonitorRequest to be processed by polling victim state through requests.
  ASSERT_TRUE(sys.request<int>(victim, Get{}, 5s).has_value());
  std::this_thread::sleep_for(20ms);
  sys.send(victim, Boom{});
  ASSERT_EQ(f.wait_for(5s), std::future_status::ready);
  const Down d = f.get();
  EXPECT_EQ(d.source, victim);
  EXPECT_EQ(d.reason.kind, ExitReason::Kind::error);
  EXPECT_EQ(d.reason.what, "boom");
  sys.send(bystander, Add{1});
  auto r = sys.request<int>(bystander, Get{}, 5s);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(*r, 1);  // the runtime and other actors go on
  EXPECT_EQ(sys.stats().actors_failed, 1u);
}

TEST(ActorSystem, MonitorOfStoppedActorGivesDownAtOnce) {
  ActorSystem sys(wall());
  auto gone = sys.spawn<Counter>();
  sys.stop(gone);
  sys.await_idle(5s);
  std::promise<Down> p;
  auto f = p.get_future();
  sys.spawn<Watcher>(gone, &p);
  ASSERT_EQ(f.wait_for(5s), std::future_status::ready);
  EXPECT_EQ(f.get().reason.kind, ExitReason::Kind::unknown);
}

TEST(ActorSystem, MessagesToStoppedActorsAreCountedDeadLetters) {
  ActorSystem sys(wall());
  auto c = sys.spawn<Counter>();
  sys.stop(c);
  ASSERT_TRUE(sys.await_idle(5s));
  EXPECT_EQ(sys.stats().actors_alive, 0u);
  const auto before = sys.stats().dead_letters;
  for (int i = 0; i < 10; ++i) sys.send(c, Add{1});
  ASSERT_TRUE(sys.await_idle(5s));
  EXPECT_EQ(sys.stats().dead_letters - before, 10u);
  auto r = sys.request<int>(c, Get{}, 5s);  // a request to it fails, it does not hang
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, RuntimeErrc::dead_actor);
}

TEST(ActorSystem, StaleRefDoesNotReachTheSlotsNextActor) {
  ActorSystem sys(wall(1));
  auto first = sys.spawn<Counter>();
  sys.stop(first);
  ASSERT_TRUE(sys.await_idle(5s));
  auto second = sys.spawn<Counter>();  // reuses the slot with a new generation
  EXPECT_EQ(second.index(), first.index());
  EXPECT_NE(second.generation(), first.generation());
  sys.send(first, Add{100});
  sys.send(second, Add{1});
  auto r = sys.request<int>(second, Get{}, 5s);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(*r, 1);
}

struct Ticker {
  using Handles = hac::Handles<Add>;
  std::promise<Duration>* out;
  Time started{};
  void on_start(Context& ctx) {
    started = ctx.now();
    ctx.schedule(30ms, Add{1});
  }
  void on(Context& ctx, const Add&) {
    out->set_value(ctx.now() - started);
    ctx.stop();
  }
};

TEST(ActorSystem, SelfTimerFiresAfterItsDelay) {
  ActorSystem sys(wall());
  std::promise<Duration> p;
  auto f = p.get_future();
  sys.spawn<Ticker>(&p);
  ASSERT_EQ(f.wait_for(5s), std::future_status::ready);
  EXPECT_GE(f.get(), 30ms);
  sys.await_all_actors_done();
}

TEST(ActorSystem, UnhandledRequestFailsAtOnce) {

  ActorSystem sys(wall());
  auto deaf = sys.spawn<Deaf>();
  auto r = sys.request<int>(deaf, Get{}, 5s);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, RuntimeErrc::request_failed);  // not a hang until the timeout
  EXPECT_EQ(sys.stats().unhandled, 1u);
}

TEST(ActorSystem, RequestToAWorkerThatSleepsTimesOut) {

  ActorSystem sys(wall());
  auto s = sys.spawn<Sleepy>();
  auto r = sys.request<int>(s, Get{}, 30ms);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, RuntimeErrc::timeout);
}

// Fairness: a flooded actor does not keep a worker from serving another actor.
TEST(ActorSystem, BatchLimitLetsOtherActorsRun) {

  ActorSystem sys(SystemConfig{.mode = ClockMode::wall, .workers = 1, .max_batch = 8});
  std::atomic<int> handled{0};
  auto slow = sys.spawn<Slow>(&handled);
  auto quick = sys.spawn<Counter>();
  for (int i = 0; i < 5000; ++i) sys.send(slow, Add{1});
  auto r = sys.request<int>(quick, Get{}, 10s);
  ASSERT_TRUE(r.has_value());
  EXPECT_LT(handled.load(), 5000);  // answered long before the flood was drained
  sys.stop(slow);
}

TEST(ActorSystem, ManyActorsManyMessagesAllDelivered) {

  ActorSystem sys(wall());
  std::atomic<long> total{0};
  std::vector<ActorRef> sinks;
  for (int i = 0; i < 1000; ++i) sinks.push_back(sys.spawn<Sink>(&total));
  std::vector<std::thread> senders;
  for (int t = 0; t < 3; ++t)
    senders.emplace_back([&] {
      for (int k = 0; k < 100; ++k)
        for (auto s : sinks) sys.send(s, Add{1});
    });
  for (auto& t : senders) t.join();
  ASSERT_TRUE(sys.await_idle(20s));
  EXPECT_EQ(total.load(), 3L * 100 * 1000);
  EXPECT_EQ(sys.stats().dead_letters, 0u);
}

TEST(SplitMix64, GivesTheReferenceSequence) {
  // The first outputs of Vigna's splitmix64.c seeded with 0.
  SplitMix64 rng(0);
  EXPECT_EQ(rng.next(), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(rng.next(), 0x6E789E6AA1B965F4ull);
}

TEST(SplitMix64, NeighbouringSeedsGiveUnrelatedStreams) {
  // Seeds 1, 2, 3... are how runs are numbered. If the stream of one seed were the stream of
  // another shifted by a few draws, "independent" runs would replay each other's draws.
  std::set<std::uint64_t> seen;
  constexpr int seeds = 64, draws = 256;
  for (std::uint64_t s = 1; s <= seeds; ++s) {
    SplitMix64 rng(s);
    for (int k = 0; k < draws; ++k) seen.insert(rng.next());
  }
  EXPECT_EQ(seen.size(), std::size_t{seeds} * draws);
}

}  // namespace
}  // namespace hac
