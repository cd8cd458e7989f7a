// hacfrl, request/reply: one driver sends `--requests` requests to each of `--n` workers
// (round-robin, all at once) and each worker replies to every one. Same protocol as
// bench/peers/caf_request_reply.cpp (the reply is a message to the sender); msgs_per_s
// counts requests + replies. The clock runs from the driver's spawn to its last reply.
#include <hac/runtime/actor_system.hpp>

#include <future>
#include <vector>

#include "peer_util.hpp"

namespace {

struct Request {
  std::uint64_t k;
};
struct Reply {
  std::uint64_t k;
};

struct Worker {
  using Handles = hac::Handles<Request>;
  void on(hac::Context& ctx, const Request& r) { ctx.send(ctx.sender(), Reply{r.k}); }
};

struct Driver {
  using Handles = hac::Handles<Reply>;
  const std::vector<hac::ActorRef>* workers;
  std::uint64_t per_worker;
  std::uint64_t remaining;
  std::promise<void>* done;
  void on_start(hac::Context& ctx) {
    for (std::uint64_t k = 1; k <= per_worker; ++k)
      for (hac::ActorRef w : *workers) ctx.send(w, Request{k});
  }
  void on(hac::Context& ctx, const Reply&) {
    if (--remaining == 0) {
      done->set_value();
      ctx.stop();
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  peer::Cli cli{"bench_runtime_request_reply", "hacfrl: one driver, n workers, each asked r times."};
  auto& n = cli.add("--n", 10'000, "worker actors");
  auto& requests = cli.add("--requests", 100, "requests per worker");
  auto& threads = cli.add("--threads", 2, "worker threads");
  cli.parse(argc, argv);

  hac::ActorSystem sys({.mode = hac::ClockMode::wall, .workers = static_cast<unsigned>(threads)});
  std::vector<hac::ActorRef> workers;  // spawned before the clock starts
  workers.reserve(n);
  for (std::uint64_t i = 0; i < n; ++i) workers.push_back(sys.spawn<Worker>());
  std::promise<void> done;
  auto finished = done.get_future();
  peer::Stopwatch clock;
  sys.spawn<Driver>(&workers, requests, n * requests, &done);
  finished.wait();
  const double seconds = clock.seconds();
  const std::uint64_t messages = 2 * n * requests;
  peer::JsonLine{}
      .add("bench", "request_reply")
      .add("impl", "hacfrl")
      .add("threads", static_cast<std::uint64_t>(sys.worker_count()))
      .add("msgs_per_s", static_cast<double>(messages) / seconds)
      .add("seconds", seconds)
      .add("n", n)
      .add("requests", requests)
      .add("messages", messages)
      .print();
}
