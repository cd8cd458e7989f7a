// Whole runs: conservation of tasks, determinism across thread counts, the auction beside
// the optimal assignment.
#include "hac/fleet/simulation.hpp"

#include <gtest/gtest.h>

#include <condition_variable>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "hac/fleet/bid.hpp"
#include "hac/fleet/results_io.hpp"
#include "hac/runtime/process_group.hpp"
#include "hac/runtime/transport.hpp"
#include "scratch_dir.hpp"

namespace hac::fleet {
namespace {

FleetConfig small(std::uint64_t seed, unsigned threads) {
  FleetConfig cfg;
  cfg.map.warehouse.shelf_block_rows = 4;
  cfg.map.warehouse.shelf_block_cols = 3;
  cfg.map.warehouse.pick_stations = 30;
  cfg.map.warehouse.drop_stations = 8;
  cfg.map.warehouse.chargers = 6;
  cfg.robots = 30;
  cfg.tasks.count = 120;
  cfg.tasks.rate = 2.0;
  cfg.sim.seed = seed;
  cfg.sim.threads = threads;
  cfg.output.clear();
  return cfg;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Simulation, EveryTaskIsAccountedFor) {
  for (AllocatorKind kind : {AllocatorKind::hacfrl, AllocatorKind::greedy, AllocatorKind::optimal}) {
    FleetConfig cfg = small(3, 2);
    cfg.allocator = kind;
    auto out = run_simulation(cfg);
    ASSERT_TRUE(out.has_value()) << out.error().message;
    const Results& r = out->results;
    EXPECT_EQ(r.tasks_created, 120u) << to_string(kind);
    EXPECT_EQ(r.tasks_created,
              r.tasks_completed_on_time + r.tasks_completed_late + r.tasks_expired + r.tasks_pending)
        << to_string(kind);
    EXPECT_GT(r.tasks_completed_on_time, 60u) << to_string(kind);  // a working fleet
    EXPECT_EQ(r.cell_actors, r.free_cells);
    EXPECT_GT(r.distance_cells, 0u);
  }
}

// A task nobody hears (R_b of one cell: only an adjacent robot could bid) widens its call,
// doubling R_b with each round nobody took while fewer than 4 robots heard it. Without that, nearly every
// task here would wait for a robot to pass next to its pickup, and expire.
TEST(Simulation, ATaskNobodyTakesCallsFartherUntilSomeoneDoes) {
  FleetConfig cfg = small(3, 1);
  cfg.auction.r_max = 1;
  cfg.auction.r_min = 1;
  auto out = run_simulation(cfg);
  ASSERT_TRUE(out.has_value()) << out.error().message;
  const Results& r = out->results;
  EXPECT_EQ(r.tasks_pending, 0u);
  EXPECT_GE(r.tasks_completed_on_time + r.tasks_completed_late, r.tasks_created * 95 / 100);
  EXPECT_GT(r.announcements, r.tasks_created);  // re-announced, wider each time
}

TEST(Simulation, SameSeedSameResultsAndTraceAtOneAndTwoThreads) {
  const auto dir = std::filesystem::temp_directory_path() / "hacfrl_determinism";
  std::filesystem::create_directories(dir);
  std::vector<std::string> traces;
  std::vector<Results> results;
  for (unsigned threads : {1u, 2u}) {
    FleetConfig cfg = small(11, threads);
    cfg.trace = (dir / ("trace" + std::to_string(threads) + ".jsonl")).string();
    auto out = run_simulation(cfg);
    ASSERT_TRUE(out.has_value()) << out.error().message;
    results.push_back(out->results);
    traces.push_back(slurp(cfg.trace));
  }
  ASSERT_FALSE(traces[0].empty());
  EXPECT_EQ(traces[0], traces[1]);
  EXPECT_EQ(results[0].trace_hash, results[1].trace_hash);
  EXPECT_EQ(results[0].tasks_completed_on_time, results[1].tasks_completed_on_time);
  EXPECT_EQ(results[0].energy_total_j, results[1].energy_total_j);
  EXPECT_EQ(results[0].messages_total, results[1].messages_total);
  EXPECT_EQ(results[0].completion_time.mean, results[1].completion_time.mean);
}

TEST(Simulation, DifferentSeedsDiffer) {
  auto a = run_simulation(small(1, 2));
  auto b = run_simulation(small(2, 2));
  ASSERT_TRUE(a && b);
  EXPECT_NE(a->results.trace_hash, b->results.trace_hash);
}

// The auction is decentralised and greedy per task; on the same snapshots (the tasks awarded
// in a 1 s window, with the bids they received and the queue term of repeated wins) the
// optimal assignment is a lower bound. We state the factor: on these small, contended
// instances (bursts of tasks for few robots) the auction stays within 25% of it on average.
TEST(Simulation, AuctionCostIsWithinAStatedFactorOfOptimal) {
  std::uint64_t snapshots = 0;
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    FleetConfig cfg = small(seed, 1);
    cfg.robots = 12;
    cfg.tasks.count = 80;
    cfg.tasks.rate = 20;
    auto out = run_simulation(cfg);
    ASSERT_TRUE(out.has_value());
    const Results& r = out->results;
    snapshots += r.optimality_snapshots;
    if (r.optimality_snapshots == 0) continue;
    EXPECT_GE(r.auction_over_optimal, 1.0 - 1e-9) << "optimal must be a lower bound";
    EXPECT_LE(r.auction_over_optimal, 1.25) << "seed " << seed;
  }
  EXPECT_GT(snapshots, 5u);  // the comparison really ran
}

TEST(Simulation, BadMapFileIsAClearError) {
  FleetConfig cfg = small(1, 1);
  cfg.map.kind = MapSource::Kind::movingai;
  cfg.map.path = "/nonexistent/dir/x.map";
  auto out = run_simulation(cfg);
  ASSERT_FALSE(out.has_value());
  EXPECT_TRUE(out.error().bad_input);
  EXPECT_NE(out.error().message.find("/nonexistent/dir/x.map"), std::string::npos) << out.error().message;
}

// League of Robot Runners round robin on a small instance: robot i gets errands i, i + n,
// ... of the file, cycled, one at a time, until tasks.count errands were revealed.
class RoundRobin : public test::ScratchDir {
 protected:
  // 4 x 8, open but for a wall in row 1; cells are row * 8 + col.
  FleetConfig instance(const std::string& tasks, std::size_t count,
                       const std::string& map_rows = "........\n.@@@@@@.\n........\n........\n") {
    std::filesystem::create_directories(dir() / "maps");
    test::write_file(dir() / "maps/rr.map", "type octile\nheight 4\nwidth 8\nmap\n" + map_rows);
    test::write_file(dir() / "rr.agents", "2\n0\n31\n");
    test::write_file(dir() / "rr.tasks", tasks);
    test::write_file(
        dir() / "rr.json",
        "{\"mapFile\": \"maps/rr.map\", \"agentFile\": \"rr.agents\", \"teamSize\": 2, "
        "\"taskFile\": \"rr.tasks\", \"numTasksReveal\": 1, \"taskAssignmentStrategy\": "
        "\"roundrobin\"}");
    FleetConfig cfg;
    cfg.map.kind = MapSource::Kind::lorr;
    cfg.map.path = (dir() / "rr.json").string();
    cfg.robots = 2;
    cfg.classes = {cfg.classes.front()};
    cfg.allocator = AllocatorKind::roundrobin;
    cfg.tasks.count = count;
    cfg.sim.duration = 0;  // until every errand revealed has ended
    cfg.sim.threads = 1;
    cfg.output.clear();
    return cfg;
  }
};

TEST_F(RoundRobin, RevealsTasksCountErrandsCyclingTheFile) {
  for (std::size_t count : {1u, 3u, 7u}) {
    auto out = run_simulation(instance("3\n5\n26\n20\n", count));
    ASSERT_TRUE(out.has_value()) << out.error().message;
    const Results& r = out->results;
    EXPECT_EQ(r.tasks_created, count);
    EXPECT_EQ(r.tasks_completed_on_time + r.tasks_completed_late, count)
        << "pending " << r.tasks_pending;
    EXPECT_FALSE(out->stalled);
  }
}

// An errand its robot cannot reach expires as unreachable, and that robot gets its next
// errand at once: it is neither carried out from afar nor offered round until the horizon.
//   ........   robot 0 at cell 0; errands 2 (cell 7) is the only one it reaches
//   @@@@@@@.
//   ......@@   errands 0, 1, 2 at cells 26, 20, 28: nobody is on this side
//   ......@.   robot 1 at cell 31, walled in
TEST_F(RoundRobin, AnErrandItsRobotCannotReachExpiresAndTheRobotGoesOn) {
  FleetConfig cfg =
      instance("5\n26\n20\n28\n2\n7\n", 6, "........\n@@@@@@@.\n......@@\n......@.\n");
  auto out = run_simulation(cfg);
  ASSERT_TRUE(out.has_value()) << out.error().message;
  const Results& r = out->results;
  // Robot 0 gets errands 0, 2, 4 (cells 26, 28, 7), robot 1 errands 1, 3, 5 = 0 (cells 20, 2,
  // 26): six in all, of which only cell 7 is reachable by its robot.
  EXPECT_EQ(r.tasks_created, 6u);
  EXPECT_EQ(r.tasks_completed_on_time + r.tasks_completed_late, 1u);
  EXPECT_EQ(r.tasks_expired, 5u);
  EXPECT_EQ(r.tasks_expired_unreachable, 5u);
  EXPECT_EQ(r.tasks_pending, 0u);
  EXPECT_FALSE(out->stalled);
  EXPECT_LT(r.sim_seconds, 100.0) << "the run waited for errands nobody reaches";
}

// --- A split run in one process ----------------------------------------------------------
// Members of a split run as threads: control messages through a shared hub, envelopes
// through LoopbackNetwork (the shared-memory group is tested in tests/integration/apps).

struct Hub {
  std::mutex mutex;
  std::condition_variable cv;
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::deque<std::vector<std::byte>>> queues;
  std::vector<bool> gone;  // per member: its run returned
};

class HubGroup final : public LockstepGroup {
 public:
  HubGroup(Hub& hub, std::uint32_t index, std::uint32_t size)
      : LockstepGroup(index, size, true), hub_(hub) {}
  ~HubGroup() override {
    std::lock_guard lock(hub_.mutex);
    hub_.gone[index()] = true;
    hub_.cv.notify_all();
  }
  NodeId node_of(std::uint32_t i) const override { return static_cast<NodeId>(i + 1); }

