// Chaos: thousands of actors exchanging messages from several external threads and from
// each other, with random stops, respawns into recycled slots, monitors and requests to
// dying actors; random preemption injected into every thread. Invariants checked at the
// end, once the system is quiescent:
//   - every plain message is handled at most once, only by the actor it was addressed to
//     (never by a later actor in the same slot);
//   - conservation: the system's dead_letters and delivered counters equal what the
//     workload's own ledger says they must be, message kind by message kind;
//   - every request from a long-lived client gets exactly one reply or one error;
//   - every monitor gets exactly one Down;
//   - every actor stopped: actors_alive == 0.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <random>
#include <thread>
#include <unordered_map>
#include <vector>

#include "hac/runtime/actor_system.hpp"
#include "stress_support.hpp"

namespace hac {
namespace {

using namespace std::chrono_literals;

struct Ledger {
  explicit Ledger(std::size_t max_plain, std::size_t max_requests)
      : plain_seen(max_plain), req_replies(max_requests), req_errors(max_requests) {}
  std::atomic<std::uint64_t> next_plain{0};
  std::atomic<std::uint64_t> next_request{0};
  std::vector<std::atomic<std::uint8_t>> plain_seen;
  std::vector<std::atomic<std::uint8_t>> req_replies, req_errors;

  std::atomic<std::uint64_t> plain_sent{0}, plain_handled{0}, plain_dup{0}, misdelivered{0};
  std::atomic<std::uint64_t> inits{0}, stops_sent{0}, self_stops{0}, stopped{0};
  std::atomic<std::uint64_t> client_requests{0}, client_asks_handled{0};
  std::atomic<std::uint64_t> replies{0}, errors_dead{0}, errors_other{0}, wrong_reply{0};
  std::atomic<std::uint64_t> t2t_requests{0}, t2t_asks_handled{0}, t2t_continuations{0};
  std::atomic<std::uint64_t> control_sent{0};  // Go / Watch to clients: never dead
  std::atomic<std::uint64_t> monitors_sent{0}, downs{0}, downs_unknown{0};

