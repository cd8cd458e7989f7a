// Actor and system lifecycles under load: slots recycled while stale mail is in flight,
// monitor/demonitor racing a stop, systems destroyed with actors, timers and requests
// mid-flight (ASan/LSan: no leak, no use after free), and the 64-worker maximum.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <random>
#include <thread>
#include <vector>

#include "hac/runtime/actor_system.hpp"
#include "stress_support.hpp"

namespace hac {
namespace {

using namespace std::chrono_literals;

struct Addressed {
  std::uint64_t to;  // the ref the sender meant
};
struct Quit {};

struct Strict {
  using Handles = hac::Handles<Addressed, Quit>;
  std::atomic<std::uint64_t>* misdelivered;
  std::atomic<std::uint64_t>* handled;
  void on(Context& ctx, const Addressed& a) {
    if (a.to != ctx.self().bits()) misdelivered->fetch_add(1);
    handled->fetch_add(1, std::memory_order_relaxed);
  }
  void on(Context& ctx, const Quit&) { ctx.stop(); }
};

// A few slots recycled as fast as possible (spawn, stop, spawn...) while two threads keep
// sending to every reference ever handed out. No message may reach a later occupant of its
// slot; every message is handled or a dead letter.
TEST(LifecycleStress, RecycledSlotsNeverReceiveStaleMail) {
  stress::Watchdog wd(120s, "LifecycleStress.RecycledSlotsNeverReceiveStaleMail");
  stress::ChaosPreempter chaos(150us, 20us);
  ActorSystem sys(SystemConfig{.mode = ClockMode::wall, .workers = 2});
  std::atomic<std::uint64_t> misdelivered{0}, handled{0}, sent{0};
  constexpr std::size_t ring = 64;
  std::vector<std::atomic<std::uint64_t>> refs(ring);
  for (auto& r : refs) r.store(sys.spawn<Strict>(&misdelivered, &handled).bits());
  std::atomic<bool> go{true};
  std::vector<std::thread> senders;
  for (int t = 0; t < 2; ++t)
    senders.emplace_back([&, t] {
      std::minstd_rand rng(static_cast<unsigned>(t) + 5);
      while (go.load(std::memory_order_relaxed)) {
        // Bounded backlog: the stops must not queue behind an ever longer flood.
        while (sent.load(std::memory_order_relaxed) >
                   handled.load(std::memory_order_relaxed) + sys.stats().dead_letters + 20'000 &&
               go.load(std::memory_order_relaxed))
          std::this_thread::yield();
        const std::uint64_t bits = refs[rng() % ring].load(std::memory_order_relaxed);
        sent.fetch_add(1, std::memory_order_relaxed);
        sys.send(ActorRef::from_bits(bits), Addressed{bits});
      }
    });
  const std::uint64_t churn = stress::scaled(100'000, 10'000, 30'000);
  std::minstd_rand rng(99);
  std::uint64_t max_generation = 0;
  for (std::uint64_t i = 0; i < churn; ++i) {
    const std::size_t k = rng() % ring;
    const ActorRef fresh = sys.spawn<Strict>(&misdelivered, &handled);
    max_generation = std::max<std::uint64_t>(max_generation, fresh.generation());
    sys.send(ActorRef::from_bits(refs[k].exchange(fresh.bits())), Quit{});
    // Let the stops catch up, so that spawns reuse the freed slots.
    while (sys.stats().actors_alive > ring + 4) std::this_thread::yield();
  }
  go.store(false);
  for (auto& t : senders) t.join();
  ASSERT_TRUE(sys.await_idle(60s));
  EXPECT_EQ(misdelivered.load(), 0u);
  const SystemStats s = sys.stats();
  EXPECT_EQ(handled.load() + s.dead_letters, sent.load()) << "a message vanished";
  EXPECT_GT(max_generation, 100u) << "slots were not recycled: the test did not test reuse";
  stress::report("max_slot_generation", static_cast<double>(max_generation), "");
  stress::report("stale_dead_letters", static_cast<double>(s.dead_letters), "msgs");
}

// Monitor and demonitor from one watcher, in alternation, while the target stops at a
// random point. FIFO from one sender means: at most one Down from the stop itself (if the
// stop fell between a monitor and its demonitor), plus one Down of kind `unknown` for each
// monitor that arrived after the stop.
struct Target {
  using Handles = hac::Handles<Quit>;
  void on(Context& ctx, const Quit&) { ctx.stop(); }
};
struct Flip {
  std::uint64_t target;
  std::uint32_t times;
};
struct Flipper {
  using Handles = hac::Handles<Flip, Down>;
  std::atomic<int>* normal_downs;
  std::atomic<int>* unknown_downs;
  void on(Context& ctx, const Flip& f) {
    const ActorRef t = ActorRef::from_bits(f.target);
    for (std::uint32_t i = 0; i < f.times; ++i) {
      ctx.monitor(t);
      ctx.demonitor(t);
    }
  }
  void on(const Down& d) {
    (d.reason.kind == ExitReason::Kind::unknown ? unknown_downs : normal_downs)->fetch_add(1);
  }
};

TEST(LifecycleStress, MonitorDemonitorRacingStop) {
  stress::Watchdog wd(120s, "LifecycleStress.MonitorDemonitorRacingStop");
  ActorSystem sys(SystemConfig{.mode = ClockMode::wall, .workers = 2});
  const int rounds = static_cast<int>(stress::scaled(2000, 300, 600));
  std::atomic<int> normal{0}, unknown{0};
  int violations = 0;
  for (int r = 0; r < rounds; ++r) {
    normal.store(0);
    unknown.store(0);
    auto target = sys.spawn<Target>();
    auto flipper = sys.spawn<Flipper>(&normal, &unknown);
    sys.send(flipper, Flip{target.bits(), 20});
    if (r % 3 != 0) std::this_thread::sleep_for(std::chrono::microseconds(r % 50));
    sys.send(target, Quit{});
    ASSERT_TRUE(sys.await_idle(10s));
    if (normal.load() > 1 || unknown.load() > 20) ++violations;
    sys.stop(flipper);
  }
  EXPECT_EQ(violations, 0);
  ASSERT_TRUE(sys.await_idle(10s));
  EXPECT_EQ(sys.stats().actors_alive, 0u);
}

// Systems destroyed while busy: a token ring circulating forever, timers pending, blocking
// external requesters in flight, actors spawning actors. No crash, no hang, no leak.
struct Hop {
  std::uint32_t n;
};
struct RingNode {
  using Handles = hac::Handles<Hop, Addressed>;
  ActorRef next;
  void on(Context& ctx, const Hop& h) {
    ctx.send(next, Hop{h.n + 1});
    if (h.n % 16 == 0) ctx.schedule(std::chrono::microseconds(50 + h.n % 500), Addressed{0});
    if (h.n % 97 == 0) {
      ActorRef c = ctx.spawn<RingNode>(ctx.self());
      ctx.monitor(c);
      ctx.request(c, Addressed{0}).timeout(1s).then([](Unit&) {});
    }
  }
  void on(const Addressed&) {}
};
struct Link {
  ActorRef next;
};
struct Linker {
  using Handles = hac::Handles<Link, Hop, Down>;
  ActorRef next;
  void on(const Link& l) { next = l.next; }
  void on(Context& ctx, const Hop& h) {
    if (next) ctx.send(next, Hop{h.n + 1});
  }
  void on(const Down&) {}
};

TEST(LifecycleStress, DestroyedMidFlight) {
  stress::Watchdog wd(240s, "LifecycleStress.DestroyedMidFlight");
  const int iterations = static_cast<int>(stress::scaled(150, 30, 60));
  std::minstd_rand rng(3);
  for (int it = 0; it < iterations; ++it) {
    std::vector<std::thread> askers;
    {
      ActorSystem sys(SystemConfig{.mode = ClockMode::wall, .workers = 1 + static_cast<unsigned>(it % 4)});
      std::vector<ActorRef> nodes;
      for (int i = 0; i < 50; ++i) nodes.push_back(sys.spawn<Linker>());
      for (int i = 0; i < 50; ++i) sys.send(nodes[static_cast<std::size_t>(i)], Link{nodes[static_cast<std::size_t>((i + 1) % 50)]});
      auto ring_head = sys.spawn<RingNode>(nodes[0]);
      for (int k = 0; k < 8; ++k) sys.send(ring_head, Hop{static_cast<std::uint32_t>(k)});
      for (int k = 0; k < 4; ++k) sys.send(nodes[static_cast<std::size_t>(k * 10)], Hop{0});
      sys.send_after(10s, nodes[3], Hop{1});  // a timer that never fires
      std::this_thread::sleep_for(std::chrono::microseconds(rng() % 3000));
    }  // destroyed with everything in flight
  }
  SUCCEED();
}

// The maximum worker count: 64 workers on 2 cores (and a request for more is clamped).
struct Echo {
  using Handles = hac::Handles<Hop>;
  std::atomic<std::uint64_t>* seen;
  void on(const Hop& h) {
    seen->fetch_add(1, std::memory_order_relaxed);
    (void)h;
  }
};

TEST(LifecycleStress, SixtyFourWorkers) {
  stress::Watchdog wd(180s, "LifecycleStress.SixtyFourWorkers");
  for (unsigned asked : {64u, 100u}) {
    ActorSystem sys(SystemConfig{.mode = ClockMode::wall, .workers = asked});
    EXPECT_EQ(sys.worker_count(), 64u);
    ASSERT_TRUE(sys.await_idle(20s)) << "await_idle with all 64 sleeper bits";
    std::atomic<std::uint64_t> seen{0};
    std::vector<ActorRef> echoes;
    for (int i = 0; i < 2000; ++i) echoes.push_back(sys.spawn<Echo>(&seen));
    const std::uint64_t rounds = stress::scaled(50, 5, 10);
    for (std::uint64_t r = 0; r < rounds; ++r) {
      for (auto e : echoes) sys.send(e, Hop{0});
      // idle -> wake cycles: most of the 64 workers park between the bursts
      ASSERT_TRUE(stress::wait_until([&] { return seen.load() == (r + 1) * echoes.size(); }, 20s))
          << "round " << r << ": " << seen.load();
      ASSERT_TRUE(sys.await_idle(20s));
    }
    // A single message must wake someone even when all 64 are parked.
    for (int k = 0; k < 200; ++k) {
      const std::uint64_t before = seen.load();
      std::this_thread::sleep_for(std::chrono::microseconds(200 + (k % 5) * 300));
      sys.send(echoes[static_cast<std::size_t>(k)], Hop{0});
      ASSERT_TRUE(stress::wait_until([&] { return seen.load() == before + 1; }, 2s)) << "wake " << k;
    }
    EXPECT_EQ(sys.stats().dead_letters, 0u);
  }
}

}  // namespace
}  // namespace hac
