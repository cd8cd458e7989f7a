// Lost-wakeup hunt: the runtime goes idle (every worker parks) and is woken by one send,
// thousands of times, with pauses of varying length so that the send lands at every phase
// of a worker's search-then-park sequence, and with random preemption injected into every
// thread. Each wake must produce its reply within a bound; a lost wakeup shows as a timeout.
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

struct Ping {
  std::uint64_t n;
};
struct Relay {
  std::uint64_t n;
};

/// Publishes the number of the last ping it saw and wakes the waiting test thread.
struct Echo {
  using Handles = hac::Handles<Ping>;
  std::atomic<std::uint64_t>* seen;
  void on(const Ping& p) {
    seen->store(p.n, std::memory_order_release);
    seen->notify_all();
  }
};

/// Forwards to a peer: the wake travels external -> A (injection) -> B (LIFO / ring).
struct Forwarder {
  using Handles = hac::Handles<Ping>;
  ActorRef next;
  void on(Context& ctx, const Ping& p) { ctx.send(next, p); }
};

/// A timer-driven wake: the external thread asks for a ping in 200 us.
struct Delayer {
  using Handles = hac::Handles<Relay>;
  ActorRef echo;
  void on(Context& ctx, const Relay& r) { ctx.send_after(200us, echo, Ping{r.n}); }
};

bool wait_for_value(std::atomic<std::uint64_t>& seen, std::uint64_t want, std::chrono::milliseconds bound) {
  const auto deadline = std::chrono::steady_clock::now() + bound;
  for (;;) {
    const std::uint64_t v = seen.load(std::memory_order_acquire);
    if (v >= want) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(20us);
  }
}

void pause_randomly(std::mt19937_64& rng) {
  switch (rng() % 4) {
    case 0: break;                                                                // no pause
    case 1: std::this_thread::yield(); break;                                     // mid-search
    case 2: std::this_thread::sleep_for(std::chrono::microseconds(rng() % 100)); break;
    default: std::this_thread::sleep_for(std::chrono::microseconds(100 + rng() % 900)); break;  // parked
  }
}

enum class Path { direct, forwarded, timer };

void hunt(unsigned workers, Path path, std::uint64_t cycles) {
  stress::Watchdog wd(600s, "lost-wakeup hunt");
  stress::ChaosPreempter chaos(150us, 20us);
  ActorSystem sys(SystemConfig{.mode = ClockMode::wall, .workers = workers});
  std::atomic<std::uint64_t> seen{0};
  const ActorRef echo = sys.spawn<Echo>(&seen);
  const ActorRef fwd2 = sys.spawn<Forwarder>(echo);
  const ActorRef fwd1 = sys.spawn<Forwarder>(fwd2);
  const ActorRef delayer = sys.spawn<Delayer>(echo);
  std::mt19937_64 rng(workers * 1000 + static_cast<unsigned>(path));
  std::chrono::nanoseconds worst{0};
  for (std::uint64_t i = 1; i <= cycles; ++i) {
    pause_randomly(rng);
    const auto t0 = std::chrono::steady_clock::now();
    switch (path) {
      case Path::direct: sys.send(echo, Ping{i}); break;
      case Path::forwarded: sys.send(fwd1, Ping{i}); break;
      case Path::timer: sys.send(delayer, Relay{i}); break;
    }
    ASSERT_TRUE(wait_for_value(seen, i, 2000ms))
        << "cycle " << i << ": no reply within 2 s (lost wakeup?); stats: delivered "
        << sys.stats().delivered;
    worst = std::max(worst, std::chrono::steady_clock::now() - t0);
  }
  stress::report("worst_wake_latency_ms", std::chrono::duration<double, std::milli>(worst).count(), "ms");
}

TEST(LostWakeup, DirectSendTwoWorkers) { hunt(2, Path::direct, stress::scaled(10'000, 2'000, 5'000)); }
TEST(LostWakeup, ForwardedTwoWorkers) { hunt(2, Path::forwarded, stress::scaled(10'000, 2'000, 5'000)); }
TEST(LostWakeup, TimerTwoWorkers) { hunt(2, Path::timer, stress::scaled(5'000, 1'000, 2'000)); }
TEST(LostWakeup, DirectSendOneWorker) { hunt(1, Path::direct, stress::scaled(10'000, 2'000, 5'000)); }
TEST(LostWakeup, ForwardedFourWorkers) { hunt(4, Path::forwarded, stress::scaled(10'000, 2'000, 5'000)); }

// Eight external threads each wake their own actor: concurrent notify_work calls race
// each other and the parking workers. Every thread's every cycle must complete.
TEST(LostWakeup, EightConcurrentWakersTwoWorkers) {
  stress::Watchdog wd(600s, "LostWakeup.EightConcurrentWakersTwoWorkers");
  stress::ChaosPreempter chaos(150us, 20us);
  ActorSystem sys(SystemConfig{.mode = ClockMode::wall, .workers = 2});
  constexpr int threads = 8;
  const std::uint64_t cycles = stress::scaled(3'000, 500, 1'000);
  std::vector<std::atomic<std::uint64_t>> seen(threads);
  std::vector<ActorRef> echoes;
  for (int t = 0; t < threads; ++t) echoes.push_back(sys.spawn<Echo>(&seen[static_cast<std::size_t>(t)]));
  std::atomic<int> failures{0};
  std::vector<std::thread> ts;
  for (int t = 0; t < threads; ++t)
    ts.emplace_back([&, t] {
      std::mt19937_64 rng(static_cast<std::uint64_t>(t) + 99);
      for (std::uint64_t i = 1; i <= cycles && failures.load() == 0; ++i) {
        pause_randomly(rng);
        sys.send(echoes[static_cast<std::size_t>(t)], Ping{i});
        if (!wait_for_value(seen[static_cast<std::size_t>(t)], i, 2000ms)) {
          std::fprintf(stderr, "thread %d cycle %llu: no reply within 2 s\n", t,
                       static_cast<unsigned long long>(i));
          failures.fetch_add(1);
        }
      }
    });
  for (auto& th : ts) th.join();
  EXPECT_EQ(failures.load(), 0) << "lost wakeups";
}

}  // namespace
}  // namespace hac
