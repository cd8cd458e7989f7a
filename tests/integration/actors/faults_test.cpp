// Phase 3 on whole runs: crashed robots are detected, their tasks reallocated, and robots
// that come back (a new incarnation, fresh state) take and deliver new work; nothing is lost.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hac/fleet/results_io.hpp"
#include "hac/fleet/simulation.hpp"

namespace hac::fleet {
namespace {

FleetConfig fleet() {
  FleetConfig cfg;
  cfg.map.warehouse.shelf_block_rows = 6;
  cfg.map.warehouse.shelf_block_cols = 4;
  cfg.map.warehouse.pick_stations = 40;
  cfg.map.warehouse.drop_stations = 10;
  cfg.map.warehouse.chargers = 10;
  cfg.robots = 60;
  cfg.tasks.count = 400;
  cfg.tasks.rate = 1.0;
  cfg.sim.seed = 5;
  cfg.sim.threads = 2;
  cfg.output.clear();
  cfg.faults.crash_fraction = 0.3;
  cfg.faults.crash_start = 30;
  cfg.faults.crash_end = 120;
  return cfg;
}

/// From a run's trace: the robots' `event`s (`crash` or `flat`: robot, time) and the tasks
/// delivered by a robot that won them more than `after` s after its last such event.
struct Comebacks {
  std::vector<std::pair<std::uint64_t, double>> events;
  std::size_t delivered_after = 0;
};
Comebacks read_comebacks(const std::filesystem::path& trace, const std::string& event,
                         double after) {
  Comebacks c;
  std::ifstream in(trace);
  std::map<std::uint64_t, double> last;           // robot -> time of its last event
  std::map<std::uint64_t, std::uint64_t> winner;  // task -> robot, awards after a comeback
  for (std::string line; std::getline(in, line);) {
    if (line.find("\"ev\"") == std::string::npos) continue;
    const auto e = nlohmann::json::parse(line);
    const std::string ev = e["ev"];
    const double t = e["t"];
    const std::uint64_t a = e["a"], b = e["b"];
    if (ev == event) {
      last[a] = t;
      c.events.emplace_back(a, t);
    }
    if (ev == "award" && last.contains(b) && t > last[b] + after) winner[a] = b;
    if (ev == "delivered" && winner.contains(a) && winner[a] == b) ++c.delivered_after;
  }
  return c;
}

std::string results_json(const Results& r) {
  std::ostringstream os;
  write_results_json(r, os);
  return os.str();
}

std::filesystem::path trace_path(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("hacfrl_" + name + "_" + std::to_string(::getpid()) + ".jsonl");
}

TEST(Faults, CrashedRobotsAreDetectedAndTheirTasksReallocated) {
  const FleetConfig cfg = fleet();
  auto out = run_simulation(cfg);
  ASSERT_TRUE(out.has_value()) << out.error().message;
  const Results& r = out->results;
  EXPECT_EQ(r.robots_crashed, 18u);
  // Every crash is detected; so is every battery run flat (silence too); nothing else.
  EXPECT_EQ(r.failures_detected, 18u + r.robots_depleted) << r.robots_depleted << " depleted";
  EXPECT_EQ(r.false_alarms, 0u);
  EXPECT_GT(r.tasks_reallocated_after_failure + r.tasks_requeued_after_failure, 0u);
  EXPECT_EQ(r.vertex_conflicts + r.edge_conflicts, 0u);
  EXPECT_TRUE(conservation_holds(r)) << conservation_equation(r);
  // Detection takes between W (6 s) and W + one check period + one heartbeat period.
  ASSERT_EQ(r.detection_time.count, 18u);
  EXPECT_GE(r.detection_time.max, 0.0);
  EXPECT_LE(r.detection_time.max, 6.0 + 1.0 + 2.0 + 0.5);
  EXPECT_GE(r.recovery_time.mean, r.detection_time.mean);
  // From the verdict, the failed robot's tasks are offered again and taken at once: well
  // within 200 ms of virtual time when messages take no time.
  ASSERT_GT(r.reassignment_time.count, 0u);
  EXPECT_LE(r.reassignment_time.max, 0.2);
}

TEST(Faults, ARobotTooLateOnItsJobIsDeclaredFailedAndItsTasksMove) {
  FleetConfig cfg;  // the built-in warehouse: long trips, some of them late
  cfg.robots = 300;
  cfg.tasks.count = 1200;
  cfg.sim.threads = 2;
  cfg.output.clear();
  cfg.faults.delay_bound = 10;  // s behind its estimate
  auto out = run_simulation(cfg);
  ASSERT_TRUE(out.has_value());
  const Results& r = out->results;
  EXPECT_GT(r.delay_verdicts, 0u);
  EXPECT_GE(r.failures_detected, r.delay_verdicts);
  EXPECT_GT(r.tasks_reallocated_after_failure + r.tasks_requeued_after_failure, 0u);
  EXPECT_EQ(r.vertex_conflicts + r.edge_conflicts, 0u);
  EXPECT_TRUE(conservation_holds(r)) << conservation_equation(r);
}

TEST(Faults, RobotsBackFromACrashRejoinAndDeliverNewWork) {
  FleetConfig cfg = fleet();
  cfg.faults.recover_after = 30;
  const std::filesystem::path trace = trace_path("faults");
  cfg.trace = trace.string();
  auto out = run_simulation(cfg);
  ASSERT_TRUE(out.has_value()) << out.error().message;
  const Results& r = out->results;
  EXPECT_EQ(r.robots_crashed, 18u);
  EXPECT_EQ(r.robots_recovered, 18u);
  EXPECT_EQ(r.vertex_conflicts + r.edge_conflicts, 0u);
  EXPECT_TRUE(conservation_holds(r)) << conservation_equation(r);
  // From the trace: robots that crashed and later delivered a task they won after coming back.
  const Comebacks c = read_comebacks(trace, "crash", cfg.faults.recover_after);
  std::filesystem::remove(trace);
  EXPECT_EQ(c.events.size(), 18u);
  EXPECT_GT(c.delivered_after, 0u) << "no robot back from a crash delivered new work";
}

TEST(Faults, SameSeedSameResultsUnderFaultsAtOneAndTwoThreads) {
  std::string json[2];
  for (unsigned threads : {1u, 2u}) {
    FleetConfig cfg = fleet();
    cfg.faults.recover_after = 20;
    cfg.faults.drain_fraction = 0.1;
    cfg.sim.threads = threads;
    auto out = run_simulation(cfg);
    ASSERT_TRUE(out.has_value());
    json[threads - 1] = results_json(out->results);
  }
  EXPECT_EQ(json[0], json[1]);
}

/// Batteries drained in flight: some run flat on their way to a charger. With
/// sim.rescue_after, staff swap each flat battery where the robot stands, rescue_after s
/// later; the robot comes back full, as a new incarnation, and takes work again.
TEST(Faults, FlatRobotsGetTheirBatterySwappedAndWorkAgain) {
  std::string json[2];
  for (unsigned threads : {1u, 2u}) {
    FleetConfig cfg = fleet();
    cfg.faults.crash_fraction = 0;
    cfg.faults.drain_fraction = 0.3;
    cfg.sim.rescue_after = 60;
    cfg.sim.threads = threads;
    const std::filesystem::path trace = trace_path("rescue");
    cfg.trace = trace.string();
    auto out = run_simulation(cfg);
    ASSERT_TRUE(out.has_value()) << out.error().message;
    const Results& r = out->results;
    json[threads - 1] = results_json(r);
    ASSERT_GT(r.robots_depleted, 0u) << "no battery ran flat: the case tests nothing";
    EXPECT_EQ(r.vertex_conflicts + r.edge_conflicts, 0u);
    EXPECT_TRUE(conservation_holds(r)) << conservation_equation(r);
    EXPECT_EQ(r.tasks_pending, 0u);
    const Comebacks c = read_comebacks(trace, "flat", cfg.sim.rescue_after);
    std::filesystem::remove(trace);
    // One trace event per battery run flat; every one due before the end was swapped.
    const auto due = std::count_if(c.events.begin(), c.events.end(), [&](const auto& f) {
      return f.second + cfg.sim.rescue_after <= r.sim_seconds + 1e-9;
    });
    EXPECT_GE(c.events.size(), r.robots_depleted);
    EXPECT_EQ(r.robots_rescued, static_cast<std::uint64_t>(due));
    EXPECT_GT(c.delivered_after, 0u) << "no robot back from a flat battery delivered new work";
  }
  EXPECT_EQ(json[0], json[1]);
}

FleetConfig radio(FleetConfig cfg, double loss, double latency_max) {
  cfg.network.enabled = true;
  cfg.network.latency_min = 0.05;
  cfg.network.latency_max = latency_max;
  cfg.network.loss = loss;
  return cfg;
}

/// The worst case together: half the robots crash, 30% of messages are lost, up to
/// 500 ms latency. The run ends, nothing collides, every task is accounted for, every crash
/// is detected, and false verdicts are as rare as the monitor's window makes them: it widens
/// to 12 beats, all lost with odds 0.3^12 = 5e-7, and this run has about 100,000 such windows
/// (30 live robots, a beat every 2 s, about 6,600 s), so about 0.05 false verdicts are
/// expected. Measured over seeds 1 to 60 of this fleet: 6 in 60 runs (2 with the binary
/// before the blocked-destination rule, which changes nothing in the detector); at most one
/// is allowed (two or more have odds of about 0.1%).
TEST(Radio, HalfTheRobotsCrashedThirtyPercentLossAndHalfSecondLatency) {
  FleetConfig cfg = radio(fleet(), 0.3, 0.5);
  cfg.faults.crash_fraction = 0.5;
  auto out = run_simulation(cfg);
  ASSERT_TRUE(out.has_value()) << out.error().message;
  const Results& r = out->results;
  EXPECT_EQ(r.vertex_conflicts + r.edge_conflicts, 0u);
  EXPECT_TRUE(conservation_holds(r)) << conservation_equation(r);
  EXPECT_EQ(r.robots_crashed, 30u);
  EXPECT_GE(r.failures_detected, 30u);
  EXPECT_LE(r.false_alarms, 1u);
  EXPECT_GT(r.radio_lost, r.radio_messages / 4);  // about 30% lost
  EXPECT_LT(r.radio_lost, r.radio_messages * 35 / 100);
  EXPECT_GT(r.tasks_completed_on_time + r.tasks_completed_late, 0u);
}

TEST(Radio, SameSeedSameResultsAtOneAndTwoThreads) {
  std::string json[2];
  for (unsigned threads : {1u, 2u}) {
    FleetConfig cfg = radio(fleet(), 0.2, 0.3);
    cfg.network.range = 20;
    cfg.sim.threads = threads;
    auto out = run_simulation(cfg);
    ASSERT_TRUE(out.has_value());
    EXPECT_GT(out->results.radio_relayed, 0u);
    std::ostringstream os;
    write_results_json(out->results, os);
    json[threads - 1] = os.str();
  }
  EXPECT_EQ(json[0], json[1]);
}

/// A zone cut off for a minute: its robots are declared failed although alive (false
/// alarms), are told so when the partition heals, drop what was given to others and rejoin;
/// nothing collides and nothing is lost.
TEST(Radio, APartitionGivesFalseAlarmsAndTheRobotsRejoin) {
  FleetConfig cfg = radio(fleet(), 0.0, 0.05);
  cfg.faults.crash_fraction = 0;
  cfg.network.partition_zone = 0;
  cfg.network.partition_start = 40;
  cfg.network.partition_duration = 60;
  auto out = run_simulation(cfg);
  ASSERT_TRUE(out.has_value());
  const Results& r = out->results;
  EXPECT_GT(r.failures_detected, 0u);
  EXPECT_EQ(r.false_alarms, r.failures_detected);  // nobody really failed
  EXPECT_EQ(r.vertex_conflicts + r.edge_conflicts, 0u);
  EXPECT_TRUE(conservation_holds(r)) << conservation_equation(r);
}

}  // namespace
}  // namespace hac::fleet
