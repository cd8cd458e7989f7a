// Cross-process throughput with batching: sender actors on node 1 send n small messages
// (8-byte payload) to one counting actor on node 2, a second process; the counter reports
// Done back when it has them all. Timed from the first send to the arrival of Done. Prints
// one JSON line: messages/s (median over --runs runs) and the batching achieved.
//
//   bench_transport_throughput [--n 5000000] [--runs 3] [--workers 1] [--senders 1]
//                              [--slice 4096] [--batch_kib 64] [--linger_us 20]
#include <chrono>
#include <algorithm>
#include <atomic>
#include <string>
#include <vector>

#include "bench_child.hpp"
#include "hac/runtime/actor_system.hpp"
#include "hac/transport/roudi_guard.hpp"
#include "hac/transport/shm_transport.hpp"
#include "peer_util.hpp"

namespace {

using namespace std::chrono_literals;

struct Item {
  static constexpr std::string_view hac_type_name = "bench.Item";
  std::uint64_t n;
};
struct Done {
  static constexpr std::string_view hac_type_name = "bench.Done";
  std::uint64_t count;
};
struct Go {};

/// Node 2: counts Items; every `expected` of them, tells `report_to` and starts over.
struct Counter {
  using Handles = hac::Handles<Item>;
  hac::ActorRef report_to;
  std::uint64_t expected;
  std::uint64_t count = 0;
  void on(hac::Context& ctx, const Item&) {
    if (++count == expected) {
      ctx.send(report_to, Done{count});
      count = 0;
    }
  }
};

/// Node 1: sends `total` Items to `target`, `slice` per turn.
struct Sender {
  using Handles = hac::Handles<Go>;
  hac::ActorRef target;
  std::uint64_t total;
  std::uint64_t slice;
  std::uint64_t next = 0;
  void on_start(hac::Context& ctx) { ctx.send(ctx.self(), Go{}); }
  void on(hac::Context& ctx, const Go&) {
    const std::uint64_t end = std::min(total, next + slice);
    for (; next < end; ++next) ctx.send(target, Item{next});
    if (next < total) {
      ctx.send(ctx.self(), Go{});
    } else {
      ctx.stop();
    }
  }
};

/// Node 1: counts Done reports.
struct Waiter {
  using Handles = hac::Handles<Done>;
  std::atomic<std::uint64_t>* reports;
  void on(const Done&) {
    // release: the main thread's acquire wait sees the run complete.
    reports->fetch_add(1, std::memory_order_release);
    reports->notify_all();
  }
};

[[noreturn]] void die(const std::string& what) {
  std::fprintf(stderr, "bench_transport_throughput: %s\n", what.c_str());
  std::exit(1);
}

hac::transport::ShmOptions shm_options(const std::string& fleet, std::uint64_t batch_kib, std::uint64_t linger_us) {
  hac::transport::ShmOptions o;
  o.fleet = fleet;
  o.batch_bytes = batch_kib * 1024;
  o.linger = std::chrono::microseconds(linger_us);
  return o;
}

int child(const std::string& fleet, unsigned workers, std::uint64_t report_to, std::uint64_t expected,
          std::uint64_t batch_kib, std::uint64_t linger_us) {
  hac::ActorSystem sys({.mode = hac::ClockMode::wall, .workers = workers, .node = 2, .name = "sink"});
  auto shm = hac::transport::ShmTransport::open(sys, shm_options(fleet, batch_kib, linger_us));
  if (!shm) die(shm.error().message());
  if (!shm->connect(1) || !shm->wait_connected(10s)) die("node 1 did not come up");
  bench::print_ready(sys.spawn<Counter>(hac::ActorRef::from_bits(report_to), expected).bits());
  bench::wait_for_stdin_eof();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 8 && std::string(argv[1]) == "--child")
    return child(argv[2], static_cast<unsigned>(std::stoul(argv[3])), std::stoull(argv[4]), std::stoull(argv[5]),
                 std::stoull(argv[6]), std::stoull(argv[7]));
  peer::Cli cli{"bench_transport_throughput", "Cross-process actor messages/s over the shared-memory transport."};
  auto& n = cli.add("--n", 5'000'000, "messages per run");
  auto& runs = cli.add("--runs", 3, "runs (the median is reported)");
  auto& workers = cli.add("--workers", 1, "worker threads per process");
  auto& senders = cli.add("--senders", 1, "sender actors on node 1 (n is split among them)");
  auto& slice = cli.add("--slice", 4096, "messages a sender sends per turn");
  auto& batch_kib = cli.add("--batch_kib", 64, "ShmOptions::batch_bytes in KiB");
  auto& linger = cli.add("--linger_us", 20, "ShmOptions::linger in µs");
  cli.parse(argc, argv);
  if (n % senders != 0) die("--n must be a multiple of --senders");

  auto guard = hac::transport::RoudiGuard::acquire();
  if (!guard) die(guard.error().message());
  const std::string fleet = bench::unique_fleet("btp");
  hac::ActorSystem sys({.mode = hac::ClockMode::wall, .workers = static_cast<unsigned>(workers), .node = 1, .name = "source"});
  auto shm = hac::transport::ShmTransport::open(sys, shm_options(fleet, batch_kib, linger));
  if (!shm) die(shm.error().message());
  if (!shm->connect(2)) die("connect");
  std::atomic<std::uint64_t> reports{0};
  const hac::ActorRef waiter = sys.spawn<Waiter>(&reports);
  bench::Child sink({"--child", fleet, std::to_string(workers), std::to_string(waiter.bits()), std::to_string(n),
                     std::to_string(batch_kib), std::to_string(linger)});
  auto ref = sink.ready();
  if (!ref) die("the sink process did not start");
  if (!shm->wait_connected(10s)) die("node 2 did not come up");
  const hac::ActorRef counter = hac::ActorRef::from_bits(*ref);

  std::vector<double> rates;
  for (std::uint64_t r = 0; r < runs; ++r) {
    peer::Stopwatch clock;
    for (std::uint64_t s = 0; s < senders; ++s) sys.spawn<Sender>(counter, n / senders, slice);
    // acquire: pairs with the Waiter's release increment.
    for (std::uint64_t seen = reports.load(std::memory_order_acquire); seen < r + 1;
         seen = reports.load(std::memory_order_acquire))
      reports.wait(seen, std::memory_order_acquire);
    rates.push_back(static_cast<double>(n) / clock.seconds());
    sys.await_idle(5s);
  }
  const auto st = shm->stats();
  peer::JsonLine{}
      .add("bench", "transport_throughput")
      .add("impl", "hacfrl")
      .add("workers", workers)
      .add("senders", senders)
      .add("n", n)
      .add("runs", runs)
      .add("msgs_per_s", bench::median(rates))
      .add("msgs_per_s_min", *std::min_element(rates.begin(), rates.end()))
      .add("msgs_per_s_max", *std::max_element(rates.begin(), rates.end()))
      .add("envelopes_per_chunk", st.chunks_sent ? static_cast<double>(st.envelopes_sent) / static_cast<double>(st.chunks_sent) : 0.0)
      .add("chunks_full", st.chunks_full)
      .add("chunks_sent", st.chunks_sent)
      .add("batch_kib", batch_kib)
      .add("linger_us", linger)
      .print();
  return 0;
}
