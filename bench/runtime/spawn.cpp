// hacfrl, spawn: spawn n idle actors from the main thread and keep them alive. As in
// bench/peers/caf_spawn.cpp, each actor runs an initialisation (on_start) and the clock
// stops when the last one has; rss_bytes_per_actor = RSS growth / n over the same span
// (the handle vector is allocated and touched first, so it is not counted).
// `--init 0`: actors without a start hook (nothing runs at spawn, like CAF's lazy_init),
// the clock stops when the spawn loop ends.
#include <hac/runtime/actor_system.hpp>

#include <atomic>
#include <future>
#include <vector>

#include "peer_util.hpp"

namespace {

struct Ping {};

struct Startup {
  std::atomic<std::uint64_t> remaining;
  std::promise<void> done;
};

struct Quiet {  // no start hook: spawning it sends nothing
  using Handles = hac::Handles<Ping>;
  Startup* startup;
  void on(const Ping&) {}
};

struct Idle {
  using Handles = hac::Handles<Ping>;
  Startup* startup;
  void on_start(hac::Context&) {
    // acq_rel: the last decrement sees every other start-up as finished.
    if (startup->remaining.fetch_sub(1, std::memory_order_acq_rel) == 1) startup->done.set_value();
  }
  void on(const Ping&) {}
};

}  // namespace

int main(int argc, char** argv) {
  peer::Cli cli{"bench_runtime_spawn", "hacfrl: spawn n idle actors, time and RSS per actor."};
  auto& n = cli.add("--n", 100'000, "actors to spawn");
  auto& threads = cli.add("--threads", 2, "worker threads");
  auto& init = cli.add("--init", 1, "1: actors run a start hook (as CAF's default)", 0);
  cli.parse(argc, argv);

  hac::ActorSystem sys({.mode = hac::ClockMode::wall, .workers = static_cast<unsigned>(threads)});
  Startup startup{{n}, {}};
  auto started = startup.done.get_future();
  std::vector<hac::ActorRef> actors(n);  // value-initialised: resident before the first reading

  const std::uint64_t rss_before = peer::resident_bytes();
  peer::Stopwatch clock;
  if (init != 0) {
    for (auto& a : actors) a = sys.spawn<Idle>(&startup);
    started.wait();
  } else {
    for (auto& a : actors) a = sys.spawn<Quiet>(&startup);
  }
  const double seconds = clock.seconds();
  const std::uint64_t rss_after = peer::resident_bytes();

  for (auto a : actors) sys.stop(a);
  sys.await_all_actors_done();

  const double grown = rss_after > rss_before ? static_cast<double>(rss_after - rss_before) : 0.0;
  peer::JsonLine{}
      .add("bench", "spawn")
      .add("impl", "hacfrl")
      .add("threads", static_cast<std::uint64_t>(sys.worker_count()))
      .add("us_per_actor", seconds * 1e6 / static_cast<double>(n))
      .add("rss_bytes_per_actor", grown / static_cast<double>(n))
      .add("seconds", seconds)
      .add("n", n)
      .add("init", init)
      .print();
}
