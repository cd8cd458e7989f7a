// hacfrl, ring: `--actors` actors in a ring pass one token `--n` hops. Same protocol as
// bench/peers/caf_ring.cpp: the clock covers the hops only.
#include <hac/runtime/actor_system.hpp>

#include <future>
#include <vector>

#include "peer_util.hpp"

namespace {

struct Token {
  std::uint64_t hops_left;
};
struct Next {
  hac::ActorRef next;
};

struct Member {
  using Handles = hac::Handles<Token, Next>;
  hac::ActorRef next;
  std::promise<void>* done;
  void on(const Next& n) { next = n.next; }
  void on(hac::Context& ctx, const Token& t) {
    if (t.hops_left > 1) {
      ctx.send(next, Token{t.hops_left - 1});
    } else {
      done->set_value();
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  peer::Cli cli{"bench_runtime_ring", "hacfrl: a token passed n hops round a ring of actors."};
  auto& n = cli.add("--n", 1'000'000, "token hops");
  auto& size = cli.add("--actors", 1000, "ring size", 2);
  auto& threads = cli.add("--threads", 2, "worker threads");
  cli.parse(argc, argv);

  hac::ActorSystem sys({.mode = hac::ClockMode::wall, .workers = static_cast<unsigned>(threads)});
  std::promise<void> done;
  auto finished = done.get_future();
  std::vector<hac::ActorRef> ring;
  for (std::uint64_t i = 0; i < size; ++i) ring.push_back(sys.spawn<Member>(hac::ActorRef{}, &done));
  for (std::uint64_t i = 0; i < size; ++i) sys.send(ring[i], Next{ring[(i + 1) % size]});
  sys.await_idle();
  peer::Stopwatch clock;
  sys.send(ring[0], Token{n});
  finished.wait();
  const double seconds = clock.seconds();
  peer::JsonLine{}
      .add("bench", "ring")
      .add("impl", "hacfrl")
      .add("threads", static_cast<std::uint64_t>(sys.worker_count()))
      .add("hops_per_s", static_cast<double>(n) / seconds)
      .add("seconds", seconds)
      .add("n", n)
      .add("actors", size)
      .print();
}