 private:
  bool post(std::uint32_t to, std::span<const std::byte> bytes) override {
    std::lock_guard lock(hub_.mutex);
    if (hub_.gone[to]) return false;
    hub_.queues[{index(), to}].emplace_back(bytes.begin(), bytes.end());
    hub_.cv.notify_all();
    return true;
  }
  std::expected<std::vector<std::byte>, LinkError> take(std::uint32_t from) override {
    std::unique_lock lock(hub_.mutex);
    auto& q = hub_.queues[{from, index()}];
    if (!hub_.cv.wait_for(lock, std::chrono::seconds(60),
                          [&] { return !q.empty() || hub_.gone[from]; }))
      return std::unexpected(LinkError{false, "member " + std::to_string(from) + " is silent"});
    if (q.empty())
      return std::unexpected(LinkError{true, "member " + std::to_string(from) + " is gone"});
    auto m = std::move(q.front());
    q.pop_front();
    return m;
  }
  Hub& hub_;
};

/// Runs member i of a split run with cfgs[i] and hooks[i], each on its own thread.
std::vector<std::expected<RunOutput, RunError>> run_members(const std::vector<FleetConfig>& cfgs,
                                                            std::vector<RunHooks> hooks) {
  const auto n = static_cast<std::uint32_t>(cfgs.size());
  Hub hub;
  hub.gone.assign(n, false);
  LoopbackNetwork net;
  std::mutex net_mutex;
  std::vector<std::expected<RunOutput, RunError>> out(n, std::unexpected(RunError{}));
  std::vector<std::thread> threads;
  for (std::uint32_t m = 0; m < n; ++m) {
    hooks[m].procs = n;
    hooks[m].proc_index = m;
    hooks[m].join_group =
        [&, m](ActorSystem& sys) -> std::expected<std::unique_ptr<ProcessGroup>, std::string> {
      std::lock_guard lock(net_mutex);
      net.join(sys);
      return std::make_unique<HubGroup>(hub, m, n);
    };
    threads.emplace_back([&, m] { out[m] = run_simulation(cfgs[m], hooks[m]); });
  }
  for (std::thread& t : threads) t.join();
  return out;
}

std::string results_json(const Results& r) {
  std::ostringstream os;
  write_results_json(r, os);
  return os.str();
}

TEST(SplitRun, TwoMembersInOneProcessGiveTheOneProcessResults) {
  const FleetConfig cfg = small(5, 1);
  auto one = run_simulation(cfg);
  ASSERT_TRUE(one.has_value()) << one.error().message;
  auto two = run_members({cfg, cfg}, {RunHooks{}, RunHooks{}});
  ASSERT_TRUE(two[0].has_value()) << two[0].error().message;
  ASSERT_TRUE(two[1].has_value()) << two[1].error().message;
  EXPECT_TRUE(two[0]->complete);
  EXPECT_FALSE(two[1]->complete);
  EXPECT_EQ(results_json(two[0]->results), results_json(one->results));
}

/// A bid adjustment that adds a constant: another policy than phi = 0.
struct Constant final : BidAdjustment {
  double adjustment(const BidState&, std::uint32_t) const override { return 0.5; }
  std::uint64_t fingerprint() const override { return 7; }
};

// Members that would not run the same fleet stop at set-up, every one of them, with bad input
// naming what differs; the embedded member's own error reaches the others.
TEST(SplitRun, MembersThatDisagreeStopAtSetUpWithWhatDiffers) {
  const FleetConfig cfg = small(5, 1);
  FleetConfig seed = cfg;
  seed.sim.seed = 6;
  RunHooks policy;
  policy.phi = std::make_shared<Constant>();
  RunHooks embed_ok, embed_bad;
  embed_ok.embedded = {3};
  embed_bad.embedded = {99};
  struct Case {
    std::vector<FleetConfig> cfgs;
    std::vector<RunHooks> hooks;
    std::string member0_says, member1_says;
  } cases[] = {
      {{cfg, seed},
       {RunHooks{}, RunHooks{}},
       "member 1 runs a different configuration: sim.seed is '6' there and '5' here",
       "member 0 runs a different configuration: sim.seed is '5' there and '6' here"},
      {{cfg, cfg},
       {RunHooks{}, policy},
       "member 1 builds a different world",
       "member 0 builds a different world"},
      {{cfg, cfg},
       {embed_ok, embed_bad},
       "member 1: embedded robot 99: not a robot of this fleet",
       "embedded robot 99: not a robot of this fleet"},
  };
  for (const Case& c : cases) {
    auto out = run_members(c.cfgs, c.hooks);
    ASSERT_FALSE(out[0].has_value());
    ASSERT_FALSE(out[1].has_value());
    EXPECT_TRUE(out[0].error().bad_input);
    EXPECT_TRUE(out[1].error().bad_input);
    EXPECT_NE(out[0].error().message.find(c.member0_says), std::string::npos)
        << out[0].error().message;
    EXPECT_NE(out[1].error().message.find(c.member1_says), std::string::npos)
        << out[1].error().message;
  }
}

}  // namespace
}  // namespace hac::fleet
