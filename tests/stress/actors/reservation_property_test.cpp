// Property tests of Phase 2 (cell reservation, SYSTEM.md Algorithm 3) on whole runs, with
// rapidcheck: for random small warehouses (the generator) and random connected obstacle
// grids, random fleets (2 to 40 robots, low to moderate density), random reservation
// settings and seeds,
//   - no two bodies ever share a cell and no two ever swap cells (the World's independent
//     validator, and for ground-only fleets a second check of our own on the trace),
//   - every task is accounted for: created = on time + late + expired + pending,
//   - the same seed and configuration give the same results at 1 and 2 worker threads.
// Each case is a small run (a few tasks) of well under a second. The number of cases per
// property is rapidcheck's (100 by default; RC_PARAMS="max_success=N" changes it, and a
// failure prints the RC_PARAMS that reproduces it).
#include <gtest/gtest.h>
#include <rapidcheck.h>
#include <rapidcheck/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "hac/fleet/config_io.hpp"
#include "hac/fleet/protocol.hpp"
#include "hac/fleet/results_io.hpp"
#include "hac/fleet/simulation.hpp"
#include "hac/mapping/movingai.hpp"
#include "hac/mapping/warehouse_generator.hpp"
#include "hac/runtime/actor_system.hpp"

namespace hac::fleet {
namespace {

namespace fs = std::filesystem;

/// A scratch file name unique in this process and among concurrent test processes.
fs::path scratch(const std::string& stem, const std::string& ext) {
  static std::atomic<unsigned> counter{0};
  const fs::path dir = fs::temp_directory_path() / "hacfrl_reservation_props";
  fs::create_directories(dir);
  return dir / (stem + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ext);
}

/// Removes a scratch file when it goes out of scope (failures included).
struct Cleanup {
  fs::path path;
  ~Cleanup() {
    std::error_code ec;
    if (!path.empty()) fs::remove(path, ec);
  }
};

/// When set, the generators below draw from it instead of rapidcheck: the fixed-seed
/// completion test replays the same cases every run.
thread_local SplitMix64* fixed_rng = nullptr;

/// A value drawn uniformly from [lo, hi). (rapidcheck's inRange scales its range with the
/// case's size, so early cases would all be near `lo`: the tiniest maps and fleets.)
template <class T>
T draw(T lo, T hi) {
  if (fixed_rng) return static_cast<T>(lo + static_cast<T>(fixed_rng->below(static_cast<std::uint64_t>(hi - lo))));
  return *rc::gen::resize(rc::kNominalSize, rc::gen::inRange<T>(lo, hi));
}
/// One of `values`, uniformly.
template <class T>
T draw_of(std::vector<T> values) {
  if (fixed_rng) return values[fixed_rng->below(values.size())];
  return *rc::gen::resize(rc::kNominalSize, rc::gen::elementOf(values));
}

/// Ground classes only (no drones): every body is in one layer, which the trace check needs.
std::vector<RobotClass> ground_classes() {
  std::vector<RobotClass> all = default_robot_classes();
  std::erase_if(all, [](const RobotClass& c) { return c.aerial; });
  return all;
}

/// A random warehouse from the generator: `min_blocks` to `max_blocks` shelf blocks a side,
/// narrow aisles.
mapping::WarehouseParams random_warehouse(int min_blocks = 1, int max_blocks = 3) {
  mapping::WarehouseParams p;
  p.shelf_block_rows = draw<std::int32_t>(min_blocks, max_blocks + 1);
  p.shelf_block_cols = draw<std::int32_t>(min_blocks, max_blocks + 1);
  p.shelf_block_height = draw<std::int32_t>(1, 3);
  p.shelf_block_width = draw<std::int32_t>(2, 7);
  p.aisle_width = draw<std::int32_t>(1, 3);
  p.border_width = draw<std::int32_t>(1, 3);
  const std::int32_t rows = 2 * p.border_width + p.shelf_block_rows * p.shelf_block_height +
                            (p.shelf_block_rows - 1) * p.aisle_width;
  const std::int32_t cols = 2 * p.border_width + p.shelf_block_cols * p.shelf_block_width +
                            (p.shelf_block_cols - 1) * p.aisle_width;
  p.chargers = draw<std::int32_t>(1, std::min(4, cols - 2 * p.border_width) + 1);
  p.charger_bays = false;  // on the top edge, as in the cases (and seeds) this file was
  p.charger_edges = 1;     // measured on
  p.drop_stations = draw<std::int32_t>(1, std::min(4, 2 * (rows - 2 * p.border_width)) + 1);
  p.pick_stations = draw<std::int32_t>(1, 7);
  p.name = "rc_warehouse";
  // Chargers and drops may take shelf-face cells: fewer picks until they fit (a block has
  // at least two free face cells below it, whatever the stations).
  while (p.pick_stations > 1 && !mapping::generate_warehouse(p)) --p.pick_stations;
  return p;
}

/// A random grid of obstacles, reduced to its largest connected free region (so every robot
/// can reach every task), with chargers, pick and drop stations on free cells. Written to a
/// MovingAI file (the run loads it from there). Returns the map, or nothing if too small.
std::optional<mapping::GridMap> random_grid() {
  const std::int32_t rows = draw<std::int32_t>(5, 15);
  const std::int32_t cols = draw<std::int32_t>(5, 17);
  const int obstacle_percent = draw<std::int32_t>(0, 35);
  const auto seed = *rc::gen::arbitrary<std::uint64_t>();
  SplitMix64 rng(seed);
  mapping::GridMap m(rows, cols, "rc_grid");
  for (std::size_t i = 0; i < m.size(); ++i)
    if (rng.below(100) < static_cast<std::uint64_t>(obstacle_percent))
      m.set_terrain(static_cast<CellIndex>(i), mapping::Terrain::obstacle);
  // Largest connected region of free cells; the rest becomes obstacles.
  std::vector<int> label(m.size(), -1);
  std::vector<std::size_t> sizes;
  for (std::size_t s = 0; s < m.size(); ++s) {
    if (!m.passable(static_cast<CellIndex>(s)) || label[s] >= 0) continue;
    const int id = static_cast<int>(sizes.size());
    sizes.push_back(0);
    std::deque<CellIndex> q{static_cast<CellIndex>(s)};
    label[s] = id;
    std::array<CellIndex, 4> nb{};
    while (!q.empty()) {
      const CellIndex c = q.front();
      q.pop_front();
      ++sizes[static_cast<std::size_t>(id)];
      const std::size_t n = m.neighbours(c, nb);
      for (std::size_t k = 0; k < n; ++k)
        if (label[nb[k]] < 0) {
          label[nb[k]] = id;
          q.push_back(nb[k]);
        }
    }
  }
  if (sizes.empty()) return std::nullopt;
  const int keep = static_cast<int>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
  std::vector<CellIndex> free;
  for (std::size_t i = 0; i < m.size(); ++i) {
    if (label[i] != keep) {
      m.set_terrain(static_cast<CellIndex>(i), mapping::Terrain::obstacle);
    } else {
      free.push_back(static_cast<CellIndex>(i));
    }
  }
  if (free.size() < 12) return std::nullopt;
  for (std::size_t i = free.size(); i > 1; --i) std::swap(free[i - 1], free[rng.below(i)]);
  std::size_t k = 0;
  for (int i = 0, n = static_cast<int>(1 + rng.below(2)); i < n; ++i) m.set_terrain(free[k++], mapping::Terrain::charger);
  for (int i = 0, n = static_cast<int>(1 + rng.below(3)); i < n; ++i) m.set_terrain(free[k++], mapping::Terrain::pick);
  for (int i = 0, n = static_cast<int>(1 + rng.below(3)); i < n; ++i) m.set_terrain(free[k++], mapping::Terrain::drop);
  return m;
}

/// The fleet and Phase 2 settings of a case, on a map of `free_cells` passable cells: from
/// 2 robots up to `max_robots`, at most 30% of the free cells (low to moderate density).
FleetConfig random_fleet(std::size_t free_cells, bool ground_only, std::size_t max_robots = 40) {
  FleetConfig cfg;
  const std::size_t most = std::clamp<std::size_t>(free_cells * 3 / 10, 2, max_robots);
  cfg.robots = draw<std::size_t>(2, most + 1);
  if (ground_only) cfg.classes = ground_classes();
  cfg.tasks.count = draw<std::size_t>(3, 31);
  cfg.tasks.rate = draw_of<double>({1.0, 2.0, 5.0, 20.0});
  cfg.reservation.enabled = true;
  cfg.reservation.window = draw<std::uint32_t>(0, 4);  // 0: the whole path
  cfg.reservation.delta = draw<std::uint32_t>(2, 7);
  cfg.reservation.zone_size = draw_of<std::uint32_t>({4, 8, 32});
  cfg.sim.seed = draw<std::uint64_t>(1, 1'000'000);
  cfg.sim.threads = 1;
  // A hard horizon (15 min of virtual time; deadlines are 2 to 10 min): a run whose robots
  // keep getting in each other's way ends there, its open tasks pending.
  cfg.sim.max_duration = 900;
  cfg.output.clear();
  return cfg;
}

/// Our own validator, from the trace's positions alone: every tick, no two robots in one
/// cell, no two swapping cells, every move to a passable 4-neighbour. Ground fleets only.
void check_trace(const std::string& path, const mapping::GridMap& map, std::size_t robots) {
  std::ifstream in(path);
  RC_ASSERT(in.good());
  std::string line;
  std::vector<CellIndex> prev;
  std::uint64_t ticks = 0;
  while (std::getline(in, line)) {
    if (line.rfind("{\"tick\":", 0) != 0) continue;
    const std::size_t open = line.find('[');
    const std::size_t close = line.find(']');
    RC_ASSERT(open != std::string::npos && close != std::string::npos);
    std::vector<CellIndex> pos;
    std::stringstream ss(line.substr(open + 1, close - open - 1));
    for (std::string item; std::getline(ss, item, ',');) pos.push_back(static_cast<CellIndex>(std::stoul(item)));
    RC_ASSERT(pos.size() == robots);
    std::vector<CellIndex> sorted = pos;
    std::sort(sorted.begin(), sorted.end());
    RC_ASSERT(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end());  // vertex
    for (std::size_t r = 0; r < pos.size(); ++r) RC_ASSERT(map.passable(pos[r]));
    if (!prev.empty()) {
      for (std::size_t r = 0; r < pos.size(); ++r) {
        if (pos[r] == prev[r]) continue;
        const mapping::Cell a = map.cell(prev[r]), b = map.cell(pos[r]);
        RC_ASSERT(std::abs(a.row - b.row) + std::abs(a.col - b.col) == 1);  // one step
        for (std::size_t o = r + 1; o < pos.size(); ++o)
          RC_ASSERT(!(prev[o] == pos[r] && pos[o] == prev[r]));  // edge (swap)
      }
    }
    prev = std::move(pos);
    ++ticks;
  }
  RC_ASSERT(ticks > 0u);
}

/// Runs `cfg` and checks the safety and conservation properties; `map` is the run's map
/// (for the trace check of ground fleets).
Results run_and_check(FleetConfig cfg, const mapping::GridMap& map, bool ground_only) {
  Cleanup trace;
  if (ground_only) {
    trace.path = scratch("trace", ".jsonl");
    cfg.trace = trace.path.string();
  }
  RC_LOG() << "map " << map.rows() << "x" << map.cols() << " free " << map.passable_count() << ", robots "
           << cfg.robots << ", tasks " << cfg.tasks.count << " at " << cfg.tasks.rate << "/s, W "
           << cfg.reservation.window << ", delta " << cfg.reservation.delta << ", zone "
           << cfg.reservation.zone_size << ", seed " << cfg.sim.seed << (ground_only ? ", ground" : ", mixed")
           << "\n";
  auto out = run_simulation(cfg);
  RC_ASSERT(out.has_value());
  const Results& r = out->results;
  RC_LOG() << conservation_equation(r) << "; deadlocks " << r.deadlocks_detected << ", livelocks " << r.livelocks
           << ", ticks " << r.ticks << "\n";
  RC_ASSERT(r.vertex_conflicts == 0u);
  RC_ASSERT(r.edge_conflicts == 0u);
  for (const TickSample& s : out->series) RC_ASSERT(s.vertex_conflicts == 0u && s.edge_conflicts == 0u);
  RC_ASSERT(r.tasks_created <= cfg.tasks.count);
  RC_ASSERT(r.tasks_created == r.tasks_completed_on_time + r.tasks_completed_late + r.tasks_expired + r.tasks_pending);
  RC_ASSERT(conservation_holds(r));
  RC_ASSERT(r.reservation);
  RC_ASSERT(r.reservations > 0u);  // Phase 2 really ran
  if (ground_only) check_trace(cfg.trace, map, cfg.robots);
  return r;
}

/// Generated warehouses: no conflicts, every task accounted for.
RC_GTEST_PROP(ReservationProperty, WarehouseRunsAreConflictFreeAndConserveTasks, ()) {
  const mapping::WarehouseParams wp = random_warehouse();
  auto map = mapping::generate_warehouse(wp);
  RC_ASSERT(map.has_value());
  const bool ground_only = *rc::gen::arbitrary<bool>();
  FleetConfig cfg = random_fleet(map->passable_count(), ground_only);
  cfg.map.kind = MapSource::Kind::generated;
  cfg.map.warehouse = wp;
  run_and_check(cfg, *map, ground_only);
}

/// Random connected obstacle grids (dead ends, single-cell corridors): the same properties.
RC_GTEST_PROP(ReservationProperty, RandomGridRunsAreConflictFreeAndConserveTasks, ()) {
  const std::optional<mapping::GridMap> map = random_grid();
  RC_PRE(map.has_value());
  Cleanup file{scratch("grid", ".map")};
  RC_ASSERT(mapping::save_movingai_map(*map, file.path).has_value());
  const bool ground_only = *rc::gen::arbitrary<bool>();
  FleetConfig cfg = random_fleet(map->passable_count(), ground_only);
  cfg.map.kind = MapSource::Kind::movingai;
  cfg.map.path = file.path.string();
  run_and_check(cfg, *map, ground_only);
}

/// Determinism: the same seed and configuration give the same results (the whole results
/// file, and the delivery-trace hash) at 1 and 2 worker threads. Larger warehouses and
/// fleets here (up to 100 robots, busy at once), so that many actors are due at once and
/// epochs really run on both threads (the runtime runs epochs of < 64 due actors on one).
RC_GTEST_PROP(ReservationProperty, SameSeedSameResultsAtOneAndTwoThreads, ()) {
  const mapping::WarehouseParams wp = random_warehouse(2, 4);
  auto map = mapping::generate_warehouse(wp);
  RC_ASSERT(map.has_value());
  FleetConfig cfg = random_fleet(map->passable_count(), /*ground_only=*/false, /*max_robots=*/100);
  cfg.tasks.count = cfg.robots / 2 + draw<std::size_t>(1, cfg.robots / 2 + 2);
  cfg.tasks.rate = 20;
  cfg.map.warehouse = wp;
  std::vector<std::string> json;
  std::vector<std::uint64_t> hash;
  for (unsigned threads : {1u, 2u}) {
    cfg.sim.threads = threads;
    auto out = run_simulation(cfg);
    RC_ASSERT(out.has_value());
    RC_ASSERT(out->wall.threads == threads);
    std::ostringstream os;
    write_results_json(out->results, os);
    json.push_back(os.str());
    hash.push_back(out->results.trace_hash);
  }
  RC_LOG() << "robots " << cfg.robots << ", tasks " << cfg.tasks.count << ", seed " << cfg.sim.seed << "\n";
  RC_ASSERT(!json[0].empty());
  RC_ASSERT(hash[0] == hash[1]);
  RC_ASSERT(json[0] == json[1]);
}

/// Phase 3 under random fault mixes: crashes (some coming back), drained batteries, and half
/// the time a lossy, slow radio with a limited range, on random warehouses. Every task is still accounted for, bodies never collide, every crash
/// is detected, and the run is the same at 1 and 2 worker threads.
RC_GTEST_PROP(FaultProperty, RandomFaultMixesKeepConservationSafetyAndDeterminism, ()) {
  const mapping::WarehouseParams wp = random_warehouse(1, 3);
  auto map = mapping::generate_warehouse(wp);
  RC_ASSERT(map.has_value());
  FleetConfig cfg = random_fleet(map->passable_count(), *rc::gen::arbitrary<bool>());
  cfg.map.kind = MapSource::Kind::generated;
  cfg.map.warehouse = wp;
  cfg.faults.crash_fraction = draw_of<double>({0.1, 0.3, 0.5});
  cfg.faults.drain_fraction = draw_of<double>({0.0, 0.1});
  cfg.faults.crash_start = 5;
  cfg.faults.crash_end = draw_of<double>({20.0, 60.0});
  cfg.faults.recover_after = draw_of<double>({0.0, 15.0, 40.0});
  if (*rc::gen::arbitrary<bool>()) {  // over the simulated radio
    cfg.network.enabled = true;
    cfg.network.latency_max = draw_of<double>({0.05, 0.2, 0.5});
    cfg.network.latency_min = std::min(0.05, cfg.network.latency_max);
    cfg.network.loss = draw_of<double>({0.0, 0.1, 0.3});
    cfg.network.range = draw_of<double>({0.0, 8.0});
  }
  // Long enough for every crash, its detection (the window widens with loss) and comeback.
  cfg.sim.duration = cfg.faults.crash_end + cfg.faults.recover_after + 90;
  std::vector<std::string> json;
  for (unsigned threads : {1u, 2u}) {
    cfg.sim.threads = threads;
    auto out = run_simulation(cfg);
    RC_ASSERT(out.has_value());
    const Results& r = out->results;
    RC_LOG() << "robots " << cfg.robots << ", crash " << cfg.faults.crash_fraction << ", recover "
             << cfg.faults.recover_after << ": " << conservation_equation(r) << ", crashed " << r.robots_crashed
             << ", detected " << r.failures_detected << "\n";
    RC_ASSERT(r.vertex_conflicts + r.edge_conflicts == 0u);
    RC_ASSERT(conservation_holds(r));
    RC_ASSERT(r.robots_crashed == static_cast<std::uint64_t>(std::llround(cfg.faults.crash_fraction * static_cast<double>(cfg.robots))));
    // Every crash is detected (each crash happens well before the end of the run).
    RC_ASSERT(r.failures_detected >= r.robots_crashed);
    std::ostringstream os;
    write_results_json(r, os);
    json.push_back(os.str());
  }
  RC_ASSERT(json[0] == json[1]);
}

/// The fleet of one of the fixed cases below.
struct CaseFleet {
  std::size_t robots;
  std::size_t tasks;
  double rate;
  std::uint32_t window;
  std::uint32_t zone_size;
  std::uint64_t seed;
  std::int32_t block_rows = 1;  ///< shelf blocks stacked, one-wide aisles between them
  std::int32_t picks = 3;
  bool ground_only = false;     ///< no drones
};

/// The fixed cases below: `f.block_rows` shelf blocks of `height` x `width` stacked in a
/// one-cell border (a one-wide ring), `f.picks` picks, 1 drop, one worker, a 15-minute horizon.
FleetConfig ring_case(std::int32_t height, std::int32_t width, std::int32_t chargers, const CaseFleet& f) {
  FleetConfig cfg;
  cfg.map.kind = MapSource::Kind::generated;
  mapping::WarehouseParams& w = cfg.map.warehouse;
  w.shelf_block_rows = f.block_rows;
  w.shelf_block_cols = 1;
  w.shelf_block_height = height;
  w.shelf_block_width = width;
  w.aisle_width = 1;
  w.border_width = 1;
  w.pick_stations = f.picks;
  w.drop_stations = 1;
  w.chargers = chargers;
  w.charger_bays = false;  // on the top edge: the cases below were found on that layout
  w.charger_edges = 1;
  cfg.robots = f.robots;
  if (f.ground_only) cfg.classes = ground_classes();
  cfg.tasks.count = f.tasks;
  cfg.tasks.rate = f.rate;
  cfg.reservation.window = f.window;
  cfg.reservation.zone_size = f.zone_size;
  cfg.sim.seed = f.seed;
  cfg.sim.threads = 1;
  cfg.sim.max_duration = 900;
  cfg.output.clear();
  return cfg;
}

/// Runs a fixed case: no conflict, every task ended before the horizon.
Results expect_every_task_ends(const FleetConfig& cfg) {
  const auto out = run_simulation(cfg);
  EXPECT_TRUE(out.has_value());
  if (!out) return {};
  const Results& r = out->results;
  EXPECT_EQ(r.vertex_conflicts + r.edge_conflicts, 0u);
  EXPECT_EQ(r.tasks_pending, 0u);
  EXPECT_LT(r.sim_seconds, 900.0);
  return r;
}

/// The fixed cases below each stand for one rule of Phase 2 and the generated warehouse
/// whose run never ended without it (docs/design/phase2.md). The seeds were chosen again
/// after the task generator's seeding was fixed and a use-after-free in Robot::on(Granted)
/// that changed small runs was mended (the scenarios the rules were found on came from
/// before): each is a seed at which the run, with that rule switched off in a temporary
/// build, leaves tasks pending at the horizon, and with it ends every task. Checked again
/// after the push rules of the stop that made priority age from a leg's start, and re-seeded
/// where the run then ended with the rule off too. With that stop's last rule (pushes go
/// round only robots that did not answer), three cases have no such seed any more in the
/// ranges scanned (each says so): they stay as completion cases, and their rule is tested by
/// a scenario of its own. Not checked again after the reroute allowance (a robot reroutes at
/// most three times until it comes a step closer): with it, some of these seeds may end with
/// their rule off too.

/// A 3 x 6 warehouse, a one-wide ring of 14 cells round one 1 x 4 shelf, 4 robots, 3 tasks.
/// The rule: an idle robot pushed onto a station does not park back through the loaded
/// robot that pushed it there (the two met head on every 36 ticks until the horizon in the
/// case this came from). Without it, this seed leaves 2 tasks pending; with it every task
/// ends, and soon.
TEST(ReservationCompletion, TheOneWideRingCaseEnds) {
  FleetConfig cfg = ring_case(1, 4, 3, {.robots = 4, .tasks = 3, .rate = 20, .window = 3, .zone_size = 8, .seed = 138});
  cfg.reservation.delta = 6;
  const Results r = expect_every_task_ends(cfg);
  EXPECT_EQ(r.tasks_completed_on_time, 3u);
  EXPECT_LT(r.sim_seconds, 60.0);
}

/// A 4 x 7 warehouse, a one-wide ring of 18 cells round a 2 x 5 shelf block, 5 robots, 28
/// tasks. The rule: a robot that yielded plans round the cycle's cells, and if there is no
/// way round those and the cells its livelock memory holds as well, the cycle's cells come
/// first (it used to drop both and go back into the cycle: two loaded robots swapped yield
/// and push every 9 ticks until the horizon). Without it, this seed left 2 tasks pending
/// before the last push rule (re-seeded from 7866 after the first ones); since that rule no
/// seed of 1 to 60,000 leaves tasks pending without it (one, 19,812, does with it too).
TEST(ReservationCompletion, TheEighteenCellRingCaseEnds) {
  // The default block height, 2.
  expect_every_task_ends(ring_case(2, 5, 1, {.robots = 5, .tasks = 28, .rate = 20, .window = 2, .zone_size = 4, .seed = 23104}));
}

/// A 5 x 10 warehouse, three 2 x 3 shelf blocks stacked in a one-wide ring with one-wide
/// aisles, 9 ground robots, 22 tasks. The rule: a robot in a queue passes a push from behind
/// on to the robot ahead (MakeWay.ARobotInAQueuePassesAPushFromBehindOnToTheOneAhead), not
/// stepping aside (two robots bound for one pickup took turns at the head of a queue behind
/// an idle robot, every 8 ticks until the horizon). Without it, this seed left 5 tasks
/// pending before the last push rule (re-seeded from 5307 after the first ones, the only such
/// seed of 1 to 100,000); since that rule none of 1 to 100,000 does. The rule's own test:
/// MakeWay.ARobotInAQueuePassesAPushFromBehindOnToTheOneAhead.
TEST(ReservationCompletion, TheQueueThatTookTurnsCaseEnds) {
  expect_every_task_ends(ring_case(2, 3, 1, {.robots = 9, .tasks = 22, .rate = 20, .window = 2, .zone_size = 8, .seed = 55530,
                                             .block_rows = 3, .picks = 1, .ground_only = true}));
}

/// A 3 x 8 warehouse, a one-wide ring of 18 cells round a 1 x 6 shelf, 4 robots, 4 tasks.
/// The rule: moving without coming closer to the goal for 2 K ticks is a livelock (two loaded
/// robots met head on; the weaker yielded a step, came back and was pushed back again, and
/// each move reset the K-tick clock, so no livelock was ever reported). Without it, this
/// seed leaves 3 of the 4 tasks pending with no livelock reported; with it, the livelock is
/// reported and the weaker goes the other way round the ring.
TEST(ReservationCompletion, TheHeadOnPushBackCaseEnds) {
  FleetConfig cfg = ring_case(1, 6, 3, {.robots = 4, .tasks = 4, .rate = 2, .window = 2, .zone_size = 8, .seed = 28, .picks = 5});
  cfg.reservation.delta = 2;
  EXPECT_GE(expect_every_task_ends(cfg).livelocks, 1u);
}

/// A 5 x 8 warehouse, two 1 x 6 shelves in a one-wide ring with a one-wide aisle, 8 ground
/// robots, 19 tasks, whole-path reservation. The rule: a live robot answers a push
/// (MakeWayHeard), and only a neighbour that neither moves nor answers is taken for a body
/// and pushed round. A chain of idle robots that cannot move yet (the far end of the chain
/// waits on a loaded robot coming the other way) used to be taken for bodies after three
/// pushes, and every push then stopped at the first of them. Without it, this seed leaves 1
/// task pending (re-seeded after the push rules, from 2334 and then from 727: the run ended
/// without it too).
TEST(ReservationCompletion, TheLiveChainTakenForBodiesCaseEnds) {
  expect_every_task_ends(ring_case(1, 6, 4, {.robots = 8, .tasks = 19, .rate = 20, .window = 0, .zone_size = 32, .seed = 1014,
                                             .block_rows = 2, .picks = 5, .ground_only = true}));
}

/// The 18-cell ring of TheEighteenCellRingCaseEnds at another seed. The rule: a push that
/// finds its robot off the requester's way (on none of its cells, holding none) was sent
/// before the robot moved, and is ignored. Three idle robots in the bottom row took turns
/// being pushed: each stale push sent the one that had just stepped aside back into the
/// requester's next cell, every 6 ticks until the horizon, and the loaded robot behind them
/// never got through (seed 3495, before the use-after-free in Robot::on(Granted) was fixed).
/// Without it, this seed left 3 tasks pending before the last push rule (re-seeded from 5058
/// after the first ones); since that rule no seed of 1 to 60,000 does. The rule's own test:
/// MakeWay.APushThatFindsItsRobotOffTheWayIsIgnored.
TEST(ReservationCompletion, TheStalePushCaseEnds) {
  expect_every_task_ends(ring_case(2, 5, 1, {.robots = 5, .tasks = 28, .rate = 20, .window = 2, .zone_size = 4, .seed = 36496}));
}

/// Eventual completion, measured on a fixed set of cases. Phase 2 does not guarantee it on
/// every map (docs/design/phase2.md, "What this does not do": on one-wide rings a few robots
/// can keep giving way to each other until the horizon); this replays 300 generated
/// warehouses and fleets (the generators above, fixed seed) and requires every task to end
/// (completed or expired) in at least 99% of them (all 300 do at the time of writing; 97%
/// was the bound before). Safety and conservation hold in all.
TEST(ReservationCompletion, AtLeast99PercentOfFixedRandomWarehouseRunsEndEveryTask) {
  // HAC_COMPLETION_RUNS and HAC_COMPLETION_SEED measure on another or a larger set (the
  // figures in docs/design/phase2.md); the test's own set is 300 cases of seed 20261213.
  const char* runs_env = std::getenv("HAC_COMPLETION_RUNS");
  const char* seed_env = std::getenv("HAC_COMPLETION_SEED");
  const int total = runs_env ? std::max(1, std::atoi(runs_env)) : 300;
  SplitMix64 rng(seed_env ? std::strtoull(seed_env, nullptr, 10) : 20261213ull);
  fixed_rng = &rng;
  int finished = 0, runs = 0;
  std::string unfinished;
  for (; runs < total; ++runs) {
    const mapping::WarehouseParams wp = random_warehouse();
    auto map = mapping::generate_warehouse(wp);
    ASSERT_TRUE(map.has_value());
    FleetConfig cfg = random_fleet(map->passable_count(), /*ground_only=*/rng.below(2) == 0);
    cfg.map.kind = MapSource::Kind::generated;
    cfg.map.warehouse = wp;
    auto out = run_simulation(cfg);
    ASSERT_TRUE(out.has_value());
    const Results& r = out->results;
    ASSERT_EQ(r.vertex_conflicts + r.edge_conflicts, 0u);
    ASSERT_TRUE(conservation_holds(r));
    if (r.tasks_pending == 0) {
      ++finished;
    } else {
      // HAC_UNFINISHED_DIR=dir: each unfinished case's configuration, for `hacfrl run --config`.
      if (const char* dir = std::getenv("HAC_UNFINISHED_DIR"); dir != nullptr && *dir != '\0')
        std::ofstream(std::filesystem::path(dir) / ("case-" + std::to_string(runs) + ".yaml")) << dump_config_yaml(cfg);
      unfinished += " [" + std::to_string(cfg.robots) + " robots, " + std::to_string(map->passable_count()) +
                    " cells, aisle " + std::to_string(wp.aisle_width) + ", pending " + std::to_string(r.tasks_pending) + "]";
    }
  }
  fixed_rng = nullptr;
  std::printf("%d of %d runs ended every task; unfinished:%s\n", finished, runs, unfinished.c_str());
  EXPECT_GE(finished * 100, runs * 99) << unfinished;
}

}  // namespace
}  // namespace hac::fleet
