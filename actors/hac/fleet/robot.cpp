#include "hac/fleet/robot.hpp"

#include <algorithm>
#include <cmath>

#include "hac/fleet/world.hpp"

namespace hac::fleet {

double move_energy(const RobotClass& c, double cells, double kg) {
  return cells * (c.energy_per_cell + c.energy_per_cell_per_kg * kg);
}

Robot::Robot(RobotEnv env, RobotId id, std::unique_ptr<Driver> driver, std::uint32_t incarnation)
    : env_(env),
      id_(id),
      class_(&env.world->robot_class(id)),
      driver_(std::move(driver)),
      // Tickets keep growing across incarnations: cells tell a stale request by its ticket.
      next_ticket_(1 + (incarnation << 24)),
      incarnation_(incarnation) {}

// ---- Phase 3: the radio, heartbeats and faults ---------------------------------------------

template <class M>
void Robot::radio(Context& ctx, ActorRef to, M&& m, CellIndex at) {
  env_.world->radio_send(ctx, to, std::forward<M>(m), driver_->position(), at);
}

void Robot::arm_retry(Context& ctx) {
  if (retry_armed_ || !env_.world->radio_on()) return;
  retry_armed_ = true;
  ctx.schedule(std::chrono::nanoseconds(static_cast<std::int64_t>(env_.world->radio_timeout() * 1e9)), RetryTick{});
}

void Robot::send_release(Context& ctx, CellIndex cell, std::uint32_t ticket) {
  const std::uint64_t l = send_stamp();
  radio(ctx, cell_ref(cell), Release{id_, cell, l, ticket}, cell);
  if (!env_.world->radio_on()) return;
  releases_.push_back({cell, ticket, l, now_s(ctx), cell_ref(cell)});
  arm_retry(ctx);
}

void Robot::send_to_task(Context& ctx, ActorRef task, CellIndex at, TaskId id, const TaskOutbox::Message& m) {
  std::visit([&](const auto& msg) { radio(ctx, task, msg, at); }, m);
  if (!env_.world->radio_on()) return;
  to_tasks_.add(task, id, at, m, now_s(ctx));
  arm_retry(ctx);
}

void Robot::on(Context& ctx, const HoldQuery& q) {
  const bool held = mode_ != Mode::dead && holds_task(q.task);
  radio(ctx, ctx.sender(), HoldReply{q.task, id_, held}, driver_->position());
}

void Robot::on(Context&, const TaskAck& a) {
  to_tasks_.ack(a.task);
}

void Robot::on(Context&, const ReleaseAck& a) {
  std::erase_if(releases_, [&](const PendingRelease& r) { return r.cell == a.cell && r.ticket == a.ticket; });
}

void Robot::on(Context& ctx, const CellsReplaced&) {
  if (mode_ == Mode::dead || !reserving()) return;
  auto replaced = [&](CellIndex cell, ActorRef was) { return was != cell_ref(cell); };
  // The window up to the first replaced cell stands; from there on it is asked for again
  // (in path order, as always), and what we held beyond it in old cells is given back.
  const auto first = std::find_if(claims_.begin(), claims_.end(), [&](const Claim& k) { return replaced(k.cell, k.to); });
  if (first != claims_.end()) {
    for (auto it = first; it != claims_.end(); ++it)
      if (!replaced(it->cell, it->to)) send_release(ctx, it->cell, it->ticket);
    claims_.erase(first, claims_.end());
    unblock(ctx);
    if (!backing_off_) reserve_ahead(ctx);
  }
  std::erase_if(releases_, [&](const PendingRelease& r) { return replaced(r.cell, r.to); });  // its grant went with it
  // The cell we stand in: the new actor knows we are there, not our ticket.
  if (replaced(driver_->position(), body_cell_)) {
    body_cell_ = cell_ref(driver_->position());
    reserve_body(ctx);
    arm_retry(ctx);
  }
}

void Robot::on(Context& ctx, const RetryTick&) {
  retry_armed_ = false;
  const double now = now_s(ctx), out = env_.world->radio_timeout();
  auto resend_releases = [&] {
    for (PendingRelease& r : releases_)
      if (now - r.sent >= out) {
        radio(ctx, cell_ref(r.cell), Release{id_, r.cell, r.lamport, r.ticket}, r.cell);
        r.sent = now;
      }
  };
  if (mode_ == Mode::dead) {  // out of battery: still give back the cells it let go of
    resend_releases();
    if (!releases_.empty()) arm_retry(ctx);
    return;
  }
  if (body_reserve_pending_)
    radio(ctx, cell_ref(driver_->position()), Reserve{id_, driver_->position(), send_stamp(), 0.0f, current_ticket_},
          driver_->position());
  to_tasks_.resend(now, out, [&](ActorRef task, const auto& m, CellIndex at) { radio(ctx, task, m, at); });
  resend_releases();
  for (Claim& c : claims_)
    if (!c.replied && now - c.sent >= out) {  // the Reserve or its answer was lost: ask again
      radio(ctx, cell_ref(c.cell), Reserve{id_, c.cell, c.lamport, priority(), c.ticket}, c.cell);
      c.sent = now;
    }
  const bool unreplied = std::any_of(claims_.begin(), claims_.end(), [](const Claim& c) { return !c.replied; });
  if (!to_tasks_.empty() || !releases_.empty() || unreplied || body_reserve_pending_) arm_retry(ctx);
}

void Robot::on_start(Context& ctx) {
  env_.world->robot_record(id_).incarnation = incarnation_;
  env_.world->robot_record(id_).carrying = no_task;  // back after a crash: the load was lost with it
  body_cell_ = cell_ref(driver_->position());
  last_ack_ = now_s(ctx);  // the monitor watches from now
  // Back after a crash: the body's cell is still ours (nobody else could enter it); ask for
  // it again to get a ticket of this incarnation.
  if (incarnation_ > 0 && reserving()) reserve_body(ctx);
  if (!env_.faults || !env_.faults->heartbeats) return;
  // The first beat at once (the monitor learns the robot), the next ones staggered by id
  // over one period so that a fleet does not beat in step.
  send_heartbeat(ctx);
  const double period = env_.faults->heartbeat_period;
  const double offset = period * static_cast<double>(id_ % 64) / 64.0;
  ctx.schedule(std::chrono::nanoseconds(static_cast<std::int64_t>((period + offset) * 1e9)), HeartbeatTick{});
}

bool Robot::holds_task(TaskId t) const {
  return (current_ && current_->info.id == t) ||
         std::any_of(queue_.begin(), queue_.end(), [&](const Job& j) { return j.info.id == t; });
}

bool Robot::loaded() const {
  if (!current_) return false;
  if (charge_then_drop_) return true;
  return leg_mode() == Mode::to_drop || mode_ == Mode::at_drop;
}

void Robot::send_heartbeat(Context& ctx) {
  Heartbeat h;
  h.robot = id_;
  h.incarnation = incarnation_;
  h.cell = driver_->position();
  h.aerial = class_->aerial;
  h.battery = static_cast<float>(battery_fraction());
  if (current_ && current_->task)
    h.delay = static_cast<float>(std::max(0.0, now_s(ctx) - (current_->awarded_at + current_->time_estimate)));
  auto add = [&](const Job& j, bool on_board) {
    if (!j.task || h.task_count >= Heartbeat::max_tasks) return;
    h.tasks[h.task_count++] = HeldTask{j.info, j.task, on_board};
  };
  if (current_) add(*current_, loaded());
  for (const Job& j : queue_) add(j, false);
  for (const Claim& c : claims_) {
    if (h.claim_count >= Heartbeat::max_claims) break;
    h.claim_cells[h.claim_count] = c.cell;
    h.claim_tickets[h.claim_count++] = c.ticket;
  }
  radio(ctx, env_.world->monitor_ref(id_), h, env_.world->zone_center(env_.world->home_zone(id_)));
}

void Robot::on(Context& ctx, const HeartbeatTick&) {
  if (mode_ == Mode::dead) return;  // a dead robot is silent: the monitor will notice
  send_heartbeat(ctx);
  ctx.schedule(std::chrono::nanoseconds(static_cast<std::int64_t>(env_.faults->heartbeat_period * 1e9)),
               HeartbeatTick{});
}

void Robot::on(Context& ctx, const Crash&) {
  // A crash: the robot stops at once, where it stands, holding what it held. Its actor
  // stops too (messages to it are dead letters); the monitor finds out by its silence.
  RobotRecord& rec = env_.world->robot_record(id_);
  rec.crashed_at = now_s(ctx);
  ++rec.crashes;
  rec.activity = RobotActivity::dead;
  mode_ = Mode::dead;
  env_.world->record({now_s(ctx), static_cast<std::uint8_t>(EventKind::crash), id_, driver_->position(), 0,
                      ctx.self_logical()});
  ctx.stop();
}

void Robot::on(Context& ctx, const Drain& d) {
  if (mode_ == Mode::dead) return;
  driver_->inject_drain(ctx, d.to * class_->battery_capacity);
}

void Robot::on(Context& ctx, const HeartbeatAck& a) {
  if (a.incarnation == incarnation_) last_ack_ = std::max(last_ack_, now_s(ctx));
}

void Robot::reserve_body(Context& ctx) {
  current_ticket_ = next_ticket_++;
  body_reserve_pending_ = true;
  radio(ctx, cell_ref(driver_->position()), Reserve{id_, driver_->position(), send_stamp(), 0.0f, current_ticket_},
        driver_->position());
}

bool Robot::halted(const Context& ctx) const {
  return env_.faults != nullptr && env_.faults->heartbeats && now_s(ctx) - last_ack_ > env_.world->halt_after();
}

void Robot::on(Context& ctx, const DeclaredFailed& d) {
  if (d.incarnation != incarnation_ || mode_ == Mode::dead) return;
  last_ack_ = now_s(ctx);  // heard: rejoin and move again
  // The monitor gave up on us (we were cut off): our unloaded tasks have new robots. Drop
  // them, keep a load that is on board (its task knows and still takes the delivery), and
  // rejoin under a new incarnation.
  ++incarnation_;
  env_.world->robot_record(id_).incarnation = incarnation_;
  next_ticket_ = std::max(next_ticket_, 1 + (incarnation_ << 24));  // a ticket names its incarnation
  // Tell each task we drop (a task already given to another robot ignores it; one the
  // monitor never heard of goes back to the auction instead of staying with us forever).
  give_back_all(ctx);
  if (current_ && !loaded()) {
    if (current_->task) {
      send_to_task(ctx, current_->task, current_->info.pickup, current_->info.id, GiveBack{current_->info.id, id_});
    }
    current_.reset();
    if (reserving()) {
      path_.resize(path_pos_ + 1);
      release_claims(ctx, false);
      unblock(ctx);
    }
    backing_off_ = false;
    ++backoff_epoch_;
    mode_ = Mode::idle;
    start_next(ctx);
  }
  // The verdict purged our waiting requests at the cells, and our grants beyond the body: ask
  // for all of them again, with fresh tickets (a Purge still on its way must not match them);
  // a cell that still has us as holder confirms.
  for (Claim& c : claims_) {
    c.granted = false;
    c.replied = false;
    c.ticket = next_ticket_++;
    c.lamport = send_stamp();
    c.sent = now_s(ctx);
    radio(ctx, cell_ref(c.cell), Reserve{id_, c.cell, c.lamport, priority(), c.ticket}, c.cell);
  }
  arm_retry(ctx);
  send_heartbeat(ctx);
  report_status(ctx);
}

double Robot::now_s(const Context& ctx) const { return static_cast<double>(ctx.now().count()) * 1e-9; }

std::uint64_t Robot::now_tick(const Context& ctx) const {
  return static_cast<std::uint64_t>(std::floor(now_s(ctx) / env_.world->tick_seconds() + 1e-9));
}

double Robot::battery_fraction() const { return driver_->battery() / class_->battery_capacity; }

float Robot::priority() const {
  if (current_) return current_->info.priority;
  // On the way to a charger: as urgent as any task (a robot that runs dry on the way is an
  // obstacle for good), not the lowest, which yields to everyone and backs off longest.
  if (leg_mode() == Mode::to_charger) return 1.0f;
  return 0.0f;
}

float Robot::effective_priority(std::uint64_t tick) const {
  // Ageing from the start of the leg (as PIBT raises the priority of agents that have not
  // reached their goal yet, and resets it at the goal): every robot on its way in time
  // outranks the others, and two robots on their way keep their order until one arrives.
  // Ageing while blocked (reset at every move) swapped that order at every push, and two
  // robots took turns pushing each other back (docs/design/phase2.md).
  const bool pursuing = goal_ != mapping::invalid_cell && going(leg_mode());
  const std::uint64_t aged = pursuing && tick > goal_started_ ? tick - goal_started_ : 0;
  // Far above any ageing (0.02 a tick reaches it after 50,000 ticks on one leg): at 30% of
  // the free cells, robots on their way to charge were pushed and re-routed through the
  // crowd until they ran flat, four times the cells of their path (docs/design/phase2.md).
  return priority() + 0.02f * static_cast<float>(aged) +
         (short_of_energy() ? low_battery_rank : 0.0f);
}

bool Robot::short_of_energy() const {
  return leg_mode() == Mode::to_charger &&
         driver_->battery() < 2 * env_.auction->battery_reserve * class_->battery_capacity;
}

CellIndex Robot::available_at() const {
  if (!queue_.empty()) return queue_.back().info.drop;
  if (current_) return current_->info.drop;
  return driver_->position();
}

double Robot::committed_energy() const {
  double e = current_ ? current_->energy_estimate : 0.0;
  for (const Job& j : queue_) e += j.energy_estimate;
  return e;
}

bool Robot::can_take_more() const {
  if (mode_ == Mode::dead || mode_ == Mode::to_charger || mode_ == Mode::charging) return false;
  return queue_.size() < env_.auction->max_queue;
}

std::optional<double> Robot::evaluate(const TaskInfo& t, bool bidding) const {
  if (!can_take_more()) return std::nullopt;
  if (t.payload > class_->payload_capacity) return std::nullopt;
  const World& w = *env_.world;
  const bool air = class_->aerial;
  const CellIndex from = available_at();
  const std::uint32_t to_pickup = w.distance(from, t.pickup, air);
  const std::uint32_t carry = w.distance(t.pickup, t.drop, air);
  const std::uint32_t to_charger = w.charger_distance(t.drop, air);
  constexpr std::uint32_t far = planning::unreachable_distance;
  if (to_pickup == far || carry == far || to_charger == far) return std::nullopt;
  // Energy: the trip, the handling, the way to a charger afterwards, idle time on the way,
  // and a reserve; all on top of what is already promised.
  const double cells = static_cast<double>(to_pickup) + carry + to_charger;
  const double seconds = cells / class_->speed + 2 * env_.tasks->handling_time;
  const double need = move_energy(*class_, to_pickup + to_charger, 0.0) + move_energy(*class_, carry, t.payload) +
                      2 * class_->energy_per_load + class_->energy_idle * seconds +
                      env_.auction->battery_reserve * class_->battery_capacity;
  if (need + committed_energy() > driver_->battery()) return std::nullopt;
  BidState s;
  s.distance = to_pickup;
  s.speed = class_->speed;
  s.battery = battery_fraction();
  s.queued = static_cast<double>(queued());
  s.priority = t.priority;
  if (env_.phi->reads_state())
    s.congestion = std::clamp(w.count_within(driver_->position(), env_.auction->local_radius) /
                                  env_.auction->local_c_max,
                              0.0, 1.0);
  return bidding ? bid_for(*env_.auction, s, *env_.phi, id_, t.id) : bid(*env_.auction, s, *env_.phi, id_);
}

std::optional<double> Robot::reallocation_cost(const TaskInfo& t) const {
  if (!evaluate(t)) return std::nullopt;  // the same feasibility as a bid
  const ReservationParams& p = *env_.reservation;
  const double d = env_.world->distance(available_at(), t.pickup, class_->aerial);
  return d / class_->speed + p.omega1 * (1.0 - battery_fraction()) + p.omega2 * static_cast<double>(queued());
}

// ---- Phase 1 -----------------------------------------------------------------------------

void Robot::on(Context& ctx, const Announce& a) {
  const std::optional<double> cost = evaluate(a.task, true);
  if (!cost) return;  // cannot take it: stay silent (the task only waits for bids)
  radio(ctx, ctx.sender(), Bid{a.task.id, id_, a.round, *cost}, a.task.pickup);
}

void Robot::on(Context& ctx, const Award& a) {
  // A resent Award (our reply was lost): the same answer, and the task only once.
  const bool held = holds_task(a.task.id);
  // The central allocators' dispatcher is on a wired link (docs/protocol.md): no radio.
  auto reply = [&](bool yes) {
    const World& w = *env_.world;
    constexpr std::uint32_t far = planning::unreachable_distance;
    const bool unreachable =
        !yes && (w.distance(available_at(), a.task.pickup, class_->aerial) == far ||
                 w.distance(a.task.pickup, a.task.drop, class_->aerial) == far);
    const AwardReply r{a.task.id, id_, yes, unreachable};
    if (env_.dispatcher && ctx.sender() == env_.dispatcher)
      ctx.send(ctx.sender(), r);
    else
      radio(ctx, ctx.sender(), r, a.task.pickup);
  };
  if (held) {
    reply(true);
    return;
  }
  const std::optional<double> cost = evaluate(a.task);
  const bool accept = cost.has_value();
  reply(accept);
  if (!accept) return;
  // Taken from us before and now ours again: a Revoke from here on is about this award, not
  // a resend of the old one (whose "dropped" would now be false, with the load on board).
  std::erase(revoked_, a.task.id);
  const World& w = *env_.world;
  const bool air = class_->aerial;
  Job j;
  j.info = a.task;
  j.task = a.task_actor;
  j.cost = a.cost;
  const std::uint32_t to_pickup = w.distance(available_at(), a.task.pickup, air);
  const std::uint32_t carry = w.distance(a.task.pickup, a.task.drop, air);
  j.energy_estimate = move_energy(*class_, to_pickup, 0.0) + move_energy(*class_, carry, a.task.payload) +
                      2 * class_->energy_per_load;
  // Until the robot is free (the estimate of its last job), then the trip and the handling.
  const Job* last = !queue_.empty() ? &queue_.back() : current_ ? &*current_ : nullptr;
  const double free_at = last ? last->awarded_at + last->time_estimate : now_s(ctx);
  j.time_estimate = std::max(0.0, free_at - now_s(ctx)) +
                    static_cast<double>(to_pickup + carry) / class_->speed + 2 * env_.tasks->handling_time;
  j.awarded_at = now_s(ctx);
  env_.phi->awarded(id_, a.task.id);
  // Queue by priority (high first), then task id: a total order, so the same run always
  // serves tasks in the same order.
  auto pos = std::find_if(queue_.begin(), queue_.end(), [&](const Job& q) {
    return q.info.priority < j.info.priority || (q.info.priority == j.info.priority && q.info.id > j.info.id);
  });
  queue_.insert(pos, j);
  env_.world->record({now_s(ctx), static_cast<std::uint8_t>(EventKind::award), a.task.id, id_, a.cost, ctx.self_logical()});
  // The monitor must know every task we hold, not only those of the last periodic beat.
  if (env_.faults && env_.faults->heartbeats) send_heartbeat(ctx);
  if (mode_ == Mode::idle && !current_) start_next(ctx);
  report_status(ctx);
}

bool Robot::can_afford(const TaskInfo& t) const {
  // The rest of the job from here, then the way to a charger, and the reserve.
  const World& w = *env_.world;
  const bool air = class_->aerial;
  const std::uint32_t a = w.distance_once(driver_->position(), t.pickup, air);
  const std::uint32_t b = w.distance_once(t.pickup, t.drop, air);
  const std::uint32_t c = w.charger_distance(t.drop, air);
  constexpr std::uint32_t far = planning::unreachable_distance;
  if (a == far || b == far || c == far) return false;
  const double need = move_energy(*class_, a + c, 0.0) + move_energy(*class_, b, t.payload) + 2 * class_->energy_per_load +
                      env_.auction->battery_reserve * class_->battery_capacity;
  return driver_->battery() >= need;
}

void Robot::give_back_all(Context& ctx) {
  for (const Job& j : queue_)
    if (j.task) {
      send_to_task(ctx, j.task, j.info.pickup, j.info.id, GiveBack{j.info.id, id_});
    }
  queue_.clear();
}

void Robot::start_next(Context& ctx) {
  if (mode_ == Mode::dead) return;
  // Not enough energy for the next job: give the queue back and charge first.
  if (!queue_.empty() && !can_afford(queue_.front().info)) {
    give_back_all(ctx);
    current_.reset();
    go_charge(ctx);
    report_status(ctx);
    return;
  }
  if (queue_.empty()) {
    current_.reset();
    rest(ctx);
    return;
  }
  current_ = queue_.front();
  queue_.erase(queue_.begin());
  current_->started_energy = env_.world->robot_record(id_).energy_used;
  start_leg(ctx, current_->info.pickup, Mode::to_pickup);
}

void Robot::rest(Context& ctx) {
  if (battery_fraction() < env_.sim->battery_low) {
    go_charge(ctx);
    return;
  }
  mode_ = Mode::idle;
  env_.world->robot_record(id_).activity = RobotActivity::idle;
  leave_station(ctx);
  watch_idle_battery(ctx);
}

void Robot::start_leg(Context& ctx, CellIndex target, Mode moving, bool around_traffic) {
  mode_ = moving;
  leg_target_ = target;
  RobotRecord& rec = env_.world->robot_record(id_);
  rec.activity = RobotActivity::moving;
  // The charger booking (World::charger_taker): kept while making way on the way to charge.
  if (moving == Mode::to_charger) {
    rec.charger = target;
  } else if (moving != Mode::making_way || resume_ != Mode::to_charger) {
    rec.charger = mapping::invalid_cell;
  }
  // Besides this plan's cells to avoid, the cells that stopped us for good lately (a body
  // that never moved: out of battery, crashed, or parked beyond reach of any push), and the
  // cells their cell actors told us a body holds (body_cells_).
  // If there is no way round both, the cells of this plan come first (a cycle we yielded
  // to), then none (World::plan_preferring).
  const std::uint64_t tick = now_tick(ctx);
  std::erase_if(stuck_cells_, [&](const auto& s) { return s.second <= tick; });
  thread_local std::vector<CellIndex> remembered;
  remembered.clear();
  const auto also_round = [&](CellIndex cell) {  // a cell in both memories may come twice
    if (cell != target && std::find(avoid_.begin(), avoid_.end(), cell) == avoid_.end())
      remembered.push_back(cell);
  };
  for (const auto& [cell, until] : stuck_cells_) also_round(cell);
  for (const CellIndex cell : body_cells_) also_round(cell);
  path_ = env_.world->plan_preferring(driver_->position(), target, class_->aerial, avoid_,
                                      remembered, around_traffic);
  avoid_.clear();
  path_pos_ = 0;
  if (path_.empty()) path_.push_back(driver_->position());  // unreachable: arrive at once, it fails there
  if (moving != Mode::making_way && target != goal_) {
    goal_ = target;
    goal_best_ = path_.size() - 1;
    goal_since_ = tick;
    goal_started_ = tick;
  }
  if (reserving()) {
    release_claims(ctx, true);
    unblock(ctx);
    last_progress_ = now_tick(ctx);
  }
  if (path_.size() == 1) {
    arrive(ctx);
    return;
  }
  if (reserving()) reserve_ahead(ctx);
  // The next move is allowed `period` ticks after the last one.
  const std::uint64_t k = now_tick(ctx);
  const std::uint64_t earliest = last_move_tick_ + env_.world->move_period(id_);
  schedule_step(ctx, earliest > k ? earliest - k : 1);
}

void Robot::schedule_step(Context& ctx, std::uint64_t ticks_ahead) {
  const std::uint64_t target = now_tick(ctx) + std::max<std::uint64_t>(ticks_ahead, 1);
  if (pending_step_ != 0 && pending_step_ <= target) return;  // an earlier Step will come
  pending_step_ = target;
  const double at = static_cast<double>(target) * env_.world->tick_seconds();
  const auto delay = std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(at * 1e9))) - ctx.now();
  ctx.schedule(std::max(delay, std::chrono::nanoseconds(1)), Step{target});
}

