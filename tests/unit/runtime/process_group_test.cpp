// Lockstep virtual time across actor systems (ActorSystem::join_group): actors spread over
// two or three systems, each run on its own thread and agreeing on every epoch through an
// in-memory ProcessGroup, with envelopes over the LoopbackNetwork, see exactly what they see
// when all of them live in one system.
#include "hac/runtime/process_group.hpp"

#include <gtest/gtest.h>

#include <condition_variable>
#include <cstring>
#include <deque>
#include <map>
#include <set>
#include <mutex>
#include <thread>
#include <vector>

#include "hac/runtime/actor_system.hpp"
#include "hac/runtime/transport.hpp"

namespace hac {
namespace {

using namespace std::chrono_literals;

struct Hop {
  static constexpr std::string_view hac_type_name = "test.lockstep.Hop";
  std::uint32_t hops_left;
  std::uint64_t value;
};

/// Forwards each hop to a peer chosen by ctx.rng(), after a random delay (0 to 3 ms, and
/// sometimes none: the 1 us minimum); keeps a digest of what it saw and when.
struct Walker {
  using Handles = hac::Handles<Hop>;
  const std::vector<ActorRef>* peers;
  std::uint64_t* digest;
  Duration floor{};  ///< every delay at least this (a lookahead for the group)
  void on(Context& ctx, const Hop& h) {
    *digest = *digest * 1099511628211ull + h.value + static_cast<std::uint64_t>(ctx.now().count());
    if (h.hops_left == 0) return;
    SplitMix64 rng = ctx.rng();
    const ActorRef to = (*peers)[rng.below(peers->size())];
    const auto delay =
        floor + (rng.below(4) == 0 ? Duration::zero() : Duration{static_cast<std::int64_t>(rng.below(3000)) * 1000});
    ctx.send_after(delay, to, Hop{h.hops_left - 1, h.value * 7 + rng.below(100)});
  }
};

/// The members' shared mailboxes of control messages.
struct Hub {
  std::mutex mutex;
  std::condition_variable cv;
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::deque<std::vector<std::byte>>> queues;
  std::set<std::uint32_t> dead;  // members whose "process" ended: what they sent stays readable
};

/// A group member over the hub. It can die (as a killed process would) after a number of
/// its messages, possibly in the middle of a round's broadcast.
class MemoryGroup final : public LockstepGroup {
 public:
  MemoryGroup(Hub& hub, std::uint32_t index, std::uint32_t size, bool tolerate_loss = true)
      : LockstepGroup(index, size, tolerate_loss), hub_(hub) {}
  NodeId node_of(std::uint32_t i) const override { return static_cast<NodeId>(i + 1); }
  /// Dies when it is about to send its message number `n` (0 = before the first).
  std::uint64_t die_at_post = UINT64_MAX;
  void die() {
    std::lock_guard lock(hub_.mutex);
    hub_.dead.insert(index());
    hub_.cv.notify_all();
  }

