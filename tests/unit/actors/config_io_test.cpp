#include "hac/fleet/config_io.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "scratch_dir.hpp"

namespace hac::fleet {
namespace {

using test::read_file;
using test::ScratchDir;
using test::write_file;

/// The YAML of FleetConfig's defaults.
std::string default_yaml() {
  const FleetConfig defaults;  // named: GCC 12 warns (-Wmaybe-uninitialized) on a temporary
  return dump_config_yaml(defaults);
}

FleetConfig parse_ok(std::string_view yaml) {
  auto cfg = parse_config_yaml(yaml, "test.yaml");
  EXPECT_TRUE(cfg.has_value()) << cfg.error().message();
  if (!cfg) return {};
  return *cfg;
}

ConfigError parse_error(std::string_view yaml) {
  auto cfg = parse_config_yaml(yaml, "test.yaml");
  EXPECT_FALSE(cfg.has_value()) << "accepted:\n" << yaml;
  return cfg ? ConfigError{} : cfg.error();
}

// --- Round trips --------------------------------------------------------------------------

TEST(ConfigYaml, DefaultsRoundTrip) {
  const FleetConfig defaults;
  const std::string yaml = dump_config_yaml(defaults);
  const FleetConfig back = parse_ok(yaml);
  EXPECT_EQ(dump_config_yaml(back), yaml);
  EXPECT_EQ(back.robots, defaults.robots);
  ASSERT_EQ(back.classes.size(), defaults.classes.size());
  for (std::size_t i = 0; i < back.classes.size(); ++i) {
    EXPECT_EQ(back.classes[i].name, defaults.classes[i].name);
    EXPECT_EQ(back.classes[i].share, defaults.classes[i].share);
    EXPECT_EQ(back.classes[i].aerial, defaults.classes[i].aerial);
  }
}

TEST(ConfigYaml, EveryFieldRoundTripsExactly) {
  FleetConfig c;
  c.map.kind = MapSource::Kind::lorr;
  c.map.path = "dir with space/inst #1: \"x\".json";
  c.map.warehouse.chargers = 7;
  c.map.warehouse.name = "true";  // a string that looks like a boolean
  c.robots = 12345;
  c.classes.resize(2);
  c.classes[0].name = "agv";
  c.classes[1].name = "123";  // looks like a number
  c.classes[1].aerial = true;
  c.classes[1].speed = 0.1;
  c.classes[1].payload_capacity = 1e-9;
  c.classes[1].battery_capacity = 1e300;
  c.classes[1].energy_per_cell = 1.0 / 3.0;
  c.classes[1].share = 0;
  c.tasks.count = 1;
  c.tasks.rate = 123456.789;
  c.tasks.priority_min = 0.999999999999;
  c.tasks.file = "";
  c.auction.lambda2 = 2.5e-5;
  c.auction.max_queue = std::numeric_limits<std::uint32_t>::max();
  c.reservation.enabled = false;
  c.reservation.window = 0;
  c.reservation.deadlock_handling = false;
  c.reservation.probe_delay = 7;
  c.reservation.delta = 2;
  c.reservation.gamma = 0.125;
  c.reservation.omega1 = 1.0 / 7.0;
  c.reservation.omega2 = 0;
  c.reservation.stuck_ticks = std::numeric_limits<std::uint32_t>::max();
  c.reservation.zone_size = 4;
  c.reservation.make_way_delay = 9;
  c.allocator = AllocatorKind::roundrobin;  // valid: map.kind is lorr
  c.sim.seed = std::numeric_limits<std::uint64_t>::max();
  c.sim.threads = 3;
  c.output = "";
  c.trace = "tab\there\nnewline \\ backslash";
  c.series = "-starts-with-dash";

  const std::string yaml = dump_config_yaml(c);
  const FleetConfig back = parse_ok(yaml);
  EXPECT_EQ(dump_config_yaml(back), yaml);
  EXPECT_EQ(back.map.kind, MapSource::Kind::lorr);
  EXPECT_EQ(back.map.path, c.map.path);
  EXPECT_EQ(back.map.warehouse.name, "true");
  EXPECT_EQ(back.classes[1].name, "123");
  EXPECT_EQ(back.classes[1].speed, 0.1);
  EXPECT_EQ(back.classes[1].payload_capacity, 1e-9);
  EXPECT_EQ(back.classes[1].battery_capacity, 1e300);
  EXPECT_EQ(back.classes[1].energy_per_cell, 1.0 / 3.0);
  EXPECT_EQ(back.tasks.rate, 123456.789);
  EXPECT_EQ(back.tasks.priority_min, 0.999999999999);
  EXPECT_EQ(back.auction.max_queue, c.auction.max_queue);
  EXPECT_EQ(back.allocator, AllocatorKind::roundrobin);
  EXPECT_FALSE(back.reservation.enabled);
  EXPECT_EQ(back.reservation.window, 0u);
  EXPECT_FALSE(back.reservation.deadlock_handling);
  EXPECT_EQ(back.reservation.probe_delay, 7u);
  EXPECT_EQ(back.reservation.delta, 2u);
  EXPECT_EQ(back.reservation.gamma, 0.125);
  EXPECT_EQ(back.reservation.omega1, 1.0 / 7.0);
  EXPECT_EQ(back.reservation.omega2, 0.0);
  EXPECT_EQ(back.reservation.stuck_ticks, c.reservation.stuck_ticks);
  EXPECT_EQ(back.reservation.zone_size, 4u);
  EXPECT_EQ(back.reservation.make_way_delay, 9u);
  EXPECT_EQ(back.sim.seed, c.sim.seed);
  EXPECT_EQ(back.output, "");
  EXPECT_EQ(back.trace, c.trace);
  EXPECT_EQ(back.series, c.series);
}

TEST(ConfigYaml, ExampleFileIsTheDumpOfTheDefaults) {
  const auto file = std::filesystem::path(HAC_SOURCE_DIR) / "examples/configs/default.yaml";
  EXPECT_EQ(read_file(file), default_yaml())
      << file << " is out of date; regenerate it with\n"
      << "  hacfrl run --print-config > examples/configs/default.yaml";
  auto loaded = load_config_yaml(file);
  ASSERT_TRUE(loaded.has_value()) << loaded.error().message();
}

TEST(ConfigYaml, DocsNameEveryKey) {
  const std::string docs = read_file(std::filesystem::path(HAC_SOURCE_DIR) / "docs/config.md");
  ASSERT_FALSE(docs.empty());
  for (const ConfigKey& k : config_keys())
    EXPECT_NE(docs.find("`" + k.path + "`"), std::string::npos)
        << "docs/config.md does not describe `" << k.path << "`";
}

TEST(ConfigYaml, KeysListEveryLeafWithItsDefault) {
  const auto keys = config_keys();
  auto value_of = [&](std::string_view path) -> std::string {
    for (const ConfigKey& k : keys)
      if (k.path == path) return k.value;
    return "<no such key>";
  };
  EXPECT_EQ(value_of("auction.lambda1"), "0.5");
  EXPECT_EQ(value_of("robot_classes[].speed"), "1");
  EXPECT_EQ(value_of("map.warehouse.chargers"), "120");
  EXPECT_EQ(value_of("allocator"), "hacfrl");
  EXPECT_EQ(value_of("reservation.enabled"), "true");
  EXPECT_EQ(value_of("reservation.window"), std::to_string(ReservationParams{}.window));
  EXPECT_EQ(value_of("reservation.deadlock_handling"), "true");
  EXPECT_EQ(value_of("reservation.gamma"), "0.5");
  EXPECT_EQ(value_of("reservation.zone_size"), "32");
  EXPECT_EQ(value_of("trace"), "\"\"");
  for (const ConfigKey& k : keys) EXPECT_FALSE(k.doc.empty()) << k.path;
}

// --- Partial files ------------------------------------------------------------------------

TEST(ConfigYaml, KeysLeftOutKeepTheirDefaults) {
  const FleetConfig c = parse_ok("robots: 10\ntasks: {rate: 2}\nallocator: greedy\n");
  EXPECT_EQ(c.robots, 10u);
  EXPECT_EQ(c.tasks.rate, 2.0);
  EXPECT_EQ(c.tasks.count, TaskParams{}.count);
  EXPECT_EQ(c.allocator, AllocatorKind::greedy);
  EXPECT_EQ(c.classes.size(), default_robot_classes().size());
}

TEST(ConfigYaml, EmptyFileAndEmptySectionsAreTheDefaults) {
  EXPECT_EQ(dump_config_yaml(parse_ok("")), default_yaml());
  EXPECT_EQ(dump_config_yaml(parse_ok("# only a comment\n")), default_yaml());
  EXPECT_EQ(dump_config_yaml(parse_ok("tasks:\nsim:\n")), default_yaml());
}

TEST(ConfigYaml, AListOfClassesReplacesTheDefaultsAndTakesRobotClassDefaults) {
  const FleetConfig c = parse_ok(
      "robot_classes:\n"
      "  - name: a\n"
      "    speed: 3\n"
      "  - {name: b, aerial: true}\n");
  ASSERT_EQ(c.classes.size(), 2u);
  EXPECT_EQ(c.classes[0].name, "a");
  EXPECT_EQ(c.classes[0].speed, 3.0);
  EXPECT_EQ(c.classes[0].payload_capacity, RobotClass{}.payload_capacity);
  EXPECT_TRUE(c.classes[1].aerial);
}

TEST(ConfigYaml, StringKeysAcceptNullAsEmpty) {
  const FleetConfig c = parse_ok("trace: ~\noutput:\n");
  EXPECT_EQ(c.trace, "");
  EXPECT_EQ(c.output, "");
}

// --- Errors with positions ----------------------------------------------------------------

TEST(ConfigYaml, MessageFormatsFileLineColumnField) {
  EXPECT_EQ((ConfigError{"f.yaml", 3, 5, "a.b", "bad"}.message()), "f.yaml:3:5: a.b: bad");
  EXPECT_EQ((ConfigError{"f.yaml", 3, 0, "a.b", "bad"}.message()), "f.yaml:3: a.b: bad");
  EXPECT_EQ((ConfigError{"f.yaml", 0, 0, "a.b", "bad"}.message()), "f.yaml: a.b: bad");
  EXPECT_EQ((ConfigError{"", 0, 0, "a.b", "bad"}.message()), "a.b: bad");
  EXPECT_EQ((ConfigError{"f.yaml", 2, 1, "", "bad"}.message()), "f.yaml:2:1: bad");
}

TEST(ConfigYaml, UnknownKeyIsAnErrorWithLineAndSuggestion) {
  const ConfigError e = parse_error("robots: 10\ntasks:\n  rat: 2\n");
  EXPECT_EQ(e.file, "test.yaml");
  EXPECT_EQ(e.line, 3u);
  EXPECT_EQ(e.column, 3u);
  EXPECT_EQ(e.field, "tasks.rat");
  EXPECT_NE(e.what.find("unknown key \"rat\""), std::string::npos) << e.what;
  EXPECT_NE(e.what.find("did you mean \"rate\""), std::string::npos) << e.what;
  EXPECT_EQ(e.message().substr(0, 26), "test.yaml:3:3: tasks.rat: ");
}

TEST(ConfigYaml, UnknownKeyFarFromAnyListsTheKeys) {
  const ConfigError e = parse_error("sim:\n  zzzzzzzzzz: 1\n");
  EXPECT_EQ(e.line, 2u);
  EXPECT_NE(e.what.find("seed, threads"), std::string::npos) << e.what;
}

TEST(ConfigYaml, UnknownTopLevelKeyAndKeyInAClass) {
  EXPECT_EQ(parse_error("robot: 5\n").field, "robot");
  const ConfigError e = parse_error("robot_classes:\n  - name: a\n    sped: 2\n");
  EXPECT_EQ(e.field, "robot_classes[0].sped");
  EXPECT_EQ(e.line, 3u);
  EXPECT_NE(e.what.find("did you mean \"speed\""), std::string::npos);
}

TEST(ConfigYaml, TypeErrorNamesLineAndField) {
  const ConfigError e = parse_error(
      "robot_classes:\n"
      "  - name: a\n"
      "  - name: b\n"
      "  - name: c\n"
      "    speed: fast\n");
  EXPECT_EQ(e.line, 5u);
  EXPECT_EQ(e.column, 12u);
  EXPECT_EQ(e.field, "robot_classes[2].speed");
  EXPECT_NE(e.what.find("expected a number, got \"fast\""), std::string::npos) << e.what;
}

TEST(ConfigYaml, TypeErrorsOfEveryKind) {
  struct Case {
    const char* yaml;
    const char* field;
    const char* what;
  };
  const Case cases[] = {
      {"robots: 1.5\n", "robots", "expected a whole number"},
      {"robots: -5\n", "robots", "must not be negative"},
      {"robots: 99999999999999999999999\n", "robots", "out of range"},
      {"robots: \"10\"\n", "robots", "the string \"10\""},
      {"tasks:\n  rate: [1, 2]\n", "tasks.rate", "expected a number, got a list"},
      {"tasks:\n  rate:\n", "tasks.rate", "expected a number, got nothing"},
      {"tasks:\n  rate: .inf\n", "tasks.rate", "expected a number"},
      {"tasks:\n  rate: nan\n", "tasks.rate", "finite"},
      {"robot_classes:\n  - name: a\n    aerial: maybe\n", "robot_classes[0].aerial",
       "expected true or false"},
      {"robot_classes:\n  - name: a\n    aerial: 1\n", "robot_classes[0].aerial",
       "expected true or false"},
      {"allocator: best\n", "allocator", "expected hacfrl, greedy, optimal or roundrobin"},
      {"reservation:\n  enabled: on\n", "reservation.enabled", "expected true or false"},
      {"reservation:\n  window: -1\n", "reservation.window", "must not be negative"},
      {"reservation:\n  window: 2.5\n", "reservation.window", "expected a whole number"},
      {"reservation: true\n", "reservation", "expected a mapping"},
      {"map:\n  kind: png\n", "map.kind", "expected generated, movingai or lorr"},
      {"map: generated\n", "map", "expected a mapping"},
      {"robot_classes: agv\n", "robot_classes", "expected a list"},
      {"robot_classes:\n  -\n", "robot_classes[0]", "expected a mapping"},
      {"output: {a: 1}\n", "output", "expected a string"},
      {"sim:\n  threads: 1e3\n", "sim.threads", "expected a whole number"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.yaml);
    const ConfigError e = parse_error(c.yaml);
    EXPECT_EQ(e.field, c.field);
    EXPECT_GT(e.line, 0u);
    EXPECT_NE(e.what.find(c.what), std::string::npos) << e.what;
  }
}

TEST(ConfigYaml, SyntaxErrorNamesTheLine) {
  const ConfigError e = parse_error("robots: 10\ntasks:\n  rate: [1, 2\n  count: 3\n");
  EXPECT_EQ(e.file, "test.yaml");
  EXPECT_GE(e.line, 3u);
  EXPECT_NE(e.what.find("YAML syntax error"), std::string::npos) << e.what;
  const ConfigError indent = parse_error("robots: 10\n  tasks: 3\n");
  EXPECT_EQ(indent.line, 2u);
}

TEST(ConfigYaml, NestingBeyondTheParsersLimitIsSaidSo) {
  const ConfigError e =
      parse_error("robots: " + std::string(5000, '[') + std::string(5000, ']') + "\n");
  EXPECT_EQ(e.line, 1u);
  EXPECT_NE(e.what.find("nested more than 2000 levels deep"), std::string::npos) << e.what;
}

TEST(ConfigYaml, DuplicateKeyIsAnError) {
  const ConfigError e = parse_error("robots: 10\nallocator: greedy\nrobots: 20\n");
  EXPECT_EQ(e.line, 3u);
  EXPECT_EQ(e.field, "robots");
  EXPECT_NE(e.what.find("duplicate key (first written on line 1)"), std::string::npos) << e.what;
}

TEST(ConfigYaml, TheFirstErrorInTheFileIsReported) {
  const ConfigError e = parse_error("sim:\n  seed: x\nrobotz: 1\n");
  EXPECT_EQ(e.line, 2u);
  EXPECT_EQ(e.field, "sim.seed");
}

TEST(ConfigYaml, RootMustBeAMappingAndOneDocument) {
  EXPECT_NE(parse_error("- 1\n- 2\n").what.find("expected a mapping"), std::string::npos);
  const ConfigError two = parse_error("robots: 1\n---\nrobots: 2\n");
  EXPECT_NE(two.what.find("2 YAML documents"), std::string::npos) << two.what;
}

TEST(ConfigYaml, RangeErrorsPointAtTheKey) {
  const ConfigError e = parse_error("sim:\n  seed: 3\nrobots: 0\n");
  EXPECT_EQ(e.file, "test.yaml");
  EXPECT_EQ(e.line, 3u);
  EXPECT_EQ(e.column, 9u);
  EXPECT_EQ(e.field, "robots");
  EXPECT_EQ(e.message(), "test.yaml:3:9: robots: must be at least 1, is 0");

  const ConfigError speed = parse_error("robot_classes:\n  - name: a\n    speed: -1\n");
  EXPECT_EQ(speed.field, "robot_classes[0].speed");
  EXPECT_EQ(speed.line, 3u);
  EXPECT_NE(speed.what.find("must be greater than 0, is -1"), std::string::npos);

  // A relation between a key in the file and a default: the line of the key in the file.
  const ConfigError deadline = parse_error("tasks:\n  deadline_max: 100\n");
  EXPECT_EQ(deadline.field, "tasks.deadline_max");
  EXPECT_EQ(deadline.line, 2u);

  // A relation of the whole list: the line of the list's key.
  const ConfigError shares = parse_error("robots: 3\nrobot_classes:\n  - {name: a, share: 0}\n");
  EXPECT_EQ(shares.field, "robot_classes");
  EXPECT_EQ(shares.line, 2u);
}

TEST(ConfigYaml, ReservationSectionReadsEveryKey) {
  const FleetConfig c = parse_ok(
      "reservation:\n"
      "  enabled: true\n"
      "  window: 0\n"
      "  deadlock_handling: false\n"
      "  probe_delay: 1\n"
      "  delta: 6\n"
      "  gamma: 2.5\n"
      "  omega1: 0\n"
      "  omega2: 1.5\n"
      "  stuck_ticks: 2\n"
      "  zone_size: 16\n"
      "  make_way_delay: 1\n");
  EXPECT_TRUE(c.reservation.enabled);
  EXPECT_EQ(c.reservation.window, 0u);
  EXPECT_FALSE(c.reservation.deadlock_handling);
  EXPECT_EQ(c.reservation.probe_delay, 1u);
  EXPECT_EQ(c.reservation.delta, 6u);
  EXPECT_EQ(c.reservation.gamma, 2.5);
  EXPECT_EQ(c.reservation.omega1, 0.0);
  EXPECT_EQ(c.reservation.omega2, 1.5);
  EXPECT_EQ(c.reservation.stuck_ticks, 2u);
  EXPECT_EQ(c.reservation.zone_size, 16u);
  EXPECT_EQ(c.reservation.make_way_delay, 1u);
  // Keys left out keep their defaults.
  const FleetConfig part = parse_ok("reservation: {window: 12}\n");
  EXPECT_EQ(part.reservation.window, 12u);
  EXPECT_EQ(part.reservation.delta, ReservationParams{}.delta);
  EXPECT_TRUE(part.reservation.deadlock_handling);
  const ConfigError typo = parse_error("reservation:\n  windw: 3\n");
  EXPECT_EQ(typo.field, "reservation.windw");
  EXPECT_EQ(typo.line, 2u);
  EXPECT_NE(typo.what.find("did you mean \"window\""), std::string::npos) << typo.what;
}

TEST(ConfigYaml, ReservationRangeErrorsPointAtTheKey) {
  struct Case {
    const char* key;
    const char* value;
    const char* message;
  };
  const Case cases[] = {
      {"probe_delay", "0", "reservation.probe_delay: must be at least 1, is 0"},
      {"delta", "1", "reservation.delta: must be at least 2, is 1"},
      {"gamma", "0", "reservation.gamma: must be greater than 0, is 0"},
      {"gamma", "-1.5", "reservation.gamma: must be greater than 0, is -1.5"},
      {"omega1", "-0.5", "reservation.omega1: must not be negative, is -0.5"},
      {"omega2", "-1", "reservation.omega2: must not be negative, is -1"},
      {"stuck_ticks", "1", "reservation.stuck_ticks: must be at least 2, is 1"},
      {"zone_size", "3", "reservation.zone_size: must be at least 4, is 3"},
      {"make_way_delay", "0", "reservation.make_way_delay: must be at least 1, is 0"},
  };
  for (const Case& k : cases) {
    const std::string yaml = std::string("robots: 10\nreservation:\n  window: 8\n  ") + k.key +
                             ": " + k.value + "\n";
    SCOPED_TRACE(yaml);
    const ConfigError e = parse_error(yaml);
    EXPECT_EQ(e.line, 4u);
    EXPECT_EQ(e.column, std::string(k.key).size() + 5);  // "  key: " then the value
    EXPECT_EQ(e.message(), "test.yaml:4:" + std::to_string(std::string(k.key).size() + 5) + ": " +
                               k.message);
  }
  // The boundaries themselves are valid.
  parse_ok(
      "reservation: {window: 0, probe_delay: 1, delta: 2, gamma: 1e-9, omega1: 0, omega2: 0, "
      "stuck_ticks: 2, zone_size: 4, make_way_delay: 1}\n");
}

TEST(ConfigYaml, RoundRobinNeedsTheErrandsOfALorrInstance) {
  const ConfigError e = parse_error("robots: 10\nallocator: roundrobin\n");
  EXPECT_EQ(e.field, "allocator");
  EXPECT_EQ(e.line, 2u);
  EXPECT_EQ(e.column, 12u);
  EXPECT_NE(e.what.find("needs map.kind: lorr (with map.path) or tasks.file"), std::string::npos)
      << e.what;
  const FleetConfig lorr = parse_ok("map: {kind: lorr, path: inst.json}\nallocator: roundrobin\n");
  EXPECT_EQ(lorr.allocator, AllocatorKind::roundrobin);
  const FleetConfig file = parse_ok("tasks: {file: inst.json}\nallocator: roundrobin\n");
  EXPECT_EQ(file.allocator, AllocatorKind::roundrobin);
  const ConfigError movingai =
      parse_error("map: {kind: movingai, path: w.map}\nallocator: roundrobin\n");
  EXPECT_EQ(movingai.field, "allocator");
}

TEST(ConfigYaml, LoadNamesTheFile) {
  const auto missing = load_config_yaml("/nonexistent/hacfrl.yaml");
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.error().message(), "/nonexistent/hacfrl.yaml: does not exist");
  const auto dir = load_config_yaml(std::filesystem::temp_directory_path());
  ASSERT_FALSE(dir.has_value());
  EXPECT_NE(dir.error().what.find("directory"), std::string::npos);
}

class ConfigFile : public ScratchDir {};

TEST_F(ConfigFile, LoadReadsAFileAndNamesItInErrors) {
  const auto good = dir() / "good.yaml";
  write_file(good, "robots: 7\n");
  auto c = load_config_yaml(good);
  ASSERT_TRUE(c.has_value()) << c.error().message();
  EXPECT_EQ(c->robots, 7u);

  const auto bad = dir() / "bad.yaml";
  write_file(bad, "robots: 7\nauction:\n  lamda1: 0.3\n");
  auto e = load_config_yaml(bad);
  ASSERT_FALSE(e.has_value());
  EXPECT_EQ(e.error().file, bad.string());
  EXPECT_EQ(e.error().message().rfind(bad.string() + ":3:3: auction.lamda1: unknown key", 0), 0u)
      << e.error().message();
}

// --- Validation ---------------------------------------------------------------------------

struct InvalidCase {
  const char* name;
  std::function<void(FleetConfig&)> change;
  const char* field;
  const char* what;
};

TEST(ConfigValidation, DefaultsAreValid) {
  const FleetConfig defaults;
  auto ok = validate_config(defaults);
  EXPECT_TRUE(ok.has_value()) << ok.error().message();
}

TEST(ConfigValidation, EveryRuleNamesTheField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const InvalidCase cases[] = {
      {"no robots", [](FleetConfig& c) { c.robots = 0; }, "robots", "must be at least 1"},
      {"negative speed", [](FleetConfig& c) { c.classes[2].speed = -1; }, "robot_classes[2].speed",
       "must be greater than 0, is -1"},
      {"zero speed", [](FleetConfig& c) { c.classes[0].speed = 0; }, "robot_classes[0].speed",
       "greater than 0"},
      {"nan speed", [nan](FleetConfig& c) { c.classes[0].speed = nan; }, "robot_classes[0].speed",
       "finite"},
      {"negative energy", [](FleetConfig& c) { c.classes[1].energy_idle = -0.5; },
       "robot_classes[1].energy_idle", "must not be negative"},
      {"negative share", [](FleetConfig& c) { c.classes[1].share = -1; }, "robot_classes[1].share",
       "must not be negative"},
      {"class shares sum to 0",
       [](FleetConfig& c) {
         for (auto& k : c.classes) k.share = 0;
       },
       "robot_classes", "shares sum to 0"},
      {"no classes", [](FleetConfig& c) { c.classes.clear(); }, "robot_classes", "at least one"},
      {"duplicate class", [](FleetConfig& c) { c.classes[3].name = c.classes[0].name; },
       "robot_classes[3].name", "already the name of robot_classes[0]"},
      {"bad class name", [](FleetConfig& c) { c.classes[1].name = "a:b"; }, "robot_classes[1].name",
       "only letters"},
      {"empty class name", [](FleetConfig& c) { c.classes[1].name = ""; }, "robot_classes[1].name",
       "empty"},
      {"no tasks", [](FleetConfig& c) { c.tasks.count = 0; }, "tasks.count", "at least 1"},
      {"zero rate", [](FleetConfig& c) { c.tasks.rate = 0; }, "tasks.rate", "greater than 0"},
      {"priority_min 0", [](FleetConfig& c) { c.tasks.priority_min = 0; }, "tasks.priority_min",
       "must be in (0, 1), is 0"},
      {"priority_min 1", [](FleetConfig& c) { c.tasks.priority_min = 1; }, "tasks.priority_min",
       "must be in (0, 1), is 1"},
      {"deadline_min > deadline_max",
       [](FleetConfig& c) {
         c.tasks.deadline_min = 700;
         c.tasks.deadline_max = 600;
       },
       "tasks.deadline_max", "less than tasks.deadline_min (700)"},
      {"payload_min > payload_max", [](FleetConfig& c) { c.tasks.payload_min = 50; },
       "tasks.payload_max", "less than tasks.payload_min"},
      {"no class carries the lightest task",
       [](FleetConfig& c) {
         c.tasks.payload_min = 300;
         c.tasks.payload_max = 400;
       },
       "tasks.payload_min", "more than any robot class"},
      {"task shares sum to 0",
       [](FleetConfig& c) {
         c.tasks.share_transport = c.tasks.share_pick = c.tasks.share_restock = 0;
       },
       "tasks", "one must be positive"},
      {"r_min > r_max", [](FleetConfig& c) { c.auction.r_min = 50; }, "auction.r_min",
       "more than auction.r_max"},
      {"negative lambda", [](FleetConfig& c) { c.auction.lambda3 = -0.1; }, "auction.lambda3",
       "must not be negative"},
      {"backoff_max < backoff_initial", [](FleetConfig& c) { c.auction.backoff_max = 0.1; },
       "auction.backoff_max", "less than auction.backoff_initial"},
      {"battery_reserve 1", [](FleetConfig& c) { c.auction.battery_reserve = 1; },
       "auction.battery_reserve", "must be in [0, 1)"},
      {"unknown allocator", [](FleetConfig& c) { c.allocator = static_cast<AllocatorKind>(7); },
       "allocator", "is not one of hacfrl, greedy, optimal or roundrobin"},
      {"roundrobin on the generated map",
       [](FleetConfig& c) { c.allocator = AllocatorKind::roundrobin; }, "allocator",
       "needs map.kind: lorr"},
      {"probe_delay 0", [](FleetConfig& c) { c.reservation.probe_delay = 0; },
       "reservation.probe_delay", "must be at least 1, is 0"},
      {"delta 1", [](FleetConfig& c) { c.reservation.delta = 1; }, "reservation.delta",
       "must be at least 2, is 1"},
      {"gamma 0", [](FleetConfig& c) { c.reservation.gamma = 0; }, "reservation.gamma",
       "must be greater than 0"},
      {"nan gamma", [nan](FleetConfig& c) { c.reservation.gamma = nan; }, "reservation.gamma",
       "finite"},
      {"negative omega1", [](FleetConfig& c) { c.reservation.omega1 = -1; }, "reservation.omega1",
       "must not be negative"},
      {"negative omega2", [](FleetConfig& c) { c.reservation.omega2 = -1; }, "reservation.omega2",
       "must not be negative"},
      {"stuck_ticks 1", [](FleetConfig& c) { c.reservation.stuck_ticks = 1; },
       "reservation.stuck_ticks", "must be at least 2"},
      {"zone_size 2", [](FleetConfig& c) { c.reservation.zone_size = 2; }, "reservation.zone_size",
       "must be at least 4, is 2"},
      {"make_way_delay 0", [](FleetConfig& c) { c.reservation.make_way_delay = 0; },
       "reservation.make_way_delay", "must be at least 1"},
      {"too many threads", [](FleetConfig& c) { c.sim.threads = 5000; }, "sim.threads",
       "must be in [0, 1024]"},
      {"negative duration", [](FleetConfig& c) { c.sim.duration = -1; }, "sim.duration",
       "must not be negative"},
      {"battery_low 1", [](FleetConfig& c) { c.sim.battery_low = 1.5; }, "sim.battery_low",
       "must be in [0, 1)"},
      {"file map without path", [](FleetConfig& c) { c.map.kind = MapSource::Kind::movingai; },
       "map.path", "needs a file"},
      {"path with the generated map", [](FleetConfig& c) { c.map.path = "x.map"; }, "map.path",
       "map.kind is generated"},
      {"bad warehouse", [](FleetConfig& c) { c.map.warehouse.aisle_width = 0; },
       "map.warehouse.aisle_width", "at least 1"},
      {"trace over output", [](FleetConfig& c) { c.trace = c.output; }, "trace",
       "also where output is written"},
      {"series over the wall stats", [](FleetConfig& c) { c.series = "results.wall.json"; },
       "series", "also where output is written"},
  };
  for (const InvalidCase& k : cases) {
    SCOPED_TRACE(k.name);
    FleetConfig c;
    k.change(c);
    auto ok = validate_config(c);
    ASSERT_FALSE(ok.has_value());
    EXPECT_EQ(ok.error().field, k.field);
    EXPECT_NE(ok.error().what.find(k.what), std::string::npos) << ok.error().what;
    EXPECT_EQ(ok.error().line, 0u);
  }
}

// --- Command-line edits -------------------------------------------------------------------

TEST(ConfigOverride, SetsAnyKey) {
  FleetConfig c;
  ASSERT_TRUE(apply_config_override(c, "auction.lambda1=0.7"));
  EXPECT_EQ(c.auction.lambda1, 0.7);
  ASSERT_TRUE(apply_config_override(c, " map.warehouse.chargers = 20 "));
  EXPECT_EQ(c.map.warehouse.chargers, 20);
  ASSERT_TRUE(apply_config_override(c, "robot_classes[1].speed=3"));
  EXPECT_EQ(c.classes[1].speed, 3.0);
  EXPECT_EQ(c.classes[0].speed, default_robot_classes()[0].speed);
  ASSERT_TRUE(apply_config_override(c, "robot_classes[3].aerial=false"));
  EXPECT_FALSE(c.classes[3].aerial);
  ASSERT_TRUE(apply_config_override(c, "trace=run.jsonl"));
  EXPECT_EQ(c.trace, "run.jsonl");
  ASSERT_TRUE(apply_config_override(c, "output="));
  EXPECT_EQ(c.output, "");
  ASSERT_TRUE(apply_config_override(c, "allocator=optimal"));
  EXPECT_EQ(c.allocator, AllocatorKind::optimal);
  ASSERT_TRUE(apply_config_override(c, "reservation.enabled=false"));
  EXPECT_FALSE(c.reservation.enabled);
  ASSERT_TRUE(apply_config_override(c, "reservation.window=0"));
  EXPECT_EQ(c.reservation.window, 0u);
  ASSERT_TRUE(apply_config_override(c, "reservation.gamma=0.5"));
  EXPECT_EQ(c.reservation.gamma, 0.5);
  ASSERT_TRUE(apply_config_override(c, "map.warehouse.name=a b"));
  EXPECT_EQ(c.map.warehouse.name, "a b");
  ASSERT_TRUE(apply_config_override(c, "map.warehouse.name='a b: c'"));  // YAML quoting
  EXPECT_EQ(c.map.warehouse.name, "a b: c");
}

TEST(ConfigOverride, ErrorsNameTheKey) {
  struct Case {
    const char* assignment;
    const char* field;
    const char* what;
  };
  const Case cases[] = {
      {"auction.lamda1=1", "auction.lamda1", "did you mean \"lambda1\""},
      {"auction.lambda1=high", "auction.lambda1", "expected a number"},
      {"robots=-1", "robots", "must not be negative"},
      {"robot_classes[9].speed=1", "robot_classes[9]", "there are 4 robot classes"},
      {"robot_classes.speed=1", "robot_classes.speed", "robot_classes[i].key"},
      {"robot_classes[1].sped=1", "robot_classes[1].sped", "did you mean \"speed\""},
      {"robots", "", "expected key=value"},
      {"=3", "", "no key"},
      {"auction..lambda1=1", "auction..lambda1", "not a dotted key path"},
      {"auction=1", "auction", "expected a mapping"},
      {"reservation.enabled=on", "reservation.enabled", "expected true or false"},
      {"reservation.delt=3", "reservation.delt", "did you mean \"delta\""},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.assignment);
    FleetConfig c;
    auto ok = apply_config_override(c, k.assignment);
    ASSERT_FALSE(ok.has_value());
    EXPECT_EQ(ok.error().file, "--set");
    EXPECT_EQ(ok.error().line, 0u);
    EXPECT_EQ(ok.error().field, k.field);
    EXPECT_NE(ok.error().what.find(k.what), std::string::npos) << ok.error().what;
  }
}

