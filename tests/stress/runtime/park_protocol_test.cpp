// The park / notify_work protocol, one interleaving at a time. Run plainly, this is an
// ordinary idle -> wake test. Run under gdb with park_protocol_gdb.py (the ctest entry
// runtime_stress_park_protocol_gdb), the script holds and releases the worker and the
// sending thread at the marker calls below and at three lines of park() / notify_work(),
// forcing this interleaving:
//
//   1. the worker W parks: sets its sleeper bit, its fence, then (held) ...
//   2. the main thread sends: notify_work() claims W's bit, counts W as searching, and is
//      held just before `target.wake.store(1)`;
//   3. W resumes: work_visible() is true, so it withdraws; its bit is already gone, so it
//      undoes the searching count; it runs the actor, searches, and parks again (wake = 0);
//   4. the main thread resumes and stores wake = 1: a wake meant for W's first park lands
//      in its second one. W takes it as "claimed and counted as searching", finds no work
//      and decrements `searching` a second time: it wraps to UINT32_MAX, and from then on
//      notify_work() returns early ("a searcher will find it") for every send.
//   5. the next send is never picked up: the reply does not arrive.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "hac/runtime/actor_system.hpp"
#include "stress_support.hpp"

extern "C" __attribute__((noinline, used)) void hac_gdb_marker(int step) {
  asm volatile("" ::"r"(step) : "memory");  // a place for gdb to stop the main thread
}

namespace hac {
namespace {

using namespace std::chrono_literals;

struct Ping {
  std::uint64_t n;
};
struct Echo {
  using Handles = hac::Handles<Ping>;
  std::atomic<std::uint64_t>* seen;
  void on(const Ping& p) {
    seen->store(p.n, std::memory_order_release);
    seen->notify_all();
  }
};

bool wait_for(std::atomic<std::uint64_t>& seen, std::uint64_t want, std::chrono::milliseconds bound) {
  return stress::wait_until([&] { return seen.load(std::memory_order_acquire) >= want; }, bound);
}

TEST(ParkProtocol, WakeMeantForAWithdrawnParkIsNotLost) {
  ActorSystem sys(SystemConfig{.mode = ClockMode::wall, .workers = 1});
  std::atomic<std::uint64_t> seen{0};
  const ActorRef echo = sys.spawn<Echo>(&seen);
  sys.send(echo, Ping{1});
  ASSERT_TRUE(wait_for(seen, 1, 5s));
  std::this_thread::sleep_for(200ms);  // W is parked
  hac_gdb_marker(1);                   // gdb: arm the breakpoint in park()
  sys.send(echo, Ping{2});             // W wakes, runs, parks again: held in park (step 1)
  ASSERT_TRUE(wait_for(seen, 2, 5s));
  hac_gdb_marker(2);                   // gdb: arm the breakpoint in notify_work()
  sys.send(echo, Ping{3});             // held before wake.store (step 2); W runs (step 3)
  hac_gdb_marker(3);                   // gdb: let everyone run (step 4)
  ASSERT_TRUE(wait_for(seen, 3, 5s));
  std::this_thread::sleep_for(200ms);  // W settles and parks
  hac_gdb_marker(4);                   // gdb: prints the scheduler's counters
  for (std::uint64_t n = 4; n < 8; ++n) {
    sys.send(echo, Ping{n});
    ASSERT_TRUE(wait_for(seen, n, 2000ms)) << "Ping " << n << " was never handled: lost wakeup";
    std::this_thread::sleep_for(50ms);
  }
}

}  // namespace
}  // namespace hac
