#include "hac/mapping/lorr.hpp"

#include <gtest/gtest.h>

#include <random>
#include <string>

#include "test_files.hpp"

namespace hac::mapping {
namespace {

using test::shared_dir;

// --- the shipped instances --------------------------------------------------------------------

struct ShippedInstance {
  const char* json;
  std::int32_t team_size;
  std::int32_t year;
  double reveal;
  const char* strategy;  // nullptr: absent
  std::size_t errands_per_task;
  CellIndex first_agent;
  std::vector<CellIndex> first_task;
};

// Names the case in test listings instead of dumping its bytes.
void PrintTo(const ShippedInstance& v, std::ostream* os) {
  *os << v.json;
}

class ShippedInstances : public ::testing::TestWithParam<ShippedInstance> {};

TEST_P(ShippedInstances, LoadCompletely) {
  const ShippedInstance& s = GetParam();
  const auto inst = load_lorr_instance(shared_dir() / "lorr" / s.json);
  ASSERT_TRUE(inst.has_value()) << inst.error().message();
  EXPECT_EQ(inst->map.rows(), 140);
  EXPECT_EQ(inst->map.cols(), 500);
  EXPECT_EQ(inst->team_size, s.team_size);
  EXPECT_EQ(inst->agent_starts.size(), static_cast<std::size_t>(s.team_size));
  EXPECT_EQ(inst->format_year, s.year);
  EXPECT_DOUBLE_EQ(inst->num_tasks_reveal, s.reveal);
  if (s.strategy == nullptr)
    EXPECT_FALSE(inst->task_assignment_strategy.has_value());
  else
    EXPECT_EQ(inst->task_assignment_strategy, std::optional<std::string>(s.strategy));
  ASSERT_EQ(inst->tasks.size(), 100000u);
  for (const auto& task : inst->tasks) {
    ASSERT_EQ(task.size(), s.errands_per_task);
    for (CellIndex e : task) ASSERT_TRUE(inst->map.passable(e));
  }
  for (CellIndex a : inst->agent_starts) ASSERT_TRUE(inst->map.passable(a));
  EXPECT_EQ(inst->agent_starts.front(), s.first_agent);
  EXPECT_EQ(inst->tasks.front(), s.first_task);
  EXPECT_TRUE(std::filesystem::exists(inst->map_file));
  EXPECT_TRUE(std::filesystem::exists(inst->task_file));
  EXPECT_EQ(inst->task_file.extension() == ".gz", s.year == 2024);
}

// First entries read off the files with head(1) / zcat | head.
INSTANTIATE_TEST_SUITE_P(
    Mapping, ShippedInstances,
    ::testing::Values(
        ShippedInstance{"tr23_warehouse/TR23-warehouse_large.json",
                        1000,
                        2023,
                        1.0,
                        "roundrobin",
                        1,
                        18999,
                        {542}},
        ShippedInstance{"tr23_sortation/TR23-sortation_large.json",
                        2000,
                        2023,
                        1.0,
                        "roundrobin",
                        1,
                        45223,
                        {69623}},
        ShippedInstance{
            "mr24_warehouse/WAREHOUSE.json", 10000, 2024, 1.5, nullptr, 2, 54427, {69250, 51948}},
        ShippedInstance{
            "mr24_sortation/SORTATION.json", 10000, 2024, 1.5, nullptr, 2, 46293, {246, 38177}}));

// --- a small instance written per test --------------------------------------------------------

// 3 x 4, obstacles at cells 5 and 6:
//   ....   0  1  2  3
//   .@@.   4  5  6  7
//   ....   8  9 10 11
const std::string small_map = "type octile\nheight 3\nwidth 4\nmap\n....\n.@@.\n....\n";

std::string json(const std::string& body_extra = {}, int team = 2) {
  return "{\n  \"mapFile\": \"maps/small.map\",\n  \"agentFile\": \"agents/small.agents\",\n"
         "  \"teamSize\": " +
         std::to_string(team) +
         ",\n  \"taskFile\": \"tasks/small.tasks\",\n"
         "  \"numTasksReveal\": 1" +
         body_extra + "\n}\n";
}

class LorrFiles : public test::ScratchDir {
 protected:
  /// Writes an instance; returns the json's path.
  std::filesystem::path instance(const std::string& agents, const std::string& tasks,
                                 const std::string& json_text = json(),
                                 const std::string& map = small_map) {
    write("maps/small.map", map);
    write("agents/small.agents", agents);
    write("tasks/small.tasks", tasks);
    return write("small.json", json_text);
  }

