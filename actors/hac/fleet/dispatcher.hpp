#pragma once
/// \file
/// The central allocator actor used by the baselines: `greedy` gives each open task (by
/// priority, then age) to the nearest idle robot that can take it; `optimal` solves a
/// minimum-cost assignment of all open tasks to robots with free queue slots every
/// dispatch period (LEMON, see assignment.hpp). Both use the same cost terms as the
/// auction's bids (Eq. 4/9 with phi = 0), computed from the RobotStatus reports.

#include <map>
#include <vector>

#include "hac/fleet/protocol.hpp"
#include "hac/runtime/actor_system.hpp"

namespace hac::fleet {

class World;

class Dispatcher {
 public:
  using Handles = hac::Handles<TaskOpen, Assigned, RobotStatus, AwardReply, DispatchRound>;

  Dispatcher(World* world, AllocatorKind kind);

  void on_start(Context& ctx);
  void on(Context& ctx, const TaskOpen& t);
  void on(Context& ctx, const Assigned& withdrawn);
  void on(Context& ctx, const RobotStatus& s);
  void on(Context& ctx, const AwardReply& r);
  void on(Context& ctx, const DispatchRound&);

  /// The cost robot `r` would have for task `t` (+infinity if it cannot take it).
  double cost(RobotId r, const TaskInfo& t) const;

 private:
  struct Open {
    TaskInfo info;
    ActorRef actor;
    bool offered = false;  ///< an Award is out, waiting for the reply
  };
  void assign_greedy(Context& ctx);
  void assign_optimal(Context& ctx);
  void offer(Context& ctx, TaskId t, RobotId r, double c);

  World* world_;
  AllocatorKind kind_;
  std::vector<RobotStatus> robots_;
  std::vector<std::uint32_t> pending_;  ///< awards out per robot
  std::map<TaskId, Open> open_;
  std::map<TaskId, std::pair<RobotId, double>> offers_;
};

}  // namespace hac::fleet
