// CAF peer, ping-pong: two event-based actors bounce one counter back and forth.
// One round trip = ping -> pong -> ping; the pong side answers by returning a value
// from its handler (CAF's implicit reply). Prints round_trips_per_s.
#include <cstdint>
#include <tuple>

#include "caf/all.hpp"
#include "peer_util.hpp"

namespace {

using ping_atom = caf::atom_constant<caf::atom("ping")>;
using pong_atom = caf::atom_constant<caf::atom("pong")>;
using done_atom = caf::atom_constant<caf::atom("done")>;

caf::behavior pong() {
  return {[](ping_atom, std::uint64_t k) { return std::make_tuple(pong_atom::value, k); }};
}

// Starts the exchange and tells `done_to` after round trip `n` completed.
caf::behavior ping(caf::event_based_actor* self, caf::actor partner, std::uint64_t n,
                   caf::actor done_to) {
  self->send(partner, ping_atom::value, std::uint64_t{1});
  return {[=](pong_atom, std::uint64_t k) {
    if (k < n) {
      self->send(partner, ping_atom::value, k + 1);
      return;
    }
    self->send(done_to, done_atom::value);
    self->send_exit(partner, caf::exit_reason::user_shutdown);
    self->quit();
  }};
}

}  // namespace

int main(int argc, char** argv) {
  peer::Cli cli{"peer_caf_pingpong", "CAF ping-pong between two actors."};
  auto& n = cli.add("--n", 1'000'000, "round trips");
  auto& threads = cli.add("--threads", 2, "scheduler worker threads");
  cli.parse(argc, argv);

  caf::actor_system_config cfg;
  cfg.set("scheduler.max-threads", static_cast<int64_t>(threads));
  caf::actor_system sys{cfg};
  caf::scoped_actor main_actor{sys};

  peer::Stopwatch clock;
  auto partner = sys.spawn(pong);
  sys.spawn(ping, partner, n, caf::actor_cast<caf::actor>(main_actor));
  main_actor->receive([](done_atom) {});
  double seconds = clock.seconds();

  peer::JsonLine{}
      .add("bench", "pingpong")
      .add("impl", "caf")
      .add("threads", static_cast<std::uint64_t>(sys.scheduler().num_workers()))
      .add("round_trips_per_s", static_cast<double>(n) / seconds)
      .add("seconds", seconds)
      .add("n", n)
      .print();
}
