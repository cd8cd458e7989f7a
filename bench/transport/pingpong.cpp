// Cross-process ping-pong latency: an actor on node 1 sends Ping to an actor on node 2 (a
// second process), which answers Pong, n times; each round trip is timed. In the same run,
// the same exchange with a plain iceoryx publisher/subscriber pair per direction (WaitSet,
// lossless policies) and a payload of the size of the chunk the transport publishes for one
// Ping. Prints one JSON line: round-trip p50/p99 in µs for both, and their ratio (medians
// over --runs runs, alternating actor and raw); for reference also raw with both sides
// busy-polling instead of blocking (raw_spin_*: a floor, at the price of two busy cores), and
// against it the actors with busy workers (ShmOptions::worker_spin on both sides:
// actor_busy_*, ratio_busy_*). With --burst B, a round trip is B pings sent
// at once and the last of their B pongs received (the raw side sends B chunks): this shows
// what batching (linger) costs a burst.
//
//   bench_transport_pingpong [--n 20000] [--warmup 2000] [--runs 3] [--workers 1]
//                            [--eager_gap_us 5] [--spin_us 0] [--burst 1] [--linger_us 20]
//                            [--worker_spin_us 1000]
#include <chrono>
#include <cstring>
#include <future>
#include <string>
#include <thread>
#include <vector>

#include "bench_child.hpp"
#include "hac/runtime/actor_system.hpp"
#include "hac/transport/batch_format.hpp"
#include "hac/transport/roudi_guard.hpp"
#include "hac/transport/shm_transport.hpp"
#include "iceoryx_posh/popo/untyped_publisher.hpp"
#include "iceoryx_posh/popo/untyped_subscriber.hpp"
#include "iceoryx_posh/popo/wait_set.hpp"
#include "peer_util.hpp"

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

struct Ping {
  static constexpr std::string_view hac_type_name = "bench.Ping";
  std::uint64_t k;
};
struct Pong {
  static constexpr std::string_view hac_type_name = "bench.Pong";
  std::uint64_t k;
};

/// Bytes of the chunk the transport publishes for one Ping: what the raw exchange sends.
constexpr std::size_t chunk_bytes =
    sizeof(hac::transport::BatchHeader) + hac::transport::record_size(sizeof(hac::EnvelopeHeader) + sizeof(Ping));

struct Ponger {
  using Handles = hac::Handles<Ping>;
  void on(hac::Context& ctx, const Ping& p) { ctx.send(ctx.sender(), Pong{p.k}); }
};

struct Pinger {
  using Handles = hac::Handles<Pong>;
  hac::ActorRef peer;
  std::uint64_t rounds;  // warmup included
  std::uint64_t warmup;
  std::uint64_t burst;
  std::vector<double>* rtt_us;
  std::promise<void>* done;
  std::uint64_t round = 0;
  std::uint64_t answered = 0;
  Clock::time_point sent{};
  void on_start(hac::Context& ctx) { fire(ctx); }
  void fire(hac::Context& ctx) {
    sent = Clock::now();
    for (std::uint64_t i = 0; i < burst; ++i) ctx.send(peer, Ping{round * burst + i});
  }
  void on(hac::Context& ctx, const Pong&) {
    if (++answered < burst) return;
    answered = 0;
    const auto now = Clock::now();
    if (round >= warmup) rtt_us->push_back(std::chrono::duration<double, std::micro>(now - sent).count());
    if (++round < rounds) {
      fire(ctx);
    } else {
      done->set_value();
      ctx.stop();
    }
  }
};

struct Settings {
  std::uint64_t n, warmup, burst, workers, eager_us, spin_us, linger_us;
  std::uint64_t worker_us = 0;  // ShmOptions::worker_spin (both sides)
};

hac::transport::ShmOptions shm_options(const std::string& fleet, const Settings& s) {
  hac::transport::ShmOptions o;
  o.fleet = fleet;
  o.eager_gap = std::chrono::microseconds(s.eager_us);
  o.receive_spin = std::chrono::microseconds(s.spin_us);
  o.linger = std::chrono::microseconds(s.linger_us);
  o.worker_spin = std::chrono::microseconds(s.worker_us);
  return o;
}

[[noreturn]] void die(const std::string& what) {
  std::fprintf(stderr, "bench_transport_pingpong: %s\n", what.c_str());
  std::exit(1);
}

iox::capro::ServiceDescription raw_service(const std::string& fleet, const char* event) {
  return {"hacfrl-bench", iox::capro::IdString_t(iox::cxx::TruncateToCapacity, fleet.c_str()),
          iox::capro::IdString_t(iox::cxx::TruncateToCapacity, event)};
}
iox::popo::PublisherOptions raw_pub_options() {
  iox::popo::PublisherOptions o;
  o.subscriberTooSlowPolicy = iox::popo::ConsumerTooSlowPolicy::WAIT_FOR_CONSUMER;
  return o;
}
iox::popo::SubscriberOptions raw_sub_options() {
  iox::popo::SubscriberOptions o;
  o.queueCapacity = 64;
  o.queueFullPolicy = iox::popo::QueueFullPolicy::BLOCK_PRODUCER;
  return o;
}

