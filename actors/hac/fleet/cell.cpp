#include "hac/fleet/cell.hpp"

#include <algorithm>

#include "hac/fleet/world.hpp"

namespace hac::fleet {

template <class M>
void Cell::tell(Context& ctx, ActorRef to, RobotId robot, M&& m) {
  if (world_ != nullptr) {
    world_->radio_send(ctx, to, std::forward<M>(m), index_, world_->position(robot));
  } else {
    ctx.send(to, std::forward<M>(m));
  }
}

std::uint64_t Cell::stamp() { return ++lamport_; }

void Cell::on(Context& ctx, const Reserve& r) {
  lamport_ = std::max(lamport_, r.lamport) + 1;  // Lamport: receive
  // Tickets only grow (per robot, across its incarnations): an older one is a duplicate
  // overtaken on the radio. Acting on it could re-key the grant to a ticket whose Release is
  // also on its way, and that Release would then free a cell the robot stands in.
  if (r.robot == holder_ && r.ticket < holder_ticket_) return;
  for (const Request& q : queue_)
    if (q.robot == r.robot && q.ticket > r.ticket) return;
  if (r.robot == holder_) {
    // Already the holder (a duplicate, or a re-request after a re-plan): confirm. A body
    // that asks is no body: alive after all, or a new incarnation after a swap.
    if (holder_failed_) {
      holder_failed_ = false;
      tell_waiters(ctx);
    }
    holder_ticket_ = r.ticket;
    holder_priority_ = r.priority;
    tell(ctx, ctx.sender(), r.robot, Granted{index_, r.robot, stamp(), r.ticket});
    return;
  }
  // One request per robot: a newer ticket replaces an older one.
  std::erase_if(queue_, [&](const Request& q) { return q.robot == r.robot; });
  const Request req{r.lamport, r.robot, r.ticket, ctx.sender(), r.priority};
  queue_.insert(std::upper_bound(queue_.begin(), queue_.end(), req), req);
  if (holder_ == no_robot) {
    grant_next(ctx);
    if (holder_ == r.robot) return;
  }
  const auto pos = static_cast<std::uint32_t>(
      std::find_if(queue_.begin(), queue_.end(), [&](const Request& q) { return q.robot == r.robot; }) -
      queue_.begin());
  tell(ctx, ctx.sender(), r.robot,
       Waiting{index_, r.robot, holder_, holder_priority_, pos, stamp(), r.ticket, holder_failed_});
}

void Cell::on(Context& ctx, const Release& r) {
  lamport_ = std::max(lamport_, r.lamport) + 1;
  // Over a lossy radio the robot resends until it hears this (a duplicate changes nothing).
  if (world_ != nullptr && world_->radio_on() && ctx.sender())
    tell(ctx, ctx.sender(), r.robot, ReleaseAck{index_, r.ticket});
  if (r.robot == holder_ && r.ticket != holder_ticket_) return;  // an older grant's release: stale
  if (r.robot == holder_) {
    hand_over(ctx);
    return;
  }
  // A request given up while waiting.
  const auto before = queue_.size();
  std::erase_if(queue_, [&](const Request& q) { return q.robot == r.robot && q.ticket <= r.ticket; });
  (void)before;
}

void Cell::on(Context& ctx, const Purge& p) {
  // The robot's waiting requests of that incarnation or older go (a newer incarnation's are
  // its own, asked for after the verdict).
  std::erase_if(queue_, [&](const Request& q) { return q.robot == p.robot && (q.ticket >> 24) <= p.incarnation; });
  // Its grant beyond its body goes too when the robot has certainly stopped: declared failed
  // for silence (a robot enters no cell without recent HeartbeatAcks, so a cut-off one stands
  // still by then), for a grant of that incarnation or older; or lost with its process (a
  // split run). A delay verdict leaves grants alone: that robot still moves.
  if (p.robot != holder_) return;
  const bool stopped = p.grants && (holder_ticket_ >> 24) <= p.incarnation;
  if (p.body == index_) {
    // Its body stands here. Declared failed for silence, it has stopped (HeartbeatAck): tell
    // the waiters it is a body, so that they plan round it rather than wait. The grant
    // stays (the verdict may be false).
    if (stopped && !holder_failed_) {
      holder_failed_ = true;
      tell_waiters(ctx);
    }
    return;
  }
  if (!stopped && !(world_ != nullptr && world_->robot_lost(p.robot))) return;
  hand_over(ctx);
}

void Cell::hand_over(Context& ctx) {
  holder_ = no_robot;
  holder_failed_ = false;
  holder_ref_ = ActorRef{};
  grant_next(ctx);
  if (holder_ != no_robot) tell_waiters(ctx);
}

void Cell::grant_next(Context& ctx) {
  if (queue_.empty()) return;
  const Request head = queue_.front();
  queue_.erase(queue_.begin());
  holder_ = head.robot;
  holder_ref_ = head.ref;
  holder_ticket_ = head.ticket;
  holder_priority_ = head.priority;
  tell(ctx, head.ref, head.robot, Granted{index_, head.robot, stamp(), head.ticket});
}

void Cell::tell_waiters(Context& ctx) {
  // The holder changed: every waiter's wait-for edge now points at the new holder.
  for (std::uint32_t i = 0; i < queue_.size(); ++i)
    tell(ctx, queue_[i].ref, queue_[i].robot,
         Waiting{index_, queue_[i].robot, holder_, holder_priority_, i, stamp(), queue_[i].ticket,
                 holder_failed_});
}

}  // namespace hac::fleet
