#pragma once
/// \file
/// What a fleet run measured. `Results` is deterministic (same seed and inputs give the
/// same values at any thread count); `WallStats` holds wall-clock figures, which are not,
/// and are written to a separate file.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace hac::fleet {

/// Summary of a sample of durations or values.
struct Distribution {
  std::uint64_t count = 0;
  double mean = 0, p50 = 0, p95 = 0, max = 0;
};

/// Messages of one type.
struct MessageCount {
  std::uint64_t count = 0;
  std::uint64_t bytes = 0;  ///< payload plus the 64-byte envelope header each would need
};

/// Deterministic results of one run.
struct Results {
  // What ran.
  std::string map_name;
  std::int32_t map_rows = 0, map_cols = 0;
  std::uint64_t free_cells = 0;
  std::uint64_t robots = 0;
  double robots_per_free_cell = 0;
  std::string allocator;
  std::uint64_t seed = 0;
  std::uint64_t cell_actors = 0;

  // Time.
  std::uint64_t ticks = 0;
  double tick_seconds = 0;
  double sim_seconds = 0;

  // Tasks. created = completed_on_time + completed_late + expired + pending.
  std::uint64_t tasks_created = 0;
  std::uint64_t tasks_completed_on_time = 0;
  std::uint64_t tasks_completed_late = 0;  ///< delivered after the deadline (a miss)
  std::uint64_t tasks_expired = 0;         ///< never delivered, deadline passed
  std::uint64_t tasks_expired_blocked = 0; ///< of which: the pickup or drop was held by a body
  std::uint64_t tasks_expired_unreachable =
      0;                                   ///< of which: dealt to a robot that cannot get there
  std::uint64_t tasks_pending = 0;         ///< still open when the run ended
  std::uint64_t tasks_held = 0;            ///< held back at least once by auction.crowd_limit
  double task_hold_seconds = 0;            ///< their time held back, in all
  double success_rate = 0;                 ///< on time / created
  std::uint64_t deadline_misses = 0;  ///< late + expired + pending past their deadline at the end
  Distribution completion_time;            ///< s from arrival to delivery
  Distribution auction_latency;            ///< s of virtual time from first announce to award
  std::uint64_t announcements = 0;         ///< including re-announcements
  std::uint64_t bids = 0;
  std::uint64_t awards_rejected = 0;       ///< winner declined at award time

  // Robots.
  double energy_total_j = 0;
  double energy_per_task_j = 0;            ///< per completed task
  std::uint64_t distance_cells = 0;        ///< cells moved by all robots
  std::uint64_t charging_trips = 0;
  std::uint64_t robots_depleted = 0;       ///< batteries that reached zero
  std::uint64_t robots_rescued = 0;        ///< flat batteries swapped (sim.rescue_after), each time

  // Safety, from the independent validator (every tick).
  std::uint64_t vertex_conflicts = 0;
  std::uint64_t edge_conflicts = 0;

  // Phase 2: reservations and deadlocks.
  bool reservation = false;
  std::uint32_t window = 0;
  std::uint64_t reservations = 0;          ///< Reserve requests sent
  std::uint64_t deadlocks_detected = 0;    ///< distinct cycles confirmed (verified probes)
  std::uint64_t resolved_by_yield = 0;     ///< short cycles: the lower-priority robot yielded
  std::uint64_t resolved_by_edge = 0;      ///< long cycles: the edge server reallocated a task
  std::uint64_t livelocks = 0;             ///< robots reported stuck for K ticks
  std::uint64_t make_way = 0;              ///< idle robots asked to step aside
  double robot_seconds_waiting = 0;        ///< sum over robots of time blocked on a cell
  double longest_wait = 0;                 ///< s, the longest single wait for a cell
  double deadlock_frequency = 0;           ///< % of completed tasks whose robot met a deadlock
  std::uint64_t deadlocks_at_end = 0;      ///< wait-for cycles among the robots still blocked when the run ended
  double reservation_messages_per_robot_tick = 0;  ///< Reserve/Release/Granted/Waiting
  double detection_messages_per_robot_tick = 0;    ///< probes and verifications

  // Phase 3: failures (heartbeat monitors) and injected faults.
  bool heartbeats = false;
  std::uint64_t robots_crashed = 0;        ///< injected crashes
  std::uint64_t robots_recovered = 0;      ///< crashed robots that came back
  std::uint64_t failures_detected = 0;     ///< failure verdicts of the monitors
  std::uint64_t false_alarms = 0;          ///< verdicts on robots heard again in the same incarnation
  std::uint64_t tasks_reallocated_after_failure = 0;  ///< to the Eq. 13 minimum
  std::uint64_t tasks_requeued_after_failure = 0;     ///< nobody nearby: back to the auction
  std::uint64_t tasks_lost_with_robot = 0;  ///< loaded on a failed robot: expire at the deadline
  Distribution detection_time;             ///< s from a crash to its verdict
  Distribution recovery_time;              ///< s from a crash to its last task reassigned
  Distribution reassignment_time;          ///< s from a verdict to the last of its tasks reassigned
  std::uint64_t delay_verdicts = 0;        ///< robots declared failed for being faults.delay_bound late
  // Phase 3: the simulated radio (all zero when network.enabled is false).
  bool network = false;
  std::uint64_t radio_messages = 0;        ///< messages sent over the radio
  std::uint64_t radio_lost = 0;            ///< of which lost (loss, partition)
  std::uint64_t radio_relayed = 0;         ///< delivered over two hops (beyond R_c)
  std::uint64_t radio_bytes = 0;
  double radio_bytes_per_second = 0;       ///< total, over the simulated time
  double radio_bytes_per_robot_second = 0;
  double radio_messages_per_second = 0;

  // Messages by type (fleet protocol plus runtime totals).
  std::map<std::string, MessageCount> messages;
  std::uint64_t messages_total = 0;
  std::uint64_t dead_letters = 0;
  std::uint64_t trace_hash = 0;  ///< the runtime's delivery-trace hash

  // Assignment quality: auction cost over optimal cost on the same snapshots.
  std::uint64_t optimality_snapshots = 0;
  double auction_over_optimal = 0;  ///< mean ratio of total bid costs (>= 1)
};

/// Wall-clock figures of one run (not deterministic).
struct WallStats {
  double wall_seconds = 0;
  double ms_per_tick_mean = 0;
  double ms_per_tick_p95 = 0;
  double messages_per_second = 0;
  double auction_wall_us_mean = 0;  ///< wall time of a task's award decision
  unsigned threads = 0;
  unsigned procs = 1;                 ///< processes the fleet ran in (--procs)
  std::uint64_t lockstep_rounds = 0;  ///< epoch-time agreements between them (0 in one process)
  /// Members lost during the run (their process ended), and what the others did about it.
  struct LostMember {
    std::uint32_t member = 0;
    std::uint64_t tick = 0;       ///< the tick after which the others took over
    std::uint64_t last_tick = 0;  ///< the last tick it took part in
  };
  std::vector<LostMember> members_lost;
};

/// One row of the per-tick CSV series.
struct TickSample {
  std::uint64_t tick = 0;
  double time = 0;
  std::uint32_t moving = 0, idle = 0, charging = 0;
  std::uint64_t open_tasks = 0, completed = 0;
  std::uint64_t vertex_conflicts = 0, edge_conflicts = 0;
  double battery_mean = 0;
};

}  // namespace hac::fleet
