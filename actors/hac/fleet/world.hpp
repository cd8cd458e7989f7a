#pragma once
/// \file
/// The simulated world around the actors: where every robot body is (ground truth), what a
/// radio broadcast reaches, distances on the map, and the per-tick bookkeeping: the
/// independent conflict validator, the trace, and the records robots and tasks leave.
///
/// Thread contract. During a virtual-time run, actors on several workers use the world at
/// once, so every mutable part has one writer: a robot writes only its own body slot and
/// record, a task only its own record; broadcasts read the positions of the last committed
/// tick. commit_tick() and the setup calls run on the main thread between runs, when no
/// actor runs (the runtime's barrier orders them).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <atomic>
#include <fstream>
#include <mutex>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hac/fleet/config.hpp"
#include "hac/fleet/protocol.hpp"
#include "hac/fleet/results.hpp"
#include "hac/mapping/grid_map.hpp"
#include "hac/planning/grid_planner.hpp"
#include "hac/runtime/actor_system.hpp"

namespace hac::fleet {

/// What a robot is doing (for the series and the trace).
enum class RobotActivity : std::uint8_t { idle, moving, handling, charging, dead };

/// What a robot leaves behind (written by its actor only).
struct RobotRecord {
  std::uint64_t cells_moved = 0;
  double energy_used = 0;
  std::uint64_t tasks_done = 0;
  std::uint64_t charging_trips = 0;
  std::uint64_t tasks_with_deadlock = 0;  ///< delivered tasks during which it met a deadlock
  double seconds_waiting = 0;             ///< blocked on cells held by others
  double longest_wait = 0;
  bool depleted = false;
  double depleted_at = -1;        ///< s it last ran flat, -1 if never
  RobotId blocked_on = no_robot;  ///< the robot it waits for now (its wait-for edge), if any
  double crashed_at = -1;   ///< s of its (last) injected crash, -1 if none
  std::uint32_t incarnation = 0;  ///< its current incarnation (crash comebacks and failure verdicts)
  std::uint32_t crashes = 0;
  RobotActivity activity = RobotActivity::idle;
  float battery = 1;
  TaskId carrying = no_task;  ///< the task whose load is on board
  /// The charger it is on its way to or charging on (its booking, World::charger_taker),
  /// invalid_cell if none. Counts only while it is moving or charging.
  CellIndex charger = mapping::invalid_cell;
};

/// What the robot's monitor (the edge server of its home zone) saw (written by it only).
struct FailureRecord {
  double detected_at = -1;      ///< s when it was (last) declared failed
  double failed_since = -1;     ///< s of the last heartbeat before that verdict
  double reassigned_at = -1;    ///< s when the last of its reallocated tasks found a new robot
  std::uint32_t failures = 0;   ///< verdicts
  std::uint32_t false_alarms = 0;  ///< verdicts for a robot heard again in the same incarnation
  std::uint32_t tasks_reallocated = 0;
  std::uint32_t tasks_requeued = 0;  ///< nobody nearby took it: back to the auction
  std::uint32_t tasks_lost = 0;      ///< the load was on board
  std::uint32_t delay_verdicts = 0;  ///< declared failed for being faults.delay_bound late
};

/// What a task leaves behind (written by its actor only).
struct TaskRecord {
  enum class State : std::uint8_t { open, awarded, on_time, late, expired };
  State state = State::open;
  TaskInfo info;
  double first_announce = -1;
  double awarded = -1;
  double completed = -1;
  RobotId robot = no_robot;
  double winning_bid = 0;
  double energy = 0;
  std::uint32_t announcements = 0;
  std::uint32_t bids = 0;
  bool lost = false;  ///< expired because its load was on a robot declared failed
  bool blocked = false;  ///< expired because its pickup or drop was held by a body
  bool unreachable = false;  ///< expired because the robot it was dealt to cannot get there
  ActorRef actor;     ///< the task actor (a split run: valid in member 0, which runs it)
  std::uint32_t rejections = 0;
  std::uint32_t crowd_holds = 0;  ///< announcements held back by AuctionParams::crowd_limit
  /// Wall clock (steady, ns) at the first announcement and at the award: how long the
  /// decision took in real time. Not deterministic; reported in WallStats only.
  std::int64_t wall_announce_ns = 0, wall_award_ns = 0;
  /// The bids received in the round that awarded the task (robot, cost), for the
  /// optimality comparison.
  std::vector<std::pair<RobotId, double>> final_bids;
};

/// A trace or log event (task and reservation events in the trace).
struct WorldEvent {
  double time = 0;
  std::uint8_t kind = 0;  ///< see event_name()
  std::uint32_t a = 0, b = 0;
  double value = 0;
  std::uint64_t order = 0;  ///< sender-side sequence: sorts ties deterministically
};

enum class EventKind : std::uint8_t {
  task_created,
  announce,
  award,
  decline,
  delivered,
  expired,
  charge,
  crash,
  lost,
  flat
};
std::string_view event_name(EventKind k);

class World {
 public:
  struct EventBuffer;
  struct ThreadCache;  ///< per-thread caches (world.cpp)
  /// A world on `map` for `classes` of robots; the robot of index i has class
  /// `robot_class[i]` and starts at `start[i]`.
  World(std::shared_ptr<const mapping::GridMap> map, const FleetConfig& cfg,
        std::vector<std::uint32_t> robot_class, std::vector<CellIndex> start);
  ~World();

