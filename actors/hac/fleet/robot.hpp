#pragma once
/// \file
/// The robot actor. Phase 1: bids for tasks it hears (Eq. 4/9), accepts awards, works its
/// queue one task at a time by priority, drives its body through a Driver, goes to a
/// charger when its battery runs low. Phase 2: reserves the next W cells of its path from
/// the cell actors (Lamport-ordered), moves only into cells it holds, releases them behind
/// it, keeps its wait-for edge from the cells' replies, detects deadlocks with edge-chasing
/// probes and resolves them (yield and backoff, or the zone's edge server). Protocol:
/// protocol.hpp and docs/protocol.md.

#include <memory>
#include <optional>
#include <vector>

#include "hac/fleet/bid.hpp"
#include "hac/fleet/driver.hpp"
#include "hac/fleet/protocol.hpp"
#include "hac/fleet/task_outbox.hpp"
#include "hac/planning/grid_path.hpp"
#include "hac/runtime/actor_system.hpp"

namespace hac::fleet {

class World;

/// Shared, read-only context every robot actor needs.
struct RobotEnv {
  World* world = nullptr;
  const AuctionParams* auction = nullptr;
  const ReservationParams* reservation = nullptr;
  const SimParams* sim = nullptr;
  const TaskParams* tasks = nullptr;
  const BidAdjustment* phi = nullptr;
  ActorRef dispatcher;  ///< valid with a central allocator: send it RobotStatus
  const FaultParams* faults = nullptr;  ///< Phase 3 (null: no heartbeats)
};

/// A task the robot has accepted.
struct Job {
  TaskInfo info;
  ActorRef task;       ///< the task actor (invalid for a charging job)
  double cost = 0;     ///< the bid that won it
  double energy_estimate = 0;
  double time_estimate = 0;   ///< seconds from the award to the delivery, as estimated then
  double awarded_at = 0;      ///< virtual seconds
  double started_energy = 0;  ///< energy used counter when it started
  bool met_deadlock = false;  ///< its robot was in a confirmed deadlock while on it
};

/// Energy a robot of class `c` needs to drive `cells` carrying `kg`.
double move_energy(const RobotClass& c, double cells, double kg);

class Robot {
 public:
  using Handles = hac::Handles<Announce, Award, Step, DriverEvent, Granted, Waiting, Probe, Yield, MakeWay,
                               BackoffOver, CostQuery, Revoke, HeartbeatTick, Crash, Drain,
                               DeclaredFailed, TaskAck, ReleaseAck, RetryTick, HoldQuery, CellsReplaced,
                               HeartbeatAck, BodyReply, MakeWayHeard>;  // and it sends GiveBack to tasks

  /// `incarnation` > 0: the robot comes back after a crash, holding only its body's cell.
  Robot(RobotEnv env, RobotId id, std::unique_ptr<Driver> driver, std::uint32_t incarnation = 0);

  void on_start(Context& ctx);
  /// Phase 3: heartbeats to the monitor, injected faults, a failure verdict it survived.
  void on(Context& ctx, const HeartbeatTick& t);
  void on(Context& ctx, const Crash& c);
  void on(Context& ctx, const Drain& d);
  void on(Context& ctx, const DeclaredFailed& d);
  /// The monitor heard us: we may keep moving (World::halt_after).
  void on(Context& ctx, const HeartbeatAck& a);
  /// Lossy radio: acknowledgements, and the timer that resends what has none yet.
  void on(Context& ctx, const TaskAck& a);
  void on(Context& ctx, const ReleaseAck& a);
  void on(Context& ctx, const RetryTick&);
  /// A task past its deadline asks whether we still hold it (a dead robot does not).
  void on(Context& ctx, const HoldQuery& q);
  /// The monitor's answer about the robot on our pickup or drop: failed, so give the job up.
  void on(Context& ctx, const BodyReply& r);
  /// A split run lost a member: the cells of its zones are new actors (CellsReplaced).
  void on(Context& ctx, const CellsReplaced&);

  void on(Context& ctx, const Announce& a);
  void on(Context& ctx, const Award& a);
  void on(Context& ctx, const Step& s);
  void on(Context& ctx, const DriverEvent& e);
  void on(Context& ctx, const Granted& g);
  void on(Context& ctx, const Waiting& w);
  void on(Context& ctx, const Probe& p);
  void on(Context& ctx, const Yield& y);
  void on(Context& ctx, const MakeWay& m);
  void on(Context& ctx, const MakeWayHeard& h);
  void on(Context& ctx, const BackoffOver& b);
  void on(Context& ctx, const CostQuery& q);
  void on(Context& ctx, const Revoke& r);