// ---------------------------------------------------------------------------------------
// Children.

int child_actor(const std::string& fleet, const Settings& s) {
  hac::ActorSystem sys({.mode = hac::ClockMode::wall, .workers = static_cast<unsigned>(s.workers), .node = 2, .name = "pong"});
  auto shm = hac::transport::ShmTransport::open(sys, shm_options(fleet, s));
  if (!shm) die(shm.error().message());
  if (!shm->connect(1) || !shm->wait_connected(10s)) die("node 1 did not come up");
  bench::print_ready(sys.spawn<Ponger>().bits());
  bench::wait_for_stdin_eof();
  return 0;
}

int child_raw(const std::string& fleet, bool spin) {
  if (auto rt = hac::transport::ensure_iceoryx_runtime(); !rt) die(rt.error().message());
  iox::popo::UntypedSubscriber sub(raw_service(fleet, "ping"), raw_sub_options());
  iox::popo::UntypedPublisher pub(raw_service(fleet, "pong"), raw_pub_options());
  iox::popo::WaitSet<1> ws;
  if (ws.attachState(sub, iox::popo::SubscriberState::HAS_DATA).has_error()) die("waitset");
  bench::print_ready(0);
  for (;;) {
    if (!spin) ws.wait();
    for (;;) {
      auto in = sub.take();
      if (in.has_error()) break;
      const auto* header = iox::mepoo::ChunkHeader::fromUserPayload(in.value());
      const std::uint32_t size = header->userPayloadSize();
      std::uint64_t k = 0;
      std::memcpy(&k, in.value(), sizeof k);
      auto out = pub.loan(size);
      if (!out.has_error()) {
        std::memcpy(out.value(), in.value(), size);
        pub.publish(out.value());
      }
      sub.release(in.value());
      if (k == ~std::uint64_t{0}) return 0;
    }
  }
}

// ---------------------------------------------------------------------------------------
// The parent's two measurements.

struct Percentiles {
  double p50, p99;
};

Percentiles run_actor(const std::string& fleet, const Settings& s, hac::transport::ShmStats* stats_out) {
  hac::ActorSystem sys({.mode = hac::ClockMode::wall, .workers = static_cast<unsigned>(s.workers), .node = 1, .name = "ping"});
  auto shm = hac::transport::ShmTransport::open(sys, shm_options(fleet, s));
  if (!shm) die(shm.error().message());
  if (!shm->connect(2)) die("connect");
  bench::Child child({"--child", "actor", fleet, std::to_string(s.workers), std::to_string(s.eager_us),
                      std::to_string(s.spin_us), std::to_string(s.linger_us), std::to_string(s.worker_us)});
  auto ref = child.ready();
  if (!ref) die("the actor child did not start");
  if (!shm->wait_connected(10s)) die("node 2 did not come up");
  std::vector<double> rtt;
  rtt.reserve(s.n);
  std::promise<void> done;
  auto finished = done.get_future();
  sys.spawn<Pinger>(hac::ActorRef::from_bits(*ref), s.warmup + s.n, s.warmup, s.burst, &rtt, &done);
  if (finished.wait_for(300s) != std::future_status::ready) die("actor ping-pong did not finish");
  sys.await_idle(5s);
  *stats_out = shm->stats();
  return {bench::quantile(rtt, 0.5), bench::quantile(rtt, 0.99)};
}

