#pragma once
/// \file
/// The fleet protocol: every message robot, task, cell and dispatcher actors exchange, who
/// sends it and when. docs/protocol.md tells the same story with sequence diagrams.
///
/// Phase 1 (SYSTEM.md, modified Contract Net):
///   TaskSource --spawn--> Task
///   Task  --Announce-->  Robot            robots within R_b of the pickup (radio broadcast)
///   Robot --Bid-->       Task             if it can carry the load and has the energy
///   Task  --Award-->     Robot            the lowest bid, after the bid window
///   Robot --AwardReply--> Task            accepted (queued) or declined (state changed)
///   Robot --Delivered--> Task             after the drop-off
/// With a central allocator (greedy, optimal) the Task sends TaskOpen to the Dispatcher,
/// robots keep it informed with RobotStatus, and the Dispatcher sends the Award.
///
/// All messages are trivially copyable: they may cross processes unchanged.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <string_view>

#include "hac/fleet/config.hpp"
#include "hac/mapping/grid_map.hpp"
#include "hac/runtime/actor_id.hpp"

namespace hac::fleet {

using mapping::CellIndex;
using RobotId = std::uint32_t;
using TaskId = std::uint32_t;
inline constexpr RobotId no_robot = 0xFFFF'FFFFu;
inline constexpr TaskId no_task = 0xFFFF'FFFFu;

/// What a task is, as announced. Times are absolute virtual seconds.
struct TaskInfo {
  TaskId id = 0;
  TaskType type = TaskType::transport;
  CellIndex pickup = 0;
  CellIndex drop = 0;
  float payload = 0;      ///< kg
  float priority = 1;     ///< P_j in (0, 1]
  double created = 0;     ///< s
  double deadline = 0;    ///< s, absolute
};

// ---- Phase 1: auction -----------------------------------------------------------------

/// Task -> robots within R_b: "who takes me?". `congestion` is C / C_max at the task, which
/// set R_b (a bidder's state uses the congestion around itself instead).
struct Announce {
  static constexpr std::string_view hac_type_name = "fleet.Announce";
  TaskInfo task;
  float congestion = 0;
  std::uint32_t round = 0;  ///< re-announcement number
};

/// Robot -> Task: its cost for the task (Eq. 4/9); lower is better.
struct Bid {
  static constexpr std::string_view hac_type_name = "fleet.Bid";
  TaskId task = 0;
  RobotId robot = no_robot;
  std::uint32_t round = 0;
  double cost = 0;
};

/// Task (or Dispatcher) -> Robot: you won; queue me.
struct Award {
  static constexpr std::string_view hac_type_name = "fleet.Award";
  TaskInfo task;
  ActorRef task_actor;
  double cost = 0;  ///< the winning bid
};

/// Robot -> the sender of the Award: accepted, or declined because its state changed.
struct AwardReply {
  static constexpr std::string_view hac_type_name = "fleet.AwardReply";
  TaskId task = 0;
  RobotId robot = no_robot;
  bool accepted = false;
  /// Declined because it cannot get to the pickup or the drop at all (not for its battery).
  bool unreachable = false;
};

/// Robot -> Task: I cannot do you after all (battery too low); find another robot.
struct GiveBack {
  static constexpr std::string_view hac_type_name = "fleet.GiveBack";
  TaskId task = 0;
  RobotId robot = no_robot;
  /// Its pickup or drop is held by a body (a robot that stayed there for blocked_windows
  /// livelock windows): nobody can do it; it expires.
  bool blocked = false;
};

/// Robot -> Task: delivered at `time` (s), having spent `energy` (J) on it.
struct Delivered {
  static constexpr std::string_view hac_type_name = "fleet.Delivered";
  TaskId task = 0;
  RobotId robot = no_robot;
  double time = 0;
  double energy = 0;
};

// ---- Central allocators ---------------------------------------------------------------

/// Task -> Dispatcher: I need a robot.
struct TaskOpen {
  static constexpr std::string_view hac_type_name = "fleet.TaskOpen";
  TaskInfo task;
};

/// Dispatcher -> Task: robot `robot` accepted you.
struct Assigned {
  static constexpr std::string_view hac_type_name = "fleet.Assigned";
  TaskId task = 0;
  RobotId robot = no_robot;
  double cost = 0;
};

/// Robot -> Dispatcher: my state changed (only with central allocators).
struct RobotStatus {
  static constexpr std::string_view hac_type_name = "fleet.RobotStatus";
  RobotId robot = no_robot;
  CellIndex available_at = 0;  ///< where it will be when its queue is done
  float battery = 1;           ///< fraction
  std::uint32_t queued = 0;    ///< Q_i (current task included)
  bool can_take = true;        ///< not charging, queue not full
};

// ---- Phase 2: cell reservation (Lamport-ordered) --------------------------------------
//
//   Robot --Reserve{L}--> Cell     for each of the next W cells of its path
//   Cell  --Granted-->    Robot    when the request heads the cell's queue and the cell is free
//   Cell  --Waiting-->    Robot    queued behind `holder` (again whenever the holder changes)
//   Robot --Release-->    Cell     after leaving the cell, or to give up a request
//
// Lamport clocks: a sender increments its clock and stamps the message; a receiver sets its
// clock to max(own, stamp) + 1. A cell orders waiting requests by (stamp, robot id).

struct Reserve {
  static constexpr std::string_view hac_type_name = "fleet.Reserve";
  RobotId robot = no_robot;
  CellIndex cell = 0;
  std::uint64_t lamport = 0;
  float priority = 1;        ///< the robot's current task priority
  std::uint32_t ticket = 0;  ///< the robot's request number: replies to stale tickets are ignored
};

struct Release {
  static constexpr std::string_view hac_type_name = "fleet.Release";
  RobotId robot = no_robot;
  CellIndex cell = 0;
  std::uint64_t lamport = 0;
  std::uint32_t ticket = 0;
};

struct Granted {
  static constexpr std::string_view hac_type_name = "fleet.Granted";
  CellIndex cell = 0;
  RobotId robot = no_robot;
  std::uint64_t lamport = 0;
  std::uint32_t ticket = 0;
};

struct Waiting {
  static constexpr std::string_view hac_type_name = "fleet.Waiting";
  CellIndex cell = 0;
  RobotId robot = no_robot;
  RobotId holder = no_robot;     ///< the assignment edge cell -> holder
  float holder_priority = 0;     ///< the holder's priority when it reserved the cell
  std::uint32_t position = 0;    ///< place in the queue, 0 = next
  std::uint64_t lamport = 0;
  std::uint32_t ticket = 0;
  /// The holder stands in the cell and its monitor has declared it failed for silence (a
  /// Purge naming the cell as its body): a body, until it asks for the cell again or leaves.
  bool holder_failed = false;
};

// ---- Phase 2: distributed deadlock detection (Chandy, Misra, Haas 1983) ---------------
//
// A robot blocked for probe_delay ticks sends a Probe to the robot holding the cell it waits
// for; a blocked robot that receives it appends itself and forwards it along its own
// wait-for edge. A probe that comes back to its initiator shows a cycle. Each member records
// its blocking epoch; a Verify pass along the cycle confirms that every member was still
// blocked in the same epoch, so no false deadlock is ever reported (all edges existed at
// once). Any member whose verified probe returns resolves (several may, concurrently): it
// asks the victim, the lowest-priority member that can step aside, to Yield; the victim acts
// on the first Yield of its blocking epoch only. A cycle longer than delta also goes to the
// zone's edge server, which reallocates the victim's task (Eq. 13).

struct CycleMember {
  RobotId robot = no_robot;
  std::uint32_t epoch = 0;
  float priority = 0;
  CellIndex cell = 0;   ///< where the member is
  CellIndex wants = 0;  ///< the cell it waits for (held by the next member)
  std::uint32_t free_neighbours = 0;  ///< sensed empty neighbour cells: can it step aside?
  static constexpr std::size_t max_route = 16;
  CellIndex route[max_route]{};       ///< its next path cells after `wants` (0 = none)
  std::uint32_t route_length = 0;
};
inline constexpr std::size_t max_probe_path = 32;

struct Probe {
  static constexpr std::string_view hac_type_name = "fleet.Probe";
  bool verify = false;            ///< second pass
  std::uint32_t length = 0;       ///< members so far (may exceed max_probe_path)
  CycleMember path[max_probe_path]{};  ///< path[0] is the initiator (unused entries zero)
};

/// Resolver -> the lowest-priority member: step back, release what you hold ahead, back off
/// gamma / P and plan again around the others.
struct Yield {
  static constexpr std::string_view hac_type_name = "fleet.Yield";
  RobotId from = no_robot;
  std::uint32_t epoch = 0;      ///< the victim's blocking epoch in the verified cycle
  bool to_edge_server = false;  ///< a long cycle: also hand the task to the edge server
  std::uint32_t length = 0;
  CellIndex avoid[max_probe_path]{};  ///< cells of the cycle's members (unused entries zero)
  CellIndex wanted[max_probe_path]{}; ///< the cells they wait for
  RobotId members[max_probe_path]{};  ///< the members: wait in the refuge until they pass
  static constexpr std::size_t max_route = 128;  ///< enough for the routes of short cycles
  std::uint32_t route_count = 0;
  CellIndex route[max_route]{};       ///< the members' next path cells: keep off them
};

/// A waiting robot -> the robot holding the cell it needs: please step aside. Priority
/// inheritance (as in PIBT, Okumura et al. 2019): an idle or waiting holder of lower
/// priority gives way, and a boxed-in one passes the request on with the same priority.
struct MakeWay {
  static constexpr std::string_view hac_type_name = "fleet.MakeWay";
  RobotId from = no_robot;
  float priority = 0;  ///< the (inherited) effective priority of the request
  CellIndex from_cell = 0;
  CellIndex avoid[8]{};  ///< the next cells of the requester's path (unused entries zero)
  std::uint32_t avoid_count = 0;
  std::uint32_t retries = 0;  ///< times a boxed-in robot has re-tried it after passing it on
  std::uint32_t hops = 0;     ///< robots it has been passed through (bounded: no endless relay)
};

/// Robot -> the robot that passed it a MakeWay: heard, and doing its part (stepping aside,
/// passing the push on, or on its way and not stuck). A body never answers, nor does a robot
/// that stays put on purpose (handling, charging) or is boxed in with nobody to pass the push
/// to: after relay_patience unanswered pushes that left it in place, the pusher goes round
/// that cell. A live chain that cannot move yet still answers.
struct MakeWayHeard {
  static constexpr std::string_view hac_type_name = "fleet.MakeWayHeard";
  RobotId from = no_robot;
};

/// Resolver -> edge server of its zone: a long cycle; reallocate the victim's task.
struct DeadlockReport {
  static constexpr std::string_view hac_type_name = "fleet.DeadlockReport";
  RobotId victim = no_robot;
  TaskInfo task;
  ActorRef task_actor;
  std::uint32_t length = 0;
  bool victim_failed = false;  ///< from the monitor: the victim is declared failed (no Revoke)
};

/// Edge server -> robots near a task: your Eq. 13 cost for it?
struct CostQuery {
  static constexpr std::string_view hac_type_name = "fleet.CostQuery";
  TaskInfo task;
  std::uint32_t round = 0;
};
/// Robot -> edge server: Eq. 13, Cost = D/V + omega1 (1 - B) + omega2 Q.
struct CostReply {
  static constexpr std::string_view hac_type_name = "fleet.CostReply";
  TaskId task = 0;
  RobotId robot = no_robot;
  std::uint32_t round = 0;
  double cost = 0;
};
/// Edge server -> the victim: drop this task, it has a new robot.
struct Revoke {
  static constexpr std::string_view hac_type_name = "fleet.Revoke";
  TaskId task = 0;
};
/// Robot -> edge server, the answer to Revoke: whether it dropped the task. A robot that
/// has loaded it already keeps it (the load is on board); the server then takes the task
/// back from the new robot instead, so that exactly one robot delivers it.
struct RevokeReply {
  static constexpr std::string_view hac_type_name = "fleet.RevokeReply";
  TaskId task = 0;
  bool dropped = false;
};

// ---- Phase 3: heartbeats, failure detection and recovery --------------------------------

/// One task a robot holds, as its heartbeat reports it.
struct HeldTask {
  TaskInfo info;
  ActorRef actor;       ///< the task actor
  bool loaded = false;  ///< the load is on board (it cannot be given to another robot)
};

/// Robot -> the edge server of its home zone (its monitor), every faults.heartbeat_period:
/// alive, where, and what it holds (so that the monitor can reallocate and release if it
/// stops hearing it).
struct Heartbeat {
  static constexpr std::string_view hac_type_name = "fleet.Heartbeat";
  static constexpr std::uint32_t max_tasks = 8;
  static constexpr std::uint32_t max_claims = 8;
  RobotId robot = no_robot;
  std::uint32_t incarnation = 0;  ///< bumped when the robot comes back after a crash or a failure verdict
  CellIndex cell = 0;
  bool aerial = false;
  float battery = 1;
  float delay = 0;  ///< s the current job is behind the time estimated when it was won
  std::uint32_t task_count = 0;
  HeldTask tasks[max_tasks];
  std::uint32_t claim_count = 0;  ///< reservations beyond the body's cell
  CellIndex claim_cells[max_claims]{};
  std::uint32_t claim_tickets[max_claims]{};
};

/// Monitor -> a robot it had declared failed and hears again in the same incarnation (it
/// was cut off, not dead): its unloaded tasks went to others; drop them and rejoin.
struct DeclaredFailed {
  static constexpr std::string_view hac_type_name = "fleet.DeclaredFailed";
  std::uint32_t incarnation = 0;
};

/// Monitor -> the TaskSource, on a verdict: which tasks does the task records say `robot`
/// holds beyond the `known` ones of its last heartbeat (a task accepted after it, whose
/// beat was lost)? Over the wired backbone: no loss, latency_min with the radio on.
struct HeldBy {
  static constexpr std::string_view hac_type_name = "fleet.HeldBy";
  RobotId robot = no_robot;
  std::uint32_t known_count = 0;
  TaskId known[Heartbeat::max_tasks]{};
};
/// TaskSource -> the monitor: the others (at most 8; more go back to the auction).
struct AlsoHeld {
  static constexpr std::string_view hac_type_name = "fleet.AlsoHeld";
  RobotId robot = no_robot;
  std::uint32_t count = 0;
  HeldTask tasks[Heartbeat::max_tasks];
};

/// Monitor -> robot, for each heartbeat it hears from a robot it has not declared failed. A
/// robot that has heard none for World::halt_after() enters no new cell (it may have been
/// declared failed, and its grants beyond its body given to others), until it hears one or
/// DeclaredFailed.
struct HeartbeatAck {
  static constexpr std::string_view hac_type_name = "fleet.HeartbeatAck";
  std::uint32_t incarnation = 0;
};

/// Monitor -> a task actor whose load is on a robot declared failed: it will not be
/// delivered (unless that robot turns out to be alive); the task expires at its deadline.
struct RobotFailed {
  static constexpr std::string_view hac_type_name = "fleet.RobotFailed";
  TaskId task = 0;
  RobotId robot = no_robot;
};

/// Monitor -> the cells around a robot declared failed: drop its waiting requests (its grants
/// stay: the verdict may be false, and a robot only ever enters cells it holds).
struct Purge {
  static constexpr std::string_view hac_type_name = "fleet.Purge";
  RobotId robot = no_robot;
  CellIndex body = 0;
  /// Also free a grant beyond the body, if its ticket is of this incarnation or older: a
  /// verdict on silence (the robot, dead or cut off, has stopped: HeartbeatAck).
  bool grants = false;
  std::uint32_t incarnation = 0;
};

/// Cell -> robot, over a lossy radio: the Release (cell, ticket) arrived. The robot sends
/// the Release again until it hears this.
struct ReleaseAck {
  static constexpr std::string_view hac_type_name = "fleet.ReleaseAck";
  CellIndex cell = 0;
  std::uint32_t ticket = 0;
};
/// Task -> robot, over a lossy radio: the Delivered or GiveBack for `task` arrived.
struct TaskAck {
  static constexpr std::string_view hac_type_name = "fleet.TaskAck";
  TaskId task = 0;
};

/// Task -> its robot, once the deadline has passed (Phase 3): do you still hold me? A task
/// held by a robot that lost it (or is gone) would otherwise stay pending for ever.
struct HoldQuery {
  static constexpr std::string_view hac_type_name = "fleet.HoldQuery";
  TaskId task = 0;
};
struct HoldReply {
  static constexpr std::string_view hac_type_name = "fleet.HoldReply";
  TaskId task = 0;
  RobotId robot = no_robot;
  bool held = false;
};

/// Robot -> the monitor (Phase 3) of the robot it has seen standing on its pickup or drop
/// for blocked_windows livelock windows: has that robot been declared failed?
struct BodyQuery {
  static constexpr std::string_view hac_type_name = "fleet.BodyQuery";
  RobotId robot = no_robot;  ///< the one on the cell
  RobotId asker = no_robot;
  TaskId task = 0;           ///< the asker's job, echoed back
};
struct BodyReply {
  static constexpr std::string_view hac_type_name = "fleet.BodyReply";
  RobotId robot = no_robot;
  TaskId task = 0;
  bool failed = false;
};

/// Fault injection (the simulation -> a robot, not over the radio).
struct Crash {
  static constexpr std::string_view hac_type_name = "fleet.Crash";
};
struct Drain {
  static constexpr std::string_view hac_type_name = "fleet.Drain";
  float to = 0.02f;  ///< battery fraction left
};

// ---- A lost process (a split run: one of its members ended) -----------------------------

/// The simulation -> each of its robots, once it and the other survivors took over the zones
/// of a lost member: the cell actors there are new, and the grants of the old ones are gone
/// with them. The robot asks again for what it needs (and for the cell it stands in).
struct CellsReplaced {
  static constexpr std::string_view hac_type_name = "fleet.CellsReplaced";
};
/// The simulation -> the new edge server of a lost member's zone, for each robot that ran in
/// that member: it is failed (declared at once, as a monitor would after silence), and what it
/// held, from the task records, as its heartbeat would have said. `since`: s of the last tick
/// the member took part in.
struct RobotLost {
  static constexpr std::string_view hac_type_name = "fleet.RobotLost";
  Heartbeat beat;
  double since = 0;
};
/// The simulation -> every open task of member 0, after a loss: an Award waiting for a lost
/// robot's answer counts as declined (World::robot_lost).
struct RobotsLost {
  static constexpr std::string_view hac_type_name = "fleet.RobotsLost";
};

// ---- Self-addressed timers ------------------------------------------------------------

/// Robot -> itself: send the next heartbeat.
struct HeartbeatTick {};
/// Robot -> itself: resend what is not acknowledged yet (lossy radio).
struct RetryTick {};
/// Task -> itself: no AwardReply within T_out; send the Award again.
struct AwardTimeout {
  std::uint32_t round = 0;
  std::size_t bid = 0;
  std::uint32_t attempt = 0;
};
/// Task -> itself: stop, once duplicates of the delivery can no longer come (lossy radio).
struct Linger {};
/// Task -> itself: the HoldQuery number `seq` got no answer in time.
struct HoldCheck {
  std::uint32_t seq = 0;
  std::uint32_t attempt = 0;
};
/// Edge server -> itself: no answer to its Award or Revoke within T_out.
struct EdgeTimeout {
  std::uint32_t round = 0;
  std::size_t candidate = 0;  ///< the reply (next_) the Award went to
  std::uint32_t attempt = 0;
  bool revoke = false;
};
/// Edge server -> itself: resend what its task actors have not acknowledged (lossy radio).
struct EdgeRetry {};
/// Edge server -> itself: check the robots it monitors.
struct MonitorTick {};

/// Robot -> itself at a tick boundary: move one cell, or continue handling / charging.
struct Step {
  std::uint64_t tick = 0;
};
/// Task -> itself: the bid window closed.
struct BidDeadline {
  std::uint32_t round = 0;
};
/// Task -> itself: time to re-announce (after backoff).
struct Reannounce {
  std::uint32_t round = 0;
};
/// Task -> itself: the deadline passed.
struct DeadlineReached {};
/// Task -> TaskSource (round robin): delivered; reveal the robot's next errand.
struct TaskDone {
  static constexpr std::string_view hac_type_name = "fleet.TaskDone";
  TaskId task = 0;
  RobotId robot = no_robot;
};

// ---- Radio size ------------------------------------------------------------------------

/// Bytes a message takes on the radio (World::radio_send counts them): its fixed fields and
/// the used entries of its bounded arrays, as a length-prefixed encoding would send it. The
/// structs are fixed-size for the runtime and shared memory; a radio sends no unused entries
/// (a Heartbeat of a robot holding no task and no claim is 40 B, not 552).
template <class M>
constexpr std::size_t wire_size(const M&) {
  return sizeof(M);
}
inline std::size_t wire_size(const Heartbeat& h) {
  const std::size_t tasks = std::min<std::size_t>(h.task_count, Heartbeat::max_tasks);
  const std::size_t claims = std::min<std::size_t>(h.claim_count, Heartbeat::max_claims);
  return sizeof(Heartbeat) - (Heartbeat::max_tasks - tasks) * sizeof(HeldTask) -
         (Heartbeat::max_claims - claims) * (sizeof(CellIndex) + sizeof(std::uint32_t));
}
inline std::size_t wire_size(const CycleMember& m) {
  const std::size_t route = std::min<std::size_t>(m.route_length, CycleMember::max_route);
  return sizeof(CycleMember) - (CycleMember::max_route - route) * sizeof(CellIndex);
}
inline std::size_t wire_size(const Probe& p) {
  const std::size_t n = std::min<std::size_t>(p.length, max_probe_path);
  std::size_t bytes = sizeof(Probe) - (max_probe_path - n) * sizeof(CycleMember);
  for (std::size_t i = 0; i < n; ++i) bytes -= sizeof(CycleMember) - wire_size(p.path[i]);
  return bytes;
}
inline std::size_t wire_size(const Yield& y) {
  const std::size_t n = std::min<std::size_t>(y.length, max_probe_path);
  const std::size_t route = std::min<std::size_t>(y.route_count, Yield::max_route);
  return sizeof(Yield) - (max_probe_path - n) * (2 * sizeof(CellIndex) + sizeof(RobotId)) -
         (Yield::max_route - route) * sizeof(CellIndex);
}
inline std::size_t wire_size(const MakeWay& m) {
  constexpr std::size_t max_avoid = std::size(MakeWay{}.avoid);
  const std::size_t n = std::min<std::size_t>(m.avoid_count, max_avoid);
  return sizeof(MakeWay) - (max_avoid - n) * sizeof(CellIndex);
}

/// TaskSource / Dispatcher -> itself.
struct NextArrival {};
struct DispatchRound {};
/// Robot -> itself: the backoff after a Yield is over.
struct BackoffOver {
  std::uint32_t epoch = 0;
};
/// Edge server -> itself: the cost replies are in.
struct CostDeadline {
  std::uint32_t round = 0;
};

}  // namespace hac::fleet