TEST(RobotMix, SetsTheSharesOfNamedClassesAndZeroesTheRest) {
  FleetConfig c;
  ASSERT_TRUE(apply_robot_mix(c, "agv:0.5, fast:0.2,heavy:0.3"));
  EXPECT_EQ(c.classes[0].share, 0.5);
  EXPECT_EQ(c.classes[1].share, 0.2);
  EXPECT_EQ(c.classes[2].share, 0.3);
  EXPECT_EQ(c.classes[3].share, 0.0);
  EXPECT_TRUE(validate_config(c).has_value());
}

TEST(RobotMix, RejectsBadMixesAndLeavesTheSharesAlone) {
  struct Case {
    const char* mix;
    const char* what;
  };
  const Case cases[] = {
      {"robot:1", "no robot class is named \"robot\"; the classes are agv, fast, heavy, drone"},
      {"agv:-1", "must be a number >= 0"},
      {"agv:x", "must be a number >= 0"},
      {"agv", "expected name:share"},
      {"agv:1,agv:2", "named twice"},
      {"agv:0,drone:0", "shares sum to 0"},
      {"", "empty"},
      {"agv:1,", "expected name:share"},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.mix);
    FleetConfig c;
    auto ok = apply_robot_mix(c, k.mix);
    ASSERT_FALSE(ok.has_value());
    EXPECT_EQ(ok.error().field, "robot_classes");
    EXPECT_NE(ok.error().what.find(k.what), std::string::npos) << ok.error().what;
    EXPECT_EQ(c.classes[0].share, default_robot_classes()[0].share);
  }
}

