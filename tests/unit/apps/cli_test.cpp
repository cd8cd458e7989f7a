// The hacfrl command as a user meets it: the built binary (HACFRL_BIN) run through the shell
// in a scratch directory, its exit code, stdout, stderr and the files it writes.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "../actors/scratch_dir.hpp"
#include "hac/fleet/config_io.hpp"

namespace hac::fleet {
namespace {

using test::read_file;
using test::write_file;

struct Outcome {
  int code = -1;  ///< exit code; -1 when killed (e.g. by the timeout)
  std::string out, err;
};

class Cli : public test::ScratchDir {
 protected:
  /// Runs `hacfrl <args>` (shell syntax) in dir(), at most `timeout_s` seconds.
  Outcome hacfrl(const std::string& args, int timeout_s = 120) const {
    const std::string cmd = "cd '" + dir().string() + "' && timeout " + std::to_string(timeout_s) +
                            " '" + HACFRL_BIN + "' " + args +
                            " >stdout.txt 2>stderr.txt </dev/null";
    const int status = std::system(cmd.c_str());
    Outcome o;
    if (WIFEXITED(status)) o.code = WEXITSTATUS(status);
    if (o.code == 124) o.code = -1;  // timeout(1) killed it
    o.out = read_file(dir() / "stdout.txt");
    o.err = read_file(dir() / "stderr.txt");
    return o;
  }

