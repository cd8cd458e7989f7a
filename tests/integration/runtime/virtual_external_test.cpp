// Virtual time with senders outside the run: ActorSystem::send is documented thread-safe,
// so a thread may send while run() is processing epochs. Whatever epoch such a message
// lands in, time must not go backwards for the receiver, and every message must arrive.
// (TSan additionally reports the unsynchronised read of the virtual clock by the sender.)
#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "hac/runtime/actor_system.hpp"
#include "../../stress/runtime/stress_support.hpp"

namespace hac {
namespace {

using namespace std::chrono_literals;

struct Tick {
  std::uint32_t left;
};
struct Poke {};

struct Clockwatcher {
  using Handles = hac::Handles<Tick, Poke>;
  std::int64_t last = -1;
  std::uint64_t backwards = 0, pokes = 0, ticks = 0;
  void observe(Context& ctx) {
    const std::int64_t now = ctx.now().count();
    if (now < last) ++backwards;
    last = now;
  }
  void on(Context& ctx, const Tick& t) {
    observe(ctx);
    ++ticks;
    if (t.left > 0) ctx.send_after(1us, ctx.self(), Tick{t.left - 1});
  }
  void on(Context& ctx, const Poke&) {
    observe(ctx);
    ++pokes;
  }
};

TEST(VirtualExternal, SendsDuringARunNeverMoveTimeBackwards) {
  ActorSystem sys(SystemConfig{.mode = ClockMode::virtual_, .workers = 2, .min_delay = 1ns});
  constexpr int watchers = 8;
  constexpr std::uint32_t ticks = 20'000;
  std::vector<ActorRef> w;
  for (int i = 0; i < watchers; ++i) w.push_back(sys.spawn<Clockwatcher>());
  for (auto a : w) sys.send(a, Tick{ticks});
  std::atomic<bool> running{true};
  std::atomic<std::uint64_t> sent{0};
  stress::ChaosPreempter chaos(100us, 50us);  // delays a sender between its clock read and its push
  auto outside = [&] {
    // Bounded: the run ends only when no mail is left, so senders must stop by themselves.
    for (int k = 0; k < 100'000 && running.load(std::memory_order_relaxed); ++k) {
      sys.send(w[sent.fetch_add(1) % watchers], Poke{});
      if (sent.load() % 64 == 0) std::this_thread::yield();
    }
  };
  std::thread outsider(outside), outsider2(outside);
  RunSummary s = sys.run();
  running.store(false);
  outsider.join();
  outsider2.join();
  s = sys.run();  // whatever arrived after the first run ended
  EXPECT_TRUE(s.quiescent);
  std::uint64_t backwards = 0, pokes = 0;
  for (auto a : w) {
    const Clockwatcher* c = sys.unsafe_state<Clockwatcher>(a);
    ASSERT_NE(c, nullptr);
    backwards += c->backwards;
    pokes += c->pokes;
    EXPECT_EQ(c->ticks, ticks + 1);
  }
  std::printf("[ FIGURE   ] external sends during the run: %llu, time went backwards %llu times\n",
              static_cast<unsigned long long>(sent.load()), static_cast<unsigned long long>(backwards));
  EXPECT_EQ(pokes, sent.load());
  EXPECT_EQ(backwards, 0u) << "an actor saw its clock go backwards";
}

}  // namespace
}  // namespace hac