void Robot::on(Context& ctx, const Step& s) {
  if (s.tick != pending_step_) return;  // superseded
  pending_step_ = 0;
  driver_->settle(ctx);
  if (driver_->battery() <= 0) {
    die(ctx);
    return;
  }
  if (backing_off_) return;  // BackoffOver restarts the leg
  // Another robot chose our charger in the same tick, and it has the booking: choose again
  // (not if every free charger was booked when we chose: we would only go round them).
  if (mode_ == Mode::to_charger && !took_booked_charger_ &&
      env_.world->booked_by_other(leg_target_, class_->aerial, id_)) {
    go_charge(ctx, leg_target_);
    return;
  }
  // On the way to a pickup, every 8 ticks: can we still afford the job? If not (waits and
  // detours cost energy the bid did not foresee), give it back and go charging.
  // Carrying: if the drop and then a charger are out of reach, charge first, load and all.
  const bool carrying = leg_mode() == Mode::to_drop;
  if (carrying && current_ && s.tick >= next_energy_check_) {
    next_energy_check_ = s.tick + 8;
    const World& w = *env_.world;
    const std::uint32_t a = w.distance_once(driver_->position(), current_->info.drop, class_->aerial);
    const std::uint32_t c = w.charger_distance(current_->info.drop, class_->aerial);
    const double need = move_energy(*class_, a, load_kg_) + class_->energy_per_load + move_energy(*class_, c, 0.0) +
                        env_.auction->battery_reserve * class_->battery_capacity;
    if (a != planning::unreachable_distance && c != planning::unreachable_distance && driver_->battery() < need) {
      if (reserving()) {
        path_.resize(path_pos_ + 1);
        release_claims(ctx, false);
        unblock(ctx);
      }
      charge_then_drop_ = true;
      go_charge(ctx);
      return;
    }
  }
  const bool before_pickup = leg_mode() == Mode::to_pickup;
  const bool check_energy = before_pickup && current_ && s.tick >= next_energy_check_;
  if (check_energy) next_energy_check_ = s.tick + 8;
  if (check_energy && !can_afford(current_->info)) {
    if (current_->task) {
      send_to_task(ctx, current_->task, current_->info.pickup, current_->info.id, GiveBack{current_->info.id, id_});
    }
    give_back_all(ctx);
    current_.reset();
    if (reserving()) {
      path_.resize(path_pos_ + 1);
      release_claims(ctx, false);
      unblock(ctx);
    }
    go_charge(ctx);
    report_status(ctx);
    return;
  }
  switch (mode_) {
    case Mode::to_pickup:
    case Mode::to_drop:
    case Mode::to_charger:
    case Mode::making_way: {
      const CellIndex next = path_[path_pos_ + 1];
      auto claim = claims_.end();
      if (reserving()) {
        // Enter only a cell we hold (Eq. 11); otherwise wait, and watch for deadlock.
        claim = find_claim(next);
        if (claim == claims_.end()) {
          reserve_ahead(ctx);
          claim = find_claim(next);
        }
        const Claim& c = *claim;
        if (!c.granted) {
          if (c.holder != no_robot && c.holder != id_) block_on(ctx, c.holder);
          while_blocked(ctx, s.tick);
          if (!backing_off_ && pending_step_ == 0) schedule_step(ctx, 1);
          return;
        }
        if (halted(ctx)) {  // no word from the monitor for long: stand still (HeartbeatAck)
          schedule_step(ctx, 1);
          return;
        }
      }
      const CellIndex from = driver_->position();
      const Driver::Completion c = driver_->move_to(ctx, next, load_kg_);
      if (c == Driver::Completion::refused) {
        if (driver_->battery() <= 0) {
          die(ctx);
        } else {
          schedule_step(ctx, 1);  // try again next tick
        }
        return;
      }
      ++path_pos_;
      last_move_tick_ = s.tick;
      if (mode_ != Mode::making_way && leg_target_ == goal_ && path_.size() - 1 - path_pos_ < goal_best_) {
        goal_best_ = path_.size() - 1 - path_pos_;
        goal_since_ = s.tick;
      }
      if (reserving()) {
        // Leave the old cell behind: release it; the claim we moved into is now our cell.
        send_release(ctx, from, current_ticket_);
        current_ticket_ = claim->ticket;
        body_cell_ = claim->to;
        claims_.erase(claim);
        unblock(ctx);
        last_progress_ = s.tick;
        reserve_ahead(ctx);
      }
      if (path_pos_ + 1 >= path_.size()) {
        arrive(ctx);
      } else {
        schedule_step(ctx, env_.world->move_period(id_));
      }
      return;
    }
    case Mode::at_pickup: {
      load_kg_ = current_->info.payload;
      env_.world->robot_record(id_).carrying = current_->info.id;
      start_leg(ctx, current_->info.drop, Mode::to_drop);
      if (env_.faults && env_.faults->heartbeats) send_heartbeat(ctx);  // loaded: it cannot go to another robot
      return;
    }
    case Mode::at_drop:
      finish_job(ctx);
      return;
    case Mode::charging: {
      driver_->charge(ctx, env_.world->tick_seconds() * 4);
      if (battery_fraction() >= 0.95) {
        env_.world->robot_record(id_).charger = mapping::invalid_cell;  // charged: the booking ends
        if (charge_then_drop_ && current_) {  // charged with the load on board: deliver it
          charge_then_drop_ = false;
          start_leg(ctx, current_->info.drop, Mode::to_drop);
          return;
        }
        start_next(ctx);
        report_status(ctx);
      } else {
        env_.world->robot_record(id_).battery = static_cast<float>(battery_fraction());
        schedule_step(ctx, 4);
      }
      return;
    }
    case Mode::idle:  // waiting on a station to be pushed on (leave_station), or run low
      if (!current_ && queue_.empty()) {
        rest(ctx);
        if (mode_ == Mode::to_charger) report_status(ctx);
      }
      return;
    case Mode::dead:
      return;
  }
}

