#pragma once
// A small fleet on a hand-drawn map, driven tick by tick exactly as run_simulation drives a
// run (virtual time, the World committing and validating every tick), with robots placed
// and tasks awarded by the test: for scenario tests of Phase 2.
#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hac/fleet/cell.hpp"
#include "hac/fleet/edge_server.hpp"
#include "hac/fleet/robot.hpp"
#include "hac/fleet/world.hpp"
#include "hac/runtime/actor_system.hpp"

namespace hac::fleet::testing {

/// Receives what robots send to a task (Delivered, AwardReply), so tests can count.
struct TaskSink {
  using Handles = hac::Handles<Delivered, AwardReply, GiveBack>;
  std::vector<Delivered>* delivered;
  std::vector<GiveBack>* given_back;
  void on(const Delivered& d) { delivered->push_back(d); }
  void on(const AwardReply&) {}
  void on(const GiveBack& g) { given_back->push_back(g); }
};

class Harness {
 public:
  /// `rows`: '.' free, '@' obstacle, 'D' drop, 'C' charger, 'P' pick station. One robot of class `cls` per start cell. `tweak` edits
  /// the configuration before anything is built; `phantom_holds` (cell, robot) are cells
  /// that start held by a robot that does not stand there.
  Harness(const std::vector<std::string>& rows, const std::vector<mapping::Cell>& starts,
          RobotClass cls = unit_class(), unsigned workers = 1, std::uint64_t seed = 1,
          const std::function<void(FleetConfig&)>& tweak = {},
          const std::vector<std::pair<mapping::Cell, RobotId>>& phantom_holds = {}) {
    auto m = std::make_shared<mapping::GridMap>(static_cast<std::int32_t>(rows.size()),
                                                static_cast<std::int32_t>(rows[0].size()), "test");
    for (std::size_t r = 0; r < rows.size(); ++r)
      for (std::size_t c = 0; c < rows[r].size(); ++c) {
        const CellIndex i = m->index({static_cast<std::int32_t>(r), static_cast<std::int32_t>(c)});
        switch (rows[r][c]) {
          case '@': m->set_terrain(i, mapping::Terrain::obstacle); break;
          case 'D': m->set_terrain(i, mapping::Terrain::drop); break;
          case 'C': m->set_terrain(i, mapping::Terrain::charger); break;
          case 'P': m->set_terrain(i, mapping::Terrain::pick); break;
          default: break;
        }
      }
    map = m;
    cfg.robots = starts.size();
    cfg.classes = {cls};
    cfg.tasks.handling_time = 0;
    cfg.reservation.zone_size = 8;
    cfg.faults.heartbeats = false;  // no failure detector, unless `tweak` turns it on
    if (tweak) tweak(cfg);
    std::vector<CellIndex> start_cells;
    for (const auto& s : starts) start_cells.push_back(map->index(s));
    world = std::make_unique<World>(map, cfg, std::vector<std::uint32_t>(starts.size(), 0), start_cells);
    sys = std::make_unique<ActorSystem>(SystemConfig{.mode = ClockMode::virtual_, .workers = workers, .seed = seed,
                                                     .count_by_type = true});
    std::vector<RobotId> at(map->size(), no_robot);
    for (RobotId r = 0; r < starts.size(); ++r) at[start_cells[r]] = r;
    // A cell that believes a robot holds it, though the robot does not know (it never
    // releases it): builds wait-for graphs that bodies alone cannot, on a bipartite grid.
    for (const auto& [cell, r] : phantom_holds) at[map->index(cell)] = r;
    for (std::size_t i = 0; i < map->size(); ++i) {
      const auto c = static_cast<CellIndex>(i);
      if (map->passable(c)) world->set_cell_ref(c, false, sys->spawn<Cell>(c, at[c]));
    }
    for (std::uint32_t z = 0; z < world->zone_count(); ++z)
      world->set_edge_ref(z, sys->spawn<EdgeServer>(world.get(), z));
    sink = sys->spawn<TaskSink>(&delivered, &given_back);
    env = RobotEnv{world.get(), &cfg.auction, &cfg.reservation, &cfg.sim, &cfg.tasks, &zero, ActorRef{},
                   cfg.faults.heartbeats ? &cfg.faults : nullptr};
    for (RobotId r = 0; r < starts.size(); ++r) {
      robots.push_back(sys->spawn<Robot>(env, r, std::make_unique<SimDriver>(*world, r, start_cells[r])));
      world->set_robot_ref(r, robots.back());
    }
  }

  static RobotClass unit_class() {
    RobotClass c;
    c.name = "unit";
    c.speed = 1;
    c.payload_capacity = 100;
    c.battery_capacity = 1e9;
    return c;
  }

  /// Gives robot `r` a task from `pickup` to `drop` at priority `p`.
  void award(RobotId r, mapping::Cell pickup, mapping::Cell drop, float p = 0.5f) {
    TaskInfo t;
    t.id = next_task_++;
    world->add_task_record(t.id);
    t.pickup = map->index(pickup);
    t.drop = map->index(drop);
    t.payload = 1;
    t.priority = p;
    t.deadline = 1e9;
    sys->send(robots[r], Award{t, sink, 1.0});
  }

  /// Runs `n` ticks; returns the number of ticks run.
  void run_ticks(std::uint64_t n) {
    for (std::uint64_t i = 0; i < n; ++i) {
      ++tick;
      sys->run(Time{static_cast<std::int64_t>(std::llround(static_cast<double>(tick) * world->tick_seconds() * 1e9))});
      world->commit_tick(tick);
    }
  }
  /// Runs until `count` deliveries (or `limit` ticks); true if reached.
  bool run_until_delivered(std::size_t count, std::uint64_t limit) {
    for (std::uint64_t i = 0; i < limit && delivered.size() < count; ++i) run_ticks(1);
    return delivered.size() >= count;
  }

  /// Runs until `count` robots have delivered (or `limit` ticks), calling `each_tick` after
  /// every tick; returns the robots in the order of their first delivery.
  std::vector<RobotId> run_until_robots_delivered(std::size_t count, std::uint64_t limit,
                                                  const std::function<void()>& each_tick = {}) {
    std::vector<RobotId> order;
    for (std::uint64_t i = 0; i < limit && order.size() < count; ++i) {
      run_ticks(1);
      if (each_tick) each_tick();
      for (const Delivered& d : delivered)
        if (std::find(order.begin(), order.end(), d.robot) == order.end()) order.push_back(d.robot);
    }
    return order;
  }

  mapping::CellIndex at(RobotId r) const { return world->position(r); }
  Robot& robot(RobotId r) { return *sys->unsafe_state<Robot>(robots[r]); }

  std::shared_ptr<mapping::GridMap> map;
  FleetConfig cfg;
  std::unique_ptr<World> world;
  ZeroAdjustment zero;
  RobotEnv env;
  std::unique_ptr<ActorSystem> sys;
  std::vector<ActorRef> robots;
  ActorRef sink;
  std::vector<Delivered> delivered;
  std::vector<GiveBack> given_back;
  std::uint64_t tick = 0;

 private:
  TaskId next_task_ = 0;
};

}  // namespace hac::fleet::testing
