#pragma once
/// \file
/// Everything a fleet run is configured by. Plain data: the command line and YAML files
/// fill it (apps/hacfrl), the Simulation reads it. Units: cells, seconds, kilograms, joules.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "hac/mapping/warehouse_generator.hpp"

namespace hac::fleet {

/// One kind of robot. A fleet mixes classes by `share`.
struct RobotClass {
  std::string name = "agv";
  bool aerial = false;                  ///< drones fly over shelves (no ground conflicts)
  double speed = 1.0;                   ///< cells per second
  double payload_capacity = 50.0;       ///< kg
  double battery_capacity = 36'000.0;   ///< J
  double energy_per_cell = 25.0;        ///< J per cell moved, unloaded
  double energy_per_cell_per_kg = 0.5;  ///< extra J per cell per kg carried
  double energy_idle = 1.0;             ///< J per second doing nothing
  double energy_per_load = 40.0;        ///< J per pick-up or drop-off
  double charge_rate = 400.0;           ///< J per second on a charger
  double share = 1.0;                   ///< relative share of the fleet
};

/// The default mix: standard and fast AGVs, heavy lifters, drones for light loads.
std::vector<RobotClass> default_robot_classes();

/// Where the map comes from.
struct MapSource {
  enum class Kind : std::uint8_t { generated, movingai, lorr };
  Kind kind = Kind::generated;
  std::string path;  ///< .map file, or LoRR instance .json
  mapping::WarehouseParams warehouse = mapping::default_warehouse_params();
};

/// What kind of job a task is (SYSTEM.md: transport, pick, restock; charge is a robot's own).
enum class TaskType : std::uint8_t { transport, pick, restock, charge };

/// How tasks arrive.
struct TaskParams {
  std::size_t count = 5000;          ///< tasks to create (Poisson) or to take from a file
  double rate = 4.0;                 ///< arrivals per second (Poisson)
  double payload_min = 1.0;          ///< kg
  double payload_max = 40.0;         ///< kg
  double deadline_min = 120.0;       ///< s after arrival
  double deadline_max = 600.0;       ///< s after arrival
  double priority_min = 0.1;         ///< P drawn uniformly from (priority_min, 1]
  double share_transport = 0.5;      ///< mix of types (charge tasks come from robots)
  double share_pick = 0.3;
  double share_restock = 0.2;
  double handling_time = 2.0;        ///< s to pick up, and again to drop off
  std::string file;                  ///< LoRR instance: take the errands from its task file
};

/// Phase 1: the auction (SYSTEM.md, Eq. 4/9) and its timings.
struct AuctionParams {
  double r_max = 40.0;           ///< R_max, cells (bidding radius with no congestion)
  double c_max = 30.0;           ///< C_max: robots in R_max at which R_b reaches 0
  double r_min = 6.0;            ///< floor for R_b so that a crowded task still has bidders
  double local_radius = 5.0;     ///< cells: the bid state's C_i counts robots this close to the bidder
  double local_c_max = 8.0;      ///< robots within local_radius at which the bid state's C_i reaches 1
  double lambda1 = 0.5;          ///< battery term
  double lambda2 = 0.25;         ///< queue term
  double lambda3 = 0.1;          ///< priority term (higher priority lowers the bid)
  double bid_window = 0.02;      ///< s a task collects bids after announcing
  double backoff_initial = 0.25; ///< s before re-announcing when nobody bid
  double backoff_max = 8.0;      ///< s, cap of the doubling backoff
  std::uint32_t max_queue = 3;   ///< tasks a robot may hold besides the current one
  double battery_reserve = 0.1;  ///< fraction kept beyond trip + way to a charger
  /// Admission: a task is not announced while more than crowd_limit robots stand within
  /// crowd_radius cells of its pickup or its drop; it looks again every crowd_wait s. 0 = off.
  std::uint32_t crowd_limit = 35;
  double crowd_radius = 5.0;  ///< cells
  double crowd_wait = 2.0;    ///< s
};

/// Phase 2: cell reservation, deadlock detection and resolution (SYSTEM.md, Algorithm 3).
struct ReservationParams {
  bool enabled = true;              ///< false: Phase 1 only (robots ignore each other)
  std::uint32_t window = 1;         ///< W: cells reserved ahead; 0 = the whole path (the paper)
  bool deadlock_handling = true;    ///< false: reserve, but never detect or resolve deadlocks
  std::uint32_t probe_delay = 3;    ///< ticks blocked before a robot sends a deadlock probe
  std::uint32_t delta = 4;          ///< cycles longer than this go to the zone's edge server
  double gamma = 0.5;               ///< backoff of the yielding robot: gamma / P_j seconds
  double omega1 = 0.5;              ///< Eq. 13 battery weight
  double omega2 = 0.25;             ///< Eq. 13 queue weight
  std::uint32_t stuck_ticks = 40;   ///< K: ticks without progress before a livelock report
  std::uint32_t zone_size = 32;     ///< side of a zone (cells); one edge server per zone
  std::uint32_t make_way_delay = 2; ///< ticks waiting on an idle holder before asking it to move
  bool reroute = true;              ///< a blocked robot first plans again around the robots it senses
};

/// Phase 3: the simulated radio between robot, task, cell and edge actors (virtual time).
struct NetworkParams {
  bool enabled = false;         ///< false: every message arrives at once and none is lost
  double latency_min = 0.05;    ///< s; each message's latency is uniform in [latency_min, latency_max]
  double latency_max = 0.05;
  double loss = 0;              ///< probability that a message (per hop) is lost
  double range = 0;             ///< R_c, cells; a message between points farther apart is relayed
                                ///< through the sender's zone edge server: two hops; 0 = unlimited
  double timeout_factor = 1.2;  ///< T_out = timeout_factor * latency_max + timeout_extra
  double timeout_extra = 0.06;  ///< s
  std::int64_t partition_zone = -1;  ///< a zone cut off (nothing in or out of it), -1 = none
  double partition_start = 0;        ///< s
  double partition_duration = 0;     ///< s
};

/// Phase 3: heartbeats, failure detection, and fault injection.
struct FaultParams {
  bool heartbeats = true;          ///< robots send heartbeats; their home zone's edge server monitors them
  double heartbeat_period = 2.0;   ///< s between a robot's heartbeats (the paper: 2 s)
  double heartbeat_window = 6.0;   ///< W: s without a heartbeat after which a robot is declared failed
  bool adaptive_window = true;     ///< over a lossy radio, widen W so that losing every beat of it has odds < 1e-6
  double delay_bound = 0;          ///< s: a robot whose current job is this late is declared failed (0 = never)
  double crash_fraction = 0;       ///< share of the robots that crash (0 to 1)
  double crash_start = 60;         ///< s: crashes happen at uniform times in [crash_start, crash_end]
  double crash_end = 300;
  double recover_after = 0;        ///< s after its crash a robot comes back (fresh state); 0 = never
  double drain_fraction = 0;       ///< share of the robots whose battery drops to 2% at a time in the crash window
};

/// Which allocator assigns tasks (all use the same cost terms).
enum class AllocatorKind : std::uint8_t {
  hacfrl,     ///< the distributed auction (Phase 1)
  greedy,     ///< nearest idle robot, centrally
  optimal,    ///< minimum-cost assignment per round (LEMON), centrally
  roundrobin, ///< League of Robot Runners 2023 rules: robot i gets tasks i, i + n, i + 2n, ...
};

/// Simulation settings.
struct SimParams {
  std::uint64_t seed = 1;
  unsigned threads = 0;          ///< worker threads; 0 = hardware threads
  double duration = 0.0;         ///< s of simulated time; 0 = until every task has ended
  double max_duration = 36'000;  ///< s, a hard horizon when duration is 0
  double battery_low = 0.25;     ///< below this fraction a robot goes to charge
  /// s after a robot runs flat that staff swap its battery where it stands: a fresh robot
  /// with a full battery in the old body. 0 = never (the body stays for good).
  double rescue_after = 0;
  /// A robot going to charge passes a charger with more than charger_crowd_limit robots
  /// within charger_crowd_radius cells for the nearest one that has fewer. 0 = never.
  std::uint32_t charger_crowd_limit = 20;
  double charger_crowd_radius = 5.0;  ///< cells
  /// A robot that has charged and has nothing to do parks at least this many cells from every
  /// charger (within 1,024 cells searched; else the nearest plain cell). 0 = the nearest.
  std::uint32_t charger_clearance = 10;
  double dispatch_period = 1.0;  ///< s between rounds of the central allocators

  /// s at which a run ends at the latest: duration, or max_duration when duration is 0.
  double horizon() const { return duration > 0 ? duration : max_duration; }
};

/// A whole run.
struct FleetConfig {
  MapSource map;
  std::size_t robots = 1000;
  std::vector<RobotClass> classes = default_robot_classes();
  TaskParams tasks;
  AuctionParams auction;
  ReservationParams reservation;
  FaultParams faults;
  NetworkParams network;
  AllocatorKind allocator = AllocatorKind::hacfrl;
  SimParams sim;
  std::string output = "results.json";  ///< deterministic results ("" = none)
  std::string trace;                     ///< JSON Lines trace ("" = none)
  std::string series;                    ///< per-tick CSV ("" = none)
};

std::string_view to_string(AllocatorKind k);
std::string_view to_string(TaskType t);

}  // namespace hac::fleet
