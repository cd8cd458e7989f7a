#include "hac/fleet/bid.hpp"

#include <gtest/gtest.h>

namespace hac::fleet {
namespace {

AuctionParams params() {
  AuctionParams a;
  a.r_max = 40;
  a.c_max = 20;
  a.r_min = 0;
  a.lambda1 = 0.5;
  a.lambda2 = 0.25;
  a.lambda3 = 0.1;
  return a;
}

TEST(BiddingRadius, ShrinksLinearlyWithCongestion) {
  const AuctionParams a = params();
  EXPECT_DOUBLE_EQ(bidding_radius(a, 0), 40.0);    // empty: R_max
  EXPECT_DOUBLE_EQ(bidding_radius(a, 5), 30.0);    // 40 * (1 - 5/20)
  EXPECT_DOUBLE_EQ(bidding_radius(a, 10), 20.0);
  EXPECT_DOUBLE_EQ(bidding_radius(a, 20), 0.0);    // C = C_max
  EXPECT_DOUBLE_EQ(bidding_radius(a, 35), 0.0);    // clamped at >= 0
}

TEST(BiddingRadius, FloorIsConfigurable) {
  AuctionParams a = params();
  a.r_min = 6;
  EXPECT_DOUBLE_EQ(bidding_radius(a, 19), 6.0);  // 40 * (1 - 19/20) = 2, floored at 6
  EXPECT_DOUBLE_EQ(bidding_radius(a, 0), 40.0);
}

TEST(Bid, MatchesEquationFourByHand) {
  const AuctionParams a = params();
  BidState s;
  s.distance = 12;
  s.speed = 2;
  s.battery = 0.6;
  s.queued = 2;
  s.priority = 0.8;
  // 12/2 + 0.5*(1-0.6) + 0.25*2 - 0.1*0.8 = 6 + 0.2 + 0.5 - 0.08 = 6.62
  EXPECT_NEAR(base_bid(a, s), 6.62, 1e-12);
  const ZeroAdjustment zero;
  EXPECT_NEAR(bid(a, s, zero, 0), 6.62, 1e-12);
}

TEST(Bid, HigherPriorityAndFullBatteryLowerTheBid) {
  const AuctionParams a = params();
  BidState low{10, 1, 0.5, 0, 0.2, 0};
  BidState high = low;
  high.priority = 1.0;
  EXPECT_LT(base_bid(a, high), base_bid(a, low));
  BidState charged = low;
  charged.battery = 1.0;
  EXPECT_LT(base_bid(a, charged), base_bid(a, low));
  BidState busy = low;
  busy.queued = 3;
  EXPECT_GT(base_bid(a, busy), base_bid(a, low));
}

struct Plus : BidAdjustment {
  double adjustment(const BidState& s, std::uint32_t) const override { return s.congestion; }
  std::uint64_t fingerprint() const override { return 1; }
};

TEST(Bid, AdjustmentIsAdded) {
  const AuctionParams a = params();
  BidState s{4, 1, 1, 0, 1, 0.75};
  EXPECT_NEAR(bid(a, s, Plus{}, 3), base_bid(a, s) + 0.75, 1e-12);
}

}  // namespace
}  // namespace hac::fleet
