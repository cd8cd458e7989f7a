#include "hac/fleet/edge_server.hpp"

#include <algorithm>
#include <cmath>

#include "hac/fleet/world.hpp"

namespace hac::fleet {

template <class M>
void EdgeServer::radio(Context& ctx, ActorRef to, M&& m, CellIndex at) {
  world_->radio_send(ctx, to, std::forward<M>(m), world_->zone_center(zone_), at);
}

void EdgeServer::send_award(Context& ctx) {
  const CostReply& c = replies_[next_];
  radio(ctx, world_->robot_ref(c.robot), Award{current_.task, current_.task_actor, c.cost}, world_->position(c.robot));
}

void EdgeServer::send_revoke(Context& ctx, RobotId to) {
  revoking_ = to;
  radio(ctx, world_->robot_ref(to), Revoke{current_.task.id}, world_->position(to));
}

std::chrono::nanoseconds EdgeServer::timeout() const {
  // With the radio off, answers are immediate unless the robot is gone (crashed): wait a
  // little all the same, so that a stopped robot cannot keep the server busy forever.
  const double t = world_->radio_on() ? world_->radio_timeout() : 0.5;
  return std::chrono::nanoseconds(static_cast<std::int64_t>(t * 1e9));
}

void EdgeServer::on(Context& ctx, const EdgeTimeout& t) {
  if (!busy_ || t.round != round_) return;
  const bool waiting_award =
      !t.revoke && !collecting_ && !awaiting_revoke_ && next_ < replies_.size() && t.candidate == next_;
  const bool waiting_revoke = t.revoke && awaiting_revoke_;
  if (!waiting_award && !waiting_revoke) return;
  if (t.attempt + 1 >= max_attempts) {
    if (waiting_award) {  // no answer: as a decline
      ++next_;
      offer_next(ctx);
    } else {
      // The victim never answered (its replies lost, or it is gone). Assume it dropped the
      // task: a task carried twice is delivered (once counted), one carried by nobody is not.
      on(ctx, RevokeReply{current_.task.id, true});
    }
    return;
  }
  if (waiting_award) send_award(ctx);
  else send_revoke(ctx, revoking_);
  ctx.schedule(timeout(), EdgeTimeout{round_, next_, t.attempt + 1, t.revoke});
}

template <class M>
void EdgeServer::tell_task(Context& ctx, ActorRef task, const M& m, TaskId id, CellIndex at) {
  radio(ctx, task, m, at);
  if (!world_->radio_on()) return;
  to_tasks_.add(task, id, at, m, static_cast<double>(ctx.now().count()) * 1e-9);
  if (!retry_armed_) {
    retry_armed_ = true;
    ctx.schedule(timeout(), EdgeRetry{});
  }
}

void EdgeServer::on(Context&, const TaskAck& a) {
  to_tasks_.ack(a.task);
}

void EdgeServer::on(Context& ctx, const EdgeRetry&) {
  retry_armed_ = false;
  const double now = static_cast<double>(ctx.now().count()) * 1e-9;
  to_tasks_.resend(now, world_->radio_timeout(),
                   [&](ActorRef task, const auto& m, CellIndex at) { radio(ctx, task, m, at); });
  if (!to_tasks_.empty()) {
    retry_armed_ = true;
    ctx.schedule(timeout(), EdgeRetry{});
  }
}

void EdgeServer::on(Context& ctx, const DeadlockReport& r) {
  // The same task reported twice (two resolvers, or a stuck report after a cycle): once. If
  // the later report says the victim is gone, the round must not wait for its answers.
  if (busy_ && current_.task.id == r.task.id) {
    current_.victim_failed = current_.victim_failed || r.victim_failed;
    return;
  }
  for (DeadlockReport& p : pending_)
    if (p.task.id == r.task.id) {
      p.victim_failed = p.victim_failed || r.victim_failed;
      return;
    }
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
    if (m != current_.victim) radio(ctx, world_->robot_ref(m), CostQuery{current_.task, round_}, world_->position(m));
  const auto window =
      std::chrono::nanoseconds(static_cast<std::int64_t>(world_->reply_window(world_->config().auction.bid_window) * 1e9));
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
  if (next_ >= replies_.size()) {
    if (current_.victim_failed) {
      // Nobody nearby can take it, and its robot is gone: back to the auction (Phase 1).
      tell_task(ctx, current_.task_actor, GiveBack{current_.task.id, current_.victim}, current_.task.id,
                current_.task.pickup);
      ++world_->failure_record(current_.victim).tasks_requeued;
    }
    finish(ctx);  // otherwise the victim keeps it
    return;
  }
  send_award(ctx);
  ctx.schedule(timeout(), EdgeTimeout{round_, next_, 0, false});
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
  if (current_.victim_failed) {  // the victim is gone: nothing to take back
    tell_task(ctx, current_.task_actor, Assigned{current_.task.id, r.robot, replies_[next_].cost}, current_.task.id,
              current_.task.pickup);
    ++reallocated_;
    world_->count_reallocation();
    FailureRecord& f = world_->failure_record(current_.victim);
    ++f.tasks_reallocated;
    f.reassigned_at = static_cast<double>(ctx.now().count()) * 1e-9;
    finish(ctx);
    return;
  }
  // Take it from the victim first; tell the task actor once the victim has dropped it.
  awaiting_revoke_ = true;
  send_revoke(ctx, current_.victim);
  ctx.schedule(timeout(), EdgeTimeout{round_, next_, 0, true});
}

void EdgeServer::on(Context& ctx, const RevokeReply& r) {
  if (!busy_ || !awaiting_revoke_ || r.task != current_.task.id) return;
  awaiting_revoke_ = false;
  const CostReply& winner = replies_[next_];
  if (r.dropped) {
    tell_task(ctx, current_.task_actor, Assigned{current_.task.id, winner.robot, winner.cost}, current_.task.id,
              current_.task.pickup);
    ++reallocated_;
    world_->count_reallocation();
  } else {
    // The victim loaded it meanwhile and delivers it: the new robot must not.
    radio(ctx, world_->robot_ref(winner.robot), Revoke{current_.task.id}, world_->position(winner.robot));
    ++undone_;
  }
  finish(ctx);
}

void EdgeServer::on(Context& ctx, const Heartbeat& h) {
  const double now = static_cast<double>(ctx.now().count()) * 1e-9;
  auto [it, fresh] = watched_.try_emplace(h.robot);
  Watch& w = it->second;
  if (!fresh && h.incarnation < w.beat.incarnation) return;  // an old one, overtaken
  if (w.failed) {
    if (h.incarnation == w.beat.incarnation) {
      // Declared failed, yet alive (it was cut off): what it held went to others. Tell it.
      ++world_->failure_record(h.robot).false_alarms;
      radio(ctx, world_->robot_ref(h.robot), DeclaredFailed{h.incarnation}, h.cell);
      return;  // it rejoins with a new incarnation
    }
    w.failed = false;  // back after a crash, with fresh state
  } else if (!fresh && h.incarnation > w.beat.incarnation) {
    // Back after a crash we had not noticed yet: its former self failed, and what that one
    // held must find other robots now (the new incarnation starts empty).
    declare_failed(ctx, w);
    w.failed = false;
  }
  w.last = now;
  w.beat = h;
  const double bound = world_->config().faults.delay_bound;
  const bool movable = std::any_of(h.tasks, h.tasks + std::min(h.task_count, Heartbeat::max_tasks),
                                   [](const HeldTask& t) { return !t.loaded; });
  if (bound > 0 && h.delay > bound && movable) {
    // Alive but too late: its tasks go to others, and it is told to drop them and rejoin.
    ++world_->failure_record(h.robot).delay_verdicts;
    declare_failed(ctx, w, /*stopped=*/false);  // it moves on: its grants stay
    radio(ctx, world_->robot_ref(h.robot), DeclaredFailed{h.incarnation}, h.cell);
    return;
  }
  radio(ctx, world_->robot_ref(h.robot), HeartbeatAck{h.incarnation}, h.cell);
  if (!ticking_) {
    ticking_ = true;
    const auto period = world_->config().faults.heartbeat_period;
    ctx.schedule(std::chrono::nanoseconds(static_cast<std::int64_t>(period * 0.5e9)), MonitorTick{});
  }
}

void EdgeServer::on_start(Context& ctx) {
  const FaultParams& f = world_->config().faults;
  if (!f.heartbeats) return;
  for (RobotId r = 0; r < world_->robot_count(); ++r) {
    if (world_->home_zone(r) != zone_ || world_->robot_lost(r)) continue;  // lost: RobotLost says
    Watch& w = watched_[r];
    w.last = static_cast<double>(ctx.now().count()) * 1e-9;  // watched from now (a takeover starts one late)
    w.beat.robot = r;
    w.beat.cell = world_->position(r);
    w.beat.aerial = world_->aerial(r);
  }
  if (watched_.empty()) return;
  ticking_ = true;
  ctx.schedule(std::chrono::nanoseconds(static_cast<std::int64_t>(f.heartbeat_period * 0.5e9)), MonitorTick{});
}

void EdgeServer::on(Context& ctx, const MonitorTick&) {
  const FaultParams& f = world_->config().faults;
  const double now = static_cast<double>(ctx.now().count()) * 1e-9;
  const double window = world_->monitor_window();
  for (auto& [robot, w] : watched_)
    if (!w.failed && now - w.last > window) declare_failed(ctx, w);
  ctx.schedule(std::chrono::nanoseconds(static_cast<std::int64_t>(f.heartbeat_period * 0.5e9)), MonitorTick{});
}

void EdgeServer::on(Context& ctx, const AlsoHeld& a) {
  reallocate_held(ctx, a.robot, std::span(a.tasks, std::min(a.count, Heartbeat::max_tasks)));
}

void EdgeServer::reallocate_held(Context& ctx, RobotId robot, std::span<const HeldTask> tasks) {
  for (const HeldTask& t : tasks) {
    if (t.loaded) {
      ++world_->failure_record(robot).tasks_lost;
      tell_task(ctx, t.actor, RobotFailed{t.info.id, robot}, t.info.id, t.info.pickup);
    } else {
      on(ctx, DeadlockReport{robot, t.info, t.actor, 0, true});
    }
  }
}

void EdgeServer::on(Context& ctx, const RobotLost& l) {
  Watch& w = watched_[l.beat.robot];
  if (w.failed) return;
  w.last = l.since;
  w.beat = l.beat;
  declare_failed(ctx, w);
}

void EdgeServer::declare_failed(Context& ctx, Watch& w, bool stopped) {
  const Heartbeat& h = w.beat;
  w.failed = true;
  const double now = static_cast<double>(ctx.now().count()) * 1e-9;
  FailureRecord& rec = world_->failure_record(h.robot);
  ++rec.failures;
  rec.detected_at = now;
  rec.failed_since = w.last;
  // Its tasks: the unloaded ones to the robot of least Eq. 13 cost, the loaded ones lost.
  reallocate_held(ctx, h.robot, std::span(h.tasks, std::min(h.task_count, Heartbeat::max_tasks)));
  // Tasks it took after its last heartbeat (whose beat was lost): the task records know.
  if (const ActorRef source = world_->task_source_ref()) {
    HeldBy q;
    q.robot = h.robot;
    q.known_count = std::min(h.task_count, Heartbeat::max_tasks);
    for (std::uint32_t i = 0; i < q.known_count; ++i) q.known[i] = h.tasks[i].info.id;
    world_->backbone_send(ctx, source, q);
  }
  // Its reservations: the ones it reported, and whatever it may have asked for since, around
  // its body (which keeps its own cell).
  const CellIndex body = world_->position(h.robot);
  for (std::uint32_t i = 0; i < std::min(h.claim_count, Heartbeat::max_claims); ++i)
    if (h.claim_cells[i] != body)
      radio(ctx, world_->cell_ref(h.claim_cells[i], h.aerial), Purge{h.robot, body, stopped, h.incarnation},
            h.claim_cells[i]);
  const mapping::GridMap& m = h.aerial ? world_->air_map() : world_->map();
  const mapping::Cell at = m.cell(body);
  constexpr std::int32_t reach = 4;
  for (std::int32_t dr = -reach; dr <= reach; ++dr)
    for (std::int32_t dc = -reach; dc <= reach; ++dc) {
      if (std::abs(dr) + std::abs(dc) > reach) continue;
      const mapping::Cell c{at.row + dr, at.col + dc};
      if (!m.passable(c)) continue;
      const ActorRef ref = world_->cell_ref(m.index(c), h.aerial);
      if (ref) radio(ctx, ref, Purge{h.robot, body, stopped, h.incarnation}, m.index(c));
    }
}

void EdgeServer::finish(Context& ctx) {
  busy_ = false;
  start(ctx);
}

void EdgeServer::on(Context& ctx, const BodyQuery& q) {
  const auto it = watched_.find(q.robot);
  const bool failed = it != watched_.end() && it->second.failed;
  radio(ctx, world_->robot_ref(q.asker), BodyReply{q.robot, q.task, failed}, world_->position(q.asker));
}

}  // namespace hac::fleet