  /// What the robot would bid for `t`, or nothing if it cannot take it (payload, energy,
  /// queue full, charging, dead). Exposed for tests.
  std::optional<double> evaluate(const TaskInfo& t, bool bidding = false) const;
  /// Eq. 13: Cost = D/V + omega1 (1 - B) + omega2 Q, or nothing if it cannot take `t`.
  std::optional<double> reallocation_cost(const TaskInfo& t) const;

  enum class Mode : std::uint8_t {
    idle, to_pickup, at_pickup, to_drop, at_drop, to_charger, charging, making_way, dead
  };
  Mode mode() const { return mode_; }
  /// On the way to a pickup, a drop or a charger.
  static constexpr bool going(Mode m) { return m == Mode::to_pickup || m == Mode::to_drop || m == Mode::to_charger; }
  /// The mode of the leg we are on: the one we resume after making way, while making way.
  Mode leg_mode() const { return mode_ == Mode::making_way ? resume_ : mode_; }
  std::size_t queued() const { return queue_.size() + (current_ ? 1 : 0); }
  RobotId id() const { return id_; }
  const Driver& driver() const { return *driver_; }
  /// Phase 2 state, for tests.
  bool blocked() const { return blocked_; }
  RobotId blocker() const { return blocker_; }
  std::uint32_t block_epoch() const { return block_epoch_; }
  std::uint64_t lamport() const { return lamport_; }
  bool holds(CellIndex c) const;
  /// A cell where a livelock stopped it, that its plans go round until `tick` (0 if none).
  std::uint64_t remembers_stuck(CellIndex c) const;
  /// A cell whose robot took relay_patience pushes without moving or answering (a body):
  /// pushes go round it until `tick` (0 if none).
  std::uint64_t remembers_silent(CellIndex c) const;
  /// A cell a cell actor told us a body holds (Waiting::holder_failed): plans go round it.
  bool knows_body(CellIndex c) const;

 private:
  /// A cell of the path ahead: requested, and perhaps granted.
  struct Claim {
    CellIndex cell;
    std::uint32_t ticket;
    bool granted = false;
    RobotId holder = no_robot;  ///< who holds it while we wait (from Waiting)
    bool replied = false;       ///< a Granted or Waiting came (else, over a lossy radio, ask again)
    std::uint64_t lamport = 0;  ///< the stamp of the request (kept when it is resent)
    double sent = 0;            ///< s
    ActorRef to;                ///< the cell actor asked (replaced if its process was lost)
  };
  /// A Release that must arrive: resent until ReleaseAck.
  struct PendingRelease {
    CellIndex cell;
    std::uint32_t ticket;
    std::uint64_t lamport;
    double sent;
    ActorRef to;
  };

  // Phase 1.
  CellIndex available_at() const;
  double committed_energy() const;
  double battery_fraction() const;
  bool can_take_more() const;
  void start_next(Context& ctx);
  /// No job left: charge if below sim.battery_low, else stand idle (off any station) and
  /// watch the battery.
  void rest(Context& ctx);
  bool can_afford(const TaskInfo& t) const;
  void give_back_all(Context& ctx);
  void start_leg(Context& ctx, CellIndex target, Mode moving, bool around_traffic = false);
  void arrive(Context& ctx);
  void finish_job(Context& ctx);
  void go_charge(Context& ctx, CellIndex except = mapping::invalid_cell);
  /// Idle: a Step for when idle drain alone takes the battery below battery_low.
  void watch_idle_battery(Context& ctx);
  void schedule_step(Context& ctx, std::uint64_t ticks_ahead);
  void report_status(Context& ctx);
  void die(Context& ctx);
  std::uint64_t now_tick(const Context& ctx) const;
  double now_s(const Context& ctx) const;
  float priority() const;
  float effective_priority(std::uint64_t tick) const;
  /// On the way to a charger with less than twice the battery reserve left: it outranks
  /// every robot that is not (low_battery_rank), so it is not held up or pushed about.
  bool short_of_energy() const;
  static constexpr float low_battery_rank = 1000.0f;