void Robot::on(Context& ctx, const DriverEvent& e) {
  // The simulated driver completes at once; a real one reports here.
  if (e.kind == DriverEvent::Kind::fault) die(ctx);
}

void Robot::arrive(Context& ctx) {
  const auto handling =
      static_cast<std::uint64_t>(std::ceil(env_.tasks->handling_time / env_.world->tick_seconds() - 1e-9));
  switch (mode_) {
    case Mode::to_pickup:
      driver_->handle_load(ctx);
      mode_ = Mode::at_pickup;
      env_.world->robot_record(id_).activity = RobotActivity::handling;
      if (handling == 0) {  // no handling time (LoRR errands): on at once
        load_kg_ = current_->info.payload;
        env_.world->robot_record(id_).carrying = current_->info.id;
        start_leg(ctx, current_->info.drop, Mode::to_drop);
        if (env_.faults && env_.faults->heartbeats) send_heartbeat(ctx);
      } else {
        schedule_step(ctx, handling);
      }
      return;
    case Mode::to_drop:
      driver_->handle_load(ctx);
      mode_ = Mode::at_drop;
      env_.world->robot_record(id_).activity = RobotActivity::handling;
      if (handling == 0) {
        finish_job(ctx);
      } else {
        schedule_step(ctx, handling);
      }
      return;
    case Mode::to_charger:
      // Charge only on a charger (a map without chargers charges on its drops). A leg that
      // ends elsewhere goes on to the nearest one, or gives up if none can be reached.
      if (const std::uint32_t d = env_.world->charger_distance(driver_->position(), class_->aerial); d != 0) {
        if (d != planning::unreachable_distance) {
          start_leg(ctx, env_.world->nearest_charger(driver_->position(), class_->aerial), Mode::to_charger);
        } else {
          mode_ = Mode::idle;
          env_.world->robot_record(id_).activity = RobotActivity::idle;
        }
        return;
      }
      mode_ = Mode::charging;
      env_.world->robot_record(id_).activity = RobotActivity::charging;
      schedule_step(ctx, 4);
      return;
    case Mode::making_way: {
      const Mode resume = resume_;
      mode_ = Mode::idle;
      env_.world->robot_record(id_).activity = RobotActivity::idle;
      if (going(resume)) {
        if (backoff_after_aside_ > 0) {  // stepped aside to resolve a deadlock: now back off
          mode_ = resume;
          leg_target_ = resume_target_;
          backing_off_ = true;
          const double seconds = backoff_after_aside_;
          backoff_after_aside_ = 0;
          ctx.schedule(std::chrono::nanoseconds(static_cast<std::int64_t>(seconds * 1e9)), BackoffOver{++backoff_epoch_});
          return;
        }
        start_leg(ctx, resume_target_, resume);
      } else if (!current_) {
        start_next(ctx);
      }
      return;
    }
    default:
      return;
  }
}