 private:
  bool post(std::uint32_t to, std::span<const std::byte> bytes) override {
    if (posts_++ == die_at_post) die();
    std::lock_guard lock(hub_.mutex);
    if (hub_.dead.contains(index()) || hub_.dead.contains(to)) return false;
    hub_.queues[{index(), to}].emplace_back(bytes.begin(), bytes.end());
    hub_.cv.notify_all();
    return true;
  }
  std::expected<std::vector<std::byte>, LinkError> take(std::uint32_t from) override {
    std::unique_lock lock(hub_.mutex);
    if (hub_.dead.contains(index())) return std::unexpected(LinkError{false, "this member is dead"});
    auto& q = hub_.queues[{from, index()}];
    if (!hub_.cv.wait_for(lock, 20s, [&] { return !q.empty() || hub_.dead.contains(from) || hub_.dead.contains(index()); }))
      return std::unexpected(LinkError{false, "member " + std::to_string(from) + " is silent"});
    if (hub_.dead.contains(index())) return std::unexpected(LinkError{false, "this member is dead"});
    if (q.empty()) return std::unexpected(LinkError{true, "member " + std::to_string(from) + " is gone"});
    auto m = std::move(q.front());
    q.pop_front();
    return m;
  }
  Hub& hub_;
  std::uint64_t posts_ = 0;
};

constexpr std::uint32_t actors = 60;

struct Outcome {
  std::vector<std::uint64_t> digests;  // per actor
  std::uint64_t trace_hash = 0;        // summed over the systems
  std::uint64_t delivered = 0;
  std::uint64_t rounds = 0;            // agreements of member 0
  std::vector<bool> failed;            // per member: its run said the group failed
  std::vector<std::vector<ProcessGroup::Loss>> losses;  // per member
  std::vector<std::uint64_t> member_rounds;
};

/// Runs the walkers on `members` systems (walker i on system i % members) with
/// `workers` threads each, until 200 ms in steps of `step`.
Outcome run_walkers(std::uint32_t members, unsigned workers, Duration step, Duration floor = Duration::zero(),
                    Duration lookahead = Duration::zero(), std::uint32_t dying = UINT32_MAX,
                    std::uint64_t die_at_post = UINT64_MAX) {
  std::vector<std::unique_ptr<ActorSystem>> systems;
  for (std::uint32_t m = 0; m < members; ++m)
    systems.push_back(std::make_unique<ActorSystem>(SystemConfig{.mode = ClockMode::virtual_,
                                                                 .workers = workers,
                                                                 .node = static_cast<NodeId>(m + 1),
                                                                 .seed = 42,
                                                                 .parallel_threshold = 4}));
  LoopbackNetwork net;
  Hub hub;
  std::vector<std::unique_ptr<MemoryGroup>> groups;
  if (members > 1) {
    for (std::uint32_t m = 0; m < members; ++m) {
      net.join(*systems[m]);
      groups.push_back(std::make_unique<MemoryGroup>(hub, m, members));
      if (m == dying) groups[m]->die_at_post = die_at_post;
      systems[m]->join_group(groups[m].get(), lookahead);
    }
  }
  Outcome out;
  out.digests.assign(actors, 0);
  std::vector<ActorRef> refs(actors);
  for (std::uint32_t i = 0; i < actors; ++i)
    refs[i] = systems[i % members]->spawn_with<Walker>(SpawnOptions{1000 + i}, &refs, &out.digests[i], floor);
  // Tokens from outside, each to a local actor.
  for (std::uint32_t i = 0; i < actors; ++i) systems[i % members]->send(refs[i], Hop{60, i});
  std::vector<std::thread> threads;
  std::vector<bool> failed(members, false);
  for (std::uint32_t m = 0; m < members; ++m) {
    threads.emplace_back([&, m] {
      for (Duration t = step; t <= 400ms; t += step)
        if (systems[m]->run(Time{t}).group_failed) {
          failed[m] = true;
          return;
        }
    });
  }
  for (auto& t : threads) t.join();
  out.failed = failed;
  for (std::uint32_t m = 0; m < members; ++m) {
    if (m == dying) continue;
    EXPECT_FALSE(failed[m]) << "member " << m << ": " << groups[m]->error();
    out.trace_hash += systems[m]->trace_hash();
    out.delivered += systems[m]->stats().delivered;
  }
  if (!groups.empty()) out.rounds = groups[0]->rounds();
  for (auto& g : groups) {
    out.losses.push_back(g->losses());
    out.member_rounds.push_back(g->rounds());
  }
  for (auto& s : systems) s->join_group(nullptr);
  return out;
}

TEST(Lockstep, TwoAndThreeSystemsSeeWhatOneSystemSees) {
  const Outcome one = run_walkers(1, 1, 200ms);
  ASSERT_EQ(one.delivered, actors * 61u);  // every hop delivered, none lost
  for (std::uint32_t members : {2u, 3u}) {
    const Outcome split = run_walkers(members, 1, 200ms);
    EXPECT_EQ(split.digests, one.digests) << members << " systems";
    EXPECT_EQ(split.trace_hash, one.trace_hash) << members << " systems";
    EXPECT_EQ(split.delivered, one.delivered) << members << " systems";
  }
}

TEST(Lockstep, SameWithSeveralWorkersAndManyShortRuns) {
  const Outcome one = run_walkers(1, 1, 200ms);
  const Outcome split = run_walkers(2, 2, 7ms);  // runs end between epochs, threads race
  EXPECT_EQ(split.digests, one.digests);
  EXPECT_EQ(split.trace_hash, one.trace_hash);
}

TEST(Lockstep, ALookaheadSkipsMostAgreementsAndChangesNothing) {
  // Every hop takes at least 2 ms, so the members may run 2 ms ahead of an agreement.
  const Outcome one = run_walkers(1, 1, 400ms, 2ms);
  const Outcome plain = run_walkers(2, 1, 10ms, 2ms);
  const Outcome ahead = run_walkers(2, 1, 10ms, 2ms, 2ms);
  ASSERT_EQ(one.delivered, actors * 61u);
  EXPECT_EQ(plain.digests, one.digests);
  EXPECT_EQ(ahead.digests, one.digests);
  EXPECT_EQ(ahead.trace_hash, one.trace_hash);
  EXPECT_LT(ahead.rounds * 5, plain.rounds) << ahead.rounds << " rounds against " << plain.rounds;
}

TEST(Lockstep, ALostMemberBreaksAGroupThatDoesNotTolerateLosses) {
  ActorSystem a(SystemConfig{.mode = ClockMode::virtual_, .workers = 1, .node = 1});
  Hub hub;
  MemoryGroup g(hub, 0, 2, /*tolerate_loss=*/false);
  MemoryGroup other(hub, 1, 2);
  other.die();
  a.join_group(&g);
  std::vector<ActorRef> refs(1);
  std::uint64_t digest = 0;
  refs[0] = a.spawn<Walker>(&refs, &digest);
  a.send(refs[0], Hop{5, 1});
  const RunSummary r = a.run(Time{1s});
  EXPECT_TRUE(r.group_failed);
  EXPECT_FALSE(r.quiescent);
  EXPECT_EQ(g.error(), "process group member 1 is gone");
  EXPECT_EQ(digest, 0u);  // nothing ran
  a.join_group(nullptr);
}

TEST(Lockstep, SurvivorsAgreeOnTheRoundAMemberWasLostFromWhereverItDied) {
  // Member 2 of 4 dies at its n-th message: between rounds, or halfway through a round's
  // broadcast (some members have its message, others do not). The others go on to the end
  // and agree on the first round without it; the same death gives the same run.
  const std::uint32_t members = 4;
  std::set<std::uint64_t> loss_rounds;
  for (std::uint64_t die_at : {0ull, 1ull, 2ull, 37ull, 61ull, 62ull, 300ull}) {
    const Outcome a = run_walkers(members, 1, 10ms, Duration::zero(), Duration::zero(), 2, die_at);
    const Outcome b = run_walkers(members, 2, 10ms, Duration::zero(), Duration::zero(), 2, die_at);
    ASSERT_TRUE(a.failed[2]) << die_at;
    std::optional<ProcessGroup::Loss> first;
    for (std::uint32_t m = 0; m < members; ++m) {
      if (m == 2) continue;
      EXPECT_FALSE(a.failed[m]) << die_at;
      ASSERT_EQ(a.losses[m].size(), 1u) << "member " << m << ", death at message " << die_at;
      EXPECT_EQ(a.losses[m][0].member, 2u);
      if (!first) first = a.losses[m][0];
      EXPECT_EQ(a.losses[m][0].round, first->round) << "member " << m << ", death at message " << die_at;
      EXPECT_EQ(a.member_rounds[m], a.member_rounds[0]) << "member " << m;
    }
    loss_rounds.insert(first->round);
    // Three messages to the others per round: dying at message n, it took part in round
    // n / 3 if it sent that round's message to anyone (the others relay it).
    EXPECT_EQ(first->round, (die_at + 2) / 3) << die_at;
    EXPECT_EQ(a.digests, b.digests) << "death at message " << die_at << ": 1 and 2 threads differ";
    EXPECT_EQ(a.losses, b.losses);
  }
  EXPECT_GE(loss_rounds.size(), 5u);
}

}  // namespace
}  // namespace hac
