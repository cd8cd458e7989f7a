// hacfrl: the command. For now `run` is a runtime demonstration (a gossip workload in
// deterministic virtual time); it becomes the fleet simulation with the fleet module.
#include <CLI/CLI.hpp>
#include <hac/runtime/actor_system.hpp>

#include <chrono>
#include <cstdio>
#include <vector>

namespace {

struct Token {
  std::uint32_t hops_left;
};
struct Peers {
  std::vector<hac::ActorRef> list;
};
struct Gossip {
  using Handles = hac::Handles<Token, Peers>;
  std::vector<hac::ActorRef> peers;
  void on(const Peers& p) { peers = p.list; }
  void on(hac::Context& ctx, const Token& t) {
    if (t.hops_left == 0) return;
    auto rng = ctx.rng();
    ctx.send_after(std::chrono::milliseconds(1 + rng.below(10)), peers[rng.below(peers.size())],
                   Token{t.hops_left - 1});
  }
};

int run_demo(unsigned actors, unsigned workers, std::uint64_t seed) {
  hac::ActorSystem sys({.mode = hac::ClockMode::virtual_, .workers = workers, .seed = seed});
  std::vector<hac::ActorRef> refs;
  for (unsigned i = 0; i < actors; ++i) refs.push_back(sys.spawn<Gossip>());
  for (auto r : refs) sys.send(r, Peers{refs});
  for (unsigned i = 0; i < actors; ++i) sys.send(refs[i], Token{50});
  const auto t0 = std::chrono::steady_clock::now();
  const hac::RunSummary s = sys.run();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto st = sys.stats();
  std::printf("actors %u, workers %u, seed %llu\n", actors, sys.worker_count(),
              static_cast<unsigned long long>(seed));
  std::printf("delivered %llu messages in %.3f s wall (%.2f M/s), %llu epochs, virtual time %.3f s\n",
              static_cast<unsigned long long>(st.delivered), wall, st.delivered / wall / 1e6,
              static_cast<unsigned long long>(s.epochs), s.end_time.count() / 1e9);
  std::printf("trace hash %016llx\n", static_cast<unsigned long long>(sys.trace_hash()));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hacfrl: actor runtime and HAC-FRL warehouse fleet"};
  app.require_subcommand(1);
  unsigned actors = 10000, workers = 2;
  std::uint64_t seed = 1;
  auto* run = app.add_subcommand("run", "run the main job on the embedded default");
  run->add_option("--actors", actors, "number of actors")->check(CLI::Range(1u, 10'000'000u));
  run->add_option("--threads", workers, "worker threads")->check(CLI::Range(1u, 64u));
  run->add_option("--seed", seed, "random seed");
  CLI11_PARSE(app, argc, argv);
  return run_demo(actors, workers, seed);
}
