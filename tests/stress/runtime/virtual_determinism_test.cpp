// Virtual time must give the same run at any worker count: same trace hash, same number of
// deliveries, same final state, same end time. The workload mixes dynamic spawns and stops
// (recycled slots), timers with random delays, requests with replies and with timeouts,
// monitors, and messages to dead actors.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "hac/runtime/actor_system.hpp"
#include "stress_support.hpp"

namespace hac {
namespace {

using namespace std::chrono_literals;

struct Token {
  std::uint32_t hops;
  std::uint64_t value;
};
struct Peers {
  std::vector<ActorRef> list;
};
struct Query {
  std::uint64_t x;
};
struct Expire {};
struct Hello {
  ActorRef who;  // trivially copyable: hashed into the trace
};

/// Short-lived: answers queries, then stops on a random timer.
struct Child {
  using Handles = hac::Handles<Query, Expire>;
  ActorRef parent;
  bool say_hello;
  std::uint64_t answered = 0;
  void on_start(Context& ctx) {
    SplitMix64 rng = ctx.rng();
    ctx.schedule(Duration{static_cast<std::int64_t>(1 + rng.below(20)) * 100'000}, Expire{});
    if (say_hello) ctx.send(parent, Hello{ctx.self()});
  }
  std::uint64_t on(Context& ctx, const Query& q) {
    ++answered;
    return q.x * 2 + static_cast<std::uint64_t>(ctx.now().count() % 1000);
  }
  void on(Context& ctx, const Expire&) { ctx.stop(); }
};

struct Node {
  using Handles = hac::Handles<Token, Peers, Query, Down, Hello>;
  std::vector<ActorRef> peers;
  std::vector<ActorRef> children;
  bool say_hello = false;
  std::uint64_t acc = 0;       // depends only on logical facts
  std::uint64_t ref_acc = 0;   // depends on ActorRef values handed out by the runtime
  std::uint64_t replies = 0, errors = 0, downs = 0;

  void mix(std::uint64_t v) { acc = detail::mix64(acc ^ v); }
  void on(const Peers& p) { peers = p.list; }
  std::uint64_t on(Context& ctx, const Query& q) { return q.x + static_cast<std::uint64_t>(ctx.now().count()); }
  void on(Context& ctx, const Down& d) {
    ++downs;
    mix(static_cast<std::uint64_t>(d.reason.kind) * 7 + static_cast<std::uint64_t>(ctx.now().count()));
  }
  void on(const Hello& h) { ref_acc = detail::mix64(ref_acc ^ h.who.bits()); }
  void on(Context& ctx, const Token& t) {
    mix(t.value + static_cast<std::uint64_t>(ctx.now().count()));
    if (t.hops == 0 || peers.empty()) return;
    SplitMix64 rng = ctx.rng();
    const int fanout = 1 + static_cast<int>(rng.below(2));
    for (int k = 0; k < fanout; ++k) {
      ActorRef to = peers[rng.below(peers.size())];
      ctx.send_after(Duration{static_cast<std::int64_t>(rng.below(8)) * 250'000}, to,
                     Token{t.hops - 1, rng.next() & 0xFFFF});
    }
    const std::uint64_t dice = rng.below(16);
    if (dice == 0) {
      // A child: monitored, asked once now and once (maybe) after it expired.
      ActorRef c = ctx.spawn<Child>(ctx.self(), say_hello);
      children.push_back(c);
      ctx.monitor(c);
      ctx.request(c, Query{t.value}).then(
          [this](Context& cx, std::uint64_t& v) {
            ++replies;
            mix(v ^ static_cast<std::uint64_t>(cx.now().count()));
          },
          [this](Context&, const RequestError& e) {
            ++errors;
            mix(0xE000 + static_cast<std::uint64_t>(e.code));
          });
    } else if (dice == 1 && !children.empty()) {
      // Ask an old child: it may be gone (dead_actor) or slow (timeout).
      ActorRef c = children[rng.below(children.size())];
      ctx.request(c, Query{t.value})
          .timeout(Duration{static_cast<std::int64_t>(1 + rng.below(3)) * 1'000'000})
          .then(
              [this](std::uint64_t& v) {
                ++replies;
                mix(v);
              },
              [this](Context&, const RequestError& e) {
                ++errors;
                mix(0xF000 + static_cast<std::uint64_t>(e.code));
              });
    } else if (dice == 2) {
      // Ask a peer with a timeout shorter than some of the delays in flight.
      ActorRef p = peers[rng.below(peers.size())];
      ctx.request(p, Query{t.value})
          .timeout(Duration{static_cast<std::int64_t>(rng.below(4)) * 1'000 + 1})
          .then([this](std::uint64_t& v) { mix(v + 1); },
                [this](Context&, const RequestError& e) { mix(0xA000 + static_cast<std::uint64_t>(e.code)); });
    } else if (dice == 3 && !children.empty()) {
      ctx.send(children[rng.below(children.size())], Token{0, 1});  // maybe a dead letter
    }
  }
};

struct Outcome {
  std::uint64_t hash = 0, delivered = 0, dead = 0, unhandled = 0, spawned = 0, state = 0, ref_state = 0;
  Time end{};
  bool operator==(const Outcome&) const = default;
};

std::ostream& operator<<(std::ostream& os, const Outcome& o) {
  return os << "{hash " << std::hex << o.hash << std::dec << ", delivered " << o.delivered << ", dead "
            << o.dead << ", unhandled " << o.unhandled << ", spawned " << o.spawned << ", state " << std::hex
            << o.state << ", ref_state " << o.ref_state << std::dec << ", end " << o.end.count() << "}";
}

Outcome run_workload(unsigned workers, std::uint64_t seed, bool say_hello, int n_nodes, std::uint32_t hops) {
  ActorSystem sys(SystemConfig{.mode = ClockMode::virtual_, .workers = workers, .seed = seed});
  std::vector<ActorRef> nodes;
  for (int i = 0; i < n_nodes; ++i) nodes.push_back(sys.spawn<Node>());
  for (auto a : nodes) {
    sys.send(a, Peers{nodes});
    sys.unsafe_state<Node>(a)->say_hello = say_hello;  // before any run: safe
  }
  for (int i = 0; i < 40; ++i)
    sys.send(nodes[static_cast<std::size_t>(i * 13 % n_nodes)], Token{hops, static_cast<std::uint64_t>(i)});
  // One run to quiescence (run(until) followed by run() is covered separately below: it
  // can hang, see RunUntilThenRunAgainThenDestroyDoesNotHang).
  const RunSummary s = sys.run();
  EXPECT_TRUE(s.quiescent);
  Outcome o;
  for (auto a : nodes) {
    const Node* n = sys.unsafe_state<Node>(a);
    if (!n) {
      ADD_FAILURE() << "node gone";
      continue;
    }
    o.state = detail::mix64(o.state ^ n->acc ^ (n->replies << 20) ^ (n->errors << 40) ^ (n->downs << 50));
    o.ref_state = detail::mix64(o.ref_state ^ n->ref_acc);
  }
  const SystemStats st = sys.stats();
  o.hash = sys.trace_hash();
  o.delivered = st.delivered;
  o.dead = st.dead_letters;
  o.unhandled = st.unhandled;
  o.spawned = st.actors_spawned;
  o.end = s.end_time;
  return o;
}

// The full workload, all seeds, 1..4 workers, each repeated 3 times.
TEST(VirtualDeterminism, SameOutcomeAtOneToFourWorkersOverSeeds) {
  stress::Watchdog wd(90s, "VirtualDeterminism.SameOutcomeAtOneToFourWorkersOverSeeds");
  const int n_nodes = static_cast<int>(stress::scaled(300, 100, 200));
  const std::uint32_t hops = static_cast<std::uint32_t>(stress::scaled(14, 10, 12));
  const std::uint64_t n_seeds = stress::scaled(4, 2, 3);
  for (std::uint64_t seed = 1; seed <= n_seeds; ++seed) {
    const Outcome ref = run_workload(1, seed, false, n_nodes, hops);
    if (seed == 1) {
      stress::report("determinism_deliveries_per_run", static_cast<double>(ref.delivered), "msgs");
      EXPECT_GT(ref.delivered, 1'000u);
      EXPECT_GT(ref.spawned, static_cast<std::uint64_t>(n_nodes) + 100);  // dynamic spawns happened
      EXPECT_GT(ref.dead, 0u);                                             // and dead letters
    }
    for (unsigned w = 1; w <= 4; ++w)
      for (int rep = 0; rep < 3; ++rep) {
        if (w == 1 && rep == 0) continue;
        const Outcome o = run_workload(w, seed, false, n_nodes, hops);
        EXPECT_EQ(o, ref) << "seed " << seed << ", " << w << " workers, repeat " << rep;
      }
  }
}

// What is and is not deterministic about identities (docs/design/runtime.md): an actor's
// logical id is, always; its ActorRef (a slot number) is only when spawns do not race within
// one parallel epoch, because slots are handed out in the order spawns reach the table.
// Children spawned concurrently by 64 parents in one epoch: their logical ids, and the state
// built from them, are the same at any worker count.
void busy_for(std::chrono::microseconds d) {  // so that both workers take part in the epoch
  const auto until = std::chrono::steady_clock::now() + d;
  while (std::chrono::steady_clock::now() < until) {
  }
}

struct LogicalHello {
  std::uint64_t logical;
};
struct Newborn {
  using Handles = hac::Handles<>;
  ActorRef parent;
  void on_start(Context& ctx) { ctx.send(parent, LogicalHello{ctx.self_logical()}); }
};
struct Spawner {
  using Handles = hac::Handles<Token, LogicalHello>;
  std::uint64_t child_logical = 0;
  void on(Context& ctx, const Token&) {
    busy_for(20us);
    ctx.spawn<Newborn>(ctx.self());
  }
  void on(const LogicalHello& h) { child_logical = h.logical; }
};

TEST(VirtualDeterminism, LogicalIdsOfConcurrentlySpawnedChildrenDoNotDependOnWorkerCount) {
  auto run = [](unsigned workers) {
    ActorSystem sys(SystemConfig{.mode = ClockMode::virtual_, .workers = workers});
    std::vector<ActorRef> parents;
    for (int i = 0; i < 64; ++i) parents.push_back(sys.spawn<Spawner>());
    for (auto p : parents) sys.send(p, Token{0, 0});
    sys.run();
    std::vector<std::uint64_t> v;
    for (auto p : parents) v.push_back(sys.unsafe_state<Spawner>(p)->child_logical);
    return std::make_pair(v, sys.trace_hash());
  };
  const auto one = run(1);
  for (int rep = 0; rep < 50; ++rep) {
    const auto two = run(2);
    ASSERT_EQ(two.first, one.first) << "repeat " << rep;
    ASSERT_EQ(two.second, one.second) << "trace hash, repeat " << rep;
  }
}

// One spawner (as the fleet's task source): the children's ActorRefs themselves are the
// same at any worker count, even while other actors run in parallel epochs.
struct RefHello {
  ActorRef who;
};
struct Reporter {
  using Handles = hac::Handles<>;
  ActorRef parent;
  void on_start(Context& ctx) { ctx.send(parent, RefHello{ctx.self()}); }
};
struct Factory {
  using Handles = hac::Handles<Token, RefHello>;
  std::vector<std::uint64_t> refs;
  void on(Context& ctx, const Token& t) {
    ctx.spawn<Reporter>(ctx.self());
    if (t.hops > 0) ctx.send_after(1us * (1 + t.hops % 3), ctx.self(), Token{t.hops - 1, 0});
  }
  void on(const RefHello& h) { refs.push_back(h.who.bits()); }
};
struct Busy {
  using Handles = hac::Handles<Token>;
  void on(Context& ctx, const Token& t) {
    busy_for(5us);
    if (t.hops > 0) ctx.send_after(1us, ctx.self(), Token{t.hops - 1, 0});
  }
};

TEST(VirtualDeterminism, ChildRefsOfASingleSpawnerDoNotDependOnWorkerCount) {
  auto run = [](unsigned workers) {
    ActorSystem sys(SystemConfig{.mode = ClockMode::virtual_, .workers = workers, .parallel_threshold = 8});
    auto factory = sys.spawn<Factory>();
    for (int i = 0; i < 100; ++i) sys.send(sys.spawn<Busy>(), Token{40, 0});
    sys.send(factory, Token{60, 0});
    sys.run();
    return std::make_pair(sys.unsafe_state<Factory>(factory)->refs, sys.trace_hash());
  };
  const auto one = run(1);
  ASSERT_EQ(one.first.size(), 61u);
  for (unsigned w : {2u, 4u}) {
    const auto other = run(w);
    EXPECT_EQ(other.first, one.first) << w << " workers";
    EXPECT_EQ(other.second, one.second) << w << " workers";
  }
}

// Minimal reproducer: an actor that stops while requests with a delay are on their way to
// it. Requests it already pulled from its mailbox into its future heap are dead-lettered at
// once (finalize_stop); those still in the mailbox are dead-lettered at their delivery time.
// Which ones it pulled depends on whether the senders, running in parallel in the same
// epoch, pushed before or after its pop loop: the time of the error reply is thread timing.
struct Doomed {
  using Handles = hac::Handles<Token, Query>;
  void on(Context& ctx, const Token&) { ctx.stop(); }
  std::uint64_t on(const Query& q) { return q.x; }
};
struct DelayedAsker {
  using Handles = hac::Handles<Token>;
  ActorRef target;
  std::int64_t error_at = -1;
  void on(Context& ctx, const Token&) {
    busy_for(20us);
    // A request that arrives 5 ms from now: by then the target has long stopped.
    ctx.send_after(5ms, target, Query{2});
    ctx.request(target, Query{3}).then([](std::uint64_t&) {},
                                       [this](Context& c, const RequestError&) { error_at = c.now().count(); });
  }
};

std::vector<std::int64_t> doomed_run(unsigned workers) {
  ActorSystem sys(SystemConfig{.mode = ClockMode::virtual_, .workers = workers});
  constexpr int pairs = 256, block = 32;  // 2 workers take 512 / 16 = 32 cells per claim
  std::vector<ActorRef> targets, askers;
  for (int i = 0; i < pairs; ++i) targets.push_back(sys.spawn<Doomed>());
  for (int i = 0; i < pairs; ++i) askers.push_back(sys.spawn<DelayedAsker>(targets[static_cast<std::size_t>(i)]));
  // One epoch (t = 1 us): every asker sends its two requests while, in parallel, every
  // target pops its mailbox (its asker's requests may or may not be there yet) and stops.
  // The due list alternates blocks of 32 askers and their 32 targets, so that two workers
  // claim an asker block and its target block at the same moment.
  for (int b = 0; b < pairs; b += block) {
    for (int i = b; i < b + block; ++i) sys.send(askers[static_cast<std::size_t>(i)], Token{0, 0});
    for (int i = b; i < b + block; ++i) sys.send(targets[static_cast<std::size_t>(i)], Token{0, 0});
  }
  sys.run();
  std::vector<std::int64_t> v;
  for (auto a : askers) v.push_back(sys.unsafe_state<DelayedAsker>(a)->error_at);
  v.push_back(static_cast<std::int64_t>(sys.stats().delivered));
  v.push_back(static_cast<std::int64_t>(sys.trace_hash()));
  return v;
}

TEST(VirtualDeterminism, MinimalStopWithDelayedMailInFlight) {
  stress::Watchdog wd(120s, "VirtualDeterminism.MinimalStopWithDelayedMailInFlight");
  const auto one = doomed_run(1);
  for (int rep = 0; rep < 300; ++rep) {  // a timing race: repeat until it shows (or not)
    const auto two = doomed_run(2);
    ASSERT_EQ(two, one) << "the outcome depends on thread timing (repeat " << rep << ")";
  }
}

// run(until) then run() again: the second run must not leave a helper worker out of step
// with the barrier (which hangs the destructor).
struct Sink {
  using Handles = hac::Handles<Token>;
  std::uint64_t got = 0;
  void on(Context& ctx, const Token& t) {
    ++got;
    if (t.hops > 0) ctx.send_after(100us, ctx.self(), Token{t.hops - 1, 0});
  }
};

TEST(VirtualDeterminism, RunUntilThenRunAgainThenDestroyDoesNotHang) {
  stress::Watchdog wd(30s, "VirtualDeterminism.RunUntilThenRunAgainThenDestroyDoesNotHang");
  const int iterations = static_cast<int>(stress::scaled(300, 50, 100));
  for (int i = 0; i < iterations; ++i) {
    ActorSystem sys(SystemConfig{.mode = ClockMode::virtual_, .workers = 2});
    auto s = sys.spawn<Sink>();
    sys.send(s, Token{20, 0});
    sys.run(Time{1ms});
    sys.run(Time{1500us});
    const RunSummary r = sys.run();
    ASSERT_TRUE(r.quiescent);
    ASSERT_EQ(sys.unsafe_state<Sink>(s)->got, 21u);
  }
}

}  // namespace
}  // namespace hac
