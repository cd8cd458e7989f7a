// fleet_monitor: a live summary of a running fleet, from its telemetry topic, with nothing
// of hacfrl but the plain struct of the sample (hac/fleet/telemetry_format.hpp): only the
// iceoryx API. Start RouDi first (scripts/roudi.sh start, or a running `hacfrl run
// --telemetry NAME` has started one), then:
//
//     fleet_monitor NAME [--every N] [--timeout S]
//
// prints a line every N ticks (default 100) and the final one, and exits 0 after the run's
// last sample; 1 if no sample came for S seconds (default 60); 2 on bad arguments.
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <unistd.h>

#include "hac/fleet/telemetry_format.hpp"
#include "iceoryx_posh/popo/subscriber.hpp"
#include "iceoryx_posh/runtime/posh_runtime.hpp"

namespace {

void print(const char* what, const hacfrl_telemetry::Tick& t) {
  std::printf("%s tick %llu t=%.1fs robots %u moving %u idle %u charging %u tasks %llu created %llu completed "
              "%llu expired %llu open deadlocks %llu failures %llu conflicts %llu\n",
              what, static_cast<unsigned long long>(t.tick), t.time, t.robots, t.moving, t.idle, t.charging,
              static_cast<unsigned long long>(t.tasks_created), static_cast<unsigned long long>(t.tasks_completed),
              static_cast<unsigned long long>(t.tasks_expired), static_cast<unsigned long long>(t.tasks_open),
              static_cast<unsigned long long>(t.deadlocks), static_cast<unsigned long long>(t.failures),
              static_cast<unsigned long long>(t.vertex_conflicts + t.edge_conflicts));
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argv[1][0] == '-') {
    std::fprintf(stderr, "usage: fleet_monitor NAME [--every N] [--timeout S]\n");
    return 2;
  }
  const std::string name = argv[1];
  if (!hacfrl_telemetry::valid_name(name)) {
    std::fprintf(stderr, "fleet_monitor: NAME: 1 to 64 letters, digits, '-', '_' or '.', got %s\n", name.c_str());
    return 2;
  }
  unsigned long every = 100;
  double timeout = 60;
  for (int i = 2; i < argc; ++i) {
    char* end = nullptr;
    if (std::strcmp(argv[i], "--every") == 0 && i + 1 < argc) {
      errno = 0;
      every = std::strtoul(argv[++i], &end, 10);  // which would take "-5" as 2^64 - 5
      if (*end != '\0' || every == 0 || errno == ERANGE || argv[i][0] == '-' || argv[i][0] == '\0') {
        std::fprintf(stderr, "fleet_monitor: --every: a whole number above 0, got %s\n", argv[i]);
        return 2;
      }
    } else if (std::strcmp(argv[i], "--timeout") == 0 && i + 1 < argc) {
      timeout = std::strtod(argv[++i], &end);
      if (*end != '\0' || !(timeout > 0) || !(timeout <= 86400)) {
        std::fprintf(stderr,
                     "fleet_monitor: --timeout: seconds above 0, at most 86400 (a day), got %s\n",
                     argv[i]);
        return 2;
      }
    } else {
      std::fprintf(stderr, "fleet_monitor: unknown argument %s\n", argv[i]);
      return 2;
    }
  }
  const std::string app = "fleet-monitor-" + std::to_string(::getpid());
  iox::runtime::PoshRuntime::initRuntime(iox::RuntimeName_t(iox::cxx::TruncateToCapacity, app.c_str()));
  iox::popo::SubscriberOptions options;
  options.queueCapacity = 256;
  options.historyRequest = 1;
  iox::popo::Subscriber<hacfrl_telemetry::Tick> sub(
      {hacfrl_telemetry::service, hacfrl_telemetry::instance, iox::capro::IdString_t(iox::cxx::TruncateToCapacity, name.c_str())},
      options);
  auto last_sample = std::chrono::steady_clock::now();
  unsigned long long samples = 0;
  while (true) {
    bool got = false;
    while (true) {
      auto taken = sub.take();
      if (taken.has_error()) break;
      got = true;
      const hacfrl_telemetry::Tick& t = *taken.value();
      if (t.format != hacfrl_telemetry::version) {
        std::fprintf(stderr, "fleet_monitor: telemetry format %u, this monitor reads %u\n", t.format,
                     hacfrl_telemetry::version);
        return 2;
      }
      ++samples;
      if (t.flags & hacfrl_telemetry::Tick::flag_last) {
        print("final", t);
        std::printf("samples %llu\n", samples);
        std::fflush(stdout);  // before the runtime's teardown (a run of the test once lost this line)
        return 0;
      }
      if (t.tick % every == 0) print("live ", t);
    }
    const auto now = std::chrono::steady_clock::now();
    if (got) last_sample = now;
    if (std::chrono::duration<double>(now - last_sample).count() > timeout) {
      std::fprintf(stderr, "fleet_monitor: no telemetry on %s for %.0f s\n", name.c_str(), timeout);
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}