  /// Expects exit code 2 and `part` in stderr.
  void expect_bad_input(const std::string& args, const std::string& part) const {
    SCOPED_TRACE("hacfrl " + args);
    const Outcome o = hacfrl(args);
    EXPECT_EQ(o.code, 2) << o.err;
    EXPECT_NE(o.err.find(part), std::string::npos) << "stderr:\n" << o.err;
  }
};

// --- Help ---------------------------------------------------------------------------------

TEST_F(Cli, HelpDocumentsEveryOptionWithDefaults) {
  const Outcome top = hacfrl("--help");
  EXPECT_EQ(top.code, 0);
  EXPECT_NE(top.out.find("run"), std::string::npos);
  EXPECT_NE(top.out.find("demo"), std::string::npos);
  EXPECT_NE(top.out.find("experiment"), std::string::npos);

  const Outcome run = hacfrl("run --help");
  EXPECT_EQ(run.code, 0);
  const std::string window = "--window N=" + std::to_string(ReservationParams{}.window);
  EXPECT_NE(run.out.find(window), std::string::npos) << window << " in\n" << run.out;
  for (const char* part : {"--config",
                           "--map ",
                           "--map-kind",
                           "--robots N=1000",
                           "--robot-mix",
                           "--tasks N=5000",
                           "--rate R=4",
                           "--task-file",
                           "--allocator NAME=hacfrl",
                           "--seed N=1",
                           "--threads N=0",
                           "--duration S=0",
                           "--output FILE=results.json",
                           "--trace",
                           "--series",
                           "--set",
                           "--reservation on|off=on",
                           "--no-deadlock-handling",
                           "roundrobin",
                           "--print-config",
                           "--no-progress",
                           "--progress",
                           "per second",
                           "Exit codes"})
    EXPECT_NE(run.out.find(part), std::string::npos) << part << " in\n" << run.out;
}

TEST_F(Cli, NoSubcommandIsBadInput) {
  const Outcome o = hacfrl("");
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("subcommand"), std::string::npos) << o.err;
}

// --- Bad option values --------------------------------------------------------------------

TEST_F(Cli, BadOptionValuesExitWithTwoAndNameTheOption) {
  expect_bad_input("run --robots abc", "--robots abc: robots: expected a whole number");
  expect_bad_input("run --robots -5", "--robots -5: robots: must not be negative, is -5");
  expect_bad_input("run --seed -1", "--seed -1: sim.seed: must not be negative");
  expect_bad_input("run --threads 5000", "--threads: sim.threads: must be in [0, 1024]");
  expect_bad_input("run --robots 0", "--robots: robots: must be at least 1, is 0");
  expect_bad_input("run --rate -1", "--rate: tasks.rate: must be greater than 0");
  expect_bad_input("run --allocator best",
                   "--allocator best: allocator: expected hacfrl, greedy, optimal or roundrobin");
  expect_bad_input("run --allocator roundrobin",
                   "--allocator: allocator: roundrobin deals out the errands of a League of Robot "
                   "Runners instance");
  expect_bad_input("run --reservation maybe", "--reservation maybe: expected on or off");
  // Both classes have a share, but one robot is of one class only: nothing would be carried.
  expect_bad_input(
      "run --robots 1 --robot-mix agv:1,heavy:1 --set tasks.payload_min=80 --set "
      "tasks.payload_max=90",
      "tasks.payload_min: 80 kg is more than the one robot carries (at most 50 kg): no task could "
      "be "
      "delivered; too few robots for a share of heavy");
  expect_bad_input("run --window -1", "--window -1: reservation.window: must not be negative");
  expect_bad_input("run --window x", "--window x: reservation.window: expected a whole number");
  expect_bad_input("run --set reservation.delta=1",
                   "--set: reservation.delta: must be at least 2, is 1");
  expect_bad_input("run --set reservation.zone_size=2",
                   "--set: reservation.zone_size: must be at least 4, is 2");
  expect_bad_input("run --robot-mix agv:1,robot:2",
                   "no robot class is named \"robot\"; the classes are agv, fast, heavy, drone");
  expect_bad_input("run --robot-mix agv:0", "--robot-mix agv:0: the shares sum to 0");
  expect_bad_input("run --map-kind png", "--map-kind png: expected generated, movingai or lorr");
  expect_bad_input("run --map-kind movingai", "map.path: is empty");
  expect_bad_input("run --map layout.txt", "cannot tell the map kind from the extension");
  expect_bad_input("run --set auction.lamda1=1", "did you mean \"lambda1\"");
  expect_bad_input("run --set auction.lambda1=-1",
                   "--set: auction.lambda1: must not be negative, is -1");
  expect_bad_input("run --no-such-option", "no-such-option");
  expect_bad_input("run --progress --no-progress", "exclude each other");
  // Numbers that would overflow a tick count, the task list or a class index.
  expect_bad_input("run --duration 1e300",
                   "--duration: sim.duration: must be in [0, 1e+09], is 1e+300");
  expect_bad_input("run --set sim.max_duration=1e300", "sim.max_duration: must be in (0, 1e+09]");
  expect_bad_input("run --set robot_classes[0].speed=1e-300",
                   "robot_classes[0].speed: 1e-300 cells/s is more than 1000 times slower than the "
                   "fastest class");
  expect_bad_input("run --duration 1e9 --set robot_classes[1].speed=10", "ticks of 0.1 s");
  expect_bad_input("run --duration 0.1", "sim.duration: 0.1 s is shorter than one tick (0.5 s");
  expect_bad_input("run --tasks 1000000000", "--tasks: tasks.count: must be in [1, 1e+07]");
  expect_bad_input("run --set robot_classes[99999999999999999999].speed=7",
                   "there are 4 robot classes");
  expect_bad_input("run --procs 32", "--procs: Value 32 not in range 1 to 20");
  expect_bad_input("run --embed 5 --group g --robots 3", "--embed 5: the fleet has robots 0 to 2");
  expect_bad_input("run --embed 1 --embed 1 --group g --robots 3", "--embed 1: given twice");
  expect_bad_input("demo --seed -1",
                   "--seed: expected a whole number from 0 to 18446744073709551615, got '-1'");
  expect_bad_input("train --seed 99999999999999999999", "--seed: expected a whole number");
  expect_bad_input("run --policy .", "--policy: .: is not a regular file");
  expect_bad_input("run --config /dev/zero", "/dev/zero: is not a regular file");
  expect_bad_input("train --quick --reward 1e308,1,1", "\"1e308\" is more than 1e6");
  expect_bad_input("train --quick --log ''", "--log: must not be empty");
  write_file(dir() / "greedy.yaml", "allocator: greedy\n");
  expect_bad_input("train --quick --config greedy.yaml",
                   "greedy.yaml: allocator: training learns the bid adjustment");
  write_file(dir() / "out.yaml", "trace: t.jsonl\n");
  expect_bad_input("train --quick --config out.yaml",
                   "out.yaml: trace: training writes no run files");
  expect_bad_input("run --set network.partition_zone=-5",
                   "network.partition_zone: must be at least -1, is -5");
  expect_bad_input("run --robots 3 --set network.partition_zone=1000",
                   "network.partition_zone: 1000, but the map has 24 zones (0 to 23; -1 = none)");
}

// Tasks hours apart: between them every task so far has ended, which is waiting, not a
// stall (the run ended 30 minutes after the first delivery, with two tasks never created).
TEST_F(Cli, ARunWaitsForSparseArrivals) {
  const Outcome o = hacfrl(
      "run --robots 3 --tasks 3 --rate 3e-4 --set sim.max_duration=100000 --no-progress --output "
      "r.json");
  EXPECT_EQ(o.code, 0) << o.err;
  EXPECT_NE(read_file(dir() / "r.json").find("\"tasks_created\": 3"), std::string::npos);
  EXPECT_EQ(o.err.find("had not arrived"), std::string::npos) << o.err;
}

// SIGTERM (as Ctrl-C) stops a single-process run after its current tick, says so, exits 1.
// (SIGTERM rather than SIGINT: a background job of a script ignores SIGINT until the run
// installs its handler.)
TEST_F(Cli, ASignalStopsARunWithAMessage) {
  const std::string cmd =
      "cd '" + dir().string() + "' && { timeout 300 '" + HACFRL_BIN +
      "' run --robots 2000 --tasks 50000 --no-progress --output r.json 2>stderr.txt & "
      "pid=$!; sleep 3; kill -TERM $pid; wait $pid; }";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string err = read_file(dir() / "stderr.txt");
  EXPECT_NE(err.find("hacfrl: interrupted at tick"), std::string::npos) << err;
}

// Two robots on a 1 x 2 map can never do their tasks: the run stops as stalled, and says so.
TEST_F(Cli, AStalledRunSaysWhyItStopped) {
  write_file(dir() / "two.map", "type octile\nheight 1\nwidth 2\nmap\n..\n");
  const Outcome o = hacfrl("run --map two.map --robots 2 --tasks 3 --no-progress --output r.json");
  EXPECT_EQ(o.code, 0) << o.err;
  EXPECT_NE(
      o.err.find(
          "hacfrl: note: the run stopped at 1800 s, before sim.max_duration: no task had ended for "
          "1800 s while 3 were open"),
      std::string::npos)
      << o.err;
  // The 3 open tasks are past their deadlines (at most 600 s): misses, though not ended.
  EXPECT_NE(read_file(dir() / "r.json").find("\"deadline_misses\": 3,"), std::string::npos)
      << read_file(dir() / "r.json");
}

// One robot of three is drained and runs flat on its way to the charger at the end of a
// one-wide corridor: its body cuts the corridor and the run stalls. The note says so and names
// the setting; with it, the battery is swapped a minute later and every task ends.
TEST_F(Cli, AStallBehindAFlatRobotNamesRescueAndRescueEndsIt) {
  write_file(dir() / "line.map",
             "type octile\nheight 1\nwidth 120\nmap\nC" + std::string(119, '.') + "\n");
  const std::string args =
      "run --map line.map --robots 3 --tasks 5 --seed 3 --no-progress --output r.json "
      "--set faults.drain_fraction=0.34 --set faults.crash_start=1 --set faults.crash_end=2";
  const Outcome stalled = hacfrl(args);
  EXPECT_EQ(stalled.code, 0) << stalled.err;
  EXPECT_NE(stalled.err.find(
                "no task had ended for 1800 s while 4 were open (pending in the results); 1 robot "
                "ran flat and its body stayed where it stopped (--set sim.rescue_after=S"),
            std::string::npos)
      << stalled.err;
  const Outcome rescued = hacfrl(args + " --set sim.rescue_after=60");
  EXPECT_EQ(rescued.code, 0) << rescued.err;
  EXPECT_EQ(rescued.err.find("the run stopped"), std::string::npos) << rescued.err;
  const std::string json = read_file(dir() / "r.json");
  EXPECT_NE(json.find("\"tasks_pending\": 0,"), std::string::npos) << json;
  EXPECT_NE(json.find("\"robots_rescued\": 1"), std::string::npos) << json;
}

// A rate so low that no arrival comes within the horizon (arrival times past what virtual
// time can hold) ends at the horizon instead of spinning on them.
TEST_F(Cli, ArrivalsBeyondAnyHorizonDoNotHangTheRun) {
  const Outcome o = hacfrl(
      "run --robots 3 --tasks 5 --rate 1e-10 --duration 100 --no-progress --output r.json", 60);
  EXPECT_EQ(o.code, 0) << o.err;
  EXPECT_NE(read_file(dir() / "r.json").find("\"tasks_created\": 0"), std::string::npos);
  EXPECT_NE(
      o.err.find("hacfrl: note: 5 of the 5 tasks had not arrived when the run ended at 100 s"),
      std::string::npos)
      << o.err;
}

TEST_F(Cli, BadConfigFilesNameFileLineAndField) {
  expect_bad_input("run --config missing.yaml", "missing.yaml: does not exist");
  write_file(dir() / "typo.yaml", "robots: 10\ntasks:\n  rat: 2\n");
  expect_bad_input(
      "run --config typo.yaml",
      "typo.yaml:3:3: tasks.rat: unknown key \"rat\" in tasks; did you mean \"rate\"?");
  write_file(dir() / "type.yaml", "robot_classes:\n  - name: a\n    speed: fast\n");
  expect_bad_input("run --config type.yaml",
                   "type.yaml:3:12: robot_classes[0].speed: expected a number, got \"fast\"");
  write_file(dir() / "syntax.yaml", "robots: [1, 2\n");
  expect_bad_input("run --config syntax.yaml", "syntax.yaml:");
  write_file(dir() / "range.yaml", "tasks:\n  priority_min: 1.5\n");
  expect_bad_input("run --config range.yaml",
                   "range.yaml:2:17: tasks.priority_min: must be in (0, 1), is 1.5");
  write_file(dir() / "zone.yaml", "robots: 10\nreservation:\n  window: 0\n  zone_size: 2\n");
  expect_bad_input("run --config zone.yaml",
                   "zone.yaml:4:14: reservation.zone_size: must be at least 4, is 2");
  write_file(dir() / "rr.yaml", "robots: 10\nallocator: roundrobin\n");
  expect_bad_input("run --config rr.yaml", "rr.yaml:2:12: allocator: roundrobin deals out");
}

TEST_F(Cli, BadMapFilesNameFileAndLine) {
  write_file(dir() / "bad.map", "type octile\nheight 3\nwidth 4\nmap\n....\n...\n....\n");
  expect_bad_input("run --map bad.map", "bad.map:6");
  expect_bad_input("run --map missing.map", "missing.map");
  write_file(dir() / "small.map", "type octile\nheight 2\nwidth 3\nmap\n...\n.@.\n");
  expect_bad_input("run --map small.map --robots 6", "6 robots do not fit on the 5 free cells");
  expect_bad_input("run --set map.warehouse.pick_stations=100000", "map.warehouse.");
}

TEST_F(Cli, UnwritableOutputIsFoundBeforeTheRun) {
  expect_bad_input("run --output no_dir/r.json", "directory no_dir does not exist");
  expect_bad_input("run --series no_dir/s.csv", "directory no_dir does not exist");
  expect_bad_input("run --trace no_dir/t.jsonl", "directory no_dir does not exist");
  expect_bad_input("run --output r.json --trace r.json", "trace");
  expect_bad_input("run --output r.json --trace ./r.json", "is also where output is written");
  // Root may write anywhere by access(), but no file can be created in /sys.
  expect_bad_input("run --output /sys/r.json", "cannot create a file in /sys");
  expect_bad_input("train --quick --out p.bin --curve p.bin",
                   "--curve: p.bin is also where --out is written");
  // Nor over a device (a new file would be renamed over it), nor over the run's inputs.
  expect_bad_input("run --output /dev/null",
                   "cannot write /dev/null: it exists and is not a regular file");
  write_file(dir() / "in.map", "type octile\nheight 2\nwidth 3\nmap\n...\n...\n");
  expect_bad_input("run --map in.map --robots 2 --trace ./in.map",
                   "is the run's map.path: writing it would destroy it");
  write_file(dir() / "in.yaml", "robots: 10\n");
  expect_bad_input("run --config in.yaml --series in.yaml",
                   "--series: in.yaml is the --config file");
}

// No output of any subcommand may be written over a file it reads: the files a LoRR
// instance names, a --policy, train's --config, experiment's inputs.
TEST_F(Cli, NoOutputOverwritesAnInput) {
  write_file(dir() / "m.map",
             "type octile\nheight 4\nwidth 6\nmap\n......\n.@@@@.\n......\n......\n");
  write_file(dir() / "a.agents", "3\n0\n5\n18\n");
  write_file(dir() / "t.tasks", "6\n13\n20\n3\n17\n22\n1\n");
  write_file(dir() / "inst.json",
             "{\"mapFile\": \"m.map\", \"agentFile\": \"a.agents\", \"teamSize\": 3,\n"
             " \"taskFile\": \"t.tasks\", \"numTasksReveal\": 1}\n");
  expect_bad_input("run --map inst.json --robots 3 --tasks 6 --output m.map",
                   "output: m.map is map.path's mapFile");
  expect_bad_input("run --map inst.json --robots 3 --tasks 6 --trace a.agents",
                   "trace: a.agents is map.path's agentFile");
  expect_bad_input("run --map m.map --robots 3 --task-file inst.json --series t.tasks",
                   "series: t.tasks is tasks.file's taskFile");
  expect_bad_input("run --map inst.json --robots 3 --tasks 6 --output ./t.tasks",
                   "is map.path's taskFile");
  write_file(dir() / "p.bin", "weights");
  expect_bad_input("run --robots 5 --tasks 5 --policy p.bin --output p.bin",
                   "--output: p.bin is the --policy file: writing it would destroy it");
  write_file(dir() / "k.yaml", "robots: 10\n");
  expect_bad_input("train --quick --config k.yaml --out k.yaml",
                   "--out: k.yaml is the --config file");
  expect_bad_input("train --quick --config k.yaml --log ./k.yaml",
                   "--log: ./k.yaml is the --config file");
  expect_bad_input("experiment --kind density --points 2 --config k.yaml --out k.yaml",
                   "--out: k.yaml is the --config file");
  expect_bad_input("experiment --kind lorr --instance inst.json --steps 5 --out t.tasks",
                   "--out: t.tasks is the instance's taskFile");
  expect_bad_input("experiment --kind policy --policy a=p.bin --out p.bin",
                   "--out: p.bin is a --policy file");
  for (const char* f : {"m.map", "a.agents", "t.tasks", "p.bin", "k.yaml"})
    EXPECT_EQ(read_file(dir() / f).find("{"), std::string::npos) << f << " was written over";
}

// Names near the file name limit are written (the temporary file beside them too), quotes
// and stray bytes in a map's name still give JSON, and shares whose sum overflows a double
// are bad input.
TEST_F(Cli, OddNamesAndHugeSharesAreHandled) {
  const std::string long_name(240, 'c');
  const Outcome o =
      hacfrl("run --robots 5 --tasks 5 --no-progress --output " + long_name + ".json");
  EXPECT_EQ(o.code, 0) << o.err;
  EXPECT_TRUE(std::filesystem::exists(dir() / (long_name + ".json")));
  EXPECT_TRUE(std::filesystem::exists(dir() / (long_name + ".wall.json")));
  write_file(dir() / "we\"ird\\\xff.map", "type octile\nheight 2\nwidth 3\nmap\n...\n...\n");
  const Outcome q =
      hacfrl("run --map 'we\"ird\\\xff.map' --robots 2 --tasks 3 --trace t.jsonl --output r.json");
  ASSERT_EQ(q.code, 0) << q.err;
  std::istringstream trace(read_file(dir() / "t.jsonl"));
  std::string first;
  std::getline(trace, first);
  EXPECT_NO_THROW((void)nlohmann::json::parse(first)) << first;
  EXPECT_NO_THROW((void)nlohmann::json::parse(read_file(dir() / "r.json")));
  expect_bad_input("run --robots 2 --tasks 2 --robot-mix agv:1e308,fast:1e308",
                   "robot_classes: the shares sum to more than a double holds");
  expect_bad_input(
      "run --robots 2 --tasks 2 --set tasks.share_transport=1e308 --set tasks.share_pick=1e308",
      "tasks: share_transport + share_pick + share_restock is more than a double holds");
}

TEST_F(Cli, ATaskFileWithFewerTasksThanAskedSaysSo) {
  write_file(dir() / "m.map", "type octile\nheight 2\nwidth 3\nmap\n...\n...\n");
  write_file(dir() / "a.agents", "2\n0\n5\n");
  write_file(dir() / "t.tasks", "1\n3\n");
  write_file(dir() / "i.json",
             "{\"mapFile\": \"m.map\", \"agentFile\": \"a.agents\", \"teamSize\": 2, "
             "\"taskFile\": \"t.tasks\", \"numTasksReveal\": 1}");
  const Outcome o = hacfrl("run --map i.json --robots 2 --tasks 6 --output '' --no-progress");
  EXPECT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.err.find("note: 5 of the 6 tasks are not in the task file, or had not arrived, when "
                       "the run ended"),
            std::string::npos)
      << o.err;
}

