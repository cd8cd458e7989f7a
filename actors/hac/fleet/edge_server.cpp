#include "hac/fleet/edge_server.hpp"

#include <algorithm>
#include <cmath>

#include "hac/fleet/world.hpp"

namespace hac::fleet {

void EdgeServer::on(Context& ctx, const DeadlockReport& r) {
  // The same task reported twice (two resolvers, or a stuck report after a cycle): once.
  if (busy_ && current_.task.id == r.task.id) return;
  for (const DeadlockReport& p : pending_)
    if (p.task.id == r.task.id) return;
  pending_.push_back(r);
  if (!busy_) start(ctx);
}

void EdgeServer::start(Context& ctx) {
  if (pending_.empty()) {
    busy_ = false;
    return;
  }
  busy_ = true;
  current_ = pending_.front();
  pending_.pop_front();
  replies_.clear();
  next_ = 0;
  ++round_;
  collecting_ = true;
  awaiting_revoke_ = false;
  // Ask the robots in radio range of the task (R_max) for their Eq. 13 cost.
  thread_local std::vector<RobotId> near;
  world_->robots_within(current_.task.pickup, world_->config().auction.r_max, near);
  for (RobotId m : near)
    if (m != current_.victim) ctx.send(world_->robot_ref(m), CostQuery{current_.task, round_});
  const auto window = std::chrono::nanoseconds(static_cast<std::int64_t>(world_->config().auction.bid_window * 1e9));
  ctx.schedule(window, CostDeadline{round_});
}

void EdgeServer::on(Context&, const CostReply& c) {
  // Only within the reply window: a late reply would be offered out of cost order.
  if (!busy_ || !collecting_ || c.round != round_ || c.task != current_.task.id || c.robot == current_.victim)
    return;
  replies_.push_back(c);
}

void EdgeServer::on(Context& ctx, const CostDeadline& d) {
  if (!busy_ || d.round != round_) return;
  collecting_ = false;
  std::sort(replies_.begin(), replies_.end(),
            [](const CostReply& a, const CostReply& b) { return a.cost != b.cost ? a.cost < b.cost : a.robot < b.robot; });
  next_ = 0;
  offer_next(ctx);
}

void EdgeServer::offer_next(Context& ctx) {
  if (next_ >= replies_.size()) {  // nobody can take it: the victim keeps it
    finish(ctx);
    return;
  }
  ctx.send(world_->robot_ref(replies_[next_].robot), Award{current_.task, current_.task_actor, replies_[next_].cost});
}

void EdgeServer::on(Context& ctx, const AwardReply& r) {
  if (!busy_ || collecting_ || awaiting_revoke_ || next_ >= replies_.size() || r.task != current_.task.id ||
      r.robot != replies_[next_].robot)
    return;
  if (!r.accepted) {
    ++next_;
    offer_next(ctx);
    return;
  }
  // Take it from the victim first; tell the task actor once the victim has dropped it.
  awaiting_revoke_ = true;
  ctx.send(world_->robot_ref(current_.victim), Revoke{current_.task.id});
}

void EdgeServer::on(Context& ctx, const RevokeReply& r) {
  if (!busy_ || !awaiting_revoke_ || r.task != current_.task.id) return;
  awaiting_revoke_ = false;
  const CostReply& winner = replies_[next_];
  if (r.dropped) {
    ctx.send(current_.task_actor, Assigned{current_.task.id, winner.robot, winner.cost});
    ++reallocated_;
    world_->count_reallocation();
  } else {
    // The victim loaded it meanwhile and delivers it: the new robot must not.
    ctx.send(world_->robot_ref(winner.robot), Revoke{current_.task.id});
    ++undone_;
  }
  finish(ctx);
}

void EdgeServer::finish(Context& ctx) {
  busy_ = false;
  start(ctx);
}

}  // namespace hac::fleet
