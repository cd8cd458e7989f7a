#include "hac/fleet/robot.hpp"

#include <algorithm>
#include <cmath>

#include "hac/fleet/world.hpp"

namespace hac::fleet {

double move_energy(const RobotClass& c, double cells, double kg) {
  return cells * (c.energy_per_cell + c.energy_per_cell_per_kg * kg);
}

Robot::Robot(RobotEnv env, RobotId id, std::unique_ptr<Driver> driver)
    : env_(env), id_(id), class_(&env.world->robot_class(id)), driver_(std::move(driver)) {}

double Robot::now_s(const Context& ctx) const { return static_cast<double>(ctx.now().count()) * 1e-9; }

std::uint64_t Robot::now_tick(const Context& ctx) const {
  return static_cast<std::uint64_t>(std::floor(now_s(ctx) / env_.world->tick_seconds() + 1e-9));
}

double Robot::battery_fraction() const { return driver_->battery() / class_->battery_capacity; }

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

std::optional<double> Robot::evaluate(const TaskInfo& t, float congestion) const {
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
  s.congestion = congestion;
  return bid(*env_.auction, s, *env_.phi, id_);
}

void Robot::on(Context& ctx, const Announce& a) {
  const std::optional<double> cost = evaluate(a.task, a.congestion);
  if (!cost) return;  // cannot take it: stay silent (the task only waits for bids)
  ctx.send(ctx.sender(), Bid{a.task.id, id_, a.round, *cost});
}

void Robot::on(Context& ctx, const Award& a) {
  const std::optional<double> cost = evaluate(a.task, 0.0f);
  const bool accept = cost.has_value();
  ctx.send(ctx.sender(), AwardReply{a.task.id, id_, accept});
  if (!accept) return;
  const World& w = *env_.world;
  const bool air = class_->aerial;
  Job j;
  j.info = a.task;
  j.task = a.task_actor;
  j.cost = a.cost;
  j.energy_estimate = move_energy(*class_, w.distance(available_at(), a.task.pickup, air), 0.0) +
                      move_energy(*class_, w.distance(a.task.pickup, a.task.drop, air), a.task.payload) +
                      2 * class_->energy_per_load;
  // Queue by priority (high first), then task id: a total order, so the same run always
  // serves tasks in the same order.
  auto pos = std::find_if(queue_.begin(), queue_.end(), [&](const Job& q) {
    return q.info.priority < j.info.priority || (q.info.priority == j.info.priority && q.info.id > j.info.id);
  });
  queue_.insert(pos, j);
  env_.world->record({now_s(ctx), static_cast<std::uint8_t>(EventKind::award), a.task.id, id_, a.cost, ctx.self_logical()});
  if (mode_ == Mode::idle && !current_) start_next(ctx);
  report_status(ctx);
}

void Robot::start_next(Context& ctx) {
  if (mode_ == Mode::dead) return;
  if (queue_.empty()) {
    current_.reset();
    if (battery_fraction() < env_.sim->battery_low) {
      go_charge(ctx);
    } else {
      mode_ = Mode::idle;
      env_.world->robot_record(id_).activity = RobotActivity::idle;
    }
    return;
  }
  current_ = queue_.front();
  queue_.erase(queue_.begin());
  current_->started_energy = env_.world->robot_record(id_).energy_used;
  start_leg(ctx, current_->info.pickup, Mode::to_pickup);
}

void Robot::start_leg(Context& ctx, CellIndex target, Mode moving) {
  mode_ = moving;
  env_.world->robot_record(id_).activity = RobotActivity::moving;
  path_ = env_.world->plan(driver_->position(), target, class_->aerial);
  path_pos_ = 0;
  if (path_.empty()) path_.push_back(driver_->position());  // unreachable: arrive at once, it fails there
  if (path_.size() == 1) {
    arrive(ctx);
    return;
  }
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
  switch (mode_) {
    case Mode::to_pickup:
    case Mode::to_drop:
    case Mode::to_charger: {
      const CellIndex next = path_[path_pos_ + 1];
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
      if (path_pos_ + 1 >= path_.size()) {
        arrive(ctx);
      } else {
        schedule_step(ctx, env_.world->move_period(id_));
      }
      return;
    }
    case Mode::at_pickup: {
      load_kg_ = current_->info.payload;
      start_leg(ctx, current_->info.drop, Mode::to_drop);
      return;
    }
    case Mode::at_drop:
      finish_job(ctx);
      return;
    case Mode::charging: {
      driver_->charge(ctx, env_.world->tick_seconds() * 4);
      if (battery_fraction() >= 0.95) {
        start_next(ctx);
        report_status(ctx);
      } else {
        env_.world->robot_record(id_).battery = static_cast<float>(battery_fraction());
        schedule_step(ctx, 4);
      }
      return;
    }
    case Mode::idle:
    case Mode::dead:
      return;
  }
}

void Robot::on(Context& ctx, const DriverEvent& e) {
  // The simulated driver completes at once; a real one reports here.
  if (e.kind == DriverEvent::Kind::fault) die(ctx);
}

void Robot::arrive(Context& ctx) {
  const std::uint64_t handling = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::ceil(env_.tasks->handling_time / env_.world->tick_seconds() - 1e-9)));
  switch (mode_) {
    case Mode::to_pickup:
      driver_->handle_load(ctx);
      mode_ = Mode::at_pickup;
      env_.world->robot_record(id_).activity = RobotActivity::handling;
      schedule_step(ctx, handling);
      return;
    case Mode::to_drop:
      driver_->handle_load(ctx);
      mode_ = Mode::at_drop;
      env_.world->robot_record(id_).activity = RobotActivity::handling;
      schedule_step(ctx, handling);
      return;
    case Mode::to_charger:
      mode_ = Mode::charging;
      env_.world->robot_record(id_).activity = RobotActivity::charging;
      schedule_step(ctx, 4);
      return;
    default:
      return;
  }
}

void Robot::finish_job(Context& ctx) {
  load_kg_ = 0;
  RobotRecord& rec = env_.world->robot_record(id_);
  ++rec.tasks_done;
  const double energy = rec.energy_used - current_->started_energy;
  if (current_->task) ctx.send(current_->task, Delivered{current_->info.id, id_, now_s(ctx), energy});
  current_.reset();
  start_next(ctx);
  report_status(ctx);
}

void Robot::go_charge(Context& ctx) {
  const CellIndex charger = env_.world->nearest_charger(driver_->position(), class_->aerial);
  if (charger == mapping::invalid_cell) {
    mode_ = Mode::idle;
    return;
  }
  ++env_.world->robot_record(id_).charging_trips;
  env_.world->record({now_s(ctx), static_cast<std::uint8_t>(EventKind::charge), id_, charger, battery_fraction(),
                      ctx.self_logical()});
  start_leg(ctx, charger, Mode::to_charger);
}

void Robot::die(Context& ctx) {
  mode_ = Mode::dead;
  RobotRecord& rec = env_.world->robot_record(id_);
  rec.activity = RobotActivity::dead;
  rec.depleted = true;
  rec.battery = 0;
  report_status(ctx);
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

}  // namespace hac::fleet