TEST_F(Cli, PrintConfigThatCannotBeWrittenIsAnError) {
  const std::string cmd =
      "'" + std::string(HACFRL_BIN) + "' run --print-config > /dev/full 2>/dev/null";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
}

// A write that fails after the run (here: files are limited to 2 KiB, and the results file is
// larger) is an error, exit 1, and the summary does not list the file as written.
TEST_F(Cli, AFailedWriteIsAnErrorAndTheSummarySaysSo) {
  const std::string cmd =
      "cd '" + dir().string() + "' && (trap '' XFSZ; ulimit -f 2; exec '" + HACFRL_BIN +
      "' run --robots 5 --tasks 5 --no-progress --output r.json 2>stderr.txt) | cat > stdout.txt";
  ASSERT_EQ(std::system(cmd.c_str()), 0);  // the pipeline's status is cat's
  const std::string out = read_file(dir() / "stdout.txt"), err = read_file(dir() / "stderr.txt");
  EXPECT_NE(err.find("cannot write r.json"), std::string::npos) << err;
  EXPECT_NE(out.find("results: r.json NOT WRITTEN"), std::string::npos) << out;
  EXPECT_NE(out.find("wall stats: r.wall.json\n"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir() / "r.json"));
  const std::string status =
      "cd '" + dir().string() + "' && (trap '' XFSZ; ulimit -f 2; exec '" + HACFRL_BIN +
      "' run --robots 5 --tasks 5 --no-progress --output r.json) > /dev/null 2>&1";
  const int rc = std::system(status.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 1);
}

