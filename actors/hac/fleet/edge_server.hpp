#pragma once
/// \file
/// The zone's edge server (SYSTEM.md, Phase 2 step 5): when a deadlock cycle is longer than
/// delta, or a robot is stuck for K ticks, the victim's task comes here. The server asks
/// the robots near the task for their Eq. 13 cost,
///
///     Cost = D_mk / V_m + omega1 * (1 - B_m) + omega2 * Q_m,
///
/// gives the task to the robot of least cost (ties to the lower id), takes it from the
/// victim (Revoke) and, once the victim confirms it dropped the task (RevokeReply), tells the
/// task actor (Assigned). A victim that has loaded the task meanwhile keeps it, and the new
/// robot gets a Revoke instead. One reallocation at a time; further reports wait in order.
///
/// It is also the failure detector (Phase 3) of the robots that start in its zone: each
/// sends it heartbeats; one silent for faults.heartbeat_window is declared failed, its
/// unloaded tasks are reallocated here by the same Eq. 13 round (no Revoke: the victim is
/// gone; if nobody nearby takes a task it goes back to the auction), the task actors of its
/// loaded tasks are told, and the cells around it drop its reservations except its body's.

#include <deque>
#include <map>
#include <span>
#include <vector>

#include "hac/fleet/protocol.hpp"
#include "hac/fleet/task_outbox.hpp"
#include "hac/runtime/actor_system.hpp"

namespace hac::fleet {

class World;

class EdgeServer {
 public:
  using Handles = hac::Handles<DeadlockReport, CostReply, AwardReply, CostDeadline, RevokeReply, Heartbeat, MonitorTick,
                               EdgeTimeout, TaskAck, EdgeRetry, RobotLost, AlsoHeld, BodyQuery>;

  EdgeServer(World* world, std::uint32_t zone) : world_(world), zone_(zone) {}

  void on(Context& ctx, const DeadlockReport& r);
  void on(Context& ctx, const CostReply& c);
  void on(Context& ctx, const CostDeadline& d);
  void on(Context& ctx, const AwardReply& r);
  void on(Context& ctx, const RevokeReply& r);
  /// Phase 3, as the monitor of the robots whose home zone this is: heartbeats in, and a
  /// periodic check that declares a robot failed after faults.heartbeat_window without one.
  void on(Context& ctx, const Heartbeat& h);
  /// The roster: every robot whose home zone this is is watched from the start, so that one
  /// never heard (all its beats lost) is still declared failed when it stays silent.
  void on_start(Context& ctx);
  void on(Context& ctx, const MonitorTick& t);
  /// Lossy radio: an Award or Revoke not answered within T_out is sent again.
  void on(Context& ctx, const EdgeTimeout& t);
  /// Lossy radio: what the task actors acknowledged, and the resend of what they did not.
  void on(Context& ctx, const TaskAck& a);
  void on(Context& ctx, const EdgeRetry&);
  /// A split run lost the member this robot ran in: failed now, its tasks as for a verdict.
  void on(Context& ctx, const RobotLost& l);
  /// The task source's answer to a verdict's HeldBy: tasks the last heartbeat did not list.
  void on(Context& ctx, const AlsoHeld& a);
  /// Is this robot (one of ours) declared failed? Asked by a robot waiting for its cell.
  void on(Context& ctx, const BodyQuery& q);

  std::uint64_t reallocated() const { return reallocated_; }
  /// Reallocations undone: the victim had loaded the task before the Revoke came.
  std::uint64_t undone() const { return undone_; }

 private:
  void start(Context& ctx);
  void offer_next(Context& ctx);
  void finish(Context& ctx);

  World* world_;
  std::uint32_t zone_;
  std::deque<DeadlockReport> pending_;
  bool busy_ = false;
  std::uint32_t round_ = 0;
  DeadlockReport current_;
  std::vector<CostReply> replies_;
  std::size_t next_ = 0;
  bool collecting_ = false;        ///< the reply window is open
  bool awaiting_revoke_ = false;   ///< the winner accepted; waiting for the victim's answer
  std::uint64_t reallocated_ = 0;
  std::uint64_t undone_ = 0;

  // Phase 3: the robots this server monitors.
  struct Watch {
    double last = 0;  ///< s of the last heartbeat
    bool failed = false;
    Heartbeat beat;   ///< the last one
  };
  /// `stopped`: silent (crashed, dead battery, cut off: no acks, so it stands still), so its
  /// grants beyond its body are freed too; false for a delay verdict (it still moves).
  void declare_failed(Context& ctx, Watch& w, bool stopped = true);
  /// A failed robot's tasks: unloaded ones to an Eq. 13 round, loaded ones reported lost.
  void reallocate_held(Context& ctx, RobotId robot, std::span<const HeldTask> tasks);
  template <class M>
  void radio(Context& ctx, ActorRef to, M&& m, CellIndex at);
  void send_award(Context& ctx);
  void send_revoke(Context& ctx, RobotId to);
  static constexpr std::uint32_t max_attempts = 10;
  std::chrono::nanoseconds timeout() const;
  /// Sends Assigned, GiveBack or RobotFailed to a task actor; over the radio, resent until TaskAck.
  template <class M>
  void tell_task(Context& ctx, ActorRef task, const M& m, TaskId id, CellIndex at);
  TaskOutbox to_tasks_;
  bool retry_armed_ = false;
  RobotId revoking_ = no_robot;
  std::map<RobotId, Watch> watched_;  ///< ordered: the check visits robots in id order
  bool ticking_ = false;
};

}  // namespace hac::fleet
