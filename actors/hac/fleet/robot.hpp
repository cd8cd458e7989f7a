#pragma once
/// \file
/// The robot actor: bids for tasks it hears (Phase 1, Eq. 4/9), accepts awards, works its
/// queue one task at a time by priority, drives its body through a Driver, and goes to a
/// charger when its battery runs low. Protocol: see protocol.hpp.

#include <memory>
#include <optional>
#include <vector>

#include "hac/fleet/bid.hpp"
#include "hac/fleet/driver.hpp"
#include "hac/fleet/protocol.hpp"
#include "hac/planning/grid_path.hpp"
#include "hac/runtime/actor_system.hpp"

namespace hac::fleet {

class World;

/// Shared, read-only context every robot actor needs.
struct RobotEnv {
  World* world = nullptr;
  const AuctionParams* auction = nullptr;
  const SimParams* sim = nullptr;
  const TaskParams* tasks = nullptr;
  const BidAdjustment* phi = nullptr;
  ActorRef dispatcher;  ///< valid with a central allocator: send it RobotStatus
};

/// A task the robot has accepted.
struct Job {
  TaskInfo info;
  ActorRef task;       ///< the task actor (invalid for a charging job)
  double cost = 0;     ///< the bid that won it
  double energy_estimate = 0;
  double started_energy = 0;  ///< energy used counter when it started
};

/// Energy a robot of class `c` needs to drive `cells` carrying `kg`.
double move_energy(const RobotClass& c, double cells, double kg);

class Robot {
 public:
  using Handles = hac::Handles<Announce, Award, Step, DriverEvent>;

  Robot(RobotEnv env, RobotId id, std::unique_ptr<Driver> driver);

  void on(Context& ctx, const Announce& a);
  void on(Context& ctx, const Award& a);
  void on(Context& ctx, const Step& s);
  void on(Context& ctx, const DriverEvent& e);

  /// What the robot would bid for `t`, or nothing if it cannot take it (payload, energy,
  /// queue full, charging, dead). Exposed for tests.
  std::optional<double> evaluate(const TaskInfo& t, float congestion) const;

  enum class Mode : std::uint8_t { idle, to_pickup, at_pickup, to_drop, at_drop, to_charger, charging, dead };
  Mode mode() const { return mode_; }
  std::size_t queued() const { return queue_.size() + (current_ ? 1 : 0); }
  RobotId id() const { return id_; }
  const Driver& driver() const { return *driver_; }

 private:
  // Where and when the robot is free for one more task, and the energy it has promised.
  CellIndex available_at() const;
  double committed_energy() const;
  double battery_fraction() const;
  bool can_take_more() const;

  void start_next(Context& ctx);
  void start_leg(Context& ctx, CellIndex target, Mode moving);
  void arrive(Context& ctx);
  void finish_job(Context& ctx);
  void go_charge(Context& ctx);
  void schedule_step(Context& ctx, std::uint64_t ticks_ahead);
  void report_status(Context& ctx);
  void die(Context& ctx);
  std::uint64_t now_tick(const Context& ctx) const;
  double now_s(const Context& ctx) const;

  RobotEnv env_;
  RobotId id_;
  const RobotClass* class_;
  std::unique_ptr<Driver> driver_;
  Mode mode_ = Mode::idle;
  std::optional<Job> current_;
  std::vector<Job> queue_;  ///< by priority (high first), then task id
  planning::GridPath path_;
  std::size_t path_pos_ = 0;
  std::uint64_t pending_step_ = 0;  ///< tick of the Step in flight (0 = none)
  std::uint64_t last_move_tick_ = 0;
  double load_kg_ = 0;
};

}  // namespace hac::fleet
