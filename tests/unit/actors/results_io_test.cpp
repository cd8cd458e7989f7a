#include "hac/fleet/results_io.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <clocale>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "scratch_dir.hpp"

namespace hac::fleet {
namespace {

using test::read_file;
using test::ScratchDir;
using test::write_file;

Results sample_results() {
  Results r;
  r.map_name = "hac_warehouse";
  r.map_rows = 76;
  r.map_cols = 100;
  r.free_cells = 4720;
  r.robots = 1000;
  r.robots_per_free_cell = 1000.0 / 4720.0;
  r.allocator = "hacfrl";
  r.seed = 1;
  r.cell_actors = 4720;
  r.ticks = 2824;
  r.tick_seconds = 0.5;
  r.sim_seconds = 1412.0;
  r.tasks_created = 10;
  r.tasks_completed_on_time = 6;
  r.tasks_completed_late = 2;
  r.tasks_expired = 1;
  r.tasks_pending = 1;
  r.success_rate = 0.6;
  r.deadline_misses = 3;
  r.completion_time = {8, 12.25, 100.0, 300.5, 512.0};
  r.auction_latency = {9, 0.02, 0.02, 0.06, 0.5};
  r.announcements = 12;
  r.bids = 40;
  r.awards_rejected = 1;
  r.energy_total_j = 1234567.891;
  r.energy_per_task_j = 1234567.891 / 8;
  r.distance_cells = 98765;
  r.charging_trips = 3;
  r.robots_depleted = 0;
  r.vertex_conflicts = 7;
  r.edge_conflicts = 2;
  r.messages = {
      {"fleet.Bid", {40, 3520}}, {"fleet.Announce", {120, 9000}}, {"fleet.Award", {9, 700}}};
  r.messages_total = 169;
  r.dead_letters = 0;
  r.trace_hash = 0x0123456789abcdefull;
  r.optimality_snapshots = 4;
  r.auction_over_optimal = 1.0625;
  r.reservation = true;
  r.window = 4;
  r.reservations = 45678;
  r.deadlocks_detected = 13;
  r.resolved_by_yield = 10;
  r.resolved_by_edge = 3;
  r.livelocks = 2;
  r.make_way = 21;
  r.robot_seconds_waiting = 1234.25;
  r.longest_wait = 37.5;
  r.deadlock_frequency = 1.25;
  r.reservation_messages_per_robot_tick = 0.875;
  r.detection_messages_per_robot_tick = 0.0625;
  return r;
}

std::string results_json(const Results& r) {
  std::ostringstream s;
  write_results_json(r, s);
  return s.str();
}

TEST(FormatNumber, FixedLocaleIndependentForms) {
  EXPECT_EQ(format_number(0.1), "0.1");
  EXPECT_EQ(format_number(0.25), "0.25");
  EXPECT_EQ(format_number(36000.0), "36000");
  EXPECT_EQ(format_number(36000.02), "36000.02");
  EXPECT_EQ(format_number(1.0 / 3.0), "0.333333333");
  EXPECT_EQ(format_number(1.5e-7), "1.5e-07");
  EXPECT_EQ(format_number(1e21), "1e+21");
  EXPECT_EQ(format_number(-2.5), "-2.5");
  EXPECT_EQ(format_number(-0.0), "0");
  EXPECT_EQ(format_number(std::numeric_limits<double>::quiet_NaN()), "null");
  EXPECT_EQ(format_number(std::numeric_limits<double>::infinity()), "null");
  // A decimal-comma locale, where the system has one, changes nothing.
  if (std::setlocale(LC_ALL, "de_DE.UTF-8") != nullptr) {
    EXPECT_EQ(format_number(0.25), "0.25");
    std::setlocale(LC_ALL, "C");
  }
}

TEST(FormatClock, HoursMinutesSeconds) {
  EXPECT_EQ(format_clock(0), "0:00:00");
  EXPECT_EQ(format_clock(3725.4), "1:02:05");
  EXPECT_EQ(format_clock(59.5), "0:01:00");
  EXPECT_EQ(format_clock(100 * 3600.0), "100:00:00");
  EXPECT_EQ(format_clock(-1), "-");
  EXPECT_EQ(format_clock(std::numeric_limits<double>::quiet_NaN()), "-");
}

TEST(ResultsJson, IsValidJsonWithEveryValue) {
  const Results r = sample_results();
  const auto j = nlohmann::json::parse(results_json(r));
  EXPECT_EQ(j["format"], "hacfrl-results/1");
  EXPECT_EQ(j["run"]["map_name"], "hac_warehouse");
  EXPECT_EQ(j["run"]["map_rows"], 76);
  EXPECT_EQ(j["run"]["robots"], 1000);
  EXPECT_NEAR(j["run"]["robots_per_free_cell"].get<double>(), 1000.0 / 4720.0, 1e-9);
  EXPECT_EQ(j["time"]["ticks"], 2824);
  EXPECT_EQ(j["tasks"]["tasks_created"], 10);
  EXPECT_EQ(j["tasks"]["success_rate"], 0.6);
  EXPECT_EQ(j["tasks"]["completion_time"]["p95"], 300.5);
  EXPECT_EQ(j["auction"]["auction_latency"]["count"], 9);
  EXPECT_EQ(j["auction"]["auction_over_optimal"], 1.0625);
  EXPECT_EQ(j["robots"]["energy_total_j"].get<double>(), 1234567.89);  // 9 significant digits
  EXPECT_EQ(j["safety"]["vertex_conflicts"], 7);
  EXPECT_EQ(j["safety"]["edge_conflicts"], 2);
  EXPECT_EQ(j["messages"]["messages_total"], 169);
  EXPECT_EQ(j["messages"]["trace_hash"], "0123456789abcdef");
  EXPECT_EQ(j["messages"]["by_type"]["fleet.Bid"]["bytes"], 3520);
  const auto& p = j["phase2"];
  EXPECT_EQ(p["reservation"], true);
  EXPECT_EQ(p["window"], 4);
  EXPECT_EQ(p["reservations"], 45678);
  EXPECT_EQ(p["deadlocks_detected"], 13);
  EXPECT_EQ(p["resolved_by_yield"], 10);
  EXPECT_EQ(p["resolved_by_edge"], 3);
  EXPECT_EQ(p["livelocks"], 2);
  EXPECT_EQ(p["make_way"], 21);
  EXPECT_EQ(p["robot_seconds_waiting"], 1234.25);
  EXPECT_EQ(p["longest_wait"], 37.5);
  EXPECT_EQ(p["deadlock_frequency"], 1.25);
  EXPECT_EQ(p["reservation_messages_per_robot_tick"], 0.875);
  EXPECT_EQ(p["detection_messages_per_robot_tick"], 0.0625);
}

TEST(ResultsJson, Phase2KeysInTheDocumentedOrder) {
  const std::string text = results_json(sample_results());
  std::size_t last = text.find("\"phase2\"");
  ASSERT_NE(last, std::string::npos);
  for (const char* key :
       {"reservation", "window", "reservations", "deadlocks_detected", "resolved_by_yield",
        "resolved_by_edge", "livelocks", "make_way", "robot_seconds_waiting", "longest_wait",
        "deadlock_frequency", "reservation_messages_per_robot_tick",
        "detection_messages_per_robot_tick"}) {
    std::string quoted = "\"";  // appends only: GCC 12 warns (-Wrestrict) about "x" + string
    quoted += key;
    quoted += "\": ";
    const std::size_t at = text.find(quoted, last);
    ASSERT_NE(at, std::string::npos) << key;
    last = at;
  }
  EXPECT_LT(last, text.find("\"messages\""));
  // A Phase 1-only run still writes the object, with reservation false.
  Results off;
  const auto j = nlohmann::json::parse(results_json(off));
  EXPECT_EQ(j["phase2"]["reservation"], false);
  EXPECT_EQ(j["phase2"]["deadlocks_detected"], 0);
}

TEST(ResultsJson, StatesTheConservationEquation) {
  const Results r = sample_results();
  const std::string text = results_json(r);
  EXPECT_NE(text.find("\"conservation\": \"created 10 = on_time 6 + late 2 + expired 1 + "
                      "pending 1\""),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("\"conservation_holds\": true"), std::string::npos);
  EXPECT_TRUE(conservation_holds(r));

  Results broken = r;
  broken.tasks_pending = 0;
  EXPECT_FALSE(conservation_holds(broken));
  EXPECT_EQ(conservation_equation(broken),
            "created 10 != on_time 6 + late 2 + expired 1 + pending 0 (= 9)");
  EXPECT_NE(results_json(broken).find("\"conservation_holds\": false"), std::string::npos);

  Results overflow = r;  // parts that wrap around 2^64 must not look balanced
  overflow.tasks_created = 0;
  overflow.tasks_completed_on_time = std::numeric_limits<std::uint64_t>::max();
  overflow.tasks_completed_late = 1;
  overflow.tasks_expired = overflow.tasks_pending = 0;
  EXPECT_FALSE(conservation_holds(overflow));
}

TEST(ResultsJson, IdenticalResultsGiveIdenticalBytesInAFixedKeyOrder) {
  const Results a = sample_results();
  const Results b = sample_results();
  EXPECT_EQ(results_json(a), results_json(b));
  const std::string text = results_json(a);
  // Sections in the documented order; message types sorted by name.
  std::size_t last = 0;
  for (const char* key :
       {"\"format\"", "\"run\"", "\"time\"", "\"tasks\"", "\"auction\"", "\"robots\"", "\"safety\"",
        "\"phase2\"", "\"messages\"", "\"fleet.Announce\"", "\"fleet.Award\"", "\"fleet.Bid\""}) {
    const std::size_t at = text.find(key, last);
    ASSERT_NE(at, std::string::npos) << key;
    last = at;
  }
  EXPECT_EQ(text.substr(0, 39), "{\n  \"format\": \"hacfrl-results/1\",\n  \"ru");
  EXPECT_EQ(text.back(), '\n');
}

TEST(ResultsJson, EscapesStringsAndWritesNullForNonFinite) {
  Results r;
  r.map_name = "a \"quoted\"\\name\n";
  r.success_rate = std::numeric_limits<double>::quiet_NaN();
  const std::string text = results_json(r);
  const auto j = nlohmann::json::parse(text);
  EXPECT_EQ(j["run"]["map_name"], "a \"quoted\"\\name\n");
  EXPECT_TRUE(j["tasks"]["success_rate"].is_null());
}

TEST(WallJson, ExactText) {
  WallStats w;
  w.wall_seconds = 12.5;
  w.ms_per_tick_mean = 3.25;
  w.ms_per_tick_p95 = 4;
  w.messages_per_second = 1.5e6;
  w.auction_wall_us_mean = 17.125;
  w.threads = 2;
  w.procs = 3;
  w.members_lost.push_back({2, 101, 100});
  std::ostringstream s;
  write_wall_json(w, s);
  EXPECT_EQ(s.str(),
            "{\n"
            "  \"format\": \"hacfrl-wall/1\",\n"
            "  \"wall_seconds\": 12.5,\n"
            "  \"ms_per_tick_mean\": 3.25,\n"
            "  \"ms_per_tick_p95\": 4,\n"
            "  \"messages_per_second\": 1500000,\n"
            "  \"auction_wall_us_mean\": 17.125,\n"
            "  \"threads\": 2,\n"
            "  \"procs\": 3,\n"
            "  \"lockstep_rounds\": 0,\n"
            "  \"members_lost\": {\n"
            "    \"2\": {\n"
            "      \"last_tick\": 100,\n"
            "      \"taken_over_after_tick\": 101\n"
            "    }\n"
            "  }\n"
            "}\n");
}

TEST(SeriesCsv, HeaderAndOneLinePerTick) {
  std::vector<TickSample> series(2);
  series[0] = {0, 0.0, 1, 2, 3, 4, 5, 6, 7, 0.75};
  series[1] = {1, 0.5, 8, 9, 10, 11, 12, 13, 14, 1.0 / 3.0};
  std::ostringstream s;
  write_series_csv(series, s);
  EXPECT_EQ(s.str(),
            "tick,time,moving,idle,charging,open_tasks,completed,vertex_conflicts,"
            "edge_conflicts,battery_mean\n"
            "0,0,1,2,3,4,5,6,7,0.75\n"
            "1,0.5,8,9,10,11,12,13,14,0.333333333\n");
}

TEST(SummaryTable, ShowsTheHeadlineFiguresAligned) {
  WallStats w;
  w.wall_seconds = 12.5;
  w.ms_per_tick_mean = 3.25;
  w.ms_per_tick_p95 = 4.5;
  w.threads = 2;
  const std::string t = summary_table(sample_results(), w);
  for (const char* part : {"success rate 60.0 %",
                           "deadline misses",
                           "30.0 % of created",
                           "completion time",
                           "12.25 s",
                           "p50 100.0 s",
                           "p95 300.5 s",
                           "energy per task",
                           "154321 J",
                           "98765 cells",
                           "vertex conflicts",
                           "edge conflicts",
                           "fleet.Announce",
                           "71.0 %",
                           "0.212 per free cell",
                           "ticks",
                           "1412 s",
                           "0:23:32",
                           "12.50 s",
                           "2 threads",
                           "ms per tick",
                           "3.25",
                           "p95 4.50",
                           "created 10 = on_time 6",
                           "1.06"})
    EXPECT_NE(t.find(part), std::string::npos) << "missing \"" << part << "\" in\n" << t;
  // Values are right-aligned: the value column ends at the same place on every row.
  std::istringstream lines(t);
  std::string line;
  std::size_t end_of_created = 0, end_of_ticks = 0;
  while (std::getline(lines, line)) {
    EXPECT_EQ(line.find_last_not_of(' ') + 1, line.size()) << "trailing spaces: " << line;
    if (line.starts_with("  created ")) end_of_created = line.find("10") + 2;
    if (line.starts_with("  ticks ")) end_of_ticks = line.find("2824") + 4;
  }
  EXPECT_GT(end_of_created, 0u);
  EXPECT_EQ(end_of_created, end_of_ticks) << t;
  // Message types: the largest first.
  EXPECT_LT(t.find("fleet.Announce"), t.find("fleet.Bid"));
  EXPECT_LT(t.find("fleet.Bid"), t.find("fleet.Award"));
}

TEST(SummaryTable, ShowsThePhase2Block) {
  WallStats w;
  const std::string t = summary_table(sample_results(), w);
  for (const char* part : {"Phase 2",
                           "reservation",
                           "window 4 cells",
                           "deadlocks detected",
                           "13",
                           "resolved by yield",
                           "76.9 %",
                           "resolved by edge",
                           "23.1 %",
                           "livelocks",
                           "make-way requests",
                           "1234 robot-s",
                           "longest single wait 37.50 s",
                           "deadlock frequency",
                           "1.25 %",
                           "0.875",
                           "0.0625"})
    EXPECT_NE(t.find(part), std::string::npos) << "missing \"" << part << "\" in\n" << t;
  EXPECT_LT(t.find("edge conflicts"), t.find("Phase 2"));
  EXPECT_LT(t.find("Phase 2"), t.find("Messages"));

  Results whole = sample_results();
  whole.window = 0;
  EXPECT_NE(summary_table(whole, w).find("the whole path"), std::string::npos);
  whole.window = 1;
  EXPECT_NE(summary_table(whole, w).find("window 1 cell\n"), std::string::npos);

  Results off = sample_results();
  off.reservation = false;
  const std::string o = summary_table(off, w);
  EXPECT_NE(o.find("Phase 1 only"), std::string::npos) << o;
  EXPECT_EQ(o.find("deadlocks detected"), std::string::npos) << o;
}

TEST(SummaryTable, FlagsBrokenConservation) {
  Results r = sample_results();
  r.tasks_pending = 5;
  EXPECT_NE(summary_table(r, {}).find("BROKEN"), std::string::npos);
}

TEST(WallStatsPath, BesideTheResults) {
  EXPECT_EQ(wall_stats_path("results.json"), "results.wall.json");
  EXPECT_EQ(wall_stats_path("out/run1.json"), "out/run1.wall.json");
  EXPECT_EQ(wall_stats_path("/a/b/res"), "/a/b/res.wall.json");
}

class AtomicWrite : public ScratchDir {};

TEST_F(AtomicWrite, WritesAndReplacesLeavingNoTemporaryFile) {
  const auto file = dir() / "r.json";
  ASSERT_TRUE(write_file_atomic(file, "first"));
  EXPECT_EQ(read_file(file), "first");
  ASSERT_TRUE(write_file_atomic(file, "second, longer"));
  EXPECT_EQ(read_file(file), "second, longer");
  ASSERT_TRUE(write_file_atomic(file, ""));
  EXPECT_EQ(read_file(file), "");
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir())) ++entries;
  EXPECT_EQ(entries, 1u);
}