  const mapping::GridMap& map() const { return *map_; }
  std::shared_ptr<const mapping::GridMap> map_ptr() const { return map_; }
  /// Drones fly over shelves: every cell in the map's bounds is passable up there.
  const mapping::GridMap& air_map() const { return *air_map_; }
  const FleetConfig& config() const { return cfg_; }

  std::size_t robot_count() const { return robot_class_.size(); }
  const RobotClass& robot_class(RobotId r) const { return cfg_.classes[robot_class_[r]]; }
  bool aerial(RobotId r) const { return robot_class(r).aerial; }
  void set_robot_ref(RobotId r, ActorRef ref) { refs_[r] = ref; }
  ActorRef robot_ref(RobotId r) const { return refs_[r]; }

  // ---- time ----
  double tick_seconds() const { return tick_seconds_; }
  /// Ticks between two moves of robot r (its speed relative to the fastest class).
  std::uint32_t move_period(RobotId r) const { return period_[robot_class_[r]]; }
  std::uint64_t tick() const { return tick_; }
  static std::uint64_t tick_of(double seconds, double tick_seconds);

  // ---- bodies (ground truth) ----
  /// Position at the last committed tick.
  CellIndex position(RobotId r) const { return pos_[r]; }
  std::span<const CellIndex> positions() const { return pos_; }
  /// Moves robot r's body to `cell` at the coming tick boundary (its own slot only).
  void move_body(RobotId r, CellIndex cell) { next_[r] = cell; }
  CellIndex pending_position(RobotId r) const { return next_[r]; }

  // ---- radio ----
  /// Robots (of any layer) within Euclidean distance `radius` (cells) of `center`, as of the
  /// last committed tick, in ascending id order.
  void robots_within(CellIndex center, double radius, std::vector<RobotId>& out) const;
  std::uint32_t count_within(CellIndex center, double radius) const;
  /// More than `limit` robots within `radius` of `center` (count_within); never with limit 0.
  bool crowded(CellIndex center, std::uint32_t limit, double radius) const {
    return limit > 0 && count_within(center, radius) > limit;
  }
  /// Local sensing: is a body (of the same layer) in `c`, as of the last committed tick?
  bool occupied(CellIndex c, bool aerial) const { return (aerial ? air_occupancy_ : occupancy_)[c] != 0; }
  /// The robot sensed in `c` (no_robot if none).
  RobotId occupant(CellIndex c, bool aerial) const {
    const std::uint32_t o = (aerial ? air_occupancy_ : occupancy_)[c];
    return o == 0 ? no_robot : o - 1;
  }