TEST(ConfigNames, KindsFromNamesAndExtensions) {
  EXPECT_EQ(map_kind_from_name("lorr"), MapSource::Kind::lorr);
  EXPECT_EQ(map_kind_from_name("LORR"), std::nullopt);
  EXPECT_EQ(allocator_from_name("greedy"), AllocatorKind::greedy);
  EXPECT_EQ(allocator_from_name("auction"), std::nullopt);
  EXPECT_EQ(allocator_from_name("roundrobin"), AllocatorKind::roundrobin);
  for (auto k : {AllocatorKind::hacfrl, AllocatorKind::greedy, AllocatorKind::optimal,
                 AllocatorKind::roundrobin})
    EXPECT_EQ(allocator_from_name(to_string(k)), k);
  for (auto k : {MapSource::Kind::generated, MapSource::Kind::movingai, MapSource::Kind::lorr})
    EXPECT_EQ(map_kind_from_name(map_kind_name(k)), k);
  EXPECT_EQ(map_kind_from_extension("a/warehouse.map"), MapSource::Kind::movingai);
  EXPECT_EQ(map_kind_from_extension("warehouse.map.gz"), MapSource::Kind::movingai);
  EXPECT_EQ(map_kind_from_extension("x/inst.json"), MapSource::Kind::lorr);
  EXPECT_EQ(map_kind_from_extension("inst.json.gz"), std::nullopt);
  EXPECT_EQ(map_kind_from_extension("map.txt"), std::nullopt);
  EXPECT_EQ(map_kind_from_extension("map"), std::nullopt);
}

}  // namespace
}  // namespace hac::fleet
