// One million idle actors in one system: memory per actor, then one message each, then a
// stop each. Each gtest case runs in its own process under ctest, so RSS is this test's.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <vector>

#include "hac/runtime/actor_system.hpp"
#include "stress_support.hpp"

namespace hac {
namespace {

using namespace std::chrono_literals;

struct Poke {
  std::uint32_t n;
};

/// A tiny idle actor: one pointer of state.
struct Idle {
  using Handles = hac::Handles<Poke>;
  std::atomic<std::uint64_t>* handled;
  void on(const Poke&) { handled->fetch_add(1, std::memory_order_relaxed); }
};

TEST(MillionIdleActors, MemoryPerActorThenOneMessageEachThenStopAll) {
  const std::uint64_t n = stress::scaled(1'000'000, 200'000, 1'000'000);
  ActorSystem sys(SystemConfig{.mode = ClockMode::wall, .workers = 2, .name = "million"});
  std::atomic<std::uint64_t> handled{0};
  std::vector<ActorRef> refs;
  refs.reserve(n);  // reserved before the first reading: not part of the per-actor cost
  // Warm up the allocator and the system's first chunk so the reading is of actors only.
  {
    auto warm = sys.spawn<Idle>(&handled);
    sys.stop(warm);
    ASSERT_TRUE(sys.await_idle(10s));
  }
  const std::uint64_t rss0 = stress::rss_bytes();
  const auto t0 = std::chrono::steady_clock::now();
  for (std::uint64_t i = 0; i < n; ++i) refs.push_back(sys.spawn<Idle>(&handled));
  const auto t1 = std::chrono::steady_clock::now();
  const std::uint64_t rss1 = stress::rss_bytes();
  const double per_actor = static_cast<double>(rss1 - rss0) / static_cast<double>(n);
  const double spawn_us = std::chrono::duration<double, std::micro>(t1 - t0).count() / static_cast<double>(n);
  stress::report("bytes_per_idle_actor", per_actor, "B");
  stress::report("spawn_us_per_actor", spawn_us, "us");
  EXPECT_EQ(sys.stats().actors_alive, n);
  if (!stress::sanitized()) {
    EXPECT_LE(per_actor, 256.0) << "design target is <= 128 B per idle actor";
  }

  // One message each, from outside: every one is handled exactly once.
  for (std::uint64_t i = 0; i < n; ++i) sys.send(refs[i], Poke{static_cast<std::uint32_t>(i)});
  ASSERT_TRUE(stress::wait_until([&] { return handled.load() == n; }, 60s))
      << handled.load() << " of " << n << " handled";
  ASSERT_TRUE(sys.await_idle(30s));
  EXPECT_EQ(handled.load(), n);
  const std::uint64_t rss2 = stress::rss_bytes();
  stress::report("bytes_per_actor_after_one_message", static_cast<double>(rss2 - rss0) / static_cast<double>(n), "B");

  // Stop them all: nobody left alive, nothing dead-lettered.
  for (std::uint64_t i = 0; i < n; ++i) sys.stop(refs[i]);
  ASSERT_TRUE(stress::wait_until([&] { return sys.stats().actors_alive == 0; }, 60s))
      << sys.stats().actors_alive << " still alive";
  ASSERT_TRUE(sys.await_idle(30s));
  const SystemStats s = sys.stats();
  EXPECT_EQ(s.actors_alive, 0u);
  EXPECT_EQ(s.dead_letters, 0u);
  EXPECT_EQ(s.unhandled, 0u);
  EXPECT_EQ(s.delivered, 2 * n + 1);  // n Pokes + n Stops + the warm-up Stop
}

}  // namespace
}  // namespace hac