  // ---- distances ----
  /// Shortest 4-connected path length from `from` to `to` for a ground (or aerial) robot;
  /// UINT32_MAX if unreachable. Exact (BFS fields cached per thread).
  std::uint32_t distance(CellIndex from, CellIndex to, bool aerial) const;
  /// The same distance for a query about one robot's own job (its periodic energy checks):
  /// from the cached field of `to` if there is one, else by one A* search, without building
  /// a field that nobody else would use (10,000 robots' own targets thrash any field cache).
  std::uint32_t distance_once(CellIndex from, CellIndex to, bool aerial) const;
  /// Distance to the nearest charger from `cell` (0 on a map without any: robots there never
  /// charge, and planning for it would only refuse every task), and that charger.
  std::uint32_t charger_distance(CellIndex cell, bool aerial) const;
  CellIndex nearest_charger(CellIndex cell, bool aerial) const;
  /// The nearest charger (of the `candidates` closest by Manhattan distance) that no robot
  /// occupies, as its status beacon reports; the nearest one if all are taken. With
  /// `crowd_limit` > 0, first the nearest free one (of all) with at most `crowd_limit` robots
  /// within `crowd_radius` cells. Before all that, the same choice among the `candidates`
  /// closest only, passing chargers another robot than `self` has booked (charger_taker).
  CellIndex free_charger(CellIndex cell, bool aerial, CellIndex except = mapping::invalid_cell,
                         std::size_t candidates = 16, std::uint32_t crowd_limit = 0,
                         double crowd_radius = 0, RobotId self = no_robot) const;
  /// The robot that has booked charger `c` (RobotRecord::charger) as of the last committed
  /// tick: the one that had it at the tick before if it still books it, else the lowest id
  /// of those that do; no_robot if none (or `c` is no charger).
  RobotId charger_taker(CellIndex c, bool aerial) const {
    const auto& t = charger_taker_[aerial ? 1 : 0];
    return c < t.size() ? t[c] : no_robot;
  }
  /// Charger `c` is booked (charger_taker) by a robot other than `self`.
  bool booked_by_other(CellIndex c, bool aerial, RobotId self) const {
    const RobotId t = charger_taker(c, aerial);
    return t != no_robot && t != self;
  }
  /// A shortest path (ground or aerial) around the cells in `avoid`; empty if none.
  /// Deterministic.
  planning::GridPath plan(CellIndex from, CellIndex to, bool aerial, std::span<const CellIndex> avoid = {},
                          bool around_traffic = false) const;
  /// plan() around `keep` and `prefer`; if there is no such path, around `keep` alone (when
  /// both are non-empty); failing that, around nothing and without traffic costs. A robot
  /// keeps off the cycle it yielded to (`keep`) before the cells of its livelock memory.
  planning::GridPath plan_preferring(CellIndex from, CellIndex to, bool aerial,
                                     std::span<const CellIndex> keep,
                                     std::span<const CellIndex> prefer,
                                     bool around_traffic = false) const;

  // ---- directory of the reservation points and zone servers (set at setup) ----
  void set_cell_ref(CellIndex c, bool aerial, ActorRef ref) { (aerial ? air_cells_ : cells_)[c] = ref; }
  ActorRef cell_ref(CellIndex c, bool aerial) const { return (aerial ? air_cells_ : cells_)[c]; }
  /// The monitor of robot r: the edge server of the zone it started in.
  ActorRef monitor_ref(RobotId r) const { return edges_[home_zone_[r]]; }
  std::uint32_t home_zone(RobotId r) const { return home_zone_[r]; }
  /// Zones are squares of reservation.zone_size cells, numbered row by row.
  std::uint32_t zone_of(CellIndex c) const;
  std::uint32_t zone_count() const { return zone_rows_ * zone_cols_; }
  void set_edge_ref(std::uint32_t zone, ActorRef ref) { edges_[zone] = ref; }
  /// The awarded tasks of each robot as the task records said at the last tick boundary
  /// (update_held(), between ticks, when no actor runs): what the TaskSource answers a
  /// monitor's HeldBy from, without reading records that task actors may be writing.
  void update_held();
  const std::vector<TaskId>& held_at_last_tick(RobotId r) const;
  /// Task `id` as robot `r`'s heartbeat would list it (loaded: its load is on board).
  HeldTask held_task(RobotId r, TaskId id) const {
    const TaskRecord& t = task_record(id);
    return HeldTask{t.info, t.actor, robot_record(r).carrying == id};
  }
  /// The TaskSource (a split run: in member 0): monitors ask it what a failed robot held.
  void set_task_source_ref(ActorRef ref) { task_source_ = ref; }
  ActorRef task_source_ref() const { return task_source_; }
  ActorRef edge_ref(CellIndex c) const { return edges_[zone_of(c)]; }
  ActorRef zone_edge_ref(std::uint32_t zone) const { return edges_[zone]; }

