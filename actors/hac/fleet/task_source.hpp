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

/// Spawns one Task actor per arrival, at its arrival time.
class TaskSource {
 public:
  using Handles = hac::Handles<NextArrival>;
  TaskSource(World* world, const AuctionParams* auction, ActorRef dispatcher, std::vector<TaskInfo> tasks);
  void on_start(Context& ctx);
  void on(Context& ctx, const NextArrival&);
  std::size_t spawned() const { return next_; }

 private:
  void schedule_next(Context& ctx);
  World* world_;
  const AuctionParams* auction_;
  ActorRef dispatcher_;
  std::vector<TaskInfo> tasks_;
  std::size_t next_ = 0;
};

}  // namespace hac::fleet