/// The same exchange with raw iceoryx: blocking in a WaitSet (`spin` false), as the
/// transport's receive thread does, or busy-polling take() on both sides (a lower bound).
Percentiles run_raw(const std::string& fleet, const Settings& s, bool spin) {
  if (auto rt = hac::transport::ensure_iceoryx_runtime(); !rt) die(rt.error().message());
  iox::popo::UntypedPublisher pub(raw_service(fleet, "ping"), raw_pub_options());
  iox::popo::UntypedSubscriber sub(raw_service(fleet, "pong"), raw_sub_options());
  iox::popo::WaitSet<1> ws;
  if (ws.attachState(sub, iox::popo::SubscriberState::HAS_DATA).has_error()) die("waitset");
  bench::Child child({"--child", spin ? "rawspin" : "raw", fleet});
  if (!child.ready()) die("the raw child did not start");
  const auto deadline = Clock::now() + 10s;
  while (!(pub.hasSubscribers() && sub.getSubscriptionState() == iox::SubscribeState::SUBSCRIBED)) {
    if (Clock::now() > deadline) die("raw pub/sub did not connect");
    std::this_thread::sleep_for(1ms);
  }
  std::vector<double> rtt;
  rtt.reserve(s.n);
  auto send = [&](std::uint64_t k) {
    auto out = pub.loan(static_cast<std::uint32_t>(chunk_bytes));
    if (out.has_error()) die("raw loan");
    std::memset(out.value(), 0, chunk_bytes);  // the transport writes a whole chunk too
    std::memcpy(out.value(), &k, sizeof k);
    pub.publish(out.value());
  };
  for (std::uint64_t round = 0; round < s.warmup + s.n; ++round) {
    const auto t0 = Clock::now();
    for (std::uint64_t i = 0; i < s.burst; ++i) send(round * s.burst + i);
    for (std::uint64_t got = 0; got < s.burst;) {
      if (!spin) ws.wait();
      for (auto in = sub.take(); !in.has_error(); in = sub.take()) {
        sub.release(in.value());
        ++got;
      }
    }
    if (round >= s.warmup) rtt.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  send(~std::uint64_t{0});  // tells the child to leave
  return {bench::quantile(rtt, 0.5), bench::quantile(rtt, 0.99)};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 3 && std::string(argv[1]) == "--child") {
    const std::string role = argv[2];
    if (role == "actor" && argc == 9) {
      Settings s{};
      s.workers = std::stoull(argv[4]);
      s.eager_us = std::stoull(argv[5]);
      s.spin_us = std::stoull(argv[6]);
      s.linger_us = std::stoull(argv[7]);
      s.worker_us = std::stoull(argv[8]);
      return child_actor(argv[3], s);
    }
    if (role == "raw" && argc == 4) return child_raw(argv[3], false);
    if (role == "rawspin" && argc == 4) return child_raw(argv[3], true);
    die("bad child arguments");
  }
  peer::Cli cli{"bench_transport_pingpong", "Cross-process ping-pong: actors over the transport vs raw iceoryx."};
  auto& n = cli.add("--n", 20'000, "timed round trips per run");
  auto& warmup = cli.add("--warmup", 2'000, "untimed round trips first", 0);
  auto& runs = cli.add("--runs", 3, "runs (medians are reported)");
  auto& burst = cli.add("--burst", 1, "pings sent at once per round trip");
  auto& workers = cli.add("--workers", 1, "worker threads per process");
  auto& eager = cli.add("--eager_gap_us", 5, "ShmOptions::eager_gap in µs (0: always batch)", 0);
  auto& spin = cli.add("--spin_us", 0, "ShmOptions::receive_spin in µs", 0);
  auto& linger = cli.add("--linger_us", 20, "ShmOptions::linger in µs");
  auto& worker_spin = cli.add("--worker_spin_us", 1000, "ShmOptions::worker_spin in µs of the busy actor run", 1);
  cli.parse(argc, argv);
  const Settings s{n, warmup, burst, workers, eager, spin, linger};
  Settings busy = s;
  busy.worker_us = worker_spin;

  auto guard = hac::transport::RoudiGuard::acquire();
  if (!guard) die(guard.error().message());
  const std::string fleet = bench::unique_fleet("bpp");
  std::vector<double> a50, a99, r50, r99, s50, s99, b50, b99;
  hac::transport::ShmStats st{};
  for (std::uint64_t r = 0; r < runs; ++r) {
    const Percentiles a = run_actor(fleet + "a" + std::to_string(r), s, &st);
    const Percentiles w = run_raw(fleet + "r" + std::to_string(r), s, false);
    const Percentiles p = run_raw(fleet + "s" + std::to_string(r), s, true);
    hac::transport::ShmStats busy_stats{};
    const Percentiles b = run_actor(fleet + "b" + std::to_string(r), busy, &busy_stats);
    b50.push_back(b.p50);
    b99.push_back(b.p99);
    s50.push_back(p.p50);
    s99.push_back(p.p99);
    a50.push_back(a.p50);
    a99.push_back(a.p99);
    r50.push_back(w.p50);
    r99.push_back(w.p99);
  }
  const double actor50 = bench::median(a50), actor99 = bench::median(a99);
  const double raw50 = bench::median(r50), raw99 = bench::median(r99);
  peer::JsonLine{}
      .add("bench", "transport_pingpong")
      .add("impl", "hacfrl")
      .add("workers", workers)
      .add("payload_bytes", static_cast<std::uint64_t>(chunk_bytes))
      .add("burst", burst)
      .add("round_trips", n)
      .add("runs", runs)
      .add("actor_rtt_p50_us", actor50)
      .add("actor_rtt_p99_us", actor99)
      .add("raw_rtt_p50_us", raw50)
      .add("raw_rtt_p99_us", raw99)
      .add("raw_spin_rtt_p50_us", bench::median(s50))
      .add("raw_spin_rtt_p99_us", bench::median(s99))
      .add("actor_busy_rtt_p50_us", bench::median(b50))
      .add("actor_busy_rtt_p99_us", bench::median(b99))
      .add("ratio_busy_p50", bench::median(b50) / bench::median(s50))
      .add("ratio_busy_p99", bench::median(b99) / bench::median(s99))
      .add("worker_spin_us", worker_spin)
      .add("ratio_p50", actor50 / raw50)
      .add("ratio_p99", actor99 / raw99)
      .add("chunks_sent", st.chunks_sent)
      .add("eager_chunks", st.chunks_eager)
      .add("eager_gap_us", eager)
      .add("linger_us", linger)
      .add("spin_us", spin)
      .print();
  return 0;
}