// --- The effective configuration ----------------------------------------------------------

TEST_F(Cli, PrintConfigOfTheDefaultsIsTheDumpOfTheDefaults) {
  const Outcome o = hacfrl("run --print-config");
  EXPECT_EQ(o.code, 0) << o.err;
  const FleetConfig defaults;
  EXPECT_EQ(o.out, dump_config_yaml(defaults));
  EXPECT_EQ(o.err, "");
}

TEST_F(Cli, OptionsOverrideTheFileAndSetComesLast) {
  write_file(dir() / "c.yaml", "robots: 5\ntasks:\n  rate: 3\nallocator: greedy\n");
  const Outcome o = hacfrl(
      "run --config c.yaml --robots 7 --robot-mix agv:1 --set auction.lambda1=0.75 "
      "--set robot_classes[1].speed=3 --seed 9 --threads 2 --duration 60 --tasks 11 "
      "--output out.json --trace t.jsonl --series s.csv --print-config");
  ASSERT_EQ(o.code, 0) << o.err;
  auto cfg = parse_config_yaml(o.out, "stdout");
  ASSERT_TRUE(cfg.has_value()) << cfg.error().message();
  EXPECT_EQ(cfg->robots, 7u);                        // option over file
  EXPECT_EQ(cfg->tasks.rate, 3.0);                   // file over default
  EXPECT_EQ(cfg->allocator, AllocatorKind::greedy);  // file
  EXPECT_EQ(cfg->auction.lambda1, 0.75);
  EXPECT_EQ(cfg->classes[0].share, 1.0);
  EXPECT_EQ(cfg->classes[1].share, 0.0);
  EXPECT_EQ(cfg->classes[1].speed, 3.0);
  EXPECT_EQ(cfg->sim.seed, 9u);
  EXPECT_EQ(cfg->sim.threads, 2u);
  EXPECT_EQ(cfg->sim.duration, 60.0);
  EXPECT_EQ(cfg->tasks.count, 11u);
  EXPECT_EQ(cfg->output, "out.json");
  EXPECT_EQ(cfg->trace, "t.jsonl");
  EXPECT_EQ(cfg->series, "s.csv");
}

