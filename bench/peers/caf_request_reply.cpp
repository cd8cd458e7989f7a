// CAF peer, request/reply: one driver actor sends `--requests` requests to each of `--n`
// worker actors (round-robin: request 1 to every worker, then request 2, ...) all at
// once, and each worker replies to every one (implicit reply: the handler returns it).
// The clock runs from the driver's spawn to its last reply; msgs_per_s counts
// requests + replies. (Measured alternatives on CAF 0.17.6: one request in flight per
// worker was slower and far noisier; request(...).then(...), one pending handler per
// request, ran at about 0.1 M msg/s.)
#include <cstdint>
#include <tuple>
#include <utility>
#include <vector>

#include "caf/all.hpp"
#include "peer_util.hpp"

namespace {

using request_atom = caf::atom_constant<caf::atom("request")>;
using reply_atom = caf::atom_constant<caf::atom("reply")>;
using done_atom = caf::atom_constant<caf::atom("done")>;

// Answers every request with its sequence number.
caf::behavior worker() {
  return {[](request_atom, std::uint64_t k) { return std::make_tuple(reply_atom::value, k); }};
}

class Driver : public caf::event_based_actor {
 public:
  Driver(caf::actor_config& cfg, std::vector<caf::actor> workers, std::uint64_t per_worker,
         caf::actor done_to)
      : caf::event_based_actor(cfg),
        workers_(std::move(workers)),
        per_worker_(per_worker),
        remaining_(per_worker * workers_.size()),
        done_to_(std::move(done_to)) {}

  caf::behavior make_behavior() override {
    for (std::uint64_t k = 1; k <= per_worker_; ++k)
      for (const auto& w : workers_) send(w, request_atom::value, k);
    return {[this](reply_atom, std::uint64_t) {
      if (--remaining_ == 0) {
        send(done_to_, done_atom::value);
        quit();
      }
    }};
  }

 private:
  std::vector<caf::actor> workers_;
  std::uint64_t per_worker_;
  std::uint64_t remaining_;  // replies still expected
  caf::actor done_to_;
};

}  // namespace

int main(int argc, char** argv) {
  peer::Cli cli{"peer_caf_request_reply", "CAF: one driver, n workers, each asked r times."};
  auto& n = cli.add("--n", 10'000, "worker actors");
  auto& requests = cli.add("--requests", 100, "requests per worker");
  auto& threads = cli.add("--threads", 2, "scheduler worker threads");
  cli.parse(argc, argv);

  caf::actor_system_config cfg;
  cfg.set("scheduler.max-threads", static_cast<int64_t>(threads));
  caf::actor_system sys{cfg};
  caf::scoped_actor main_actor{sys};

  std::vector<caf::actor> workers;  // spawned before the clock starts
  workers.reserve(n);
  for (std::uint64_t i = 0; i < n; ++i) workers.push_back(sys.spawn(worker));

  peer::Stopwatch clock;
  sys.spawn<Driver>(workers, requests, caf::actor_cast<caf::actor>(main_actor));
  main_actor->receive([](done_atom) {});
  double seconds = clock.seconds();
  for (auto& w : workers) caf::anon_send_exit(w, caf::exit_reason::user_shutdown);

  std::uint64_t messages = 2 * n * requests;
  peer::JsonLine{}
      .add("bench", "request_reply")
      .add("impl", "caf")
      .add("threads", static_cast<std::uint64_t>(sys.scheduler().num_workers()))
      .add("msgs_per_s", static_cast<double>(messages) / seconds)
      .add("seconds", seconds)
      .add("n", n)
      .add("requests", requests)
      .add("messages", messages)
      .print();
}
