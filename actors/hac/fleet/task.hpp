#pragma once
/// \file
/// The task actor, the initiator of the auction (Phase 1, SYSTEM.md): it announces itself
/// to the robots within R_b = R_max (1 - C_i / C_max) of its pickup, collects bids for the
/// bid window, awards the lowest (ties: lower robot id), falls back to the next bid when the
/// winner declines, re-announces with doubling backoff when nobody bid, and expires when
/// its deadline passes unassigned. With a central allocator it registers with the
/// Dispatcher instead. It records its outcome in the World and stops once delivered.

#include <vector>

#include "hac/fleet/protocol.hpp"
#include "hac/runtime/actor_system.hpp"

namespace hac::fleet {

class World;

class Task {
 public:
  using Handles = hac::Handles<Bid, AwardReply, Delivered, Assigned, GiveBack, BidDeadline, Reannounce, DeadlineReached,
                               RobotFailed, AwardTimeout, Linger, HoldReply, HoldCheck, RobotsLost>;

  /// A task of `info`. With a `dispatcher` it registers there; with a `preassigned` robot
  /// (League of Robot Runners round robin) it goes straight to that robot and tells
  /// `source` when it is delivered; otherwise it runs the auction.
  Task(World* world, const AuctionParams* auction, ActorRef dispatcher, TaskInfo info,
       RobotId preassigned = no_robot, ActorRef source = {});

  void on_start(Context& ctx);
  void on(Context& ctx, const Bid& b);
  void on(Context& ctx, const AwardReply& r);
  void on(Context& ctx, const Delivered& d);
  void on(Context& ctx, const Assigned& a);
  void on(Context& ctx, const GiveBack& g);
  void on(Context& ctx, const BidDeadline& d);
  void on(Context& ctx, const Reannounce& r);
  void on(Context& ctx, const DeadlineReached&);
  /// Phase 3: the robot carrying my load was declared failed.
  void on(Context& ctx, const RobotFailed& f);
  /// Lossy radio: resend an unanswered Award; stop once late duplicates cannot come.
  void on(Context& ctx, const AwardTimeout& t);
  void on(Context& ctx, const Linger&);
  /// Past the deadline, awarded: is the task still held? No, or no answer from its robot
  /// five times in a row: it expires (with that reason) instead of staying pending for ever.
  void on(Context& ctx, const HoldReply& r);
  void on(Context& ctx, const HoldCheck& c);
  /// Robots were lost with their process: an Award out to one of them counts as declined.
  void on(Context& ctx, const RobotsLost&);

 private:
  void announce(Context& ctx);
  void award_next(Context& ctx);
  void backoff(Context& ctx);
  double now_s(const Context& ctx) const;

  World* world_;
  const AuctionParams* auction_;
  ActorRef dispatcher_;
  TaskInfo info_;
  RobotId preassigned_;
  ActorRef source_;
  std::uint32_t round_ = 0;
  bool collecting_ = false;
  bool awarded_ = false;
  bool done_ = false;
  bool lost_ = false;
  void finish(Context& ctx);
  void ask_holder(Context& ctx, std::uint32_t attempt);
  /// The Award to the current bidder (over a lossy radio, with its timeout, try `attempt`).
  void send_award(Context& ctx, std::uint32_t attempt);
  void expire(Context& ctx);
  std::uint32_t hold_seq_ = 0;
  static constexpr std::uint32_t max_hold_attempts = 5;
  static constexpr std::uint32_t max_award_attempts = 10;  ///< the load is on a robot declared failed: expire at the deadline
  double backoff_ = 0;
  /// Rounds in a row that ended with nobody taking the task while fewer than
  /// `few_hearers` robots heard it: each doubles R_b (up to the whole map), or a task in a
  /// crowd with no robot near would call to nobody forever. Heard by more, nobody took it
  /// because they are busy: the call does not widen (that would be the bid storm R_b avoids).
  std::uint32_t unanswered_ = 0;
  std::size_t last_hearers_ = 0;
  static constexpr std::size_t few_hearers = 4;
  std::vector<Bid> bids_;       ///< this round's bids
  std::size_t next_bid_ = 0;    ///< the next one to award after a decline
};

}  // namespace hac::fleet