  std::uint64_t new_plain_id() {
    const std::uint64_t id = next_plain.fetch_add(1, std::memory_order_relaxed);
    return id < plain_seen.size() ? id : UINT64_MAX;
  }
};

struct Msg {
  std::uint64_t id;
  std::uint64_t to;  // the ref it was addressed to
  std::uint32_t hops;
};
struct Ask {
  std::uint64_t id;
  bool from_client;
};
struct Go {
  std::uint64_t target;
};
struct Watch {
  std::uint64_t target;
};

struct Table {
  explicit Table(std::size_t n) : slots(n) {}
  std::vector<std::atomic<std::uint64_t>> slots;
  ActorRef pick(std::uint64_t r) const {
    return ActorRef::from_bits(slots[r % slots.size()].load(std::memory_order_relaxed));
  }
};

struct Target {
  using Handles = hac::Handles<Msg, Ask>;
  Ledger* L;
  Table* T;
  void on_start(Context&) { L->inits.fetch_add(1, std::memory_order_relaxed); }
  void on(Context& ctx, const Msg& m) {
    if (m.to != ctx.self().bits()) L->misdelivered.fetch_add(1);
    if (m.id != UINT64_MAX) {
      if (L->plain_seen[m.id].fetch_add(1, std::memory_order_relaxed) != 0) L->plain_dup.fetch_add(1);
    }
    L->plain_handled.fetch_add(1, std::memory_order_relaxed);
    SplitMix64 rng = ctx.rng();
    if (m.hops > 0) {
      const ActorRef to = T->pick(rng.next());
      L->plain_sent.fetch_add(1, std::memory_order_relaxed);
      ctx.send(to, Msg{L->new_plain_id(), to.bits(), m.hops - 1});
    }
    if (rng.below(64) == 0) {
      // Actor-to-actor request; this actor may be gone when the answer comes.
      const ActorRef to = T->pick(rng.next());
      L->t2t_requests.fetch_add(1, std::memory_order_relaxed);
      ctx.request(to, Ask{0, false})
          .then([l = L](std::uint64_t&) { l->t2t_continuations.fetch_add(1, std::memory_order_relaxed); },
                [l = L](Context&, const RequestError&) {
                  l->t2t_continuations.fetch_add(1, std::memory_order_relaxed);
                });
    }
    if (rng.below(4096) == 0) {
      L->self_stops.fetch_add(1, std::memory_order_relaxed);
      ctx.stop();
    }
  }
  std::uint64_t on(Context& ctx, const Ask& a) {
    (void)ctx;
    if (a.from_client) {
      L->client_asks_handled.fetch_add(1, std::memory_order_relaxed);
    } else {
      L->t2t_asks_handled.fetch_add(1, std::memory_order_relaxed);
    }
    return a.id;
  }
  void on_stop(Context&, const ExitReason&) { L->stopped.fetch_add(1, std::memory_order_relaxed); }
};

/// Long-lived: issues requests and monitors on command, and keeps its own books.
struct Client {
  using Handles = hac::Handles<Go, Watch, Down>;
  Ledger* L;
  std::unordered_map<std::uint64_t, int> monitors, downs;
  void on(Context& ctx, const Go& g) {
    const std::uint64_t id = L->next_request.fetch_add(1, std::memory_order_relaxed);
    if (id >= L->req_replies.size()) return;
    L->client_requests.fetch_add(1, std::memory_order_relaxed);
    ctx.request(ActorRef::from_bits(g.target), Ask{id, true})
        .then(
            [l = L, id](std::uint64_t& v) {
              if (v != id) l->wrong_reply.fetch_add(1);
              l->req_replies[id].fetch_add(1, std::memory_order_relaxed);
              l->replies.fetch_add(1, std::memory_order_relaxed);
            },
            [l = L, id](Context&, const RequestError& e) {
              l->req_errors[id].fetch_add(1, std::memory_order_relaxed);
              if (e.code == RuntimeErrc::dead_actor) {
                l->errors_dead.fetch_add(1, std::memory_order_relaxed);
              } else {
                l->errors_other.fetch_add(1, std::memory_order_relaxed);
              }
            });
  }
  void on(Context& ctx, const Watch& w) {
    ++monitors[w.target];
    L->monitors_sent.fetch_add(1, std::memory_order_relaxed);
    ctx.monitor(ActorRef::from_bits(w.target));
  }
  void on(const Down& d) {
    ++downs[d.source.bits()];
    L->downs.fetch_add(1, std::memory_order_relaxed);
    if (d.reason.kind == ExitReason::Kind::unknown) L->downs_unknown.fetch_add(1, std::memory_order_relaxed);
  }
};

void run_chaos(unsigned workers) {
  const std::size_t n_targets = stress::scaled(5000, 1000, 2000);
  const std::size_t n_clients = 16;
  const unsigned n_threads = 3;
  const std::uint64_t ops_per_thread = stress::scaled(1'000'000, 40'000, 150'000);
  Ledger L(8 * n_threads * ops_per_thread, n_threads * ops_per_thread);
  Table T(n_targets);
  ActorSystem sys(SystemConfig{.mode = ClockMode::wall, .workers = workers, .seed = 7, .name = "chaos"});
  std::vector<ActorRef> clients;
  for (std::size_t i = 0; i < n_clients; ++i) clients.push_back(sys.spawn<Client>(&L));
  for (std::size_t i = 0; i < n_targets; ++i) T.slots[i].store(sys.spawn<Target>(&L, &T).bits());

  {
    stress::ChaosPreempter chaos(100us, 30us);
    std::vector<std::thread> threads;
    for (unsigned t = 0; t < n_threads; ++t) {
      threads.emplace_back([&, t] {
        std::mt19937_64 rng(1234 + t);
        for (std::uint64_t op = 0; op < ops_per_thread; ++op) {
          const std::uint64_t r = rng();
          const unsigned kind = static_cast<unsigned>(r % 100);
          if (kind < 75) {
            const ActorRef to = T.pick(rng());
            L.plain_sent.fetch_add(1, std::memory_order_relaxed);
            sys.send(to, Msg{L.new_plain_id(), to.bits(), static_cast<std::uint32_t>(rng() % 4)});
          } else if (kind < 88) {
            L.control_sent.fetch_add(1, std::memory_order_relaxed);
            sys.send(clients[rng() % n_clients], Go{T.pick(rng()).bits()});
          } else if (kind < 96) {
            L.control_sent.fetch_add(1, std::memory_order_relaxed);
            sys.send(clients[rng() % n_clients], Watch{T.pick(rng()).bits()});
          } else if (kind < 98) {
            // Stop a random target and put a fresh one in its table slot (the runtime
            // will likely recycle the stopped actor's slot for a later spawn).
            const ActorRef fresh = sys.spawn<Target>(&L, &T);
            const ActorRef old = ActorRef::from_bits(T.slots[rng() % n_targets].exchange(fresh.bits()));
            L.stops_sent.fetch_add(1, std::memory_order_relaxed);
            sys.stop(old);
          } else if (rng() % 4 == 0) {
            // Stop without replacement: the slot keeps a stale reference (dead letters).
            L.stops_sent.fetch_add(1, std::memory_order_relaxed);
            sys.stop(T.pick(rng()));
          }
          if ((op & 1023) == 0) std::this_thread::yield();
        }
      });
    }
    for (auto& th : threads) th.join();
    stress::report("chaos_preemptions_injected", static_cast<double>(chaos.hits()), "signals");
  }
  ASSERT_TRUE(sys.await_idle(60s)) << "no quiescence after the chaos phase";
  // Stop every target that may still be alive; the clients then hold all their Downs.
  for (auto& s : T.slots) {
    L.stops_sent.fetch_add(1, std::memory_order_relaxed);
    sys.stop(ActorRef::from_bits(s.load()));
  }
  ASSERT_TRUE(sys.await_idle(60s)) << "no quiescence after stopping all targets";
  const SystemStats st = sys.stats();
  EXPECT_EQ(st.actors_alive, n_clients) << "only the clients should be left";

  // Exactly-once delivery and addressing.
  EXPECT_EQ(L.plain_dup.load(), 0u) << "a message was delivered twice";
  EXPECT_EQ(L.misdelivered.load(), 0u) << "a message reached a later actor in its slot";
  EXPECT_EQ(L.wrong_reply.load(), 0u);
  EXPECT_EQ(L.errors_other.load(), 0u);
  // Every client request: exactly one reply or one error.
  std::uint64_t bad = 0;
  const std::uint64_t nreq = std::min<std::uint64_t>(L.next_request.load(), L.req_replies.size());
  for (std::uint64_t i = 0; i < nreq; ++i)
    if (L.req_replies[i].load() + L.req_errors[i].load() != 1) ++bad;
  EXPECT_EQ(bad, 0u) << "requests without exactly one answer";
  EXPECT_EQ(L.replies.load() + L.errors_dead.load(), L.client_requests.load());
  EXPECT_EQ(L.client_asks_handled.load(), L.replies.load());
  // Every monitor: exactly one Down, per (client, target).
  std::uint64_t monitor_mismatch = 0;
  for (ActorRef c : clients) {
    const Client* cs = sys.unsafe_state<Client>(c);
    ASSERT_NE(cs, nullptr);
    if (cs->monitors != cs->downs) ++monitor_mismatch;
  }
  EXPECT_EQ(monitor_mismatch, 0u) << "a monitor got no Down, or two";
  EXPECT_EQ(L.downs.load(), L.monitors_sent.load());

  // Conservation: every message the workload caused is either delivered or a dead letter.
  const std::uint64_t effective_stops = L.stopped.load() - L.self_stops.load();
  const std::uint64_t expect_dead = (L.plain_sent.load() - L.plain_handled.load()) +
                                    (L.stops_sent.load() - effective_stops) +
                                    (L.client_requests.load() - L.client_asks_handled.load()) +
                                    L.downs_unknown.load() +
                                    (L.t2t_requests.load() - L.t2t_asks_handled.load()) +
                                    (L.t2t_requests.load() - L.t2t_continuations.load());
  const std::uint64_t expect_delivered =
      L.plain_handled.load() + effective_stops + L.inits.load() + L.client_asks_handled.load() +
      L.t2t_asks_handled.load() + L.replies.load() + L.errors_dead.load() + L.t2t_continuations.load() +
      L.control_sent.load() + (L.monitors_sent.load() - L.downs_unknown.load()) + L.downs.load();
  EXPECT_EQ(L.client_requests.load() - L.client_asks_handled.load(), L.errors_dead.load());
  EXPECT_EQ(stress::undelivered(st), expect_dead);  // a Msg may be forwarded to its own sender
  EXPECT_EQ(st.delivered, expect_delivered);
  EXPECT_EQ(st.unhandled, 0u);
  EXPECT_EQ(st.actors_failed, 0u);
  stress::report("chaos_plain_messages", static_cast<double>(L.plain_sent.load()), "msgs");
  stress::report("chaos_dead_letters", static_cast<double>(st.dead_letters), "msgs");
  stress::report("chaos_spawned", static_cast<double>(st.actors_spawned), "actors");

  for (ActorRef c : clients) sys.stop(c);
  ASSERT_TRUE(stress::wait_until([&] { return sys.stats().actors_alive == 0; }, 30s));
  EXPECT_EQ(sys.stats().actors_alive, 0u);
}

TEST(Chaos, TwoWorkers) { run_chaos(2); }
TEST(Chaos, FourWorkers) { run_chaos(4); }

}  // namespace
}  // namespace hac
