// A whole fleet run, timed: prints one JSON line with wall time, ms per tick and messages
// per second. Default: the embedded warehouse, 1000 robots, 5000 tasks (the `hacfrl run`
// default). `--map FILE --robots 10000 ...` for the scale runs of docs/benchmarks.md.
#include <hac/fleet/simulation.hpp>

#include <cstdio>
#include <cstring>
#include <string>

#include "peer_util.hpp"

int main(int argc, char** argv) {
  // The map path is the only non-numeric flag: take it out before the numeric parser.
  std::string map;
  std::vector<char*> rest{argv[0]};
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--map") == 0 && i + 1 < argc) {
      map = argv[++i];
    } else {
      rest.push_back(argv[i]);
    }
  }
  peer::Cli cli{"bench_fleet", "A fleet run (--map FILE for a MovingAI map), timed."};
  auto& robots = cli.add("--robots", 1000, "robots");
  auto& tasks = cli.add("--tasks", 5000, "tasks");
  auto& rate = cli.add("--rate", 4, "task arrivals per second");
  auto& duration = cli.add("--duration", 0, "simulated seconds (0: until all tasks end)", 0);
  auto& threads = cli.add("--threads", 2, "worker threads");
  auto& seed = cli.add("--seed", 1, "seed", 0);
  cli.parse(static_cast<int>(rest.size()), rest.data());

  hac::fleet::FleetConfig cfg;
  if (!map.empty()) {
    cfg.map.kind = hac::fleet::MapSource::Kind::movingai;
    cfg.map.path = map;
  }
  cfg.robots = robots;
  cfg.tasks.count = tasks;
  cfg.tasks.rate = static_cast<double>(rate);
  cfg.sim.duration = static_cast<double>(duration);
  cfg.sim.threads = static_cast<unsigned>(threads);
  cfg.sim.seed = seed;
  cfg.output.clear();
  auto out = hac::fleet::run_simulation(cfg);
  if (!out) {
    std::fprintf(stderr, "bench_fleet: %s\n", out.error().message.c_str());
    return 2;
  }
  const auto& r = out->results;
  const auto& w = out->wall;
  peer::JsonLine{}
      .add("bench", "fleet")
      .add("impl", "hacfrl")
      .add("map", r.map_name.c_str())
      .add("robots", r.robots)
      .add("cell_actors", r.cell_actors)
      .add("threads", static_cast<std::uint64_t>(w.threads))
      .add("ticks", r.ticks)
      .add("wall_seconds", w.wall_seconds)
      .add("ms_per_tick_mean", w.ms_per_tick_mean)
      .add("ms_per_tick_p95", w.ms_per_tick_p95)
      .add("messages", r.messages_total)
      .add("messages_per_s", w.messages_per_second)
      .add("success_rate", r.success_rate)
      .print();
}
