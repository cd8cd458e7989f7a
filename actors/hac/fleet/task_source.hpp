#pragma once
/// \file
/// Where tasks come from: a Poisson arrival process over the map's stations, or the errands
/// of a League of Robot Runners task file. Both are computed up front from the seed (pure
/// functions, testable), and the TaskSource actor spawns each Task actor at its arrival.

#include <cstdint>
#include <expected>
#include <string>
#include <vector>

#include "hac/fleet/config.hpp"
#include "hac/fleet/protocol.hpp"
#include "hac/mapping/grid_map.hpp"
#include "hac/runtime/actor_system.hpp"

namespace hac::fleet {

class World;

/// The stations tasks go between: shelves (pick), outbound/inbound (drop). Maps without
/// marked stations get shelf faces (free cells next to an obstacle) and the outer columns.
struct Stations {
  std::vector<CellIndex> pick;
  std::vector<CellIndex> drop;
};
Stations find_stations(const mapping::GridMap& map);

/// `p.count` tasks with Poisson arrivals at `p.rate` per second, drawn with `seed`.
std::vector<TaskInfo> generate_tasks(const TaskParams& p, const Stations& s, std::uint64_t seed);

/// Tasks from LoRR errand lists (first errand = pickup, last = drop), arriving as a
/// Poisson process at `p.rate`; payload, priority and deadline drawn as for generated tasks.
std::vector<TaskInfo> tasks_from_errands(const TaskParams& p, const std::vector<std::vector<CellIndex>>& errands,
                                         std::uint64_t seed);

/// Spawns one Task actor per arrival, at its arrival time. In round-robin mode (League of
/// Robot Runners 2023: numTasksReveal 1) robot i gets errands i, i + n, i + 2n, ... of the
/// list, cycling, each revealed when the robot delivered its previous one, until `budget`
/// errands were revealed in all.
class TaskSource {
 public:
  using Handles = hac::Handles<NextArrival, TaskDone, HeldBy>;
  TaskSource(World* world, const AuctionParams* auction, ActorRef dispatcher,
             std::vector<TaskInfo> tasks, bool round_robin = false, std::size_t budget = 0);
  void on_start(Context& ctx);
  void on(Context& ctx, const NextArrival&);
  void on(Context& ctx, const TaskDone& d);
  /// A monitor's verdict: the tasks the records give to that robot besides the known ones.
  void on(Context& ctx, const HeldBy& q);
  std::size_t spawned() const { return spawned_; }

 private:
  void schedule_next(Context& ctx);
  void reveal(Context& ctx, RobotId robot);
  World* world_;
  const AuctionParams* auction_;
  ActorRef dispatcher_;
  std::vector<TaskInfo> tasks_;
  bool round_robin_;
  std::size_t budget_;  ///< round robin: errands to reveal in all
  std::size_t next_ = 0;
  std::size_t spawned_ = 0;
  std::vector<std::uint64_t> errand_of_;  ///< round robin: the next errand index per robot
};

}  // namespace hac::fleet
