// The cell actor (Phase 2, SYSTEM.md Algorithm 3, Eq. 11), message by message with the
// deterministic fixture: one holder at a time, waiting requests served in (Lamport stamp,
// robot id) order, releases checked against the grant's ticket, Waiting replies that name
// the holder (the assignment edge of the resource-allocation graph), Lamport clocks.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "hac/fleet/cell.hpp"
#include "hac/runtime/testing/fixture.hpp"

namespace hac::fleet {
namespace {

/// Test -> stand-in: send this Reserve (or Release) to the cell, as the robot would.
struct DoReserve {
  ActorRef cell;
  Reserve r;
};
struct DoRelease {
  ActorRef cell;
  Release r;
};

/// A robot stand-in: sends what the test tells it to and keeps the cell's replies.
struct FakeRobot {
  using Handles = hac::Handles<DoReserve, DoRelease, Granted, Waiting>;
  std::vector<Granted> granted;
  std::vector<Waiting> waiting;
  void on(Context& ctx, const DoReserve& d) { ctx.send(d.cell, d.r); }
  void on(Context& ctx, const DoRelease& d) { ctx.send(d.cell, d.r); }
  void on(const Granted& g) { granted.push_back(g); }
  void on(const Waiting& w) { waiting.push_back(w); }
};

constexpr CellIndex here = 17;

struct Bench {
  testing::Fixture fx;
  ActorRef cell;
  std::vector<ActorRef> robots;  ///< robots[i] speaks for robot id i