void Robot::finish_job(Context& ctx) {
  load_kg_ = 0;
  env_.world->robot_record(id_).carrying = no_task;
  RobotRecord& rec = env_.world->robot_record(id_);
  ++rec.tasks_done;
  if (current_->met_deadlock) ++rec.tasks_with_deadlock;
  const double energy = rec.energy_used - current_->started_energy;
  if (current_->task) {
    send_to_task(ctx, current_->task, current_->info.pickup, current_->info.id,
                 Delivered{current_->info.id, id_, now_s(ctx), energy});
  }
  if (current_->task) {
    BidOutcome o;
    o.completion_ratio = (now_s(ctx) - current_->awarded_at) / std::max(current_->time_estimate, 1e-3);
    o.energy_ratio = energy / std::max(current_->energy_estimate, 1e-3);
    o.deadlock = current_->met_deadlock;
    o.time_s = now_s(ctx) - current_->info.created;
    o.energy_j = energy;
    env_.phi->completed(id_, current_->info.id, o);
  }
  current_.reset();
  start_next(ctx);
  report_status(ctx);
}

void Robot::watch_idle_battery(Context& ctx) {
  // Standing idle drains the battery too: look again when it would cross battery_low.
  if (mode_ != Mode::idle || class_->energy_idle <= 0) return;
  const double seconds =
      (driver_->battery() - env_.sim->battery_low * class_->battery_capacity) / class_->energy_idle;
  if (now_s(ctx) + seconds > env_.sim->horizon()) return;  // not before the run ends (LoRR: 1e12 J)
  schedule_step(ctx, static_cast<std::uint64_t>(
                         std::ceil(std::max(seconds, 0.0) / env_.world->tick_seconds())) +
                         1);
}

void Robot::go_charge(Context& ctx, CellIndex except) {
  const CellIndex charger =
      env_.world->free_charger(driver_->position(), class_->aerial, except, 16,
                               env_.sim->charger_crowd_limit, env_.sim->charger_crowd_radius, id_);
  if (charger == mapping::invalid_cell) {
    mode_ = Mode::idle;
    return;
  }
  took_booked_charger_ = env_.world->booked_by_other(charger, class_->aerial, id_);
  if (mode_ != Mode::to_charger) ++env_.world->robot_record(id_).charging_trips;  // a re-choice is the same trip
  env_.world->record({now_s(ctx), static_cast<std::uint8_t>(EventKind::charge), id_, charger, battery_fraction(),
                      ctx.self_logical()});
  start_leg(ctx, charger, Mode::to_charger);
}

void Robot::die(Context& ctx) {
  mode_ = Mode::dead;
  RobotRecord& rec = env_.world->robot_record(id_);
  rec.activity = RobotActivity::dead;
  rec.depleted = true;
  rec.depleted_at = now_s(ctx);
  rec.battery = 0;
  env_.world->record({now_s(ctx), static_cast<std::uint8_t>(EventKind::flat), id_,
                      driver_->position(), 0, ctx.self_logical()});
  // The body stays where it is and keeps its cell: an obstacle until removed. What it had
  // asked for ahead is given back.
  if (reserving()) {
    path_.resize(path_pos_ + 1);
    release_claims(ctx, false);
    unblock(ctx);
  }
  report_status(ctx);
  // Staff will swap the battery (sim.rescue_after): a fresh actor takes the body then, as
  // after a crash, and this one must not answer for it meanwhile.
  if (env_.sim->rescue_after > 0) ctx.stop();
}

void Robot::report_status(Context& ctx) {
  if (!env_.dispatcher) return;
  RobotStatus s;
  s.robot = id_;
  s.available_at = available_at();
  s.battery = static_cast<float>(battery_fraction());
  s.queued = static_cast<std::uint32_t>(queued());
  s.can_take = can_take_more();
  ctx.send(env_.dispatcher, s);
}

// ---- Phase 2: reservations ---------------------------------------------------------------

bool Robot::reserving() const { return env_.reservation != nullptr && env_.reservation->enabled; }

ActorRef Robot::cell_ref(CellIndex c) const { return env_.world->cell_ref(c, class_->aerial); }

std::uint64_t Robot::send_stamp() { return ++lamport_; }  // Lamport: increment on send

void Robot::receive_stamp(std::uint64_t l) { lamport_ = std::max(lamport_, l) + 1; }  // on receive

CycleMember Robot::member() const {
  CycleMember m{id_, block_epoch_, priority(), driver_->position(), path_[path_pos_ + 1], free_neighbours()};
  for (std::size_t i = path_pos_ + 2; i < path_.size() && m.route_length < CycleMember::max_route; ++i) m.route[m.route_length++] = path_[i];
  return m;
}

std::uint32_t Robot::free_neighbours() const {
  const mapping::GridMap& m = class_->aerial ? env_.world->air_map() : env_.world->map();
  std::array<CellIndex, 4> nb{};
  const std::size_t n = m.neighbours(driver_->position(), nb);
  std::uint32_t free = 0;
  for (std::size_t i = 0; i < n; ++i) free += env_.world->occupied(nb[i], class_->aerial) ? 0 : 1;
  return free;
}

std::vector<Robot::Claim>::iterator Robot::find_claim(CellIndex c) {
  return std::find_if(claims_.begin(), claims_.end(), [&](const Claim& k) { return k.cell == c; });
}

bool Robot::is_next(CellIndex c) const { return path_pos_ + 1 < path_.size() && path_[path_pos_ + 1] == c; }

bool Robot::holds(CellIndex c) const {
  if (c == driver_->position()) return true;
  return std::any_of(claims_.begin(), claims_.end(), [&](const Claim& k) { return k.cell == c && k.granted; });
}

void Robot::reserve_ahead(Context& ctx) {
  const std::uint32_t w = env_.reservation->window;
  const std::size_t last = w == 0 ? path_.size() - 1 : std::min(path_.size() - 1, path_pos_ + w);
  // In path order, one request outstanding at a time: a robot that waits for a cell holds
  // none beyond it. (Holding cells ahead while waiting lets two robots each hold what the
  // other needs next: a cycle made by the window alone, and one no yield can undo when the
  // victim is boxed in.)
  for (std::size_t i = path_pos_ + 1; i <= last; ++i) {
    const CellIndex cell = path_[i];
    const auto held = find_claim(cell);
    if (held != claims_.end()) {
      if (!held->granted) return;  // wait for it before asking for the next
      continue;
    }
    const std::uint32_t ticket = next_ticket_++;
    const std::uint64_t l = send_stamp();
    Claim c{};
    c.cell = cell;
    c.ticket = ticket;
    c.to = cell_ref(cell);
    c.lamport = l;
    c.sent = now_s(ctx);
    claims_.push_back(c);
    radio(ctx, cell_ref(cell), Reserve{id_, cell, l, priority(), ticket}, cell);
    arm_retry(ctx);
    env_.world->count_reservation();
    return;
  }
}