  // ---- the simulated radio (Phase 3) ----
  bool radio_on() const { return cfg_.network.enabled; }
  /// Phase 3: a robot silent this long is declared failed by its monitor: W
  /// (faults.heartbeat_window), plus latency_max with the radio on, widened with
  /// faults.adaptive_window so that losing every beat of it has odds below 1e-6.
  double monitor_window() const;
  /// A robot that has heard no HeartbeatAck for this long enters no new cell: by the time its
  /// monitor could declare it failed (the last ack left at the last beat heard, and took at
  /// most latency_max), it stands still. The window less latency_max and two ticks.
  double halt_after() const;
  /// T_out = timeout_factor * latency_max + timeout_extra (s): how long to wait for a reply.
  double radio_timeout() const {
    return cfg_.network.timeout_factor * cfg_.network.latency_max + cfg_.network.timeout_extra;
  }
  /// Independent tries, each failing with probability `miss` (0 < miss), needed so that all of
  /// them fail with odds below 1e-6 (a failure verdict or a give-up that is wrong that rarely).
  static double tries_for_rare_failure(double miss) {
    return std::ceil(std::log(1e-6) / std::log(std::min(miss, 0.99)));
  }
  /// A window for replies to a broadcast (bids, cost replies): `base`, or over the radio at
  /// least a round trip, 2 latency_max + timeout_extra.
  double reply_window(double base) const {
    return cfg_.network.enabled ? std::max(base, 2 * cfg_.network.latency_max + cfg_.network.timeout_extra) : base;
  }
  /// The cell an edge server stands for (the middle of its zone, clamped to the map).
  CellIndex zone_center(std::uint32_t zone) const;
  CellIndex edge_cell(CellIndex c) const { return zone_center(zone_of(c)); }
  /// Sends `m` from a sender at cell `from` to an actor at cell `at` over the simulated radio:
  /// lost with probability network.loss per hop, or inside a partition; delayed by a latency
  /// drawn per hop from [latency_min, latency_max]; beyond R_c relayed through the sender's
  /// zone edge server (two hops). Counted (messages, bytes, losses). Network off: ctx.send.
  /// Deterministic: the draws come from ctx.rng().
  /// Between infrastructure actors (edge servers, the task source): a wired backbone, no
  /// loss; latency_min with the radio on (within a split run's lookahead), else direct.
  template <class M>
  void backbone_send(hac::Context& ctx, ActorRef to, M&& m) {
    if (!cfg_.network.enabled) {
      ctx.send(to, std::forward<M>(m));
      return;
    }
    ctx.send_after(std::chrono::nanoseconds(std::max<std::int64_t>(1, static_cast<std::int64_t>(cfg_.network.latency_min * 1e9))),
                   to, std::forward<M>(m));
  }

