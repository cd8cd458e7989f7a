#include "hac/fleet/bid.hpp"

#include <algorithm>

namespace hac::fleet {

double congestion_ratio(const AuctionParams& a, double robots_in_rmax) {
  if (a.c_max <= 0) return 0.0;
  return std::clamp(robots_in_rmax / a.c_max, 0.0, 1.0);
}

double bidding_radius(const AuctionParams& a, double robots_in_rmax) {
  const double r = a.r_max * (1.0 - congestion_ratio(a, robots_in_rmax));
  return std::clamp(r, std::min(a.r_min, a.r_max), a.r_max);
}

double base_bid(const AuctionParams& a, const BidState& s) {
  const double travel = s.speed > 0 ? s.distance / s.speed : s.distance;
  return travel + a.lambda1 * (1.0 - s.battery) + a.lambda2 * s.queued - a.lambda3 * s.priority;
}

double bid(const AuctionParams& a, const BidState& s, const BidAdjustment& phi, std::uint32_t robot) {
  return base_bid(a, s) + phi.adjustment(s, robot);
}

double bid_for(const AuctionParams& a, const BidState& s, const BidAdjustment& phi, std::uint32_t robot,
               std::uint64_t task) {
  return base_bid(a, s) + phi.bid_adjustment(s, robot, task);
}

}  // namespace hac::fleet