void Robot::release_claims(Context& ctx, bool keep_path_cells) {
  // Keep the claims on the new path ahead (in path order); give the others back.
  std::vector<Claim> kept;
  const std::uint32_t w = env_.reservation->window;
  const std::size_t last = w == 0 ? path_.size() - 1 : std::min(path_.size() - 1, path_pos_ + w);
  if (keep_path_cells) {
    for (std::size_t i = path_pos_ + 1; i <= last && i < path_.size(); ++i)
      for (const Claim& k : claims_)
        if (k.cell == path_[i]) kept.push_back(k);
  }
  for (const Claim& k : claims_) {
    const bool keep = std::any_of(kept.begin(), kept.end(), [&](const Claim& c) { return c.ticket == k.ticket; });
    if (!keep) send_release(ctx, k.cell, k.ticket);
  }
  claims_ = std::move(kept);
}

void Robot::on(Context& ctx, const Granted& g) {
  receive_stamp(g.lamport);
  if (g.cell == driver_->position() && g.ticket == current_ticket_) {  // our own cell again
    body_reserve_pending_ = false;
    return;
  }
  auto it = std::find_if(claims_.begin(), claims_.end(),
                         [&](const Claim& k) { return k.cell == g.cell && k.ticket == g.ticket; });
  if (it == claims_.end()) {
    // A grant we no longer want (we re-planned, or yielded): hand it straight back, or the
    // cell would stay held by nobody's body.
    send_release(ctx, g.cell, g.ticket);
    return;
  }
  learn_body(g.cell, false);
  it->granted = true;
  it->replied = true;
  it->holder = id_;
  const CellIndex cell = g.cell;  // reserve_ahead may grow claims_ and so move `it`
  if (!backing_off_) reserve_ahead(ctx);  // the next cell of the window
  if (is_next(cell)) {
    unblock(ctx);
    if (!backing_off_) schedule_step(ctx, 1);
  }
}

void Robot::on(Context& ctx, const Waiting& w) {
  receive_stamp(w.lamport);
  const bool body = w.holder_failed && w.holder != id_;
  const bool news = learn_body(w.cell, body);
  auto it = std::find_if(claims_.begin(), claims_.end(),
                         [&](const Claim& k) { return k.cell == w.cell && k.ticket == w.ticket; });
  if (it == claims_.end() || it->granted) return;
  it->holder = w.holder;
  it->replied = true;
  if (body && w.cell == leg_target_) {
    // A body on our pickup or drop: nobody can do this job while it is there (as on a yes
    // to a BodyQuery, which this answers sooner, and without the robot being in sight).
    if (current_ && (mode_ == Mode::to_pickup || mode_ == Mode::to_drop)) {
      give_up_blocked_job(ctx);
      return;
    }
    if (mode_ == Mode::to_charger) {
      go_charge(ctx, leg_target_);  // a body on our charger: another one
      return;
    }
  }
  // A body on the way ahead: plan round it now (and round every body we know of), rather
  // than wait for a livelock window to find it, and forget it again ten windows later.
  if (news && w.cell != leg_target_ && !backing_off_ &&
      (going(mode_) || mode_ == Mode::making_way)) {
    start_leg(ctx, leg_target_, mode_);
    return;
  }
  if (is_next(it->cell) && w.holder != no_robot && w.holder != id_) block_on(ctx, w.holder);
}

bool Robot::learn_body(CellIndex cell, bool body) {
  const auto it = std::find(body_cells_.begin(), body_cells_.end(), cell);
  if (!body) {
    if (it != body_cells_.end()) body_cells_.erase(it);
    return false;
  }
  if (it != body_cells_.end()) return false;
  if (body_cells_.size() >= max_body_cells) body_cells_.erase(body_cells_.begin());
  body_cells_.push_back(cell);
  return true;
}

bool Robot::knows_body(CellIndex c) const {
  return std::find(body_cells_.begin(), body_cells_.end(), c) != body_cells_.end();
}

void Robot::block_on(Context& ctx, RobotId holder) {
  if (blocked_ && holder == blocker_) return;
  if (!blocked_) {
    blocked_since_ = now_tick(ctx);
    blocked_since_s_ = now_s(ctx);
  }
  blocked_ = true;
  blocker_ = holder;
  env_.world->robot_record(id_).blocked_on = holder;
  ++block_epoch_;  // a new wait-for edge: probes of the old one are void
  probed_ = false;
  asked_way_ = false;
  rerouted_ = false;
}

void Robot::unblock(Context& ctx) {
  if (!blocked_) return;
  record_wait_end(ctx);
  blocked_ = false;
  blocker_ = no_robot;
  env_.world->robot_record(id_).blocked_on = no_robot;
  ++block_epoch_;
}

void Robot::record_wait_end(Context& ctx) {
  RobotRecord& rec = env_.world->robot_record(id_);
  const double waited = now_s(ctx) - blocked_since_s_;
  rec.seconds_waiting += waited;
  rec.longest_wait = std::max(rec.longest_wait, waited);
}

void Robot::while_blocked(Context& ctx, std::uint64_t tick) {
  const ReservationParams& p = *env_.reservation;
  if (!p.deadlock_handling) return;  // the comparison run: wait forever if need be
  const std::uint64_t waited = blocked_ ? tick - blocked_since_ : 0;
  // Two robots meeting head-on would both change lanes on the same tick and meet again (a
  // corridor dance, forever): the one of higher id re-plans first; the other waits until
  // deadlock detection (probe_delay) has had its turn, in case the first found no way round.
  const std::uint64_t reroute_after = id_ < blocker_ ? 2 * std::uint64_t{p.probe_delay} + 2 : 2;
  if (rerouted_since_ != goal_since_) {  // a step closer since the last reroute: a fresh allowance
    rerouted_since_ = goal_since_;
    reroutes_ = 0;
  }
  if (p.reroute && blocked_ && blocker_ != no_robot && !rerouted_ && reroutes_ < max_reroutes &&
      waited >= reroute_after && mode_ != Mode::making_way) {
    // Congestion: plan again around the robots we sense before anything else; in two-lane
    // aisles this takes the other lane instead of queueing or forming a cycle. Once per
    // wait, and at most max_reroutes times until we come a step closer to the goal: between
    // two ways both held by robots, each reroute can turn us round (we sense other robots
    // from each end), every step starts a new wait, and we would turn back and forth
    // without ever waiting long enough to push.
    rerouted_ = true;
    ++reroutes_;
    const CellIndex before = path_[path_pos_ + 1];
    const std::uint32_t epoch = block_epoch_;
    const std::uint64_t since = blocked_since_;
    const double since_s = blocked_since_s_;
    start_leg(ctx, leg_target_, mode_, true);
    if (path_.size() > 1 && path_[path_pos_ + 1] != before) return;  // a way round: take it
    // Same next cell: still waiting on the same robot; keep the episode as it was.
    if (!blocked_) {
      blocked_ = true;
      blocker_ = claims_.empty() ? blocker_ : claims_.front().holder;
      block_epoch_ = epoch;
      blocked_since_ = since;
      blocked_since_s_ = since_s;
    }
  }
  if (blocked_ && blocker_ != no_robot) {
    if (waited >= p.make_way_delay && (!asked_way_ || waited % (2 * p.make_way_delay) == 0)) {
      // The holder may be idle or waiting in our way: ask it to step aside; it gives way if
      // our priority is higher (or it has nothing to do), else it leaves by itself.
      radio(ctx, env_.world->robot_ref(blocker_), make_way_request(effective_priority(tick)), env_.world->position(blocker_));
      asked_way_ = true;
    }
    if (waited >= p.probe_delay && (!probed_ || waited % (2 * p.probe_delay) == 0)) {
      Probe probe;
      probe.length = 1;
      probe.path[0] = member();
      radio(ctx, env_.world->robot_ref(blocker_), probe, env_.world->position(blocker_));
      env_.world->count_probe();
      probed_ = true;
    }
  }
  // Livelock: no progress for K ticks while wanting to move. Report it (the edge server
  // may give our task to another robot), step aside if we can, and plan again around the
  // cell that blocks us after a backoff. Again every K ticks while it lasts (what blocks us
  // may be a body that will never move: a robot out of battery, or crashed).
  // Moving without coming closer counts too, over a longer window: pushed back and forth.
  if (tick - last_progress_ >= p.stuck_ticks || (going(mode_) && leg_target_ == goal_ && tick - goal_since_ >= 2 * std::uint64_t{p.stuck_ticks})) {
    goal_since_ = tick;
    env_.world->count_livelock();
    watch_destination(ctx, tick);
    if (current_ && current_->task && mode_ == Mode::to_pickup) {
      DeadlockReport r{id_, current_->info, current_->task, 0};
      radio(ctx, env_.world->edge_ref(driver_->position()), r, env_.world->edge_cell(driver_->position()));
    }
    last_progress_ = tick;
    const CellIndex blocked_cell = path_[path_pos_ + 1];
    const bool stopped_here_before = remembers_stuck(blocked_cell) > tick;
    remember_stuck(blocked_cell, tick);
    if (mode_ == Mode::to_charger) {
      // That charger is taken (another robot stands on it, or has booked it), or a second
      // livelock at the same cell: pick another free one. Not at the first livelock on the
      // way to a charger that waits for us: the way is jammed, and going on to the next
      // charger through the jam costs energy that waiting does not (at 30% of the free
      // cells, robots went from charger to charger along the edge until they ran flat).
      const RobotId on = env_.world->occupant(leg_target_, class_->aerial);
      if ((on != no_robot && on != id_) ||
          env_.world->charger_taker(leg_target_, class_->aerial) != id_ || stopped_here_before) {
        go_charge(ctx, leg_target_);
        return;
      }
    }
    const Mode moving = mode_;
    const CellIndex target = leg_target_;
    if (moving != Mode::making_way) {
      resume_ = moving;
      resume_target_ = target;
      backoff_after_aside_ = env_.reservation->gamma / std::max(0.05f, priority());
      const CellIndex avoid[1] = {blocked_cell};
      if (step_aside(ctx, avoid, mapping::invalid_cell, true)) {
        avoid_.assign(1, blocked_cell);
        return;
      }
      backoff_after_aside_ = 0;
      mode_ = moving;
      leg_target_ = target;
    }
    avoid_.assign(1, blocked_cell);
    start_leg(ctx, leg_target_, mode_);
  }
}

