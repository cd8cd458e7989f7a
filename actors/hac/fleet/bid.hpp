#pragma once
/// \file
/// Phase 1 cost terms of HAC-FRL (SYSTEM.md; the paper's Eq. 4/9 and the bidding radius):
///
///     R_b    = R_max * (1 - C_i / C_max), clamped to [r_min, R_max]
///     beta_ij = D_ij / V_i + lambda1 (1 - B_i) + lambda2 Q_i - lambda3 P_j + phi_theta(s)
///
/// with s = [D_ij, V_i, B_i, Q_i, P_j, C_i]. The paper prints -0.1 next to "-lambda3 P_j";
/// we use lambda3 = +0.1 with the minus sign, so that higher priority lowers the bid.

#include <cstdint>
#include <memory>

#include "hac/fleet/config.hpp"

namespace hac::fleet {

/// The bidding state s of robot i for task j (raw units).
struct BidState {
  double distance = 0;    ///< D_ij, cells from where the robot will be free to the pickup
  double speed = 1;       ///< V_i, cells per second
  double battery = 1;     ///< B_i, fraction of capacity
  double queued = 0;      ///< Q_i, tasks the robot holds
  double priority = 1;    ///< P_j in (0, 1]
  /// C_i in [0, 1] around the robot: robots within auction.local_radius of it over
  /// auction.local_c_max. The robot's own, not the task's: the task's is the same in every bid
  /// for it, so an adjustment of it alone would shift every bid alike and never change who
  /// wins. And closer than R_max, which on a small map holds most of the fleet (C saturates).
  double congestion = 0;
};

/// What a robot reports to phi_theta when it delivers a task (the GRU's input, Eq. 7's terms).
struct BidOutcome {
  double completion_ratio = 1;  ///< time from award to delivery / the time estimated at the award
  double energy_ratio = 1;      ///< energy used / the energy estimated at the award
  bool deadlock = false;        ///< the robot met a confirmed deadlock on this task
  double time_s = 0;            ///< from the task's creation to its delivery
  double energy_j = 0;          ///< energy the robot used on the task
};

/// phi_theta: the learned bid adjustment (Eq. 5, 8). Thread contract: the members are
/// called concurrently by robots on different workers, so they are const; an
/// implementation that keeps per-robot state (a recurrent memory) touches only robot
/// `robot`'s slot in a call for `robot`, and a robot actor runs on one worker at a time.
class BidAdjustment {
 public:
  virtual ~BidAdjustment() = default;
  /// Adjustment for robot `robot` in state `s`.
  virtual double adjustment(const BidState& s, std::uint32_t robot) const = 0;
  /// The adjustment of a bid robot `robot` sends for `task` (training: a sampled one).
  virtual double bid_adjustment(const BidState& s, std::uint32_t robot, std::uint64_t task) const {
    (void)task;
    return adjustment(s, robot);
  }
  /// False if the adjustment never reads the state (phi = 0): robots then skip working out
  /// the parts of it that only phi uses (the congestion around them).
  virtual bool reads_state() const { return true; }
  /// Equal for two adjustments that adjust every bid alike (0: phi = 0). The members of a
  /// split run compare it, so that none bids with another policy.
  virtual std::uint64_t fingerprint() const = 0;
  /// Robot `robot` won `task` with the bid it sent for it.
  virtual void awarded(std::uint32_t robot, std::uint64_t task) const {
    (void)robot;
    (void)task;
  }
  /// Robot `robot` delivered `task`.
  virtual void completed(std::uint32_t robot, std::uint64_t task, const BidOutcome& outcome) const {
    (void)robot;
    (void)task;
    (void)outcome;
  }
};

/// phi = 0: the plain auction (the default until a policy is loaded).
class ZeroAdjustment final : public BidAdjustment {
 public:
  double adjustment(const BidState&, std::uint32_t) const override { return 0.0; }
  bool reads_state() const override { return false; }
  std::uint64_t fingerprint() const override { return 0; }
};

/// Bidding radius R_b for a task where `robots_in_rmax` robots are within R_max.
double bidding_radius(const AuctionParams& a, double robots_in_rmax);

/// Congestion C_i / C_max, clamped to [0, 1].
double congestion_ratio(const AuctionParams& a, double robots_in_rmax);

/// beta_ij without phi (Eq. 4/9 with phi = 0).
double base_bid(const AuctionParams& a, const BidState& s);

/// beta_ij = base_bid + phi(s).
double bid(const AuctionParams& a, const BidState& s, const BidAdjustment& phi, std::uint32_t robot);
/// beta_ij = base_bid + phi(s) for the bid robot `robot` sends for `task`.
double bid_for(const AuctionParams& a, const BidState& s, const BidAdjustment& phi, std::uint32_t robot,
               std::uint64_t task);

}  // namespace hac::fleet
