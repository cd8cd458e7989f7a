// Requests end to end: timeouts racing replies, requesters that stop with requests in
// flight, requests whose payload is a runtime message, and what a request leaves behind.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "hac/runtime/actor_system.hpp"
#include "../../stress/runtime/stress_support.hpp"

namespace hac {
namespace {

using namespace std::chrono_literals;

struct Get {};
struct Work {
  std::uint32_t micros;
};
struct Go {
  std::uint32_t n;
};

struct Counter {
  using Handles = hac::Handles<Get>;
  int on(const Get&) { return 42; }
};

/// Replies after busy-waiting the given time (the reply races the requester's timeout).
struct Slowpoke {
  using Handles = hac::Handles<Work>;
  std::uint32_t on(const Work& w) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(w.micros);
    while (std::chrono::steady_clock::now() < until) {
    }
    return w.micros;
  }
};

struct Tally {
  std::atomic<int> replies{0}, timeouts{0}, other{0}, done{0};
  std::vector<std::atomic<int>> per_request;
  explicit Tally(std::size_t n) : per_request(n) {}
};

/// Sends `n` requests one after another (the next when the previous was answered, so each
/// race is independent of queueing), each with a 300 us timeout, to a responder that takes
/// 0..600 us.
struct Next {
  std::uint32_t i;
};
struct Racer {
  using Handles = hac::Handles<Go, Next>;
  ActorRef responder;
  Tally* t;
  std::uint32_t n = 0;
  void on(Context& ctx, const Go& g) {
    n = g.n;
    ctx.send(ctx.self(), Next{0});
  }
  void on(Context& ctx, const Next& next) {
    const std::uint32_t i = next.i;
    if (i >= n) return;
    const std::uint32_t micros = static_cast<std::uint32_t>(ctx.rng().below(600) + (i % 7) * 13) % 600;
    ctx.request(responder, Work{micros})
        .timeout(300us)
        .then(
            [tt = t, i](Context& c, std::uint32_t&) {
              tt->replies.fetch_add(1);
              tt->per_request[i].fetch_add(1);
              tt->done.fetch_add(1);
              c.send(c.self(), Next{i + 1});
            },
            [tt = t, i](Context& c, const RequestError& e) {
              (e.code == RuntimeErrc::timeout ? tt->timeouts : tt->other).fetch_add(1);
              tt->per_request[i].fetch_add(1);
              tt->done.fetch_add(1);
              c.send(c.self(), Next{i + 1});
            });
  }
};

TEST(Requests, TimeoutRacingReplyGivesExactlyOneAnswer) {
  ActorSystem sys(SystemConfig{.mode = ClockMode::wall, .workers = 2});
  constexpr std::uint32_t n = 400;
  Tally t(n);
  auto slow = sys.spawn<Slowpoke>();
  auto racer = sys.spawn<Racer>(slow, &t);
  sys.send(racer, Go{n});
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (t.done.load() < static_cast<int>(n) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(1ms);
  std::this_thread::sleep_for(50ms);  // a late second answer would show up here
  EXPECT_EQ(t.done.load(), static_cast<int>(n));
  EXPECT_EQ(t.other.load(), 0);
  int wrong = 0;
  for (auto& p : t.per_request) wrong += p.load() != 1;
  EXPECT_EQ(wrong, 0) << "a request got no answer, or two";
  if (!stress::sanitized()) {  // under sanitizers everything is slow: all may time out
    EXPECT_GT(t.timeouts.load(), 0);  // the race really happened both ways
    EXPECT_GT(t.replies.load(), 0);
  }
}

// A finished request must not keep the system busy: after a blocking request returns its
// reply, the system is idle at once, and nothing becomes a dead letter later. Today the
// request's timeout timer stays armed for the whole timeout (await_idle waits for it) and
// fires into the stopped proxy actor: a dead letter per successful request.
TEST(Requests, AnsweredRequestLeavesNoTimerAndNoDeadLetter) {
  ActorSystem sys(SystemConfig{.mode = ClockMode::wall, .workers = 2});
  auto c = sys.spawn<Counter>();
  auto r = sys.request<int>(c, Get{}, 1500ms);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(*r, 42);
  EXPECT_TRUE(sys.await_idle(500ms)) << "idle only once the answered request's timer expired";
  std::this_thread::sleep_for(1500ms);
  ASSERT_TRUE(sys.await_idle(5s));
  EXPECT_EQ(sys.stats().dead_letters, 0u) << "the stale timeout of an answered request became a dead letter";
}

// Every request gets an answer, whatever its payload: a request carrying a runtime
// message (here Stop) is answered too (a Unit reply, or an error), not left to time out.
struct StopAsker {
  using Handles = hac::Handles<Go>;
  ActorRef target;
  std::atomic<int>* outcome;  // 1 reply, 2 timeout, 3 other error
  void on(Context& ctx, const Go&) {
    ctx.request(target, Stop{})
        .timeout(1s)
        .then([o = outcome](Unit&) { o->store(1); },
              [o = outcome](Context&, const RequestError& e) { o->store(e.code == RuntimeErrc::timeout ? 2 : 3); });
  }
};

TEST(Requests, RequestWithARuntimeMessageIsAnswered) {
  ActorSystem sys(SystemConfig{.mode = ClockMode::wall, .workers = 2});
  std::atomic<int> outcome{0};
  auto target = sys.spawn<Counter>();
  auto asker = sys.spawn<StopAsker>(target, &outcome);
  sys.send(asker, Go{1});
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (outcome.load() == 0 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(1ms);
  EXPECT_NE(outcome.load(), 0);
  EXPECT_NE(outcome.load(), 2) << "request(Stop) was never answered: it timed out";
  EXPECT_EQ(sys.stats().actors_alive, 1u);  // the target did stop
}

// A requester that stops with requests in flight: the replies are dead letters and the
// (destroyed) continuations never run, even when the requester's slot already holds a new
// actor. Repeated to make slot reuse certain.
struct Fickle {
  using Handles = hac::Handles<Go>;
  ActorRef responder;
  std::atomic<int>* continuations;
  void on(Context& ctx, const Go& g) {
    for (std::uint32_t i = 0; i < g.n; ++i)
      ctx.request(responder, Work{20}).then([c = continuations](std::uint32_t&) { c->fetch_add(1); });
    ctx.stop();
  }
};

TEST(Requests, RequesterStoppingWithRequestsInFlight) {
  ActorSystem sys(SystemConfig{.mode = ClockMode::wall, .workers = 2});
  std::atomic<int> continuations{0};
  auto slow = sys.spawn<Slowpoke>();
  std::uint64_t requests = 0;
  for (int round = 0; round < 300; ++round) {
    auto f = sys.spawn<Fickle>(slow, &continuations);
    sys.send(f, Go{5});
    requests += 5;
  }
  ASSERT_TRUE(sys.await_idle(30s));
  EXPECT_EQ(continuations.load(), 0);
  const SystemStats s = sys.stats();
  EXPECT_EQ(s.dead_letters, requests) << "each reply to a stopped requester is one dead letter";
  EXPECT_EQ(s.actors_alive, 1u);
}

}  // namespace
}  // namespace hac
