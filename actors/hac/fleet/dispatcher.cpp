#include "hac/fleet/dispatcher.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "hac/fleet/assignment.hpp"
#include "hac/fleet/bid.hpp"
#include "hac/fleet/robot.hpp"
#include "hac/fleet/world.hpp"

namespace hac::fleet {

Dispatcher::Dispatcher(World* world, AllocatorKind kind) : world_(world), kind_(kind) {
  robots_.resize(world->robot_count());
  pending_.assign(world->robot_count(), 0);
  for (RobotId r = 0; r < robots_.size(); ++r) {
    robots_[r].robot = r;
    robots_[r].available_at = world->position(r);
  }
}

void Dispatcher::on_start(Context& ctx) {
  if (kind_ == AllocatorKind::optimal)
    ctx.schedule(std::chrono::nanoseconds(static_cast<std::int64_t>(world_->config().sim.dispatch_period * 1e9)),
                 DispatchRound{});
}

double Dispatcher::cost(RobotId r, const TaskInfo& t) const {
  const RobotStatus& s = robots_[r];
  const RobotClass& c = world_->robot_class(r);
  const AuctionParams& a = world_->config().auction;
  if (!s.can_take || world_->robot_lost(r) || s.queued + pending_[r] > a.max_queue || t.payload > c.payload_capacity)
    return std::numeric_limits<double>::infinity();
  const std::uint32_t d = world_->distance(s.available_at, t.pickup, c.aerial);
  const std::uint32_t carry = world_->distance(t.pickup, t.drop, c.aerial);
  if (d == planning::unreachable_distance || carry == planning::unreachable_distance)
    return std::numeric_limits<double>::infinity();
  // A cheap energy screen; the robot makes the exact check when it gets the award.
  if (move_energy(c, d + carry, t.payload) > s.battery * c.battery_capacity)
    return std::numeric_limits<double>::infinity();
  BidState b;
  b.distance = d;
  b.speed = c.speed;
  b.battery = s.battery;
  b.queued = s.queued + pending_[r];
  b.priority = t.priority;
  return base_bid(a, b);
}

void Dispatcher::on(Context& ctx, const TaskOpen& t) {
  open_[t.task.id] = Open{t.task, ctx.sender(), false};
  if (kind_ == AllocatorKind::greedy) assign_greedy(ctx);
}

void Dispatcher::on(Context& ctx, const Assigned& withdrawn) {
  // A task withdraws (it expired); an award already out for it is left to the robot.
  open_.erase(withdrawn.task);
  (void)ctx;
}

void Dispatcher::on(Context& ctx, const RobotStatus& s) {
  if (s.robot >= robots_.size()) return;
  robots_[s.robot] = s;
  if (kind_ == AllocatorKind::greedy && s.queued == 0 && s.can_take) assign_greedy(ctx);
}

void Dispatcher::on(Context& ctx, const AwardReply& r) {
  auto it = offers_.find(r.task);
  if (it == offers_.end() || it->second.first != r.robot) return;
  const double c = it->second.second;
  offers_.erase(it);
  if (pending_[r.robot] > 0) --pending_[r.robot];
  auto open = open_.find(r.task);
  if (open == open_.end()) return;
  if (r.accepted) {
    ctx.send(open->second.actor, Assigned{r.task, r.robot, c});
    open_.erase(open);
  } else {
    open->second.offered = false;
    robots_[r.robot].can_take = false;  // until it reports again
    if (kind_ == AllocatorKind::greedy) assign_greedy(ctx);
  }
}

void Dispatcher::on(Context& ctx, const DispatchRound&) {
  assign_optimal(ctx);
  ctx.schedule(std::chrono::nanoseconds(static_cast<std::int64_t>(world_->config().sim.dispatch_period * 1e9)),
               DispatchRound{});
}

void Dispatcher::offer(Context& ctx, TaskId t, RobotId r, double c) {
  Open& o = open_.at(t);
  o.offered = true;
  ++pending_[r];
  offers_[t] = {r, c};
  ctx.send(world_->robot_ref(r), Award{o.info, o.actor, c});
}

void Dispatcher::assign_greedy(Context& ctx) {
  // Open tasks by priority (high first), then age (id); each to the nearest idle robot.
  std::vector<const Open*> order;
  for (auto& [id, o] : open_)
    if (!o.offered) order.push_back(&o);
  std::stable_sort(order.begin(), order.end(),
                   [](const Open* a, const Open* b) { return a->info.priority > b->info.priority; });
  for (const Open* o : order) {
    RobotId best = no_robot;
    std::uint32_t best_d = planning::unreachable_distance;
    for (RobotId r = 0; r < robots_.size(); ++r) {
      const RobotStatus& s = robots_[r];
      if (s.queued != 0 || pending_[r] != 0 || !s.can_take) continue;  // idle robots only
      if (!std::isfinite(cost(r, o->info))) continue;
      const std::uint32_t d = world_->distance(s.available_at, o->info.pickup, world_->aerial(r));
      if (d < best_d) {
        best_d = d;
        best = r;
      }
    }
    if (best == no_robot) return;  // nobody idle: wait for a status report
    offer(ctx, o->info.id, best, cost(best, o->info));
  }
}

void Dispatcher::assign_optimal(Context& ctx) {
  std::vector<TaskId> tasks;
  for (auto& [id, o] : open_)
    if (!o.offered) tasks.push_back(id);
  if (tasks.empty()) return;
  CostMatrix m(robots_.size(), tasks.size());
  std::vector<std::uint32_t> capacity(robots_.size(), 0);
  const std::uint32_t max_queue = world_->config().auction.max_queue;
  for (RobotId r = 0; r < robots_.size(); ++r) {
    const std::uint32_t used = robots_[r].queued + pending_[r];
    capacity[r] = robots_[r].can_take && used <= max_queue ? max_queue + 1 - used : 0;
    for (std::size_t j = 0; j < tasks.size(); ++j) {
      const double c = capacity[r] ? cost(r, open_.at(tasks[j]).info) : std::numeric_limits<double>::infinity();
      if (std::isfinite(c)) {
        m.set(r, j, c);
      } else {
        m.forbid(r, j);
      }
    }
  }
  auto a = optimal_assignment(m, capacity);
  if (!a) return;
  for (std::size_t j = 0; j < tasks.size(); ++j) {
    const std::int32_t r = a->robot_of_task[j];
    if (r >= 0) offer(ctx, tasks[j], static_cast<RobotId>(r), m.cost(static_cast<std::size_t>(r), j));
  }
}

}  // namespace hac::fleet
