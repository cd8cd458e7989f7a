// `hacfrl run --telemetry NAME` publishes one sample per tick; examples/fleet_monitor, a
// separate process with only the iceoryx API, follows the run and its final line agrees
// with the results file.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>

#include "hac/transport/name_lock.hpp"
#include "hac/transport/roudi_guard.hpp"

namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Telemetry, FleetMonitorFollowsARunToItsEnd) {
  auto guard = hac::transport::RoudiGuard::acquire();
  ASSERT_TRUE(guard.has_value()) << "no RouDi: " << guard.error().message();
  const auto dir = std::filesystem::temp_directory_path() / ("hacfrl_telemetry_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string name = "test-" + std::to_string(::getpid());
  const std::string monitor = "cd '" + dir.string() + "' && timeout 120 '" + FLEET_MONITOR_BIN +
                              "' " + name +
                              " --every 50 --timeout 60 > monitor.txt 2>&1 & echo $! > '" +
                              (dir / "monitor.pid").string() + "'";
  ASSERT_EQ(std::system(monitor.c_str()), 0);
  ::sleep(1);  // let it subscribe (it would also get the latest sample if late)
  const std::string run = "cd '" + dir.string() + "' && timeout 120 '" + HACFRL_BIN +
                          "' run --robots 40 --tasks 80 --rate 2 --threads 1 --telemetry " + name +
                          " --output r.json --no-progress > run.txt 2>&1";
  ASSERT_EQ(std::system(run.c_str()), 0) << slurp(dir / "run.txt");
  // The monitor exits by itself after the final sample.
  const std::string wait = "cd '" + dir.string() + "' && for i in $(seq 1 200); do kill -0 $(cat monitor.pid) 2>/dev/null || exit 0; sleep 0.1; done; exit 1";
  ASSERT_EQ(std::system(wait.c_str()), 0) << "the monitor did not end: " << slurp(dir / "monitor.txt");
  const std::string out = slurp(dir / "monitor.txt");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex(R"(final tick (\d+) .* robots (\d+) .* tasks (\d+) created (\d+) completed .* conflicts (\d+))")))
      << out;
  const auto results = nlohmann::json::parse(slurp(dir / "r.json"));
  EXPECT_EQ(std::stoull(m[1]), results["time"]["ticks"].get<std::uint64_t>());
  EXPECT_EQ(m[2], "40");
  EXPECT_EQ(std::stoull(m[3]), results["tasks"]["tasks_created"].get<std::uint64_t>());
  EXPECT_EQ(std::stoull(m[4]), results["tasks"]["tasks_completed_on_time"].get<std::uint64_t>() +
                                   results["tasks"]["tasks_completed_late"].get<std::uint64_t>());
  EXPECT_EQ(m[5], "0");
  EXPECT_NE(out.find("samples "), std::string::npos);
  std::filesystem::remove_all(dir);
}

// Two runs under one name would interleave their samples in every monitor: while a name is
// taken (here by this test, as a run holds it), a run asking for it is bad input and names
// the holder; once it is free, the run publishes.
TEST(Telemetry, TwoRunsCannotPublishUnderOneName) {
  auto guard = hac::transport::RoudiGuard::acquire();
  ASSERT_TRUE(guard.has_value()) << "no RouDi: " << guard.error().message();
  const std::string name = "taken-" + std::to_string(::getpid());
  const std::string out = (std::filesystem::temp_directory_path() / (name + ".txt")).string();
  const std::string cmd = std::string("'") + HACFRL_BIN +
                          "' run --robots 5 --tasks 5 --no-progress --telemetry " + name +
                          " --output '' > '" + out + "' 2>&1";
  {
    auto held = hac::transport::NameLock::acquire("telemetry-" + name);
    ASSERT_TRUE(held.has_value()) << held.error().what;
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 2) << slurp(out);
    EXPECT_NE(slurp(out).find("another run (process " + std::to_string(::getpid()) + ")"),
              std::string::npos)
        << slurp(out);
  }
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << slurp(out);
  std::filesystem::remove(out);
}

TEST(Telemetry, FleetMonitorRefusesBadOptions) {
  for (const char* args :
       {"x --timeout inf", "x --timeout 1e300", "x --timeout 0", "x --every -5", "'a b'"}) {
    const std::string cmd =
        std::string("'") + FLEET_MONITOR_BIN + "' " + args + " > /dev/null 2>&1";
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status)) << args;
    EXPECT_EQ(WEXITSTATUS(status), 2) << args;
  }
}

TEST(Telemetry, ABadTopicNameIsBadInput) {
  const std::string cmd = std::string("'") + HACFRL_BIN + "' run --robots 5 --tasks 5 --telemetry 'a b' --output '' > /dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
}

}  // namespace