  /// Loads an instance that must fail, and checks where.
  LoadError failure(const std::filesystem::path& json_path, LoadErrc code,
                    const std::string& file_suffix, std::size_t line, const std::string& field) {
    const auto inst = load_lorr_instance(json_path);
    EXPECT_FALSE(inst.has_value());
    if (inst) return {};
    const LoadError& e = inst.error();
    EXPECT_EQ(e.code, code) << to_string(e.code) << ": " << e.message();
    EXPECT_TRUE(e.file.ends_with(file_suffix)) << e.file;
    EXPECT_EQ(e.line, line) << e.message();
    EXPECT_EQ(e.field, field) << e.message();
    EXPECT_FALSE(e.what.empty());
    return e;
  }
};

TEST_F(LorrFiles, Small2023InstanceLoads) {
  const auto inst = load_lorr_instance(instance(
      "2\n0\n3\n", "3\n1\n2\n11\n", json(",\n  \"taskAssignmentStrategy\": \"roundrobin\"")));
  ASSERT_TRUE(inst.has_value()) << inst.error().message();
  EXPECT_EQ(inst->format_year, 2023);
  EXPECT_EQ(inst->map.name(), "small");
  EXPECT_EQ(inst->agent_starts, (std::vector<CellIndex>{0, 3}));
  EXPECT_EQ(inst->tasks, (std::vector<std::vector<CellIndex>>{{1}, {2}, {11}}));
  EXPECT_EQ(inst->task_assignment_strategy, std::optional<std::string>("roundrobin"));
}

TEST_F(LorrFiles, Small2024InstanceLoads) {
  const auto inst = load_lorr_instance(instance("# version for LoRR 2024\n2\n0\n3\n",
                                                "# version for LoRR 2024\n2\n1,2,11\n 8 , 9\n"));
  ASSERT_TRUE(inst.has_value()) << inst.error().message();
  EXPECT_EQ(inst->format_year, 2024);
  EXPECT_EQ(inst->tasks, (std::vector<std::vector<CellIndex>>{{1, 2, 11}, {8, 9}}));
  EXPECT_FALSE(inst->task_assignment_strategy.has_value());
}

TEST_F(LorrFiles, JsonVersionAloneSelects2024) {
  const auto inst = load_lorr_instance(
      instance("2\n0\n3\n", "1\n1,2\n", json(",\n  \"version\": \"2024 LoRR\"")));
  ASSERT_TRUE(inst.has_value()) << inst.error().message();
  EXPECT_EQ(inst->format_year, 2024);
}

TEST_F(LorrFiles, UsesTheFirstTeamSizeAgentsOfALargerFile) {
  const auto inst = load_lorr_instance(instance("4\n0\n3\n8\n11\n", "1\n1\n"));
  ASSERT_TRUE(inst.has_value()) << inst.error().message();
  EXPECT_EQ(inst->agent_starts, (std::vector<CellIndex>{0, 3}));
}

TEST_F(LorrFiles, CommentsCrLfAndTrailingBlankLinesAreAccepted) {
  const auto inst = load_lorr_instance(
      instance("# made by hand\r\n2\r\n0\r\n# between\r\n3\r\n\r\n", "1\r\n1\r\n\n\n"));
  ASSERT_TRUE(inst.has_value()) << inst.error().message();
  EXPECT_EQ(inst->agent_starts, (std::vector<CellIndex>{0, 3}));
  EXPECT_EQ(inst->tasks.size(), 1u);
}

// An entry beyond the count is an error, not silently dropped (after the team's agents, the
// rest of an agents file's count is skipped unread, as above).
TEST_F(LorrFiles, EntriesBeyondTheCount) {
  failure(instance("2\n0\n3\n8\n", "1\n1\n"), LoadErrc::bad_value, "small.agents", 4, "count");
  failure(instance("4\n0\n3\n8\n11\n9\n", "1\n1\n"), LoadErrc::bad_value, "small.agents", 6,
          "count");
  failure(instance("2\n0\n3\n", "1\n1\n# a comment\n2\n"), LoadErrc::bad_value, "small.tasks", 4,
          "count");
}

TEST_F(LorrFiles, AgentOnObstacle) {
  failure(instance("2\n0\n5\n", "1\n1\n"), LoadErrc::on_obstacle, "small.agents", 3, "agent 1");
}

TEST_F(LorrFiles, ErrandOnObstacle) {
  failure(instance("2\n0\n3\n", "# version for LoRR 2024\n2\n1,2\n9,6\n"), LoadErrc::on_obstacle,
          "small.tasks", 4, "task 1, errand 1");
}

TEST_F(LorrFiles, TruncatedAgentsFile) {
  failure(instance("2\n0\n", "1\n1\n"), LoadErrc::truncated, "small.agents", 3, "agent 1");
}

TEST_F(LorrFiles, AgentsFileWithFewerThanTeamSize) {
  failure(instance("1\n0\n", "1\n1\n"), LoadErrc::bad_value, "small.agents", 1, "count");
}

TEST_F(LorrFiles, TruncatedTasksFile) {
  failure(instance("2\n0\n3\n", "3\n1\n2\n"), LoadErrc::truncated, "small.tasks", 4, "task 2");
}

TEST_F(LorrFiles, EmptyTasksFile) {
  failure(instance("2\n0\n3\n", ""), LoadErrc::truncated, "small.tasks", 1, "count");
}

TEST_F(LorrFiles, BadNumberInAgentsFile) {
  failure(instance("2\n0\n1x\n", "1\n1\n"), LoadErrc::bad_value, "small.agents", 3, "agent 1");
}

TEST_F(LorrFiles, BadCount) {
  failure(instance("two\n0\n1\n", "1\n1\n"), LoadErrc::bad_value, "small.agents", 1, "count");
}

TEST_F(LorrFiles, NegativeAndOutOfRangeLocations) {
  failure(instance("2\n-1\n3\n", "1\n1\n"), LoadErrc::bad_value, "small.agents", 2, "agent 0");
  failure(instance("2\n0\n3\n", "2\n1\n12\n"), LoadErrc::bad_value, "small.tasks", 3,
          "task 1, errand 0");
  failure(instance("2\n0\n3\n", "1\n99999999999999999999\n"), LoadErrc::bad_value, "small.tasks", 2,
          "task 0, errand 0");
}

TEST_F(LorrFiles, EmptyLineAmongEntries) {
  failure(instance("2\n0\n\n3\n", "1\n1\n"), LoadErrc::bad_value, "small.agents", 3, "agent 1");
}

TEST_F(LorrFiles, EmptyErrand) {
  failure(instance("2\n0\n3\n", "# version for LoRR 2024\n1\n1,\n"), LoadErrc::bad_value,
          "small.tasks", 3, "task 0, errand 1");
}

TEST_F(LorrFiles, CommaSeparatedErrandsNeedThe2024Format) {
  failure(instance("2\n0\n3\n", "1\n1,2\n"), LoadErrc::bad_value, "small.tasks", 2, "task 0");
}

TEST_F(LorrFiles, TwoAgentsOnOneCell) {
  const LoadError e =
      failure(instance("2\n3\n3\n", "1\n1\n"), LoadErrc::bad_value, "small.agents", 3, "agent 1");
  EXPECT_NE(e.what.find("agent 0"), std::string::npos) << e.what;
}

TEST_F(LorrFiles, MissingJsonFields) {
  for (const char* key : {"mapFile", "agentFile", "taskFile", "teamSize"}) {
    std::string text = json();
    const auto at = text.find(std::string("\"") + key + "\"");
    ASSERT_NE(at, std::string::npos);
    text.erase(at, text.find('\n', at) + 1 - at);  // drop that line
    const LoadError e =
        failure(instance("2\n0\n3\n", "1\n1\n", text), LoadErrc::bad_json, "small.json", 0, key);
    EXPECT_NE(e.what.find("missing"), std::string::npos) << e.what;
  }
}

TEST_F(LorrFiles, MistypedJsonFields) {
  // Line 4 of json() is the teamSize line.
  std::string text = json();
  text.replace(text.find("2,"), 1, "\"two\"");
  failure(instance("2\n0\n3\n", "1\n1\n", text), LoadErrc::bad_json, "small.json", 4, "teamSize");
  failure(instance("2\n0\n3\n", "1\n1\n", json({}, 0)), LoadErrc::bad_json, "small.json", 4,
          "teamSize");
  failure(instance("2\n0\n3\n", "1\n1\n", json({}, -5)), LoadErrc::bad_json, "small.json", 4,
          "teamSize");
  std::string fractional = json();
  fractional.replace(fractional.find("2,"), 1, "2.5");
  failure(instance("2\n0\n3\n", "1\n1\n", fractional), LoadErrc::bad_json, "small.json", 4,
          "teamSize");
  std::string reveal = json();
  reveal.replace(reveal.find("\"numTasksReveal\": 1"), 19, "\"numTasksReveal\": \"1\"");
  failure(instance("2\n0\n3\n", "1\n1\n", reveal), LoadErrc::bad_json, "small.json", 6,
          "numTasksReveal");
  failure(instance("2\n0\n3\n", "1\n1\n", json(",\n  \"taskAssignmentStrategy\": 3")),
          LoadErrc::bad_json, "small.json", 7, "taskAssignmentStrategy");
}

TEST_F(LorrFiles, InvalidJson) {
  failure(instance("2\n0\n3\n", "1\n1\n",
                   "{\n  \"mapFile\": \"maps/small.map\",\n  \"teamSize\": ,\n}\n"),
          LoadErrc::bad_json, "small.json", 3, "json");
  failure(instance("2\n0\n3\n", "1\n1\n", "[1, 2]\n"), LoadErrc::bad_json, "small.json", 0, "json");
}

TEST_F(LorrFiles, APathWithANulIsAnError) {
  failure(instance("2\n0\n3\n", "1\n1\n",
                   "{\n  \"mapFile\": \"maps/small.map\\u0000x\",\n  \"agentFile\": "
                   "\"agents/small.agents\",\n"
                   "  \"teamSize\": 2,\n  \"taskFile\": \"tasks/small.tasks\"\n}\n"),
          LoadErrc::bad_json, "small.json", 2, "mapFile");
}

// nlohmann keeps the last of two equal keys: which one was meant is unknown, so neither is taken.
TEST_F(LorrFiles, AKeyGivenTwiceIsAnError) {
  const LoadError e = failure(instance("2\n0\n3\n", "1\n1\n", json(",\n  \"teamSize\": 1")),
                              LoadErrc::bad_json, "small.json", 7, "teamSize");
  EXPECT_NE(e.what.find("twice"), std::string::npos) << e.message();
}

TEST_F(LorrFiles, MissingFilesNameThePathTheJsonGave) {
  const auto json_path = instance("2\n0\n3\n", "1\n1\n");
  std::filesystem::remove(dir() / "tasks" / "small.tasks");
  failure(json_path, LoadErrc::cannot_open, "tasks/small.tasks", 0, "");
  failure(dir() / "absent.json", LoadErrc::cannot_open, "absent.json", 0, "");
}

TEST_F(LorrFiles, MapErrorsPropagateWithTheMapFile) {
  failure(instance("2\n0\n3\n", "1\n1\n", json(),
                   "type octile\nheight 3\nwidth 4\nmap\n....\n.@@\n....\n"),
          LoadErrc::wrong_row_length, "maps/small.map", 6, "row 1");
}

TEST_F(LorrFiles, AbsolutePathsInTheJsonAreUsedAsGiven) {
  instance("2\n0\n3\n", "1\n1\n");
  const std::string text = "{\"mapFile\": \"" + (dir() / "maps" / "small.map").string() +
                           "\", \"agentFile\": \"agents/small.agents\", \"teamSize\": 2, "
                           "\"taskFile\": \"tasks/small.tasks\"}";
  const auto inst = load_lorr_instance(write("abs.json", text));
  ASSERT_TRUE(inst.has_value()) << inst.error().message();
  EXPECT_DOUBLE_EQ(inst->num_tasks_reveal, 1.0);  // absent: the Start-Kit default
}

// Never crash, never throw: random edits of valid agents and tasks files either load into a
// consistent instance or give an error that says something.
TEST_F(LorrFiles, SurvivesRandomMutationsOfItsFiles) {
  std::mt19937 rng(2024);
  const std::string agents = "# version for LoRR 2024\n2\n0\n3\n";
  const std::string tasks = "# version for LoRR 2024\n3\n1,2\n11\n8,9,10\n";
  const std::string alphabet = "0123456789,#-\n\r x";
  std::size_t loaded = 0;
  for (int round = 0; round < 400; ++round) {
    std::string a = agents, t = tasks;
    std::string& victim = round % 2 == 0 ? a : t;
    for (int e = 0; e < 1 + static_cast<int>(rng() % 3); ++e) {
      const std::size_t pos = rng() % (victim.size() + 1);
      if (rng() % 2 == 0)
        victim.insert(pos, 1, alphabet[rng() % alphabet.size()]);
      else if (pos < victim.size())
        victim.erase(pos, 1);
    }
    const auto inst = load_lorr_instance(instance(a, t));
    if (inst) {
      ++loaded;
      EXPECT_EQ(inst->agent_starts.size(), 2u);
      for (CellIndex c : inst->agent_starts) EXPECT_TRUE(inst->map.passable(c));
      for (const auto& task : inst->tasks) {
        EXPECT_FALSE(task.empty());
        for (CellIndex c : task) EXPECT_TRUE(inst->map.passable(c));
      }
    } else {
      EXPECT_FALSE(inst.error().what.empty());
      EXPECT_FALSE(inst.error().file.empty());
    }
  }
  EXPECT_GT(loaded, 0u);
}

}  // namespace
}  // namespace hac::mapping