TEST_F(AtomicWrite, RelativePathInTheWorkingDirectory) {
  const auto cwd = std::filesystem::current_path();
  std::filesystem::current_path(dir());
  const auto ok = write_file_atomic("plain.json", "x");
  std::filesystem::current_path(cwd);
  ASSERT_TRUE(ok) << ok.error();
  EXPECT_EQ(read_file(dir() / "plain.json"), "x");
}

TEST_F(AtomicWrite, MissingDirectoryIsNamed) {
  const auto file = dir() / "no_such_dir" / "r.json";
  const auto ok = write_file_atomic(file, "x");
  ASSERT_FALSE(ok);
  EXPECT_EQ(ok.error(), "cannot write " + file.string() + ": directory " +
                            (dir() / "no_such_dir").string() + " does not exist");
  EXPECT_FALSE(check_writable(file));
}

TEST_F(AtomicWrite, DirectoryAndFileInPlaceOfADirectory) {
  const auto is_dir = write_file_atomic(dir(), "x");
  ASSERT_FALSE(is_dir);
  EXPECT_NE(is_dir.error().find("is a directory"), std::string::npos) << is_dir.error();
  write_file(dir() / "plain", "x");
  const auto under_file = write_file_atomic(dir() / "plain" / "r.json", "x");
  ASSERT_FALSE(under_file);
  EXPECT_NE(under_file.error().find("is not a directory"), std::string::npos);
}

TEST_F(AtomicWrite, ReadOnlyDirectoryIsNamed) {
  if (::geteuid() == 0) GTEST_SKIP() << "root writes into read-only directories";
  const auto ro = dir() / "ro";
  std::filesystem::create_directory(ro);
  std::filesystem::permissions(
      ro, std::filesystem::perms::owner_read | std::filesystem::perms::owner_exec);
  const auto ok = write_file_atomic(ro / "r.json", "x");
  std::filesystem::permissions(ro, std::filesystem::perms::owner_all);
  ASSERT_FALSE(ok);
  EXPECT_NE(ok.error().find("directory " + ro.string() + " is not writable"), std::string::npos)
      << ok.error();
}

}  // namespace
}  // namespace hac::fleet