// ---- Phase 2: deadlocks --------------------------------------------------------------

void Robot::on(Context& ctx, const Probe& p) {
  if (p.length == 0) return;

  const bool initiator = p.path[0].robot == id_;
  if (initiator) {
    if (!blocked_ || p.path[0].epoch != block_epoch_) return;  // we moved on: void
    if (!p.verify) {
      // The probe came back: a cycle, if every member is still blocked as it was. Check.
      Probe v = p;
      v.verify = true;
      radio(ctx, env_.world->robot_ref(blocker_), v, env_.world->position(blocker_));
      env_.world->count_probe();
      return;
    }
    // Verified: every edge of the cycle existed at once. Whoever confirms it asks the
    // lowest-priority member (ties: the higher id) to yield; several members may confirm the
    // same cycle, and the victim acts on the first request only, and counts the deadlock.
    const std::uint32_t n = std::min<std::uint32_t>(p.length, max_probe_path);
    auto above = [](const CycleMember& a, const CycleMember& b) {
      return a.priority != b.priority ? a.priority > b.priority : a.robot < b.robot;
    };
    // The victim: the lowest-priority member that can step aside (a free neighbour), else
    // the lowest-priority member.
    const CycleMember* victim = nullptr;
    for (std::uint32_t i = 0; i < n; ++i)
      if (p.path[i].free_neighbours > 0 && (victim == nullptr || above(*victim, p.path[i]))) victim = &p.path[i];
    if (victim == nullptr) victim = std::max_element(p.path, p.path + n, above);
    const bool long_cycle = p.length > env_.reservation->delta;
    if (current_) current_->met_deadlock = true;
    Yield y;
    y.from = id_;
    y.epoch = victim->epoch;
    y.to_edge_server = long_cycle;
    y.length = n;
    for (std::uint32_t i = 0; i < n; ++i) {
      y.avoid[i] = p.path[i].cell;
      y.wanted[i] = p.path[i].wants;
      y.members[i] = p.path[i].robot;
      if (&p.path[i] == victim) continue;  // its own way ahead is what it plans again
      for (std::uint32_t k = 0; k < p.path[i].route_length && y.route_count < Yield::max_route; ++k)
        y.route[y.route_count++] = p.path[i].route[k];
    }
    radio(ctx, env_.world->robot_ref(victim->robot), y, env_.world->position(victim->robot));
    return;
  }
  if (!blocked_ || blocker_ == no_robot) return;  // not waiting: no cycle through us
  const std::uint32_t n = std::min<std::uint32_t>(p.length, max_probe_path);
  if (p.verify) {
    // Forward only if we are still blocked in the epoch we recorded, on the same robot.
    std::uint32_t i = 1;
    while (i < n && p.path[i].robot != id_) ++i;
    if (i == n || p.path[i].epoch != block_epoch_) return;
    const RobotId next = i + 1 < n ? p.path[i + 1].robot : p.path[0].robot;
    if (next != blocker_) return;
    radio(ctx, env_.world->robot_ref(blocker_), p, env_.world->position(blocker_));
    env_.world->count_probe();
    return;
  }
  for (std::uint32_t i = 1; i < n; ++i)
    if (p.path[i].robot == id_) return;  // a cycle not through the initiator: ours will find it
  // Full: past max_probe_path members a revisit can no longer be seen, and a probe from a
  // robot outside a longer cycle would go round it for ever. Such a cycle is never verified
  // anyway (the livelock rule handles it).
  if (p.length >= max_probe_path) return;
  Probe q = p;
  if (q.length < max_probe_path)
    q.path[q.length] = member();
  ++q.length;
  radio(ctx, env_.world->robot_ref(blocker_), q, env_.world->position(blocker_));
  env_.world->count_probe();
}

void Robot::on(Context& ctx, const Yield& y) {
  // One yield per blocking episode: a second confirmation of the same cycle, or one that
  // arrives after we moved on, changes nothing.
  if (backing_off_ || mode_ == Mode::dead || !blocked_ || y.epoch != block_epoch_) return;
  env_.world->count_deadlock(y.to_edge_server);
  const std::uint32_t n = std::min<std::uint32_t>(y.length, max_probe_path);
  std::vector<CellIndex> cycle_cells;
  bool my_cell_wanted = false;
  for (std::uint32_t i = 0; i < n; ++i) {
    if (y.avoid[i] != driver_->position()) cycle_cells.push_back(y.avoid[i]);
    if (y.wanted[i] == driver_->position()) my_cell_wanted = true;
    if (y.wanted[i] != driver_->position()) cycle_cells.push_back(y.wanted[i]);
  }
  for (std::uint32_t k = 0; k < std::min<std::uint32_t>(y.route_count, Yield::max_route); ++k)
    if (y.route[k] != driver_->position()) cycle_cells.push_back(y.route[k]);
  yielded_to_.clear();
  yielded_seen_.clear();
  for (std::uint32_t i = 0; i < n; ++i)
    if (y.members[i] != id_) {
      yielded_to_.push_back(y.members[i]);
      yielded_seen_.push_back(y.avoid[i]);  // where it stood in the cycle
    }
  extra_waits_ = 0;
  if (!current_ || mode_ == Mode::making_way || mode_ == Mode::idle) {
    // Nothing to resume: step out of the cycle at once rather than wait in it. (On the way
    // to a charger there is a leg to resume: before its target was kept here, the robot went
    // on to the target of an older leg, a drop say, and charged there, or ran dry on it.)
    if (mode_ != Mode::making_way) {
      resume_ = mode_;
      resume_target_ = leg_target_;
    }
    if (!step_aside(ctx, cycle_cells, mapping::invalid_cell)) schedule_step(ctx, 1);
    return;
  }
  current_->met_deadlock = true;
  // A long cycle: hand the task to the edge server (Eq. 13), unless it is on board already.
  if (y.to_edge_server && current_->task && mode_ == Mode::to_pickup)
    radio(ctx, env_.world->edge_ref(driver_->position()), DeadlockReport{id_, current_->info, current_->task, y.length},
          env_.world->edge_cell(driver_->position()));
  // Give back everything ahead. If the cycle waits for the very cell we stand on (robots
  // meeting head on), step aside out of it first, and back off there.
  const Mode moving = mode_;
  const CellIndex target = leg_target_;
  path_.resize(path_pos_ + 1);
  release_claims(ctx, false);
  unblock(ctx);
  const double seconds = env_.reservation->gamma / std::max(0.05f, priority());
  if (my_cell_wanted && going(moving)) {
    resume_ = moving;
    resume_target_ = target;
    backoff_after_aside_ = seconds;
    if (step_aside(ctx, cycle_cells, mapping::invalid_cell)) {
      avoid_ = std::move(cycle_cells);
      return;
    }
    backoff_after_aside_ = 0;
    mode_ = moving;
    leg_target_ = target;
  }
  avoid_ = std::move(cycle_cells);
  backing_off_ = true;
  ctx.schedule(std::chrono::nanoseconds(static_cast<std::int64_t>(seconds * 1e9)), BackoffOver{++backoff_epoch_});
}

void Robot::on(Context& ctx, const BackoffOver& b) {
  if (b.epoch != backoff_epoch_ || !backing_off_) return;
  backing_off_ = false;
  if (going(mode_) || mode_ == Mode::making_way) {
    const std::vector<CellIndex> avoid = avoid_;
    start_leg(ctx, leg_target_, mode_);
    // Someone we yielded to is one step from our way out: it has not passed yet. Stay in
    // the refuge a little longer (bounded: it may have stopped there for good).
    if (path_.size() > 1 && extra_waits_ < max_extra_waits && yielded_to_near(path_[1])) {
      ++extra_waits_;
      avoid_ = avoid;
      path_.resize(path_pos_ + 1);
      release_claims(ctx, false);
      unblock(ctx);
      backing_off_ = true;
      ctx.schedule(std::chrono::nanoseconds(static_cast<std::int64_t>(env_.world->tick_seconds() * 1e9)),
                   BackoffOver{++backoff_epoch_});
      return;
    }
    // No way round: the first step would go back into the cycle. Step aside instead.
    if (path_.size() > 1 && std::find(avoid.begin(), avoid.end(), path_[1]) != avoid.end()) {
      if (mode_ != Mode::making_way) {
        resume_ = mode_;
        resume_target_ = leg_target_;
      }
      step_aside(ctx, avoid, path_[1]);
    }
  } else if (mode_ == Mode::idle && !current_) {
    start_next(ctx);
  }
}

void Robot::watch_destination(Context& ctx, std::uint64_t tick) {
  // Only the failure detector can tell a body from a robot that is merely boxed in.
  if (!current_ || (mode_ != Mode::to_pickup && mode_ != Mode::to_drop) || env_.faults == nullptr ||
      !env_.faults->heartbeats)
    return;
  const RobotId occupant = env_.world->occupant(leg_target_, class_->aerial);
  if (env_.world->map().manhattan(driver_->position(), leg_target_) > body_sight || occupant == no_robot ||
      occupant == id_) {
    watched_target_ = mapping::invalid_cell;
    return;
  }
  if (watched_target_ != leg_target_ || target_occupant_ != occupant) {
    watched_target_ = leg_target_;
    target_occupant_ = occupant;
    target_occupied_since_ = tick;
    return;
  }
  if (tick - target_occupied_since_ >= std::uint64_t{blocked_windows} * env_.reservation->stuck_ticks)
    radio(ctx, env_.world->monitor_ref(occupant), BodyQuery{occupant, id_, current_->info.id},
          env_.world->zone_center(env_.world->home_zone(occupant)));
}

