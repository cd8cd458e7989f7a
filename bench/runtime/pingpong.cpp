// hacfrl, ping-pong: two actors exchange a message n times (one round trip = ping + pong).
// Same protocol as bench/peers/caf_pingpong.cpp: the pong answers the sender.
#include <hac/runtime/actor_system.hpp>

#include <future>

#include "peer_util.hpp"

namespace {

struct Ping {
  std::uint64_t left;
};
struct Pong {
  std::uint64_t left;
};

struct Ponger {
  using Handles = hac::Handles<Ping>;
  void on(hac::Context& ctx, const Ping& p) { ctx.send(ctx.sender(), Pong{p.left}); }
};

struct Pinger {
  using Handles = hac::Handles<Pong>;
  hac::ActorRef peer;
  std::uint64_t rounds;
  std::promise<void>* done;
  void on_start(hac::Context& ctx) { ctx.send(peer, Ping{rounds}); }
  void on(hac::Context& ctx, const Pong& p) {
    if (p.left > 1) {
      ctx.send(peer, Ping{p.left - 1});
    } else {
      done->set_value();
      ctx.stop();
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  peer::Cli cli{"bench_runtime_pingpong", "hacfrl: n ping-pong round trips between two actors."};
  auto& n = cli.add("--n", 1'000'000, "round trips");
  auto& threads = cli.add("--threads", 2, "worker threads");
  cli.parse(argc, argv);

  hac::ActorSystem sys({.mode = hac::ClockMode::wall, .workers = static_cast<unsigned>(threads)});
  auto ponger = sys.spawn<Ponger>();
  std::promise<void> done;
  auto finished = done.get_future();
  peer::Stopwatch clock;
  sys.spawn<Pinger>(ponger, n, &done);
  finished.wait();
  const double seconds = clock.seconds();
  peer::JsonLine{}
      .add("bench", "pingpong")
      .add("impl", "hacfrl")
      .add("threads", static_cast<std::uint64_t>(sys.worker_count()))
      .add("round_trips_per_s", static_cast<double>(n) / seconds)
      .add("seconds", seconds)
      .add("n", n)
      .print();
}
