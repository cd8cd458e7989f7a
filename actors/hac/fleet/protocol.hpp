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

#include <cstdint>
#include <string_view>

#include "hac/fleet/config.hpp"
#include "hac/mapping/grid_map.hpp"
#include "hac/runtime/actor_id.hpp"

namespace hac::fleet {

using mapping::CellIndex;
using RobotId = std::uint32_t;
using TaskId = std::uint32_t;
inline constexpr RobotId no_robot = 0xFFFF'FFFFu;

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

/// Task -> robots within R_b: "who takes me?". `congestion` is C_i / C_max at the task.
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

// ---- Self-addressed timers ------------------------------------------------------------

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
/// TaskSource / Dispatcher -> itself.
struct NextArrival {};
struct DispatchRound {};

}  // namespace hac::fleet
