// CAF peer, ring: `--actors` event-based actors in a ring pass one token `--n` hops.
// A hop is one delivery of the token; the token carries the hops still to go and the
// actor that receives the last one reports. The clock covers the hops only (the ring is
// built and linked before).
#include <cstdint>
#include <utility>
#include <vector>

#include "caf/all.hpp"
#include "peer_util.hpp"

namespace {

using next_atom = caf::atom_constant<caf::atom("next")>;
using token_atom = caf::atom_constant<caf::atom("token")>;
using done_atom = caf::atom_constant<caf::atom("done")>;

struct Member {
  caf::actor next;
};

caf::behavior member(caf::stateful_actor<Member>* self, caf::actor done_to) {
  return {
      [=](next_atom, caf::actor next) { self->state.next = std::move(next); },
      [=](token_atom, std::uint64_t hops_left) {
        if (hops_left > 1)
          self->send(self->state.next, token_atom::value, hops_left - 1);
        else
          self->send(done_to, done_atom::value);
      },
  };
}

}  // namespace

int main(int argc, char** argv) {
  peer::Cli cli{"peer_caf_ring", "CAF: a token passed around a ring of actors."};
  auto& n = cli.add("--n", 1'000'000, "token hops");
  auto& size = cli.add("--actors", 1'000, "actors in the ring");
  auto& threads = cli.add("--threads", 2, "scheduler worker threads");
  cli.parse(argc, argv);

  caf::actor_system_config cfg;
  cfg.set("scheduler.max-threads", static_cast<int64_t>(threads));
  caf::actor_system sys{cfg};
  caf::scoped_actor main_actor{sys};
  auto done_to = caf::actor_cast<caf::actor>(main_actor);

  std::vector<caf::actor> ring;
  ring.reserve(size);
  for (std::uint64_t i = 0; i < size; ++i) ring.push_back(sys.spawn(member, done_to));
  // Each link is in its member's mailbox before the token can reach it: the token is
  // sent after every link has been enqueued.
  for (std::uint64_t i = 0; i < size; ++i)
    caf::anon_send(ring[i], next_atom::value, ring[(i + 1) % size]);

  peer::Stopwatch clock;
  caf::anon_send(ring[0], token_atom::value, n);
  main_actor->receive([](done_atom) {});
  double seconds = clock.seconds();

  for (auto& a : ring) caf::anon_send_exit(a, caf::exit_reason::user_shutdown);
  peer::JsonLine{}
      .add("bench", "ring")
      .add("impl", "caf")
      .add("threads", static_cast<std::uint64_t>(sys.scheduler().num_workers()))
      .add("hops_per_s", static_cast<double>(n) / seconds)
      .add("seconds", seconds)
      .add("n", n)
      .add("actors", size)
      .print();
}