TEST_F(Cli, ReservationOptionsSetThePhase2Keys) {
  const Outcome o =
      hacfrl("run --reservation off --window 0 --no-deadlock-handling --print-config");
  ASSERT_EQ(o.code, 0) << o.err;
  auto cfg = parse_config_yaml(o.out, "stdout");
  ASSERT_TRUE(cfg.has_value()) << cfg.error().message();
  EXPECT_FALSE(cfg->reservation.enabled);
  EXPECT_EQ(cfg->reservation.window, 0u);
  EXPECT_FALSE(cfg->reservation.deadlock_handling);

  // Options override the file.
  write_file(dir() / "r.yaml", "reservation:\n  enabled: false\n  window: 9\n");
  const Outcome on = hacfrl("run --config r.yaml --reservation on --print-config");
  ASSERT_EQ(on.code, 0) << on.err;
  cfg = parse_config_yaml(on.out, "stdout");
  ASSERT_TRUE(cfg.has_value()) << cfg.error().message();
  EXPECT_TRUE(cfg->reservation.enabled);
  EXPECT_EQ(cfg->reservation.window, 9u);
  EXPECT_TRUE(cfg->reservation.deadlock_handling);

  // roundrobin is accepted with a LoRR map.
  const Outcome rr = hacfrl("run --map inst.json --allocator roundrobin --print-config");
  ASSERT_EQ(rr.code, 0) << rr.err;
  EXPECT_NE(rr.out.find("allocator: roundrobin"), std::string::npos);
}

TEST_F(Cli, MapOptionTellsTheKindFromTheExtension) {
  write_file(dir() / "m.map", "type octile\nheight 2\nwidth 3\nmap\n...\n...\n");
  const Outcome o = hacfrl("run --map m.map --print-config");
  ASSERT_EQ(o.code, 0) << o.err;
  auto cfg = parse_config_yaml(o.out, "stdout");
  ASSERT_TRUE(cfg.has_value()) << cfg.error().message();
  EXPECT_EQ(cfg->map.kind, MapSource::Kind::movingai);
  EXPECT_EQ(cfg->map.path, "m.map");

  const Outcome lorr = hacfrl("run --map inst.json --print-config");
  ASSERT_EQ(lorr.code, 0) << lorr.err;
  EXPECT_NE(lorr.out.find("kind: lorr"), std::string::npos);
  const Outcome forced = hacfrl("run --map m.txt --map-kind movingai --print-config");
  EXPECT_EQ(forced.code, 0) << forced.err;
  expect_bad_input("run --map m.map --map-kind generated", "built-in layout, not a file");
}

// --- Runs ---------------------------------------------------------------------------------

TEST_F(Cli, DemoStillRuns) {
  const Outcome o = hacfrl("demo --actors 100 --threads 1");
  EXPECT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("trace hash"), std::string::npos) << o.out;
}

TEST_F(Cli, SmallRunWritesResultsWallStatsSeriesAndASummary) {
  const Outcome o = hacfrl(
      "run --robots 20 --tasks 40 --threads 1 --output out.json --series s.csv "
      "--trace t.jsonl");
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(o.err, "");  // no progress bar: stderr is not a terminal
  for (const char* part : {"success rate", "completion time", "vertex conflicts", "ms per tick",
                           "Phase 2", "results: out.json", "wall stats: out.wall.json"})
    EXPECT_NE(o.out.find(part), std::string::npos) << part << " in\n" << o.out;
  const auto results = nlohmann::json::parse(read_file(dir() / "out.json"));
  EXPECT_EQ(results["tasks"]["tasks_created"], 40);
  EXPECT_EQ(results["tasks"]["conservation_holds"], true);
  EXPECT_EQ(results["run"]["robots"], 20);
  EXPECT_TRUE(results["phase2"]["reservation"].is_boolean());
  EXPECT_TRUE(results["phase2"]["deadlocks_detected"].is_number_unsigned());
  const auto wall = nlohmann::json::parse(read_file(dir() / "out.wall.json"));
  EXPECT_GT(wall["wall_seconds"].get<double>(), 0.0);
  const std::string series = read_file(dir() / "s.csv");
  EXPECT_EQ(series.rfind("tick,time,", 0), 0u);
  EXPECT_GT(std::count(series.begin(), series.end(), '\n'), 2);
  EXPECT_TRUE(std::filesystem::exists(dir() / "t.jsonl"));
}

