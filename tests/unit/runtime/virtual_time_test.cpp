#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

#include "hac/runtime/actor_system.hpp"

namespace hac {
namespace {

using namespace std::chrono_literals;

struct Token {
  std::uint32_t hops_left;
  std::uint64_t value;
};
struct Peers {
  std::vector<ActorRef> list;
};
// Lives for one message: answers its parent, then stops (its slot is recycled).
struct Child {
  using Handles = hac::Handles<Token>;
  void on(Context& ctx, const Token& t) {
    ctx.send(ctx.sender(), Token{0, t.value + 1});
    ctx.stop();
  }
};

// A gossiping actor: forwards tokens to random peers after random delays, sometimes
// spawns a short-lived child. Everything random comes from ctx.rng(), so the run is a
// function of the seed alone.
struct Gossip {
  using Handles = hac::Handles<Token, Peers>;
  std::vector<ActorRef> peers;
  std::uint64_t acc = 0;
  void on(const Peers& p) { peers = p.list; }
  void on(Context& ctx, const Token& t) {
    acc = acc * 31 + t.value + static_cast<std::uint64_t>(ctx.now().count());
    if (t.hops_left == 0 || peers.empty()) return;
    SplitMix64 rng = ctx.rng();
    const int fanout = 1 + static_cast<int>(rng.below(2));
    for (int k = 0; k < fanout; ++k) {
      ActorRef to = peers[rng.below(peers.size())];
      ctx.send_after(Duration{static_cast<std::int64_t>(rng.below(5)) * 1'000'000}, to,
                     Token{t.hops_left - 1, rng.next() & 0xFFFF});
    }
    if (rng.below(8) == 0) {
      ActorRef c = ctx.spawn<Child>();
      ctx.send(c, Token{0, acc & 0xFF});
    }
  }
};

struct Outcome {
  std::uint64_t hash;
  std::uint64_t delivered;
  std::uint64_t state;
  Time end;
};

Outcome run_gossip(unsigned workers, std::uint64_t seed) {
  ActorSystem sys(SystemConfig{.mode = ClockMode::virtual_, .workers = workers, .seed = seed});
  constexpr int n = 200;
  std::vector<ActorRef> actors;
  for (int i = 0; i < n; ++i) actors.push_back(sys.spawn<Gossip>());
  for (auto a : actors) sys.send(a, Peers{actors});
  for (int i = 0; i < 30; ++i) sys.send(actors[static_cast<std::size_t>(i * 7 % n)], Token{13, static_cast<std::uint64_t>(i)});
  const RunSummary s = sys.run();
  EXPECT_TRUE(s.quiescent);
  std::uint64_t state = 0;
  for (auto a : actors) {
    const Gossip* g = sys.unsafe_state<Gossip>(a);
    if (g == nullptr) {
      ADD_FAILURE() << "gossip actor gone";
      continue;
    }
    state = state * 1000003 + g->acc;
  }
  return {sys.trace_hash(), sys.stats().delivered, state, s.end_time};
}

TEST(VirtualTime, SameSeedSameTraceAtOneTwoAndFourWorkers) {
  const Outcome one = run_gossip(1, 42);
  EXPECT_GT(one.delivered, 10'000u);  // a real workload, not a trivial one
  for (unsigned w : {2u, 4u}) {
    const Outcome o = run_gossip(w, 42);
    EXPECT_EQ(o.hash, one.hash) << w << " workers";
    EXPECT_EQ(o.delivered, one.delivered) << w << " workers";
    EXPECT_EQ(o.state, one.state) << w << " workers";
    EXPECT_EQ(o.end, one.end) << w << " workers";
  }
}

// Many short runs back to back (a simulation advancing tick by tick) must behave like one
// long run: same trace, and no helper thread left behind between runs.
TEST(VirtualTime, ManyShortRunsEqualOneLongRun) {
  auto run = [](unsigned workers, bool stepwise) {
    ActorSystem sys(SystemConfig{.mode = ClockMode::virtual_, .workers = workers, .seed = 5});
    std::vector<ActorRef> actors;
    for (int i = 0; i < 50; ++i) actors.push_back(sys.spawn<Gossip>());
    for (auto a : actors) sys.send(a, Peers{actors});
    for (int i = 0; i < 10; ++i) sys.send(actors[static_cast<std::size_t>(i)], Token{12, static_cast<std::uint64_t>(i)});
    if (stepwise) {
      for (int k = 1; k <= 3000 && !sys.run(Time{std::chrono::microseconds(k * 50)}).quiescent; ++k) {
      }
    }
    sys.run();
    return std::pair{sys.trace_hash(), sys.stats().delivered};
  };
  const auto whole = run(1, false);
  EXPECT_EQ(run(2, true), whole);
  EXPECT_EQ(run(4, true), whole);
}

TEST(VirtualTime, DifferentSeedDifferentTrace) {
  EXPECT_NE(run_gossip(2, 1).hash, run_gossip(2, 2).hash);
}

struct Recorder {
  using Handles = hac::Handles<Token>;
  std::vector<std::pair<std::int64_t, std::uint64_t>> seen;
  void on(Context& ctx, const Token& t) { seen.emplace_back(ctx.now().count(), t.value); }
};

const Recorder& recorder(ActorSystem& sys, ActorRef r) {
  const Recorder* rec = sys.unsafe_state<Recorder>(r);
  if (rec == nullptr) throw std::logic_error("recorder gone");
  return *rec;
}

TEST(VirtualTime, DelaysAreExactAndClockJumpsOverIdleTime) {
  ActorSystem sys(SystemConfig{.mode = ClockMode::virtual_, .workers = 2, .min_delay = 1us});
  auto r = sys.spawn<Recorder>();
  sys.send_after(5s, r, Token{0, 2});
  sys.send_after(1ms, r, Token{0, 1});
  const RunSummary s = sys.run();
  const auto& seen = recorder(sys, r).seen;
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0], (std::pair<std::int64_t, std::uint64_t>{1'000'000, 1}));
  EXPECT_EQ(seen[1], (std::pair<std::int64_t, std::uint64_t>{5'000'000'000, 2}));
  EXPECT_EQ(s.epochs, 2u);  // two distinct delivery times, nothing in between
}

TEST(VirtualTime, RunUntilStopsAtTheBoundAndResumes) {
  ActorSystem sys(SystemConfig{.mode = ClockMode::virtual_, .workers = 2});
  auto r = sys.spawn<Recorder>();
  sys.send_after(10ms, r, Token{0, 1});
  sys.send_after(30ms, r, Token{0, 2});
  RunSummary s = sys.run(Time{20ms});
  EXPECT_FALSE(s.quiescent);
  EXPECT_EQ(sys.now(), Time{20ms});
  EXPECT_EQ(recorder(sys, r).seen.size(), 1u);
  s = sys.run();
  EXPECT_TRUE(s.quiescent);
  EXPECT_EQ(recorder(sys, r).seen.size(), 2u);
}

struct Burst {
  using Handles = hac::Handles<Peers>;
  std::uint64_t tag;
  void on(Context& ctx, const Peers& p) {
    for (int i = 0; i < 3; ++i) ctx.send(p.list[0], Token{0, tag * 10 + static_cast<std::uint64_t>(i)});
  }
};

// Mail due at one time reaches an actor ordered by sender and send order, whatever the
// order in which parallel workers pushed it.
TEST(VirtualTime, SameTimeMailIsOrderedBySenderThenSequence) {
  auto order = [](unsigned workers) {
    ActorSystem sys(SystemConfig{.mode = ClockMode::virtual_, .workers = workers});
    auto r = sys.spawn<Recorder>();
    std::vector<ActorRef> senders;
    for (std::uint64_t t = 1; t <= 8; ++t) senders.push_back(sys.spawn<Burst>(t));
    for (auto s : senders) sys.send(s, Peers{{r}});
    sys.run();
    std::vector<std::uint64_t> v;
    for (auto [time, value] : recorder(sys, r).seen) v.push_back(value);
    return v;
  };
  const auto one = order(1);
  ASSERT_EQ(one.size(), 24u);
  // Within each sender, send order is kept.
  for (std::size_t i = 0; i + 1 < one.size(); ++i) {
    if (one[i] / 10 == one[i + 1] / 10) {
      EXPECT_LT(one[i], one[i + 1]);
    }
  }
  EXPECT_EQ(order(4), one);
}

}  // namespace
}  // namespace hac