void Robot::on(Context& ctx, const BodyReply& r) {
  // Still on that job (maybe stepping aside on the way), and the failed robot still on its
  // pickup or drop?
  const Mode leg = leg_mode();
  if (!r.failed || !current_ || current_->info.id != r.task || (leg != Mode::to_pickup && leg != Mode::to_drop) ||
      watched_target_ == mapping::invalid_cell || env_.world->occupant(watched_target_, class_->aerial) != r.robot)
    return;
  give_up_blocked_job(ctx);
}

void Robot::give_up_blocked_job(Context& ctx) {
  // Nobody can do this job while the body is there: the task expires (Task, GiveBack). A
  // load on board is set down here for the site to collect; then the next job.
  if (current_->task)
    send_to_task(ctx, current_->task, current_->info.pickup, current_->info.id, GiveBack{current_->info.id, id_, true});
  current_.reset();
  load_kg_ = 0;
  charge_then_drop_ = false;
  env_.world->robot_record(id_).carrying = no_task;
  watched_target_ = mapping::invalid_cell;
  resume_ = Mode::idle;
  abandon_leg(ctx);
}

void Robot::remember(CellMemory& memory, CellIndex cell, std::uint64_t tick) {
  auto known = std::find_if(memory.begin(), memory.end(), [&](const auto& s) { return s.first == cell; });
  if (known == memory.end()) {
    if (memory.size() >= max_stuck_cells) memory.erase(memory.begin());
    memory.emplace_back(cell, 0);
    known = memory.end() - 1;
  }
  known->second = tick + stuck_memory * std::uint64_t{env_.reservation->stuck_ticks};
}

std::uint64_t Robot::recall(const CellMemory& memory, CellIndex c) {
  for (const auto& [cell, until] : memory)
    if (cell == c) return until;
  return 0;
}

void Robot::remember_stuck(CellIndex cell, std::uint64_t tick) { remember(stuck_cells_, cell, tick); }
std::uint64_t Robot::remembers_stuck(CellIndex c) const { return recall(stuck_cells_, c); }
std::uint64_t Robot::remembers_silent(CellIndex c) const { return recall(silent_cells_, c); }

bool Robot::yielded_to_near(CellIndex exit) {
  const mapping::GridMap& m = env_.world->map();
  const mapping::Cell e = m.cell(exit);
  bool near = false;
  for (std::size_t i = 0; i < yielded_to_.size(); ++i) {
    const CellIndex now = env_.world->position(yielded_to_[i]);
    const mapping::Cell at = m.cell(now);
    // One that has not moved since the last look has stopped (at its goal, or waiting on
    // something else): it is not passing through, so do not wait for it.
    if (now != yielded_seen_[i] && std::abs(at.row - e.row) + std::abs(at.col - e.col) <= 1) near = true;
    yielded_seen_[i] = now;
  }
  return near;
}

bool Robot::step_aside(Context& ctx, std::span<const CellIndex> avoid, CellIndex also_avoid, bool shuffle) {
  // A refuge: the nearest cell, within a few steps, that nobody stands in (local sensing)
  // and that is off the cells to avoid (the others' routes); plain floor before stations.
  // The way there may run along the avoided cells (ahead of whoever wants them) but never
  // through an occupied cell or `also_avoid` (the requester's cell).
  const mapping::GridMap& m = class_->aerial ? env_.world->air_map() : env_.world->map();
  const CellIndex start = driver_->position();
  auto avoided = [&](CellIndex c) { return c == also_avoid || std::find(avoid.begin(), avoid.end(), c) != avoid.end(); };
  constexpr std::size_t max_nodes = 64;
  constexpr std::uint32_t max_depth = 12;
  thread_local std::vector<std::pair<CellIndex, std::uint32_t>> nodes;  // (cell, parent index)
  nodes.clear();
  nodes.emplace_back(start, 0);
  std::size_t best = 0;
  int best_score = -1;
  std::vector<std::uint32_t> depth{0};
  for (std::size_t head = 0; head < nodes.size() && nodes.size() < max_nodes; ++head) {
    if (depth[head] >= max_depth) continue;
    std::array<CellIndex, 4> nb{};
    std::size_t n = m.neighbours(nodes[head].first, nb);
    if (shuffle && n > 1) {
      SplitMix64 rng = ctx.rng();
      for (std::size_t i = n; i > 1; --i) std::swap(nb[i - 1], nb[rng.below(i)]);
    }
    for (std::size_t i = 0; i < n; ++i) {
      const CellIndex c = nb[i];
      if (c == also_avoid || env_.world->occupied(c, class_->aerial)) continue;
      if (std::any_of(nodes.begin(), nodes.end(), [&](const auto& x) { return x.first == c; })) continue;
      nodes.emplace_back(c, static_cast<std::uint32_t>(head));
      depth.push_back(depth[head] + 1);
      if (!avoided(c)) {
        const int score = m.terrain(c) == mapping::Terrain::free ? 1 : 0;
        if (score > best_score) {
          best = nodes.size() - 1;
          best_score = score;
        }
      }
    }
    if (best_score == 1) break;  // nearest plain refuge found
  }
  if (best_score < 0) return false;
  planning::GridPath way;
  for (std::size_t k = best; k != 0; k = nodes[k].second) way.push_back(nodes[k].first);
  way.push_back(start);
  std::reverse(way.begin(), way.end());
  env_.world->count_make_way();
  release_claims(ctx, false);
  unblock(ctx);
  mode_ = Mode::making_way;
  leg_target_ = way.back();
  path_ = std::move(way);
  path_pos_ = 0;
  last_progress_ = now_tick(ctx);
  env_.world->robot_record(id_).activity = RobotActivity::moving;
  reserve_ahead(ctx);
  schedule_step(ctx, 1);
  return true;
}

CellIndex Robot::way_to_room(CellIndex behind, std::uint64_t tick, std::span<const CellIndex> not_room) const {
  const mapping::GridMap& m = class_->aerial ? env_.world->air_map() : env_.world->map();
  const CellIndex start = driver_->position();
  constexpr std::size_t max_nodes = 96;
  thread_local std::vector<std::pair<CellIndex, std::uint32_t>> nodes;  // (cell, parent index)
  nodes.clear();
  nodes.emplace_back(start, 0);
  for (std::size_t head = 0; head < nodes.size() && nodes.size() < max_nodes; ++head) {
    std::array<CellIndex, 4> nb{};
    const std::size_t n = m.neighbours(nodes[head].first, nb);
    for (std::size_t i = 0; i < n; ++i) {
      const CellIndex c = nb[i];
      if (c == behind || std::any_of(nodes.begin(), nodes.end(), [&](const auto& x) { return x.first == c; })) continue;
      if (std::find(not_room.begin(), not_room.end(), c) != not_room.end()) continue;
      if (remembers_silent(c) > tick) continue;  // a body that did not move when pushed
      nodes.emplace_back(c, static_cast<std::uint32_t>(head));
      if (env_.world->occupied(c, class_->aerial)) continue;  // a robot: go on through it
      // Room: walk back to the first step.
      std::size_t k = nodes.size() - 1;
      while (nodes[k].second != 0) k = nodes[k].second;
      return head == 0 ? mapping::invalid_cell : nodes[k].first;
    }
  }
  return mapping::invalid_cell;
}

CellIndex Robot::parking_cell(CellIndex wall, std::uint32_t min_charger_distance) const {
  const mapping::GridMap& m = class_->aerial ? env_.world->air_map() : env_.world->map();
  const CellIndex start = driver_->position();
  const std::size_t max_nodes = min_charger_distance > 0 ? 1024 : 256;
  thread_local std::vector<CellIndex> seen;
  seen.assign(1, start);
  for (std::size_t head = 0; head < seen.size() && seen.size() < max_nodes; ++head) {
    std::array<CellIndex, 4> nb{};
    const std::size_t n = m.neighbours(seen[head], nb);
    for (std::size_t i = 0; i < n; ++i) {
      const CellIndex c = nb[i];
      if (c == wall || std::find(seen.begin(), seen.end(), c) != seen.end()) continue;
      seen.push_back(c);
      if (m.terrain(c) == mapping::Terrain::free && !env_.world->occupied(c, class_->aerial) &&
          (min_charger_distance == 0 || env_.world->charger_distance(c, class_->aerial) >= min_charger_distance))
        return c;
    }
  }
  return min_charger_distance > 0 ? parking_cell(wall, 0) : mapping::invalid_cell;
}

void Robot::leave_station(Context& ctx) {
  // Nothing to do: do not wait on a station (others need it, and a station at a dead end
  // would box us in behind the next robot that comes for it). Park on plain floor.
  const mapping::Terrain here = (class_->aerial ? env_.world->air_map() : env_.world->map()).terrain(driver_->position());
  if (!reserving() || here == mapping::Terrain::free) return;
  // Not back through a robot we have just made way for: it is coming this way and would
  // meet us head on (it yields, we follow, it pushes us back here: a livelock on a one-wide
  // ring). With no other way, wait to be pushed on, and look again when that is over.
  const std::uint64_t tick = now_tick(ctx);
  const CellIndex wall =
      made_way_for_ != no_robot && tick <= made_way_until_ ? env_.world->position(made_way_for_) : mapping::invalid_cell;
  // Off a charger: park clear of the chargers' lane, or the robots that charged fill it
  // and those that come to charge must push through them (some run dry on the way).
  const CellIndex spot =
      parking_cell(wall, here == mapping::Terrain::charger ? env_.sim->charger_clearance : 0);
  if (spot != mapping::invalid_cell) {
    if (wall != mapping::invalid_cell) avoid_.assign(1, wall);
    park(ctx, spot);
  } else if (wall != mapping::invalid_cell) {
    schedule_step(ctx, made_way_until_ + 1 - tick);
  }
}

void Robot::park(Context& ctx, CellIndex cell) {
  resume_ = Mode::idle;
  backoff_after_aside_ = 0;
  env_.world->count_make_way();
  start_leg(ctx, cell, Mode::making_way);
}