TEST_F(Cli, ForcedProgressGoesToStderr) {
  const Outcome o = hacfrl("run --robots 10 --tasks 10 --threads 1 --output '' --progress");
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.err.find("10/10 tasks"), std::string::npos) << o.err;
  EXPECT_EQ(o.out.find("\r"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir() / "results.json"));
}

TEST_F(Cli, SameSeedSameResultsFileAtOneAndTwoThreads) {
  const std::string run = "run --robots 30 --tasks 60 --seed 7 --no-progress ";
  const Outcome one = hacfrl(run + "--threads 1 --output one.json", 60);
  ASSERT_EQ(one.code, 0) << one.err;
  const Outcome two = hacfrl(run + "--threads 2 --output two.json", 60);
  ASSERT_EQ(two.code, 0) << two.err;
  const std::string a = read_file(dir() / "one.json");
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, read_file(dir() / "two.json"));
}

// --- hacfrl experiment ----------------------------------------------------------------------

/// The lines of a CSV file, split into fields (no quoting needed for the ones tested).
std::vector<std::vector<std::string>> read_csv(const std::filesystem::path& file) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(read_file(file));
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::size_t start = 0;
    for (;;) {
      const auto comma = line.find(',', start);
      fields.push_back(line.substr(start, comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    rows.push_back(std::move(fields));
  }
  return rows;
}

/// The CSV columns of the density sweep: the point, then mean and 95% CI of every metric.
std::vector<std::string> density_header() {
  std::vector<std::string> h = {"variant", "robots",    "robots_per_zone", "robots_per_free_cell",
                                "free_cells", "zone_size", "tasks",   "task_rate",
                                "duration_s", "seeds"};
  for (const char* m : {"success_rate", "completion_time", "tasks_completed", "deadlock_frequency",
                        "deadlocks_detected", "resolved_by_yield", "resolved_by_edge", "livelocks",
                        "vertex_conflicts", "edge_conflicts", "messages_total",
                        "messages_per_robot_tick", "reservation_messages_per_robot_tick",
                        "detection_messages_per_robot_tick", "robot_seconds_waiting",
                        "longest_wait", "wall_ms_per_tick"}) {
    h.push_back(std::string(m) + "_mean");
    h.push_back(std::string(m) + "_ci95");
  }
  return h;
}

TEST_F(Cli, ExperimentHelpListsItsOptions) {
  const Outcome o = hacfrl("experiment --help");
  EXPECT_EQ(o.code, 0);
  for (const char* part : {"--kind", "density", "lorr", "--out", "--seeds", "--threads", "--quick",
                           "--config", "--set", "--points", "--duration", "--instance", "--steps",
                           "Exit codes"})
    EXPECT_NE(o.out.find(part), std::string::npos) << part << " in\n" << o.out;
}

TEST_F(Cli, QuickDensityExperimentWritesTheCsvAndATable) {
  const Outcome o =
      hacfrl("experiment --kind density --quick --seeds 2 --threads 1 --out sweep.csv", 280);
  ASSERT_EQ(o.code, 0) << o.err;
  const auto rows = read_csv(dir() / "sweep.csv");
  ASSERT_FALSE(rows.empty());
  EXPECT_EQ(rows[0], density_header());
  // --quick: two densities (10 and 25 robots per zone), three variants each.
  ASSERT_EQ(rows.size(), 1u + 3 * 2);
  const std::vector<std::string> variants = {"hacfrl", "no-deadlock-handling", "phase1-only"};
  for (std::size_t i = 1; i < rows.size(); ++i) {
    SCOPED_TRACE(i);
    ASSERT_EQ(rows[i].size(), rows[0].size());
    EXPECT_EQ(rows[i][0], variants[(i - 1) % 3]);
    EXPECT_EQ(rows[i][2], (i <= 3 ? "10" : "25"));
    EXPECT_EQ(rows[i][9], "2");  // seeds
    const double robots = std::stod(rows[i][1]);
    const double per_free_cell = std::stod(rows[i][3]);
    EXPECT_NEAR(per_free_cell, robots / std::stod(rows[i][4]), 1e-6);
    // Every metric has a mean; with two seeds, a confidence interval too.
    for (std::size_t c = 10; c < rows[i].size(); ++c)
      EXPECT_FALSE(rows[i][c].empty()) << rows[0][c];
    const double success = std::stod(rows[i][10]);
    EXPECT_GE(success, 0.0);
    EXPECT_LE(success, 1.0);
  }
  // The same densities for each variant.
  EXPECT_EQ(rows[1][1], rows[3][1]);
  EXPECT_LT(std::stod(rows[1][1]), std::stod(rows[4][1]));
  for (const char* part : {"variant", "per free cell", "success %", "deadlock %", "ms/tick",
                           "no-deadlock-handling", "phase1-only", "95% confidence interval",
                           "CSV: sweep.csv"})
    EXPECT_NE(o.out.find(part), std::string::npos) << part << " in\n" << o.out;
  EXPECT_NE(o.err.find("[6/12]"), std::string::npos) << o.err;  // one progress line per run
}

TEST_F(Cli, DensityExperimentTakesTheBaseConfigAndPoints) {
  write_file(dir() / "base.yaml", "reservation:\n  zone_size: 16\n");
  const Outcome o = hacfrl(
      "experiment --config base.yaml --set sim.seed=5 --points 4 --seeds 1 --duration 30 "
      "--quiet",
      120);
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(o.err, "");
  const auto rows = read_csv(dir() / "experiment-density.csv");  // the default --out
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[1][5], "16");  // zone_size from the file
  EXPECT_EQ(rows[1][2], "4");
  EXPECT_EQ(rows[1][9], "1");
  EXPECT_TRUE(rows[1][11].empty());  // one seed: no confidence interval
  EXPECT_NE(o.out.find("sim.seed 5"), std::string::npos) << o.out;
}

