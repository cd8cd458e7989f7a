#pragma once
/// \file
/// One-for-one supervision (as in Erlang/OTP): a supervisor starts its children, watches
/// them, and restarts the one that stopped, according to its restart policy, unless
/// restarts come too often; then it gives up and stops itself with an error, so that its
/// own watcher (a supervisor above it) decides.
///
///     std::vector<hac::ChildSpec> kids;
///     kids.push_back({"worker", [](hac::Context& c) { return c.spawn<Worker>(); }});
///     auto sup = sys.spawn<hac::Supervisor>(std::move(kids));
///     auto worker = sys.request<hac::ActorRef>(sup, hac::WhichChild{0}, 1s);

#include <chrono>
#include <deque>
#include <functional>
#include <string>
#include <vector>

#include "hac/runtime/actor_system.hpp"

namespace hac {

/// When a stopped child is started again.
enum class Restart : std::uint8_t {
  permanent,  ///< always
  transient,  ///< only if it failed (ExitReason::Kind::error)
  temporary,  ///< never
};

/// How to start one child. `start` runs in the supervisor's context and must spawn it.
struct ChildSpec {
  std::string name;
  std::function<ActorRef(Context&)> start;
  Restart restart = Restart::permanent;
};

/// Request to a supervisor: the current ref of child `index` (invalid if it is not running).
struct WhichChild {
  std::uint32_t index = 0;
};

class Supervisor {
 public:
  using Handles = hac::Handles<Down, WhichChild>;

  /// At most `max_restarts` restarts within `window`; one more and the supervisor stops.
  explicit Supervisor(std::vector<ChildSpec> children, std::uint32_t max_restarts = 3,
                      Duration window = std::chrono::seconds(5))
      : specs_(std::move(children)), max_restarts_(max_restarts), window_(window) {}

  void on_start(Context& ctx) {
    refs_.resize(specs_.size());
    for (std::size_t i = 0; i < specs_.size(); ++i) start(ctx, i);
  }

  void on(Context& ctx, const Down& d) {
    std::size_t i = 0;
    while (i < refs_.size() && refs_[i] != d.source) ++i;
    if (i == refs_.size()) return;  // not (or no longer) one of ours
    refs_[i] = ActorRef{};
    const ChildSpec& spec = specs_[i];
    const bool again = spec.restart == Restart::permanent ||
                       (spec.restart == Restart::transient && d.reason.is_error());
    if (!again) return;
    // Restart intensity: restarts older than the window no longer count.
    const Time now = ctx.now();
    while (!restarts_.empty() && now - restarts_.front() > window_) restarts_.pop_front();
    if (restarts_.size() >= max_restarts_) {
      ctx.stop(ExitReason::error("supervisor: child '" + spec.name + "' restarted " +
                                 std::to_string(max_restarts_) + " times within the window"));
      return;
    }
    restarts_.push_back(now);
    ++restarted_;
    start(ctx, i);
  }

  ActorRef on(const WhichChild& w) const { return w.index < refs_.size() ? refs_[w.index] : ActorRef{}; }

  /// Restarts performed so far.
  std::uint64_t restarted() const { return restarted_; }

 private:
  void start(Context& ctx, std::size_t i) {
    refs_[i] = specs_[i].start(ctx);
    ctx.monitor(refs_[i]);
  }

  std::vector<ChildSpec> specs_;
  std::vector<ActorRef> refs_;
  std::deque<Time> restarts_;
  std::uint32_t max_restarts_;
  Duration window_;
  std::uint64_t restarted_ = 0;
};

}  // namespace hac