  explicit Bench(std::size_t n, RobotId initial_holder = no_robot) {
    for (std::size_t i = 0; i < n; ++i) robots.push_back(fx.spawn<FakeRobot>());
    cell = fx.spawn<Cell>(here, initial_holder,
                          initial_holder == no_robot ? ActorRef{} : robots.at(initial_holder));
  }
  /// Robot `id` puts its Reserve in the cell's mailbox (the Reserve itself is not delivered).
  void send_reserve(RobotId id, std::uint64_t lamport, std::uint32_t ticket, float priority = 0.5f) {
    fx.sys.send(robots[id], DoReserve{cell, Reserve{id, here, lamport, priority, ticket}});
    fx.prepone<DoReserve>().to(robots[id]);
  }
  /// Robot `id`'s Reserve, delivered to the cell.
  void reserve(RobotId id, std::uint64_t lamport, std::uint32_t ticket, float priority = 0.5f) {
    send_reserve(id, lamport, ticket, priority);
    fx.expect<Reserve>().from(robots[id]).to(cell);
  }
  /// Robot `id`'s Release, delivered to the cell.
  void release(RobotId id, std::uint64_t lamport, std::uint32_t ticket) {
    fx.sys.send(robots[id], DoRelease{cell, Release{id, here, lamport, ticket}});
    fx.expect<DoRelease>().to(robots[id]);
    fx.expect<Release>().from(robots[id]).to(cell);
  }
  Cell& state() { return fx.state<Cell>(cell); }
  FakeRobot& robot(RobotId id) { return fx.state<FakeRobot>(robots[id]); }
};

/// A free cell grants the first request at once, to the requester, with its ticket, and the
/// reply's stamp follows the Lamport rules (receive: max(own, L) + 1; send: + 1).
TEST(CellActor, FreeCellGrantsAtOnceWithALamportStampAboveTheRequest) {
  Bench b(1);
  b.reserve(0, 41, 7, 0.9f);
  Granted g;
  b.fx.expect<Granted>().from(b.cell).to(b.robots[0]).capture(g);
  EXPECT_EQ(g.cell, here);
  EXPECT_EQ(g.robot, 0u);
  EXPECT_EQ(g.ticket, 7u);
  EXPECT_EQ(g.lamport, 43u);  // 41 received -> 42, +1 for the send
  EXPECT_EQ(b.state().holder(), 0u);
  EXPECT_EQ(b.state().queued(), 0u);
  EXPECT_EQ(b.state().lamport(), 43u);
  EXPECT_TRUE(b.fx.no_mail_left());
}

/// The clock never goes back: a request stamped below the cell's clock still gets a reply
/// stamped above the cell's clock.
TEST(CellActor, LamportClockTakesTheMaximumOfOwnAndReceived) {
  Bench b(2);
  b.reserve(0, 100, 1);
  b.fx.expect<Granted>().with([](const Granted& g) { return g.lamport == 102; });
  b.reserve(1, 3, 1);  // an old stamp: the cell's clock (102) wins
  b.fx.expect<Waiting>().to(b.robots[1]).with([](const Waiting& w) { return w.lamport == 104; });
  EXPECT_EQ(b.state().lamport(), 104u);
}

/// A held cell queues the request and answers Waiting, naming the holder and the priority
/// the holder reserved with, so the waiter can draw its wait-for edge.
TEST(CellActor, WaitingNamesTheHolderAndItsPriority) {
  Bench b(2);
  b.reserve(0, 1, 1, 0.8f);
  b.fx.expect<Granted>().to(b.robots[0]);
  b.reserve(1, 2, 5, 0.3f);
  Waiting w;
  b.fx.expect<Waiting>().from(b.cell).to(b.robots[1]).capture(w);
  EXPECT_EQ(w.cell, here);
  EXPECT_EQ(w.robot, 1u);
  EXPECT_EQ(w.holder, 0u);
  EXPECT_FLOAT_EQ(w.holder_priority, 0.8f);
  EXPECT_EQ(w.position, 0u);
  EXPECT_EQ(w.ticket, 5u);
  EXPECT_EQ(b.state().holder(), 0u);
  EXPECT_EQ(b.state().queued(), 1u);
  b.fx.disallow<Granted>();
}

/// A cell built with a holder (a robot standing on it at the start) is held from the start,
/// by ticket 0, the robot's first "current cell" ticket.
TEST(CellActor, InitialHolderHoldsUntilItReleasesTicketZero) {
  Bench b(2, /*initial_holder=*/0);
  EXPECT_EQ(b.state().holder(), 0u);
  b.reserve(1, 1, 1);
  b.fx.expect<Waiting>().to(b.robots[1]).with([](const Waiting& w) { return w.holder == 0; });
  b.release(0, 2, 0);
  b.fx.expect<Granted>().from(b.cell).to(b.robots[1]).with([](const Granted& g) { return g.ticket == 1; });
  EXPECT_EQ(b.state().holder(), 1u);
}

/// Waiting requests are served in (L, robot id) order, whatever order they arrived in; the
/// positions in the Waiting replies are the places in that order at arrival time.
TEST(CellActor, ServesWaitersInLamportThenRobotIdOrder) {
  Bench b(6);
  b.reserve(5, 1, 1);
  b.fx.expect<Granted>().to(b.robots[5]);
  struct Req {
    RobotId id;
    std::uint64_t lamport;
    std::uint32_t expected_position;
  };
  // Arrival order and the place each takes: (9,2) | (5,4) (9,2) | (5,3) (5,4) (9,2) | ... (12,1)
  // | (5,3) (5,4) (9,0) (9,2) (12,1).
  const Req arrivals[] = {{2, 9, 0}, {4, 5, 0}, {3, 5, 0}, {1, 12, 3}, {0, 9, 2}};
  for (const Req& r : arrivals) {
    b.reserve(r.id, r.lamport, 10 + r.id);
    b.fx.expect<Waiting>().to(b.robots[r.id]).with([&](const Waiting& w) {
      return w.position == r.expected_position && w.holder == 5;
    });
  }
  EXPECT_EQ(b.state().queued(), 5u);
  // Expected service order: (5,3) (5,4) (9,0) (9,2) (12,1).
  const RobotId order[] = {3, 4, 0, 2, 1};
  RobotId holder = 5;
  std::uint32_t holder_ticket = 1;
  for (RobotId next : order) {
    b.release(holder, 50, holder_ticket);
    b.fx.expect<Granted>().from(b.cell).to(b.robots[next]).with([&](const Granted& g) {
      return g.robot == next && g.ticket == 10 + next;
    });
    // Every remaining waiter hears of the new holder, with its new place.
    for (std::uint32_t i = 0; i < b.state().queued(); ++i)
      b.fx.expect<Waiting>().from(b.cell).with([&](const Waiting& w) { return w.holder == next && w.position == i; });
    EXPECT_EQ(b.state().holder(), next);
    holder = next;
    holder_ticket = 10 + next;
  }
  b.release(holder, 60, holder_ticket);
  EXPECT_EQ(b.state().holder(), no_robot);
  EXPECT_TRUE(b.fx.no_mail_left());
}

/// Two requests in the cell's mailbox in the same delivery round: the one with the lower
/// (L, id) gets the cell next even when the higher one is delivered first.
TEST(CellActor, LowerStampInTheSameRoundBeatsAHigherOneDeliveredFirst) {
  Bench b(3);
  b.reserve(0, 1, 1);
  b.fx.expect<Granted>().to(b.robots[0]);
  b.send_reserve(2, 30, 4);  // higher stamp, sent (and delivered) first
  b.send_reserve(1, 20, 4);
  b.fx.prepone<Reserve>().from(b.robots[2]).to(b.cell);
  b.fx.prepone<Reserve>().from(b.robots[1]).to(b.cell);
  b.fx.expect<Waiting>().to(b.robots[2]).with([](const Waiting& w) { return w.position == 0; });
  b.fx.expect<Waiting>().to(b.robots[1]).with([](const Waiting& w) { return w.position == 0; });
  b.release(0, 40, 1);
  b.fx.expect<Granted>().to(b.robots[1]);
  b.fx.expect<Waiting>().to(b.robots[2]).with([](const Waiting& w) { return w.holder == 1; });
  b.fx.disallow<Granted>().to(b.robots[2]);
}

/// Equal stamps: the lower robot id goes first (the total order of Lamport's algorithm).
TEST(CellActor, EqualStampsGoToTheLowerRobotId) {
  Bench b(4);
  b.reserve(0, 1, 1);
  b.fx.expect<Granted>();
  b.reserve(3, 8, 2);
  b.fx.expect<Waiting>();
  b.reserve(2, 8, 2);
  b.fx.expect<Waiting>().to(b.robots[2]).with([](const Waiting& w) { return w.position == 0; });
  b.release(0, 9, 1);
  b.fx.expect<Granted>().to(b.robots[2]);
}

/// A free cell has nobody to wait for: the first request delivered is granted, whatever its
/// stamp. (The cell is the only authority over itself; it cannot wait for requests it has not
/// seen. Eq. 11 orders the requests that are queued.)
TEST(CellActor, FreeCellGrantsTheFirstDeliveredRequestWhateverItsStamp) {
  Bench b(2);
  b.send_reserve(1, 90, 1);
  b.send_reserve(0, 2, 1);
  b.fx.prepone<Reserve>().from(b.robots[1]);
  b.fx.prepone<Granted>().to(b.robots[1]);
  b.fx.expect<Reserve>().from(b.robots[0]);
  b.fx.expect<Waiting>().to(b.robots[0]).with([](const Waiting& w) { return w.holder == 1; });
}

/// A Release by the holder with the ticket of an older grant is stale: ignored, the cell
/// stays held and the waiter keeps waiting. The right ticket frees it for the waiter.
TEST(CellActor, StaleReleaseIsIgnoredAndTheRightTicketHandsOver) {
  Bench b(2);
  b.reserve(0, 1, 6);
  b.fx.expect<Granted>();
  b.reserve(1, 2, 1);
  b.fx.expect<Waiting>();
  b.release(0, 3, 5);  // an older grant's ticket
  b.fx.disallow<Granted>();
  EXPECT_TRUE(b.fx.no_mail_left());
  EXPECT_EQ(b.state().holder(), 0u);
  EXPECT_EQ(b.state().queued(), 1u);
  b.release(0, 4, 7);  // a ticket the cell never granted: stale as well
  EXPECT_EQ(b.state().holder(), 0u);
  b.release(0, 5, 6);
  b.fx.expect<Granted>().to(b.robots[1]).with([](const Granted& g) { return g.ticket == 1; });
  EXPECT_EQ(b.state().holder(), 1u);
  EXPECT_EQ(b.state().queued(), 0u);
}

/// The holder asking again (a duplicate, or a re-plan through the same cell) is confirmed
/// with the new ticket; from then on only the new ticket releases the cell.
/// A failure verdict purges the robot's requests; a verdict on silence (the robot has
/// stopped: it enters no cell without HeartbeatAcks) frees its grant too, if the grant is of
/// that incarnation or older, and never the cell its body stands in. A delay verdict (the
/// robot still moves) leaves the grant.
TEST(CellActor, APurgeFreesTheGrantOnlyAfterASilenceVerdictAndOnlyOfThatIncarnation) {
  Bench b(3);
  auto purge = [&](Purge p) {
    b.fx.sys.send(b.cell, p);
    b.fx.expect<Purge>().to(b.cell);
  };
  b.reserve(0, 1, 5);  // incarnation 0
  b.fx.expect<Granted>().to(b.robots[0]);
  b.reserve(1, 2, 1);
  b.fx.expect<Waiting>();
  b.reserve(2, 3, (1u << 24) + 3);  // robot 2, incarnation 1
  b.fx.expect<Waiting>();
  purge(Purge{0, 99, /*grants=*/false, 0});  // a delay verdict
  EXPECT_TRUE(b.fx.no_mail_left());
  EXPECT_EQ(b.state().holder(), 0u);
  purge(Purge{2, 99, true, 0});  // an older incarnation's verdict: robot 2's request stays
  EXPECT_EQ(b.state().queued(), 2u);
  purge(Purge{0, 99, true, 0});  // silence: robot 0 has stopped, its grant goes to the next
  b.fx.expect<Granted>().to(b.robots[1]).with([](const Granted& g) { return g.ticket == 1; });
  b.fx.expect<Waiting>().to(b.robots[2]);  // its wait-for edge now points at robot 1
  EXPECT_EQ(b.state().holder(), 1u);
  purge(Purge{1, here, true, 0});  // robot 1 stands here: its body keeps the cell
  b.fx.expect<Waiting>().to(b.robots[2]).with([](const Waiting& w) {
    return w.holder == 1 && w.holder_failed;
  });
  EXPECT_TRUE(b.fx.no_mail_left());
  EXPECT_EQ(b.state().holder(), 1u);
  EXPECT_EQ(b.state().queued(), 1u);
}

/// A holder declared failed for silence while it stands in the cell is a body: every waiter
/// is told so at once, and so is every later one (Waiting::holder_failed). A delay verdict
/// does not make a body (that robot still moves), nor does a verdict on an older
/// incarnation than the grant's. The holder asking again (alive after all, or back with a
/// swapped battery) ends it, and the waiters are told.
TEST(CellActor, AHolderDeclaredFailedInItsCellIsABodyUntilItAsksAgain) {
  Bench b(3, 0);  // robot 0 stands here from the start (ticket 0, incarnation 0)
  auto purge = [&](Purge p) {
    b.fx.sys.send(b.cell, p);
    b.fx.expect<Purge>().to(b.cell);
  };
  b.reserve(1, 1, 1);
  b.fx.expect<Waiting>().to(b.robots[1]).with([](const Waiting& w) {
    return w.holder == 0 && !w.holder_failed;
  });
  purge(Purge{0, here, /*grants=*/false, 0});  // a delay verdict
  EXPECT_TRUE(b.fx.no_mail_left());
  EXPECT_FALSE(b.state().holder_failed());
  purge(Purge{0, here, true, 0});  // silence, and its body stands here
  b.fx.expect<Waiting>().to(b.robots[1]).with([](const Waiting& w) {
    return w.holder == 0 && w.holder_failed;
  });
  EXPECT_TRUE(b.fx.no_mail_left());
  EXPECT_TRUE(b.state().holder_failed());
  EXPECT_EQ(b.state().holder(), 0u);  // the grant stays: the verdict may be false
  purge(Purge{0, here, true, 0});     // the same verdict again changes nothing
  EXPECT_TRUE(b.fx.no_mail_left());
  b.reserve(2, 2, 1);
  b.fx.expect<Waiting>().to(b.robots[2]).with([](const Waiting& w) { return w.holder_failed; });
  b.reserve(0, 3, (1u << 24) + 1);  // the body asks again, as its next incarnation
  b.fx.expect<Waiting>().to(b.robots[1]).with([](const Waiting& w) {
    return w.holder == 0 && !w.holder_failed;
  });
  b.fx.expect<Waiting>().to(b.robots[2]).with([](const Waiting& w) {
    return w.holder == 0 && !w.holder_failed;
  });
  b.fx.expect<Granted>().to(b.robots[0]);
  EXPECT_FALSE(b.state().holder_failed());
  purge(Purge{0, here, true, 0});  // a verdict on the old incarnation: not a body now
  EXPECT_TRUE(b.fx.no_mail_left());
  EXPECT_FALSE(b.state().holder_failed());
}

TEST(CellActor, HolderReRequestIsConfirmedAndMovesTheTicket) {
  Bench b(2);
  b.reserve(0, 1, 3, 0.2f);
  b.fx.expect<Granted>().with([](const Granted& g) { return g.ticket == 3; });
  b.reserve(0, 2, 9, 0.7f);
  b.fx.expect<Granted>().to(b.robots[0]).with([](const Granted& g) { return g.ticket == 9; });
  EXPECT_EQ(b.state().queued(), 0u);  // not queued behind itself
  b.reserve(1, 3, 1);
  b.fx.expect<Waiting>().with([](const Waiting& w) { return w.holder == 0 && w.holder_priority == 0.7f; });
  b.release(0, 4, 3);  // the replaced ticket
  EXPECT_EQ(b.state().holder(), 0u);
  b.release(0, 5, 9);
  b.fx.expect<Granted>().to(b.robots[1]);
}

/// A waiter giving up (Release with its request's ticket, or a later one) leaves the queue
/// and is not granted later; a Release with an older ticket leaves the newer request queued.
TEST(CellActor, WaiterReleaseWithdrawsOnlyRequestsUpToItsTicket) {
  Bench b(3);
  b.reserve(0, 1, 1);
  b.fx.expect<Granted>();
  b.reserve(1, 2, 4);
  b.fx.expect<Waiting>();
  b.reserve(2, 3, 8);
  b.fx.expect<Waiting>();
  b.release(1, 4, 6);  // withdraws robot 1's ticket 4
  EXPECT_EQ(b.state().queued(), 1u);
  b.release(2, 5, 7);  // older than robot 2's ticket 8: still queued
  EXPECT_EQ(b.state().queued(), 1u);
  b.release(0, 6, 1);
  b.fx.expect<Granted>().to(b.robots[2]).with([](const Granted& g) { return g.ticket == 8; });
  b.fx.disallow<Granted>().to(b.robots[1]);
  EXPECT_TRUE(b.fx.no_mail_left());
}

/// A Release from a robot that neither holds nor waits changes nothing.
TEST(CellActor, ReleaseFromAStrangerChangesNothing) {
  Bench b(3);
  b.reserve(0, 1, 1);
  b.fx.expect<Granted>();
  b.reserve(1, 2, 1);
  b.fx.expect<Waiting>();
  b.release(2, 3, 1);
  EXPECT_EQ(b.state().holder(), 0u);
  EXPECT_EQ(b.state().queued(), 1u);
  EXPECT_TRUE(b.fx.no_mail_left());
}

/// One request per robot: a newer ticket replaces the robot's older one and takes the place
/// its own stamp gives it; the grant carries the newer ticket.
TEST(CellActor, NewerRequestOfAWaiterReplacesItsOlderOne) {
  Bench b(3);
  b.reserve(0, 1, 1);
  b.fx.expect<Granted>();
  b.reserve(1, 2, 3);
  b.fx.expect<Waiting>().with([](const Waiting& w) { return w.position == 0; });
  b.reserve(2, 5, 1);
  b.fx.expect<Waiting>().with([](const Waiting& w) { return w.position == 1; });
  b.reserve(1, 9, 4);  // re-requested later: now behind robot 2
  b.fx.expect<Waiting>().to(b.robots[1]).with([](const Waiting& w) { return w.position == 1 && w.ticket == 4; });
  EXPECT_EQ(b.state().queued(), 2u);
  b.release(0, 10, 1);
  b.fx.expect<Granted>().to(b.robots[2]);
  b.fx.expect<Waiting>().to(b.robots[1]).with([](const Waiting& w) { return w.holder == 2 && w.ticket == 4; });
  b.release(2, 11, 1);
  b.fx.expect<Granted>().to(b.robots[1]).with([](const Granted& g) { return g.ticket == 4; });
}

/// Mutual exclusion under a random schedule, against a model of the specification: robots
/// request, release and give up at random, and the pending messages (the robots' commands,
/// the Reserves and Releases at the cell, its replies) are delivered in random order. After
/// every delivery (in any order the runtime allows: first in, first out per sender and
/// receiver) the cell's holder is the model's: a free cell goes to the first request,
/// and a released one to the queued request of least (L, id). At most one robot ever has
/// an unreleased grant, and it is the holder.
TEST(CellActor, RandomScheduleMatchesTheModelAndKeepsOneHolder) {
  struct Queued {
    std::uint64_t lamport;
    RobotId robot;
    std::uint32_t ticket;
  };
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    SplitMix64 rng(seed);
    constexpr RobotId n = 5;
    Bench b(n);
    // What each robot has asked for: its latest ticket, not yet released.
    std::vector<std::uint32_t> out_ticket(n, 0);
    std::uint32_t next_ticket = 1;
    std::vector<std::uint64_t> clock(n, 0);  // each robot's own Lamport clock: stamps tie often
    // The model of the cell (the specification, written independently of cell.cpp).
    RobotId m_holder = no_robot;
    std::uint32_t m_ticket = 0;
    std::vector<Queued> m_queue;
    std::size_t grants = 0;
    for (int step = 0; step < 800; ++step) {
      if (b.fx.pending() > 0 && rng.below(3) != 0) {
        // Any message may overtake any other, except one of the same sender to the same
        // receiver (the runtime delivers those in send order): take the oldest of its pair.
        std::size_t i = rng.below(b.fx.pending());
        const auto pending = b.fx.sys.manual_pending();
        for (std::size_t j = 0; j < i; ++j)
          if (pending[j]->from == pending[i]->from && pending[j]->to == pending[i]->to) {
            i = j;
            break;
          }
        MailNode* m = pending[i];
        if (m->meta == meta_of<Reserve>()) {
          const Reserve r = m->as<Reserve>();
          if (r.robot == m_holder) {
            m_ticket = r.ticket;
          } else {
            std::erase_if(m_queue, [&](const Queued& q) { return q.robot == r.robot; });
            m_queue.push_back({r.lamport, r.robot, r.ticket});
          }
        } else if (m->meta == meta_of<Release>()) {
          const Release r = m->as<Release>();
          if (r.robot == m_holder && r.ticket == m_ticket) {
            m_holder = no_robot;
          } else if (r.robot != m_holder) {
            std::erase_if(m_queue, [&](const Queued& q) { return q.robot == r.robot && q.ticket <= r.ticket; });
          }
        } else if (m->meta == meta_of<Granted>()) {
          ++grants;
        }
        if (m_holder == no_robot && !m_queue.empty()) {
          auto head = std::min_element(m_queue.begin(), m_queue.end(), [](const Queued& x, const Queued& y) {
            return x.lamport != y.lamport ? x.lamport < y.lamport : x.robot < y.robot;
          });
          m_holder = head->robot;
          m_ticket = head->ticket;
          m_queue.erase(head);
        }
        b.fx.sys.manual_deliver(i);
        ASSERT_EQ(b.state().holder(), m_holder) << "seed " << seed << " step " << step;
        ASSERT_EQ(b.state().queued(), m_queue.size()) << "seed " << seed << " step " << step;
      } else {
        // A robot acts: asks for the cell, or gives back what it asked for (leaves the cell
        // or stops waiting).
        const auto id = static_cast<RobotId>(rng.below(n));
        if (out_ticket[id] == 0) {
          out_ticket[id] = next_ticket++;
          b.fx.sys.send(b.robots[id], DoReserve{b.cell, Reserve{id, here, ++clock[id], 0.5f, out_ticket[id]}});
        } else if (rng.below(2) == 0) {
          b.fx.sys.send(b.robots[id], DoRelease{b.cell, Release{id, here, ++clock[id], out_ticket[id]}});
          out_ticket[id] = 0;
        }
      }
      // Robots holding a grant for their outstanding ticket: at most one, the holder.
      std::size_t believers = 0;
      for (RobotId id = 0; id < n; ++id) {
        const FakeRobot& f = b.robot(id);
        if (out_ticket[id] != 0 && std::any_of(f.granted.begin(), f.granted.end(), [&](const Granted& g) {
              return g.ticket == out_ticket[id];
            })) {
          ++believers;
          EXPECT_EQ(b.state().holder(), id) << "seed " << seed << " step " << step;
        }
      }
      ASSERT_LE(believers, 1u) << "seed " << seed << " step " << step;
    }
    EXPECT_GT(grants, 10u) << "seed " << seed;  // the schedule really exercised the cell
  }
}

}  // namespace
}  // namespace hac::fleet