TEST_F(Cli, LorrExperimentOnASmallInstance) {
  // A 4 x 6 map, three agents, six one-errand tasks (locations are row * 6 + col).
  write_file(dir() / "m.map", "type octile\nheight 4\nwidth 6\nmap\n......\n.@@@@.\n......\n......\n");
  write_file(dir() / "a.agents", "3\n0\n5\n18\n");
  write_file(dir() / "t.tasks", "6\n13\n20\n3\n17\n22\n1\n");
  write_file(dir() / "inst.json",
             "{\"mapFile\": \"m.map\", \"agentFile\": \"a.agents\", \"teamSize\": 3,\n"
             " \"taskFile\": \"t.tasks\", \"numTasksReveal\": 1,\n"
             " \"taskAssignmentStrategy\": \"roundrobin\"}\n");
  const Outcome o =
      hacfrl("experiment --kind lorr --instance inst.json --steps 50 --threads 1 --out l.csv");
  ASSERT_EQ(o.code, 0) << o.err;
  const auto rows = read_csv(dir() / "l.csv");
  ASSERT_EQ(rows.size(), 2u);
  const std::vector<std::string> keys = {"instance", "agents",    "robots_per_free_cell",
                                         "free_cells", "steps", "allocator", "seeds"};
  ASSERT_GT(rows[0].size(), keys.size());
  EXPECT_TRUE(std::equal(keys.begin(), keys.end(), rows[0].begin()));
  for (const char* col : {"errands_completed_mean", "wall_ms_per_step_mean",
                          "vertex_conflicts_mean", "deadlocks_detected_mean"})
    EXPECT_NE(std::find(rows[0].begin(), rows[0].end(), col), rows[0].end()) << col;
  EXPECT_EQ(rows[1][1], "3");
  EXPECT_EQ(rows[1][3], "20");
  EXPECT_EQ(rows[1][4], "50");
  EXPECT_EQ(rows[1][5], "roundrobin");
  for (const char* part : {"errands completed", "wall ms per step", "3 agents",
                           "best 2023 entry: 19,758 errands (not comparable: different rules)"})
    EXPECT_NE(o.out.find(part), std::string::npos) << part << " in\n" << o.out;
}

TEST_F(Cli, ExperimentBadOptionsExitWithTwo) {
  expect_bad_input("experiment --kind speed", "--kind speed: expected density, lorr, faults or policy");
  expect_bad_input("experiment --kind density --points nan",
                   "--points: robots per zone must be greater than 0 and "
                   "at most 1e6, got nan");
  expect_bad_input("experiment --kind density --points 99999999999999999999",
                   "robots per zone must be greater than 0 and at most 1e6");
  expect_bad_input("experiment --kind faults --duration 100",
                   "--duration 100: the faults sweeps crash robots between 60 s and half the run");
  expect_bad_input("experiment --kind lorr", "--kind lorr needs --instance FILE");
  expect_bad_input("experiment --kind lorr --instance missing.json",
                   "--instance missing.json: does not exist");
  write_file(dir() / "bad.json", "{\"mapFile\": 3}\n");
  expect_bad_input("experiment --kind lorr --instance bad.json", "bad.json");
  expect_bad_input("experiment --instance x.json", "--instance is an option of --kind lorr");
  expect_bad_input("experiment --kind lorr --instance x.json --points 10",
                   "--points is an option of --kind density");
  expect_bad_input("experiment --seeds 0", "--seeds");
  expect_bad_input("experiment --seeds x", "--seeds");
  expect_bad_input("experiment --points 0", "--points: robots per zone must be greater than 0");
  expect_bad_input("experiment --points 0.001", "--points 0.00100: less than one robot");
  expect_bad_input("experiment --points 1,,2", "entry 2 of '1,,2' is empty");
  expect_bad_input("experiment --points 10,", "entry 2 of '10,' is empty");
  expect_bad_input("experiment --points , --seeds 1", "entry 1 of ',' is empty");
  expect_bad_input("experiment --points 10,x", "entry 2 of '10,x' is not a number: 'x'");
  expect_bad_input("experiment --points 1e400", "entry 1 of '1e400' is out of range");
  expect_bad_input("experiment --points 10 --tasks-per-robot 1e-9",
                   "--tasks-per-robot 1e-09: less than one task for the 168 robots of "
                   "--points 10.0");
  expect_bad_input("experiment --points 10 --tasks-per-robot 1e300",
                   "--tasks-per-robot 1e+300: 1.68e+302 tasks for the 168 robots of --points "
                   "10.0 is not a task count");
  // Each point's configuration is checked before the first run: the last point is bad here.
  expect_bad_input("experiment --points 10,600 --tasks-per-robot 2000",
                   "--points 600 with --tasks-per-robot 2000 (10078 robots, 20.2M tasks, "
                   "hacfrl): tasks.count: must be in [1, 1e+07], is 20156000");
  const Outcome help = hacfrl("experiment --help");
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("faults (Phase 3 sweeps"), std::string::npos) << help.out;
  EXPECT_NE(help.out.find("policy (a learned bid adjustment"), std::string::npos) << help.out;
  expect_bad_input("experiment --points 100000", "robots do not fit on the 10600 free cells");
  expect_bad_input("experiment --duration 0", "--duration: must be greater than 0");
  expect_bad_input("experiment --out no_dir/x.csv", "directory no_dir does not exist");
  expect_bad_input("experiment --set reservation.delta=1",
                   "reservation.delta: must be at least 2, is 1");
  expect_bad_input("experiment --set auction.lamda1=1", "did you mean \"lambda1\"");
  expect_bad_input("experiment --config missing.yaml", "missing.yaml: does not exist");
  expect_bad_input("experiment --no-such-option", "no-such-option");
  expect_bad_input("experiment --kind lorr --instance x.json --steps -5",
                   "--steps: expected a whole number");
  expect_bad_input("experiment --kind lorr --instance x.json --steps 0",
                   "--steps: Value 0 not in range 1 to 1000000000");
}

