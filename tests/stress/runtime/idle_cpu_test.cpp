// An idle runtime costs (almost) no CPU: parked workers sleep, they do not spin.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "hac/runtime/actor_system.hpp"
#include "stress_support.hpp"

namespace hac {
namespace {

using namespace std::chrono_literals;

struct Poke {};
struct Tick {};

struct Quiet {
  using Handles = hac::Handles<Poke>;
  void on(const Poke&) {}
};

/// Re-arms a self-timer every 100 ms, forever.
struct Periodic {
  using Handles = hac::Handles<Tick>;
  std::atomic<int>* ticks;
  void on_start(Context& ctx) { ctx.schedule(100ms, Tick{}); }
  void on(Context& ctx, const Tick&) {
    ticks->fetch_add(1, std::memory_order_relaxed);
    ctx.schedule(100ms, Tick{});
  }
};

double cpu_percent_over(std::chrono::milliseconds window) {
  const std::int64_t c0 = stress::process_cpu_ns();
  const auto w0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(window);
  const std::int64_t c1 = stress::process_cpu_ns();
  const auto w1 = std::chrono::steady_clock::now();
  const double wall_ns = std::chrono::duration<double, std::nano>(w1 - w0).count();
  return 100.0 * static_cast<double>(c1 - c0) / wall_ns;
}

TEST(IdleCpu, QuietActorsUseNoCpu) {
  ActorSystem sys(SystemConfig{.mode = ClockMode::wall, .workers = 2});
  std::vector<ActorRef> actors;
  for (int i = 0; i < 1000; ++i) actors.push_back(sys.spawn<Quiet>());
  for (auto a : actors) sys.send(a, Poke{});  // every worker has had work and parked since
  ASSERT_TRUE(sys.await_idle(10s));
  const double pct = cpu_percent_over(1000ms);
  stress::report("idle_cpu_percent", pct, "% of one core");
  EXPECT_LT(pct, 5.0);
}

TEST(IdleCpu, PeriodicTimerEvery100msStaysCheap) {
  ActorSystem sys(SystemConfig{.mode = ClockMode::wall, .workers = 2});
  std::atomic<int> ticks{0};
  for (int i = 0; i < 100; ++i) sys.spawn<Quiet>();
  sys.spawn<Periodic>(&ticks);
  std::this_thread::sleep_for(150ms);  // settle after spawning
  const int t0 = ticks.load();
  const double pct = cpu_percent_over(1000ms);
  const int fired = ticks.load() - t0;
  stress::report("idle_cpu_percent_with_100ms_timer", pct, "% of one core");
  EXPECT_GE(fired, 5);   // the timer really runs (10 expected; generous for a noisy box)
  EXPECT_LE(fired, 12);
  EXPECT_LT(pct, 5.0);
}

}  // namespace
}  // namespace hac
