// An ActorRef's generation has 22 bits and freed slots are reused last-in first-out, so a
// churning workload cycles the same slot. Before its generation comes round again the slot
// must be retired, or a stale reference would reach whatever actor then occupies it. Shown
// in manual mode, where a spawn-stop cycle is synchronous and takes a fraction of a
// microsecond.
#include <gtest/gtest.h>

#include <cstdint>

#include "hac/runtime/testing/fixture.hpp"

namespace hac {
namespace {

struct Note {
  std::uint32_t value;
};
struct Keeper {
  using Handles = hac::Handles<Note>;
  std::uint32_t got = 0;
  void on(const Note& n) { got = n.value; }
};

TEST(GenerationWrap, StaleReferenceNeverReachesALaterActor) {
  testing::Fixture fx;
  const ActorRef old = fx.spawn<Keeper>();
  fx.sys.stop(old);
  fx.run();
  ActorRef current;
  std::uint64_t cycles = 0;
  // Cycle the slot until its generation comes round to the old one (or give up).
  for (; cycles < (std::uint64_t{1} << 23); ++cycles) {
    current = fx.spawn<Keeper>();
    if (current.index() != old.index()) break;  // the slot was retired before wrapping
    ASSERT_NE(current.generation(), old.generation()) << "a generation repeated in one slot";
    fx.sys.stop(current);
    fx.run();
  }
  EXPECT_GE(cycles, (std::uint64_t{1} << 22) - 3) << "retired too early";
  EXPECT_LT(cycles, std::uint64_t{1} << 22) << "never retired";
  std::printf("[ FIGURE   ] spawn/stop cycles until the slot was retired: %llu\n",
              static_cast<unsigned long long>(cycles));
  fx.sys.send(old, Note{7});  // meant for the actor stopped long ago
  fx.run();
  EXPECT_EQ(fx.state<Keeper>(current).got, 0u) << "a stale reference reached the slot's new actor";
  EXPECT_EQ(fx.sys.stats().dead_letters, 1u);
}

}  // namespace
}  // namespace hac
