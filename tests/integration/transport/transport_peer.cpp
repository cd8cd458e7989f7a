// transport_peer: the second process of the transport integration tests.
//
//   transport_peer <fleet> <node> <peer-node>
//
// Opens node <node>'s inbox in fleet <fleet>, connects to <peer-node> (whose inbox must be
// up already), spawns a Service actor, prints "READY <service ActorRef bits>" and serves
// until its stdin reaches EOF (the test closed it, or died). Then it prints
// "STATS <envelopes received> <chunks rejected>" and exits 0. Exit 3: set-up failed.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "hac/runtime/actor_system.hpp"
#include "hac/transport/shm_transport.hpp"
#include "peer_protocol.hpp"

namespace {

using namespace hac;
using namespace hac::transport::test;

struct Continue {
  static constexpr std::string_view hac_type_name = "tt.Continue";
};

/// Sends `total` Seq items to `target`, 1,000 per turn, so other actors get the worker too.
struct Streamer {
  using Handles = hac::Handles<Continue>;
  std::uint32_t id;
  ActorRef target;
  std::uint64_t total;
  std::uint64_t next = 0;
  void on_start(Context& ctx) { ctx.send(ctx.self(), Continue{}); }
  void on(Context& ctx, const Continue&) {
    const std::uint64_t end = std::min(total, next + 1000);
    for (; next < end; ++next) ctx.send(target, Seq{id, 0, next});
    if (next < total) {
      ctx.send(ctx.self(), Continue{});
    } else {
      ctx.stop();
    }
  }
};

struct Service {
  using Handles = hac::Handles<Add, GetSum, StreamTo, AskBack, Blob>;
  std::int64_t sum = 0;
  void on(const Add& a) { sum += a.n; }
  Sum on(const Blob& b) {
    std::int64_t s = 0;
    for (std::uint8_t x : b.bytes) s += x;
    return Sum{s};
  }
  Sum on(const GetSum&) { return Sum{sum}; }
  void on(Context& ctx, const StreamTo& s) {
    for (std::uint32_t i = 0; i < s.senders; ++i) ctx.spawn<Streamer>(i, s.target, s.per_sender);
  }
  void on(Context& ctx, const AskBack& a) {
    const ActorRef target = a.target;
    ctx.request(target, Ping{7}).then([target](Context& c, Pong& p) { c.send(target, Report{p.k}); });
  }
};

int fail(const std::string& what) {
  std::fprintf(stderr, "transport_peer: %s\n", what.c_str());
  return 3;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) return fail("usage: transport_peer <fleet> <node> <peer-node>");
  const std::string fleet = argv[1];
  const auto node = static_cast<NodeId>(std::atoi(argv[2]));
  const auto peer = static_cast<NodeId>(std::atoi(argv[3]));

  ActorSystem sys(SystemConfig{.mode = ClockMode::wall, .workers = 2, .node = node, .name = "peer"});
  auto shm = transport::ShmTransport::open(sys, {.fleet = fleet});
  if (!shm) return fail(shm.error().message());
  if (auto c = shm->connect(peer); !c) return fail(c.error().message());
  if (auto w = shm->wait_connected(std::chrono::seconds(10)); !w) return fail(w.error().message());
  const ActorRef service = sys.spawn<Service>();
  std::printf("READY %llu\n", static_cast<unsigned long long>(service.bits()));
  std::fflush(stdout);

  char buf[64];
  while (::read(0, buf, sizeof buf) > 0) {
  }
  shm->flush();
  const auto st = shm->stats();
  std::printf("STATS %llu %llu\n", static_cast<unsigned long long>(st.envelopes_received),
              static_cast<unsigned long long>(st.chunks_rejected));
  std::fflush(stdout);
  shm->close();
  return 0;
}
