#pragma once
/// \file
/// How a robot actor commands its body. The simulated driver moves the body in the World in
/// virtual time and spends energy; a real robot's driver implements the same calls (over a
/// fieldbus, ROS 2, ...) and, for operations that take time, answers `pending` and later
/// sends the robot actor a DriverEvent. The robot actor treats both alike.

#include <cstdint>
#include <string_view>

#include "hac/fleet/config.hpp"
#include "hac/fleet/protocol.hpp"
#include "hac/runtime/actor_system.hpp"

namespace hac::fleet {

class World;

/// Sent by a driver to its robot actor when a `pending` operation has finished or failed.
struct DriverEvent {
  static constexpr std::string_view hac_type_name = "fleet.DriverEvent";
  enum class Kind : std::uint8_t { arrived, handled, charged, fault };
  Kind kind = Kind::arrived;
  CellIndex cell = 0;
};

/// The body interface. Thread contract: owner-only (the robot actor's handlers).
class Driver {
 public:
  enum class Completion : std::uint8_t { done, pending, refused };
  virtual ~Driver() = default;
  /// Cell the body is in (or last reported).
  virtual CellIndex position() const = 0;
  /// Energy left, J.
  virtual double battery() const = 0;
  /// Moves to the adjacent cell `next` carrying `load_kg`.
  virtual Completion move_to(Context& ctx, CellIndex next, double load_kg) = 0;
  /// Picks up or drops off a load (the handling itself).
  virtual Completion handle_load(Context& ctx) = 0;
  /// Charges for `seconds` (the body must be on a charger).
  virtual Completion charge(Context& ctx, double seconds) = 0;
  /// Accounts for what the body consumed while idle up to now.
  virtual void settle(Context& ctx) = 0;
  /// Fault injection (simulation only): the battery drops to `joules_left`. A real driver
  /// ignores it.
  virtual void inject_drain(Context& ctx, double joules_left) {
    (void)ctx;
    (void)joules_left;
  }
};

/// The built-in simulated body. Moves are instantaneous at tick boundaries (the robot actor
/// calls move_to from its Step at a tick); energy follows the robot's class.
class SimDriver final : public Driver {
 public:
  /// `battery` < 0: a full battery.
  SimDriver(World& world, RobotId robot, CellIndex start, double battery = -1);
  CellIndex position() const override { return cell_; }
  double battery() const override { return battery_; }
  Completion move_to(Context& ctx, CellIndex next, double load_kg) override;
  Completion handle_load(Context& ctx) override;
  Completion charge(Context& ctx, double seconds) override;
  void settle(Context& ctx) override;
  void inject_drain(Context& ctx, double joules_left) override;

 private:
  void spend(double joules);
  World& world_;
  RobotId robot_;
  const RobotClass& class_;
  CellIndex cell_;
  double battery_;
  double settled_at_ = 0;  // s: idle consumption accounted up to here
};

}  // namespace hac::fleet