  // Phase 2.
  bool reserving() const;
  std::vector<Claim>::iterator find_claim(CellIndex c);
  bool is_next(CellIndex c) const;
  std::uint32_t free_neighbours() const;
  CycleMember member() const;
  ActorRef cell_ref(CellIndex c) const;
  std::uint64_t send_stamp();
  void receive_stamp(std::uint64_t l);
  void reserve_ahead(Context& ctx);
  void release_claims(Context& ctx, bool keep_path_cells);
  void block_on(Context& ctx, RobotId holder);
  void unblock(Context& ctx);
  void while_blocked(Context& ctx, std::uint64_t tick);
  bool step_aside(Context& ctx, std::span<const CellIndex> avoid, CellIndex also_avoid, bool shuffle = false);
  /// True if a robot of the cycle we yielded to, still on the move, is within one cell of
  /// `exit`. Updates where they were last seen.
  bool yielded_to_near(CellIndex exit);
  static constexpr std::uint32_t max_make_way_retries = 1;
  static constexpr std::uint32_t max_make_way_hops = 8;
  /// Boxed in: the neighbour (a robot's cell) on the shortest way through other robots to a
  /// free cell, not through `behind` nor the cells `not_room`; invalid_cell if there is none
  /// within a few dozen cells (or room is a free neighbour already).
  CellIndex way_to_room(CellIndex behind, std::uint64_t tick, std::span<const CellIndex> not_room = {}) const;
  /// The last MakeWay we passed on: to whom, in which cell, when, whether it answered
  /// (MakeWayHeard); and how many times in a row that neighbour was still there two ticks
  /// later without answering.
  RobotId relayed_to_ = no_robot;
  bool relay_heard_ = false;
  CellIndex relayed_cell_ = mapping::invalid_cell;
  std::uint64_t relayed_tick_ = 0;
  std::uint32_t relay_failures_ = 0;
  static constexpr std::uint32_t relay_patience = 3;
  /// A MakeWay from us, at `priority`, with the next cells of our path to keep clear.
  MakeWay make_way_request(float priority) const;
  /// When we last passed a push from behind on to the robot that holds us up (MakeWay).
  std::uint64_t forwarded_tick_ = 0;
  /// A destination held by a body. At each livelock of a leg to a pickup or drop in sight
  /// (within body_sight cells), the robot standing on it, and since when that same robot
  /// has been seen there; after blocked_windows livelock windows, ask its monitor whether it
  /// has been declared failed (BodyQuery); if so, the job is given up (BodyReply).
  void watch_destination(Context& ctx, std::uint64_t tick);
  void give_up_blocked_job(Context& ctx);
  CellIndex watched_target_ = mapping::invalid_cell;
  RobotId target_occupant_ = no_robot;
  std::uint64_t target_occupied_since_ = 0;
  static constexpr std::uint32_t blocked_windows = 3;
  static constexpr std::int32_t body_sight = 8;
  /// Cells, each with the tick until which it is remembered.
  using CellMemory = std::vector<std::pair<CellIndex, std::uint64_t>>;
  /// Remembers `cell` in `memory` for the next stuck_memory livelock windows (at most
  /// max_stuck_cells cells, the oldest forgotten first); recall gives the tick, 0 if none.
  void remember(CellMemory& memory, CellIndex cell, std::uint64_t tick);
  static std::uint64_t recall(const CellMemory& memory, CellIndex c);
  /// Cells where a livelock stopped us (or a body sat): plans go round them. Pushes do not:
  /// a live robot that once held us up is pushed again. Taking those for bodies too, a robot
  /// never pushed the idle robot a livelock had blamed, and in a traced one-wide column two
  /// loaded robots stayed head on until the horizon.
  CellMemory stuck_cells_;
  void remember_stuck(CellIndex cell, std::uint64_t tick);
  /// Cells whose robot neither moved nor answered relay_patience pushes: pushes go round them.
  CellMemory silent_cells_;
  static constexpr std::size_t max_stuck_cells = 8;
  static constexpr std::uint64_t stuck_memory = 10;  ///< in livelock windows (stuck_ticks)
  /// Cells whose holder its monitor declared failed (Waiting::holder_failed): bodies. Plans
  /// go round them like round stuck cells, but they are not forgotten with time: only when
  /// the cell says otherwise (a Waiting without the flag, or a Granted). At most
  /// max_body_cells, the oldest forgotten first.
  std::vector<CellIndex> body_cells_;
  static constexpr std::size_t max_body_cells = 64;
  /// Learns from a cell's reply whether a body holds it; true if that is news.
  bool learn_body(CellIndex cell, bool body);
  /// The nearest plain floor cell nobody stands in, searched through occupied cells too (the
  /// way there is reserved like any other) but not through `wall`; invalid_cell if none is
  /// close.
  CellIndex parking_cell(CellIndex wall, std::uint32_t min_charger_distance = 0) const;
  /// The robot we last made way for, and until which tick we do not park back through it.
  RobotId made_way_for_ = no_robot;
  std::uint64_t made_way_until_ = 0;
  /// Idle on a station: parks on plain floor (parking_cell), not back through the robot we
  /// last made way for.
  void leave_station(Context& ctx);
  /// Drives to `cell` in making-way mode and turns idle there.
  void park(Context& ctx, CellIndex cell);
  static constexpr std::uint32_t max_extra_waits = 8;
  /// Drops task `t` if it is queued or not loaded yet; false if the load is on board (or the
  /// task is not ours).
  bool drop_job(Context& ctx, TaskId t);
  /// The current job is gone (dropped or given up): stop this leg (its path, reservations and
  /// any backoff) and take the next job.
  void abandon_leg(Context& ctx);
  /// The current job's load is on board.
  bool loaded() const;
  /// Task `t` is ours: the current job or queued.
  bool holds_task(TaskId t) const;
  void send_heartbeat(Context& ctx);
  /// Sends over the simulated radio from where the robot stands to an actor at `at`.
  template <class M>
  void radio(Context& ctx, ActorRef to, M&& m, CellIndex at);
  void send_release(Context& ctx, CellIndex cell, std::uint32_t ticket);
  /// A message a task actor must get: sent now and, over the radio, kept until acknowledged.
  void send_to_task(Context& ctx, ActorRef task, CellIndex at, TaskId id, const TaskOutbox::Message& m);
  void arm_retry(Context& ctx);
  void record_wait_end(Context& ctx);

