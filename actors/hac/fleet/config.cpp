#include "hac/fleet/config.hpp"

namespace hac::fleet {

std::vector<RobotClass> default_robot_classes() {
  RobotClass agv;  // the workhorse: 1 cell/s, 50 kg
  agv.name = "agv";
  agv.share = 0.6;

  RobotClass fast = agv;  // light and quick
  fast.name = "fast";
  fast.speed = 2.0;
  fast.payload_capacity = 20.0;
  fast.energy_per_cell = 18.0;
  fast.share = 0.15;

  RobotClass heavy = agv;  // slow lifter for big loads
  heavy.name = "heavy";
  heavy.speed = 0.5;
  heavy.payload_capacity = 200.0;
  heavy.battery_capacity = 72'000.0;
  heavy.energy_per_cell = 60.0;
  heavy.energy_per_cell_per_kg = 0.3;
  heavy.energy_per_load = 80.0;
  heavy.charge_rate = 800.0;
  heavy.share = 0.15;

  RobotClass drone;  // flies over the shelves, small loads, short endurance
  drone.name = "drone";
  drone.aerial = true;
  drone.speed = 2.0;
  drone.payload_capacity = 5.0;
  drone.battery_capacity = 12'000.0;
  drone.energy_per_cell = 30.0;
  drone.energy_per_cell_per_kg = 4.0;
  drone.energy_idle = 2.0;
  drone.energy_per_load = 20.0;
  drone.charge_rate = 300.0;
  drone.share = 0.1;
  return {agv, fast, heavy, drone};
}

std::string_view to_string(AllocatorKind k) {
  switch (k) {
    case AllocatorKind::hacfrl: return "hacfrl";
    case AllocatorKind::greedy: return "greedy";
    case AllocatorKind::optimal: return "optimal";
    case AllocatorKind::roundrobin: return "roundrobin";
  }
  return "?";
}

std::string_view to_string(TaskType t) {
  switch (t) {
    case TaskType::transport: return "transport";
    case TaskType::pick: return "pick";
    case TaskType::restock: return "restock";
    case TaskType::charge: return "charge";
  }
  return "?";
}

}  // namespace hac::fleet