  template <class M>
  void radio_send(hac::Context& ctx, ActorRef to, M&& m, CellIndex from, CellIndex at) {
    if (!cfg_.network.enabled) {
      ctx.send(to, std::forward<M>(m));
      return;
    }
    const NetworkParams& n = cfg_.network;
    radio_messages_.fetch_add(1, std::memory_order_relaxed);
    radio_bytes_.fetch_add(wire_size(m), std::memory_order_relaxed);
    const double now = static_cast<double>(ctx.now().count()) * 1e-9;
    if (partitioned(from, now) != partitioned(at, now)) {  // across the cut: nothing passes
      radio_lost_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    SplitMix64 rng = ctx.rng();
    const int hops = n.range > 0 && cell_distance(from, at) > n.range ? 2 : 1;
    double latency = 0;
    for (int h = 0; h < hops; ++h) {
      if (n.loss > 0 && rng.uniform() < n.loss) {
        radio_lost_.fetch_add(1, std::memory_order_relaxed);
        return;
      }
      latency += n.latency_min + rng.uniform() * (n.latency_max - n.latency_min);
    }
    if (hops == 2) radio_relayed_.fetch_add(1, std::memory_order_relaxed);
    ctx.send_after(std::chrono::nanoseconds(std::max<std::int64_t>(1, static_cast<std::int64_t>(latency * 1e9))), to,
                   std::forward<M>(m));
  }
  std::uint64_t radio_messages() const { return radio_messages_.load(std::memory_order_relaxed) + others_[11]; }
  std::uint64_t radio_lost() const { return radio_lost_.load(std::memory_order_relaxed) + others_[12]; }
  std::uint64_t radio_relayed() const { return radio_relayed_.load(std::memory_order_relaxed) + others_[13]; }
  std::uint64_t radio_bytes() const { return radio_bytes_.load(std::memory_order_relaxed) + others_[14]; }
  /// Euclidean distance between two cells of the map, in cells.
  double cell_distance(CellIndex a, CellIndex b) const;
  /// Is `c` inside the partitioned zone at time `t` (s)?
  bool partitioned(CellIndex c, double t) const {
    const NetworkParams& n = cfg_.network;
    return n.partition_zone >= 0 && t >= n.partition_start && t < n.partition_start + n.partition_duration &&
           zone_of(c) == static_cast<std::uint32_t>(n.partition_zone);
  }

  // ---- Phase 2 counters (commutative: the same totals at any thread count) ----
  void count_reservation() { reservations_.fetch_add(1, std::memory_order_relaxed); }
  void count_probe() { probes_.fetch_add(1, std::memory_order_relaxed); }
  void count_livelock() { livelocks_.fetch_add(1, std::memory_order_relaxed); }
  void count_make_way() { make_way_.fetch_add(1, std::memory_order_relaxed); }
  void count_deadlock(bool long_cycle) {
    deadlocks_.fetch_add(1, std::memory_order_relaxed);
    (long_cycle ? by_edge_ : by_yield_).fetch_add(1, std::memory_order_relaxed);
  }
  void count_reallocation() { reallocations_.fetch_add(1, std::memory_order_relaxed); }
  std::uint64_t reservations() const { return reservations_.load(std::memory_order_relaxed) + others_[3]; }
  std::uint64_t probes() const { return probes_.load(std::memory_order_relaxed) + others_[4]; }
  std::uint64_t livelocks() const { return livelocks_.load(std::memory_order_relaxed) + others_[5]; }
  std::uint64_t make_ways() const { return make_way_.load(std::memory_order_relaxed) + others_[6]; }
  std::uint64_t deadlocks() const { return deadlocks_.load(std::memory_order_relaxed) + others_[7]; }
  std::uint64_t resolved_by_yield() const { return by_yield_.load(std::memory_order_relaxed) + others_[8]; }
  std::uint64_t resolved_by_edge() const { return by_edge_.load(std::memory_order_relaxed) + others_[9]; }
  std::uint64_t reallocations() const { return reallocations_.load(std::memory_order_relaxed) + others_[10]; }

  // ---- records ----
  RobotRecord& robot_record(RobotId r) { return robot_records_[r]; }
  const RobotRecord& robot_record(RobotId r) const { return robot_records_[r]; }
  FailureRecord& failure_record(RobotId r) { return failure_records_[r]; }
  const FailureRecord& failure_record(RobotId r) const { return failure_records_[r]; }
  /// The record of task t. Records live in fixed chunks, so one never moves: the task source
  /// (one actor) creates them in id order with add_task_record while other actors read and
  /// write theirs.
  TaskRecord& task_record(TaskId t);
  const TaskRecord& task_record(TaskId t) const;
  /// Creates the record of task `t` (== task_count()). Single writer: the task source.
  TaskRecord& add_task_record(TaskId t);
  std::size_t task_count() const { return task_count_.load(std::memory_order_acquire); }
  /// Task totals so far (commutative counters: the same at any thread count).
  void count_created() { created_.fetch_add(1, std::memory_order_relaxed); }
  void count_completed() { completed_.fetch_add(1, std::memory_order_relaxed); }
  void count_expired() { expired_.fetch_add(1, std::memory_order_relaxed); }
  std::uint64_t tasks_created() const { return created_.load(std::memory_order_relaxed) + others_[0]; }
  std::uint64_t tasks_completed() const { return completed_.load(std::memory_order_relaxed) + others_[1]; }
  std::uint64_t tasks_expired() const { return expired_.load(std::memory_order_relaxed) + others_[2]; }
  /// Appends an event (thread-safe; merged in a deterministic order at commit).
  void record(const WorldEvent& e);

  // ---- a fleet split over processes (main thread, between runs) ----
  /// The counters above, in declaration order: created, completed, expired, reservations,
  /// probes, livelocks, make_ways, deadlocks, by_yield, by_edge, reallocations,
  /// radio_messages, radio_lost, radio_relayed, radio_bytes.
  static constexpr std::size_t counter_count = 15;
  using Counters = std::array<std::uint64_t, counter_count>;
  /// This process's own counts (without the other processes').
  Counters local_counters() const;
  /// The other processes' counts, summed; every counter getter adds them.
  void set_other_counters(const Counters& sum) { others_ = sum; }
  /// Records of robot r from the process that runs it.
  void set_robot_record(RobotId r, const RobotRecord& rec) { robot_records_[r] = rec; }
  /// A split run: robot r ran in a member that was lost (its process ended). Set by the
  /// simulation between ticks, the same in every member; read by tasks, edge servers and
  /// the dispatcher (a lost robot answers nothing).
  bool robot_lost(RobotId r) const { return r < robot_lost_.size() && robot_lost_[r] != 0; }
  void set_robot_lost(RobotId r) {
    if (robot_lost_.size() <= r) robot_lost_.resize(robot_records_.size(), 0);
    robot_lost_[r] = 1;
  }
  void set_failure_record(RobotId r, const FailureRecord& rec) { failure_records_[r] = rec; }

  // ---- tick commit (main thread, between runs) ----
  /// Applies the pending moves of tick k, checks them (vertex and edge conflicts, per
  /// layer), writes the trace line and the series sample.
  void commit_tick(std::uint64_t k);
  std::uint64_t vertex_conflicts() const { return vertex_conflicts_; }
  std::uint64_t edge_conflicts() const { return edge_conflicts_; }
  const std::vector<TickSample>& series() const { return series_; }
  /// Opens the JSON Lines trace; false if the file cannot be written.
  bool open_trace(const std::string& path);
  /// Writes what is buffered and closes the trace; false if any write to it failed.
  bool close_trace();

 private:
  EventBuffer& local_events();
  ThreadCache& cache() const;
  void rebuild_radio();
  void rebuild_charger_bookings();
  void flush_events();

  std::uint64_t id_;  ///< unique per World in the process (thread caches key on it)
  std::shared_ptr<const mapping::GridMap> map_;
  std::shared_ptr<const mapping::GridMap> air_map_;
  FleetConfig cfg_;
  std::vector<std::uint32_t> robot_class_;
  std::vector<ActorRef> refs_;
  std::vector<std::uint32_t> period_;
  double tick_seconds_ = 1;
  std::uint64_t tick_ = 0;

  std::vector<CellIndex> pos_, next_;
  // Radio: robots bucketed by square blocks of cells.
  std::int32_t bucket_size_ = 8, bucket_rows_ = 1, bucket_cols_ = 1;
  std::vector<std::vector<RobotId>> buckets_;
  std::vector<std::uint32_t> occupancy_, air_occupancy_;  // robot id + 1, 0 = empty

  // Charger distance fields (multi-source BFS), ground and air.
  std::vector<std::uint32_t> charger_dist_[2];
  std::vector<CellIndex> chargers_;
  std::vector<CellIndex> charger_of_[2];
  std::vector<RobotId> charger_taker_[2];  // by cell; rebuilt by commit_tick from the records

  std::vector<RobotRecord> robot_records_;
  std::vector<std::uint8_t> robot_lost_;
  std::vector<std::vector<TaskId>> held_;
  ActorRef task_source_;
  std::vector<FailureRecord> failure_records_;
  static constexpr std::size_t task_chunk = 4096;
  std::vector<std::unique_ptr<TaskRecord[]>> task_chunks_;  // reserved up front: never reallocates
  std::vector<std::atomic<TaskRecord*>> task_chunk_ptrs_;
  std::atomic<std::size_t> task_count_{0};
  // relaxed: pure counters, read on the main thread after the run's barrier.
  std::atomic<std::uint64_t> created_{0}, completed_{0}, expired_{0};
  std::atomic<std::uint64_t> reservations_{0}, probes_{0}, livelocks_{0}, make_way_{0}, deadlocks_{0},
      by_yield_{0}, by_edge_{0}, reallocations_{0};
  std::atomic<std::uint64_t> radio_messages_{0}, radio_lost_{0}, radio_relayed_{0}, radio_bytes_{0};
  Counters others_{};  // the other processes' (set_other_counters)
  std::vector<ActorRef> cells_, air_cells_, edges_;
  std::uint32_t zone_size_ = 32, zone_rows_ = 1, zone_cols_ = 1;
  std::vector<std::uint32_t> home_zone_;

  std::vector<std::unique_ptr<EventBuffer>> event_buffers_;
  std::mutex event_buffers_mutex_;  // registering a thread's buffer only

  std::uint64_t vertex_conflicts_ = 0, edge_conflicts_ = 0;
  std::vector<TickSample> series_;
  std::unique_ptr<std::ofstream> trace_;
  std::vector<std::uint32_t> stamp_;  // per-cell scratch for the validator
  std::uint32_t stamp_gen_ = 0;
};

}  // namespace hac::fleet