  RobotEnv env_;
  RobotId id_;
  const RobotClass* class_;
  std::unique_ptr<Driver> driver_;
  Mode mode_ = Mode::idle;
  Mode resume_ = Mode::idle;  ///< after making way
  CellIndex resume_target_ = 0;
  std::optional<Job> current_;
  std::vector<Job> queue_;  ///< by priority (high first), then task id
  planning::GridPath path_;
  std::size_t path_pos_ = 0;
  CellIndex leg_target_ = 0;
  std::uint64_t pending_step_ = 0;  ///< tick of the Step in flight (0 = none)
  std::uint64_t last_move_tick_ = 0;
  double load_kg_ = 0;

  // Phase 2.
  std::uint64_t lamport_ = 0;
  std::uint32_t next_ticket_ = 1;
  std::vector<Claim> claims_;        ///< in path order, excluding the current cell
  std::uint32_t current_ticket_ = 0; ///< the grant of the cell we stand on
  ActorRef body_cell_;               ///< the cell actor that granted it
  bool blocked_ = false;
  RobotId blocker_ = no_robot;
  std::uint32_t block_epoch_ = 0;
  std::uint64_t blocked_since_ = 0;  ///< tick
  double blocked_since_s_ = 0;
  std::uint64_t last_progress_ = 0;  ///< tick of the last move (or leg start)
  /// Progress toward the goal (a pickup, a drop or a charger), which moves alone do not
  /// show: two robots can push each other back and forth for ever. The goal, the fewest cells
  /// left to it so far, and the tick that record was set.
  CellIndex goal_ = mapping::invalid_cell;
  std::size_t goal_best_ = 0;
  std::uint64_t goal_since_ = 0;
  std::uint64_t goal_started_ = 0;  ///< tick the goal was set (effective_priority ages from it)
  bool probed_ = false;
  bool asked_way_ = false;
  bool rerouted_ = false;
  std::uint64_t rerouted_since_ = ~std::uint64_t{0};  ///< goal_since_ when reroutes_ was last reset
  std::uint32_t reroutes_ = 0;                        ///< reroutes since we last came a step closer
  static constexpr std::uint32_t max_reroutes = 3;
  bool backing_off_ = false;
  double backoff_after_aside_ = 0;   ///< s to back off once a deadlock step-aside is done
  bool took_booked_charger_ = false;  ///< ours was booked by another robot when we chose it
  std::uint32_t backoff_epoch_ = 0;
  std::vector<CellIndex> avoid_;     ///< cells to plan around next (after a Yield)
  std::vector<RobotId> yielded_to_;  ///< the cycle we left: let them pass before going back
  std::vector<CellIndex> yielded_seen_;  ///< where they were at the last look
  std::uint32_t extra_waits_ = 0;    ///< ticks waited beyond the backoff for them to pass
  std::uint32_t edge_round_ = 0;
  std::uint64_t next_energy_check_ = 0;  ///< tick of the next "can I still afford it" check
  bool charge_then_drop_ = false;        ///< charging with a load on board

  // Phase 3.
  std::uint32_t incarnation_ = 0;
  double last_ack_ = 0;  ///< s of the last HeartbeatAck (or start, or DeclaredFailed)
  /// No HeartbeatAck for World::halt_after(): enter no new cell.
  bool halted(const Context& ctx) const;
  /// Asks the cell we stand in for it again, under a fresh ticket (resent until Granted).
  void reserve_body(Context& ctx);
  TaskOutbox to_tasks_;                      ///< Delivered and GiveBack not acknowledged yet (lossy radio)
  std::vector<PendingRelease> releases_;     ///< unacknowledged (lossy radio)
  std::vector<TaskId> revoked_;              ///< recent Revokes obeyed (a resent one gets the same answer)
  bool retry_armed_ = false;
  bool body_reserve_pending_ = false;  ///< back from a crash, the body's cell not confirmed yet
};

}  // namespace hac::fleet