// --- Learning --------------------------------------------------------------------------------

TEST_F(Cli, TrainWritesWeightsCurveAndLogThatRunAndEvaluationUse) {
  const Outcome t = hacfrl("train --quick --out phi.bin");
  ASSERT_EQ(t.code, 0) << t.err;
  for (const char* f : {"phi.bin", "phi.mba.bin", "phi.mba-ppo.bin", "phi.curve.csv", "phi.log"})
    EXPECT_TRUE(std::filesystem::exists(dir() / f)) << f;
  const auto curve = read_csv(dir() / "phi.curve.csv");
  ASSERT_GE(curve.size(), 2u);
  EXPECT_EQ(curve[0][0], "iteration");
  EXPECT_NE(read_file(dir() / "phi.log").find("final: score"), std::string::npos);
  EXPECT_NE(read_file(dir() / "phi.log").find("validation (1 unseen seeds)"), std::string::npos);
  // The same seed gives the same weights file.
  ASSERT_EQ(hacfrl("train --quick --out again.bin").code, 0);
  EXPECT_EQ(read_file(dir() / "phi.bin"), read_file(dir() / "again.bin"));
  const Outcome r = hacfrl("run --policy phi.bin --robots 20 --tasks 40 --rate 2 --threads 1 --output r.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const Outcome e = hacfrl("experiment --kind policy --quick --policy learned=phi.bin --out e.csv --quiet");
  ASSERT_EQ(e.code, 0) << e.err;
  EXPECT_NE(e.out.find("phi=0"), std::string::npos);
  EXPECT_NE(e.out.find("Eq. 8 behaviour"), std::string::npos);
  const auto rows = read_csv(dir() / "e.csv");
  ASSERT_EQ(rows.size(), 1u + 2u * 2u);  // header, 2 layouts x (phi = 0, learned)
}

// The training episode from a `hacfrl run` configuration (here a MovingAI map), and Eq. 7's
// weights: both change what is learned, and the log says what was used.
TEST_F(Cli, TrainTakesItsEpisodeFromAConfigAndItsRewardWeights) {
  write_file(dir() / "m.map", "type octile\nheight 6\nwidth 8\nmap\n........\n.@@..@@.\n........\n........\n.@@..@@.\n........\n");
  write_file(dir() / "ep.yaml", "map:\n  kind: movingai\n  path: m.map\nrobots: 6\ntasks:\n  count: 20\n  rate: 2\n");
  const Outcome a = hacfrl("train --quick --config ep.yaml --out a.bin");
  ASSERT_EQ(a.code, 0) << a.err;
  EXPECT_NE(read_file(dir() / "a.log").find("on m.map"), std::string::npos) << read_file(dir() / "a.log");
  const Outcome b = hacfrl("train --quick --config ep.yaml --reward 1,0,0 --out b.bin");
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_NE(read_file(dir() / "b.log").find("Eq. 7 weights 1.000000, 0.000000, 0.000000"), std::string::npos);
  const Outcome c = hacfrl("train --quick --out c.bin");
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_NE(read_file(dir() / "a.bin"), read_file(dir() / "c.bin"));  // another episode, other weights
  expect_bad_input("train --quick --reward 1,2", "expected three numbers");
  expect_bad_input("train --quick --reward 1,-2,0", "\"-2\" is not a number >= 0");
  expect_bad_input("train --quick --reward 0,0,0", "all 0");
  expect_bad_input("train --quick --config missing.yaml", "missing.yaml");
  write_file(dir() / "bad.yaml", "robots: many\n");
  expect_bad_input("train --quick --config bad.yaml", "robots");
}

TEST_F(Cli, BadPolicyFilesAreBadInputNamingTheFile) {
  write_file(dir() / "junk.bin", "not a policy");
  expect_bad_input("run --policy junk.bin --robots 5 --tasks 5", "junk.bin");
  expect_bad_input("run --policy missing.bin --robots 5 --tasks 5", "missing.bin");
  expect_bad_input("experiment --kind policy --policy x=junk.bin", "junk.bin");
  expect_bad_input("experiment --kind policy --policy junk.bin", "expected NAME=FILE");
  expect_bad_input("experiment --kind density --policy x=junk.bin", "--policy is an option of --kind policy");
  expect_bad_input("train --no-mba --no-ppo", "leave nothing to train");
}

TEST_F(Cli, QuickFaultExperimentWritesEverySweep) {
  const Outcome o = hacfrl("experiment --kind faults --quick --seeds 1 --out f.csv --quiet");
  ASSERT_EQ(o.code, 0) << o.err;
  const auto rows = read_csv(dir() / "f.csv");
  ASSERT_EQ(rows.size(), 1u + 5u + 6u + 5u + 4u + 4u + 3u);  // header + the points of six sweeps
  EXPECT_EQ(rows[0][0], "sweep");
  for (const char* col : {"success_rate_mean", "conflicts_mean", "recovery_time_mean", "radio_bytes_per_second_mean"})
    EXPECT_NE(std::find(rows[0].begin(), rows[0].end(), col), rows[0].end()) << col;
  const auto conflicts = std::find(rows[0].begin(), rows[0].end(), "conflicts_mean") - rows[0].begin();
  for (std::size_t i = 1; i < rows.size(); ++i) EXPECT_EQ(rows[i][static_cast<std::size_t>(conflicts)], "0") << rows[i][0];
  EXPECT_NE(o.out.find("allocator (30% crashes; 10% loss; 300 ms)"), std::string::npos);
}

}  // namespace
}  // namespace hac::fleet
