// The radio counts a message's used entries only (hac::fleet::wire_size), not the unused
// tail of its fixed-size arrays.
#include <gtest/gtest.h>

#include "hac/fleet/protocol.hpp"

namespace hac::fleet {
namespace {

TEST(WireSize, AHeartbeatCountsTheTasksAndClaimsItHolds) {
  Heartbeat h;
  const std::size_t fixed = sizeof(Heartbeat) - Heartbeat::max_tasks * sizeof(HeldTask) -
                            Heartbeat::max_claims * (sizeof(CellIndex) + sizeof(std::uint32_t));
  EXPECT_EQ(wire_size(h), fixed);
  EXPECT_LT(wire_size(h), sizeof(Heartbeat) / 10);
  h.task_count = 2;
  h.claim_count = 3;
  EXPECT_EQ(wire_size(h), fixed + 2 * sizeof(HeldTask) + 3 * 8);
  h.task_count = Heartbeat::max_tasks;
  h.claim_count = Heartbeat::max_claims;
  EXPECT_EQ(wire_size(h), sizeof(Heartbeat));
  h.task_count = 1000;  // corrupt counts never count past the arrays
  EXPECT_EQ(wire_size(h), sizeof(Heartbeat));
}

TEST(WireSize, AProbeCountsItsMembersAndTheirRoutes) {
  Probe p;
  p.length = 2;
  p.path[0].route_length = 3;
  const std::size_t member = sizeof(CycleMember) - CycleMember::max_route * sizeof(CellIndex);
  EXPECT_EQ(wire_size(p), sizeof(Probe) - max_probe_path * sizeof(CycleMember) + 2 * member +
                              3 * sizeof(CellIndex));
  p.length = 40;  // longer than the path it carries: the whole path
  for (CycleMember& m : p.path) m.route_length = CycleMember::max_route;
  EXPECT_EQ(wire_size(p), sizeof(Probe));
}

TEST(WireSize, AYieldAndAMakeWayCountTheirUsedCells) {
  Yield y;
  y.length = 3;
  y.route_count = 5;
  EXPECT_EQ(wire_size(y), sizeof(Yield) - (max_probe_path - 3) * 12 - (Yield::max_route - 5) * 4);
  MakeWay m;
  m.avoid_count = 2;
  EXPECT_EQ(wire_size(m), sizeof(MakeWay) - 6 * sizeof(CellIndex));
  const Bid b;  // no arrays: its size
  EXPECT_EQ(wire_size(b), sizeof(Bid));
}

}  // namespace
}  // namespace hac::fleet
