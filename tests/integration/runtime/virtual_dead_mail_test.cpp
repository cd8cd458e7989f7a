// Virtual time: mail that reaches an actor after it stopped must still become a dead
// letter. One worker, so every step below is deterministic:
//   t = 1 us  the target stops; then the sender sends it two delayed messages, A due at
//             3 us (registers the cell for 3 us) and B due at 10 us (not registered: the
//             cell is already registered earlier, and its run at 3 us is trusted to
//             re-register whatever it leaves for later);
//   t = 3 us  the dead cell runs: A is a dead letter; its pop loop also takes B, not due
//             yet, into a future heap it creates for the dead cell, and since the cell is
//             not alive nothing registers 10 us;
//   t = 10 us nothing happens. B is neither delivered nor a dead letter, and the extras
//             (with B's node) leak (LeakSanitizer reports them).
#include <gtest/gtest.h>

#include "hac/runtime/actor_system.hpp"

namespace hac {
namespace {

using namespace std::chrono_literals;

struct Go {};
struct Quit {};
struct Stale {};

struct Target {
  using Handles = hac::Handles<Quit, Stale>;
  void on(Context& ctx, const Quit&) { ctx.stop(); }
  void on(const Stale&) {}
};

struct Sender {
  using Handles = hac::Handles<Go>;
  ActorRef target;
  void on(Context& ctx, const Go&) {
    ctx.send_after(2us, target, Stale{});   // A, due at 3 us
    ctx.send_after(9us, target, Stale{});   // B, due at 10 us
  }
};

TEST(VirtualDeadMail, DelayedMailToAStoppedActorIsADeadLetter) {
  ActorSystem sys(SystemConfig{.mode = ClockMode::virtual_, .workers = 1});
  auto target = sys.spawn<Target>();
  auto sender = sys.spawn<Sender>(target);
  sys.send(target, Quit{});  // t = 1 us, first in the epoch
  sys.send(sender, Go{});    // t = 1 us, after the target
  const RunSummary s = sys.run();
  EXPECT_TRUE(s.quiescent);
  EXPECT_EQ(sys.stats().dead_letters, 2u) << "mail B to the stopped actor vanished";
  EXPECT_EQ(s.end_time, Time{10us}) << "the run never reached B's delivery time";
}

}  // namespace
}  // namespace hac
