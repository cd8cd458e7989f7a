// CAF peer, spawn: spawn n idle event-based actors from the main thread and keep them
// alive. us_per_actor = wall time from the first spawn until every actor has run its
// initialisation (installed its behaviour) / n; rss_bytes_per_actor = (RSS then - RSS
// before the first spawn) / n. The handle vector is allocated and touched before the
// first RSS reading, so it is not counted. Then every actor is told to exit.
// `--lazy-init 1` uses CAF's lazy_init spawn option instead: an actor then initialises
// on its first message, so the clock stops when the spawn loop ends.
#include <atomic>
#include <cstdint>
#include <vector>

#include "caf/all.hpp"
#include "peer_util.hpp"

namespace {

using ping_atom = caf::atom_constant<caf::atom("ping")>;
using done_atom = caf::atom_constant<caf::atom("done")>;

// Shared by the eagerly initialised actors: the last one to start tells `done_to`.
struct Startup {
  std::atomic<std::uint64_t> remaining;
  caf::actor done_to;
};

// An idle actor: one handler it never gets to use.
class IdleActor : public caf::event_based_actor {
 public:
  IdleActor(caf::actor_config& cfg, Startup* startup)
      : caf::event_based_actor(cfg), startup_(startup) {}

  caf::behavior make_behavior() override {
    // acq_rel: the last decrement sees every other actor's start-up as finished.
    if (startup_ != nullptr && startup_->remaining.fetch_sub(1, std::memory_order_acq_rel) == 1)
      send(startup_->done_to, done_atom::value);
    return {[](ping_atom) {}};
  }

 private:
  Startup* startup_;  // null with lazy_init: nobody waits for the start-up
};

}  // namespace

int main(int argc, char** argv) {
  peer::Cli cli{"peer_caf_spawn", "CAF: spawn n idle actors, time and RSS per actor."};
  auto& n = cli.add("--n", 100'000, "actors to spawn");
  auto& threads = cli.add("--threads", 2, "scheduler worker threads");
  auto& lazy = cli.add("--lazy-init", 0, "1: spawn with caf::lazy_init", 0);
  cli.parse(argc, argv);

  caf::actor_system_config cfg;
  cfg.set("scheduler.max-threads", static_cast<int64_t>(threads));
  caf::actor_system sys{cfg};
  caf::scoped_actor main_actor{sys};
  Startup startup{{n}, caf::actor_cast<caf::actor>(main_actor)};
  std::vector<caf::actor> actors(n);  // value-initialised: its pages are resident already

  std::uint64_t rss_before = peer::resident_bytes();
  peer::Stopwatch clock;
  if (lazy != 0) {
    for (auto& a : actors) a = sys.spawn<IdleActor, caf::lazy_init>(nullptr);
  } else {
    for (auto& a : actors) a = sys.spawn<IdleActor>(&startup);
    main_actor->receive([](done_atom) {});
  }
  double seconds = clock.seconds();
  std::uint64_t rss_after = peer::resident_bytes();

  for (auto& a : actors) caf::anon_send_exit(a, caf::exit_reason::user_shutdown);
  actors.clear();

  double grown = rss_after > rss_before ? static_cast<double>(rss_after - rss_before) : 0.0;
  peer::JsonLine{}
      .add("bench", "spawn")
      .add("impl", "caf")
      .add("threads", static_cast<std::uint64_t>(sys.scheduler().num_workers()))
      .add("us_per_actor", seconds * 1e6 / static_cast<double>(n))
      .add("rss_bytes_per_actor", grown / static_cast<double>(n))
      .add("seconds", seconds)
      .add("n", n)
      .add("lazy_init", lazy)
      .print();
}