MakeWay Robot::make_way_request(float priority) const {
  MakeWay m;
  m.from = id_;
  m.priority = priority;
  m.from_cell = driver_->position();
  for (std::size_t i = path_pos_ + 1; i < path_.size() && m.avoid_count < 8; ++i) m.avoid[m.avoid_count++] = path_[i];
  return m;
}

void Robot::on(Context& ctx, const MakeWay& m) {
  if (mode_ == Mode::dead || m.from == id_) return;
  // Backing off after a yield, in the way of a robot we yielded to: the refuge was on its
  // route after all; move on out of it (and back off again there).
  const bool refuge_in_the_way =
      backing_off_ && std::find(yielded_to_.begin(), yielded_to_.end(), m.from) != yielded_to_.end();
  if (backing_off_ && !refuge_in_the_way) return;
  if (refuge_in_the_way) {
    backing_off_ = false;
    ++backoff_epoch_;  // cancels the pending BackoffOver
    backoff_after_aside_ = env_.world->tick_seconds();
  }
  const std::uint64_t tick = now_tick(ctx);
  const CellIndex* const way_end = m.avoid + std::min<std::uint32_t>(m.avoid_count, 8);  // the requester's way
  // The first cell of the requester's way that we stand on or hold (holds: our own cell too).
  const CellIndex* const ours = std::find_if(m.avoid, way_end, [&](CellIndex c) { return holds(c); });
  // Sent before we moved (or re-tried after): we neither stand on nor hold any cell of the
  // requester's way any more. Stepping aside now could only take us back into it.
  if (m.avoid_count > 0 && !refuge_in_the_way && ours == way_end) return;
  const bool idle = mode_ == Mode::idle && !current_ && queue_.empty();
  const bool moving = going(mode_);
  // Tell the pusher we are doing our part: stepping aside, passing the push on, or on our
  // way (we leave by ourselves). A body, a robot that stays put on purpose (handling,
  // charging), or one boxed in with nobody to pass the push to says nothing, and after
  // relay_patience pushes the pusher goes round it.
  const auto heard = [&] { radio(ctx, env_.world->robot_ref(m.from), MakeWayHeard{id_}, m.from_cell); };
  // Waiting in a queue for the very cell the requester needs after ours: stepping aside
  // would not let the requester pass (it would wait for that cell next, and the two of us
  // would take turns at the head of the queue, pushing each other back for ever). Pass the
  // push on to the robot that stands in that cell (priority inheritance, as in PIBT), or,
  // if nobody does, wait: our way is clearing.
  if (moving && blocked_ && !refuge_in_the_way && path_pos_ + 1 < path_.size()) {
    const CellIndex next = path_[path_pos_ + 1];
    const RobotId ahead = env_.world->occupant(next, class_->aerial);
    if (ahead != m.from && std::find(m.avoid, way_end, next) != way_end && remembers_silent(next) <= tick) {
      if (ahead != no_robot && ahead != id_ && m.hops < max_make_way_hops && tick >= forwarded_tick_ + 2) {
        MakeWay pass = make_way_request(std::max(m.priority, effective_priority(tick)));
        pass.hops = m.hops + 1;
        radio(ctx, env_.world->robot_ref(ahead), pass, next);
        forwarded_tick_ = tick;
      }
      heard();
      return;
    }
  }
  // A busy robot that is on its way leaves by itself; one that waits, and ranks below the
  // request, gives way (priority inheritance); handling and charging robots stay.
  if (!idle && !refuge_in_the_way && !(moving && blocked_ && m.priority > effective_priority(tick)) &&
      mode_ != Mode::making_way) {
    if (moving && (!blocked_ || tick - blocked_since_ < env_.reservation->stuck_ticks)) heard();  // not stuck
    return;
  }
  if (mode_ == Mode::making_way && !blocked_) {  // already stepping aside
    heard();
    return;
  }
  made_way_for_ = m.from;
  made_way_until_ = tick + env_.reservation->stuck_ticks;
  std::vector<CellIndex> avoid(m.avoid, way_end);
  if (moving) {
    resume_ = mode_;
    resume_target_ = leg_target_;
  } else if (mode_ != Mode::making_way) {
    resume_ = Mode::idle;
  }
  // Where to: off the requester's path if possible. If not, a neighbour with room behind it
  // off the path is asked to move (the push is passed on below, and re-tried once it has):
  // ahead along the path may be a dead end, the requester's goal itself. Failing that (a
  // corridor), ahead along it, away from the requester, pushed on until a side opens (as in
  // PIBT); never back towards the requester: a refuge between it and us would leave us in
  // its way, a cell nearer (in one corridor an idle robot did that to a loaded one until the
  // horizon).
  const std::span<const CellIndex> behind(m.avoid, ours == way_end ? m.avoid : ours);
  const bool aside = step_aside(ctx, avoid, m.from_cell);
  const CellIndex off_way = !aside && m.retries == 0 ? way_to_room(m.from_cell, tick, avoid) : mapping::invalid_cell;
  if (aside || (off_way == mapping::invalid_cell && step_aside(ctx, behind, m.from_cell))) {
    heard();
    return;
  }
  // Boxed in: pass the request on, with the same priority, to a neighbour other than the
  // requester (it inherits the priority): the one on the shortest way through the robots
  // round us to a free cell, so that a push through a crowd heads for room.
  const mapping::GridMap& map = class_->aerial ? env_.world->air_map() : env_.world->map();
  std::array<CellIndex, 4> nb{};
  std::size_t n = m.retries == 0 ? map.neighbours(driver_->position(), nb) : 0;  // a re-try only looks for room
  // A neighbour we passed a request to before and that is still there, as it was, after
  // relay_patience requests: it cannot move (out of battery, crashed, or boxed in for
  // good). Push round it instead, and plan round it (remember_stuck).
  if (relayed_to_ != no_robot && tick >= relayed_tick_ + 2) {
    if (env_.world->occupant(relayed_cell_, class_->aerial) == relayed_to_ && !relay_heard_) {
      if (++relay_failures_ >= relay_patience) {
        remember_stuck(relayed_cell_, tick);
        remember(silent_cells_, relayed_cell_, tick);
      }
    } else {
      relay_failures_ = 0;
    }
    relayed_to_ = no_robot;
  }
  const CellIndex toward = off_way != mapping::invalid_cell ? off_way
                           : n > 0                           ? way_to_room(m.from_cell, tick)
                                                             : mapping::invalid_cell;
  if (toward != mapping::invalid_cell) {
    nb[0] = toward;
    n = 1;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (nb[i] == m.from_cell || remembers_silent(nb[i]) > tick) continue;
    const RobotId occupant = env_.world->occupant(nb[i], class_->aerial);
    if (occupant == no_robot || occupant == id_ || occupant == m.from) continue;
    MakeWay pass = m;
    pass.from = id_;
    pass.from_cell = driver_->position();
    pass.avoid_count = 0;
    pass.retries = 0;
    if (++pass.hops > max_make_way_hops) break;
    radio(ctx, env_.world->robot_ref(occupant), pass, nb[i]);
    if (relayed_cell_ != nb[i]) relay_failures_ = 0;
    if (relay_failures_ == 0) heard();  // not if our own push there went unanswered: a chain ending in a body is silent
    relayed_to_ = occupant;
    relay_heard_ = false;
    relayed_cell_ = nb[i];
    relayed_tick_ = tick;
    // Once the neighbour has moved, there is room: try again, once (a push along a corridor
    // of idle robots, one step per robot per try).
    if (m.retries < max_make_way_retries) {
      MakeWay again = m;
      ++again.retries;
      ctx.schedule(std::chrono::nanoseconds(static_cast<std::int64_t>(2 * env_.world->tick_seconds() * 1e9)), again);
    }
    break;
  }
  if (moving) {  // not moved after all: carry on waiting
    mode_ = resume_;
    leg_target_ = resume_target_;
  }
  if (refuge_in_the_way) {  // and carry on backing off
    backoff_after_aside_ = 0;
    backing_off_ = true;
    ctx.schedule(std::chrono::nanoseconds(static_cast<std::int64_t>(env_.world->tick_seconds() * 1e9)),
                 BackoffOver{++backoff_epoch_});
  }
}

void Robot::on(Context&, const MakeWayHeard& h) {
  if (h.from == relayed_to_) relay_heard_ = true;
}

void Robot::on(Context& ctx, const CostQuery& q) {
  if (const auto c = reallocation_cost(q.task))
    radio(ctx, ctx.sender(), CostReply{q.task.id, id_, q.round, *c}, env_.world->edge_cell(q.task.pickup));
}

void Robot::on(Context& ctx, const Revoke& r) {
  // A resent Revoke (our answer was lost) gets the same answer.
  bool dropped = std::find(revoked_.begin(), revoked_.end(), r.task) != revoked_.end();
  if (!dropped) dropped = drop_job(ctx, r.task);
  if (dropped) {
    revoked_.push_back(r.task);
    if (revoked_.size() > 16) revoked_.erase(revoked_.begin());
  }
  radio(ctx, ctx.sender(), RevokeReply{r.task, dropped}, driver_->position());
}

bool Robot::drop_job(Context& ctx, TaskId t) {
  if (std::erase_if(queue_, [&](const Job& j) { return j.info.id == t; }) > 0) return true;
  if (!current_ || current_->info.id != t) return false;
  // Not loaded yet: on the way to the pickup, or stepping aside (or backing off) on the way.
  if (mode_ == Mode::making_way && resume_ == Mode::to_pickup) {
    current_.reset();
    resume_ = Mode::idle;  // finish stepping aside, then take the next job
    backoff_after_aside_ = 0;
    report_status(ctx);
    return true;
  }
  if (mode_ != Mode::to_pickup) return false;
  current_.reset();
  abandon_leg(ctx);
  return true;
}

void Robot::abandon_leg(Context& ctx) {
  ++backoff_epoch_;  // a pending BackoffOver is void
  path_.resize(path_pos_ + 1);
  if (reserving()) {
    release_claims(ctx, false);
    unblock(ctx);
  }
  backing_off_ = false;
  mode_ = Mode::idle;
  start_next(ctx);
  report_status(ctx);
}

}  // namespace hac::fleet
