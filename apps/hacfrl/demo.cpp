#include "demo.hpp"

#include <chrono>
#include <cstdio>
#include <hac/runtime/actor_system.hpp>
#include <memory>
#include <vector>

namespace hacfrl_app {
namespace {

struct Token {
  std::uint32_t hops_left;
};
/// Everyone's address, shared: a copy per actor would take N^2 memory (7.8 GB at 30,000).
struct Peers {
  std::shared_ptr<const std::vector<hac::ActorRef>> list;
};
struct Gossip {
  using Handles = hac::Handles<Token, Peers>;
  std::shared_ptr<const std::vector<hac::ActorRef>> peers;
  void on(const Peers& p) { peers = p.list; }
  void on(hac::Context& ctx, const Token& t) {
    if (t.hops_left == 0) return;
    auto rng = ctx.rng();
    ctx.send_after(std::chrono::milliseconds(1 + rng.below(10)), (*peers)[rng.below(peers->size())],
                   Token{t.hops_left - 1});
  }
};

}  // namespace

int run_demo(unsigned actors, unsigned workers, std::uint64_t seed) {
  hac::ActorSystem sys({.mode = hac::ClockMode::virtual_, .workers = workers, .seed = seed});
  std::vector<hac::ActorRef> refs;
  for (unsigned i = 0; i < actors; ++i) refs.push_back(sys.spawn<Gossip>());
  const auto everyone = std::make_shared<const std::vector<hac::ActorRef>>(refs);
  for (auto r : refs) sys.send(r, Peers{everyone});
  for (unsigned i = 0; i < actors; ++i) sys.send(refs[i], Token{50});
  const auto t0 = std::chrono::steady_clock::now();
  const hac::RunSummary s = sys.run();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto st = sys.stats();
  std::printf("actors %u, workers %u, seed %llu\n", actors, sys.worker_count(),
              static_cast<unsigned long long>(seed));
  std::printf(
      "delivered %llu messages in %.3f s wall (%.2f M/s), %llu epochs, virtual time %.3f s\n",
      static_cast<unsigned long long>(st.delivered), wall, st.delivered / wall / 1e6,
      static_cast<unsigned long long>(s.epochs), s.end_time.count() / 1e9);
  std::printf("trace hash %016llx\n", static_cast<unsigned long long>(sys.trace_hash()));
  return 0;
}

}  // namespace hacfrl_app
