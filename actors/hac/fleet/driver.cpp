#include "hac/fleet/driver.hpp"

#include <algorithm>

#include "hac/fleet/world.hpp"

namespace hac::fleet {

namespace {
double seconds(const Context& ctx) { return static_cast<double>(ctx.now().count()) * 1e-9; }
}  // namespace

SimDriver::SimDriver(World& world, RobotId robot, CellIndex start, double battery)
    : world_(world), robot_(robot), class_(world.robot_class(robot)), cell_(start),
      battery_(battery < 0 ? class_.battery_capacity : std::min(battery, class_.battery_capacity)) {}

void SimDriver::inject_drain(Context& ctx, double joules_left) {
  settle(ctx);
  battery_ = std::clamp(joules_left, 0.0, battery_);
  world_.robot_record(robot_).battery = static_cast<float>(battery_ / class_.battery_capacity);
}

void SimDriver::spend(double joules) {
  battery_ = std::max(0.0, battery_ - joules);
  RobotRecord& rec = world_.robot_record(robot_);
  rec.energy_used += joules;
  rec.battery = static_cast<float>(battery_ / class_.battery_capacity);
}

void SimDriver::settle(Context& ctx) {
  const double now = seconds(ctx);
  if (now > settled_at_) spend(class_.energy_idle * (now - settled_at_));
  settled_at_ = now;
}

Driver::Completion SimDriver::move_to(Context& ctx, CellIndex next, double load_kg) {
  settle(ctx);
  if (battery_ <= 0) return Completion::refused;
  const bool adjacent = world_.map().manhattan(cell_, next) == 1;
  const auto& m = class_.aerial ? world_.air_map() : world_.map();
  if (!adjacent || !m.passable(next)) return Completion::refused;
  cell_ = next;
  world_.move_body(robot_, next);
  spend(class_.energy_per_cell + class_.energy_per_cell_per_kg * load_kg);
  ++world_.robot_record(robot_).cells_moved;
  return Completion::done;
}

Driver::Completion SimDriver::handle_load(Context& ctx) {
  settle(ctx);
  if (battery_ <= 0) return Completion::refused;
  spend(class_.energy_per_load);
  return Completion::done;
}

Driver::Completion SimDriver::charge(Context& ctx, double secs) {
  settle(ctx);
  battery_ = std::min(class_.battery_capacity, battery_ + class_.charge_rate * secs);
  world_.robot_record(robot_).battery = static_cast<float>(battery_ / class_.battery_capacity);
  return Completion::done;
}

}  // namespace hac::fleet
