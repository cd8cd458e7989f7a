#pragma once
/// \file
/// The cell actor: one per passable grid cell, the only owner of that cell's reservation
/// (Phase 2, SYSTEM.md Algorithm 3, Eq. 11). At most one robot holds the cell; requests
/// wait in a queue ordered by (Lamport stamp, robot id), and the head is granted the cell
/// when its holder releases it. Every reply names the holder, so each robot can build its
/// own resource-allocation graph (request edge robot -> cell, assignment edge cell ->
/// holder) and the wait-for graph derived from it.
///
/// Idle cells cost memory only: an 88-byte actor control block plus this state.

#include <vector>

#include "hac/fleet/protocol.hpp"
#include "hac/runtime/actor_system.hpp"

namespace hac::fleet {

class World;

class Cell {
 public:
  using Handles = hac::Handles<Reserve, Release, Purge>;

  /// A cell, held from the start by `holder` (a robot standing on it) or by nobody. With a
  /// `world`, replies travel over its simulated radio (Phase 3); without, directly.
  Cell(CellIndex index, RobotId holder = no_robot, ActorRef holder_ref = {}, World* world = nullptr)
      : index_(index), holder_(holder), holder_ref_(holder_ref), world_(world) {}

  void on(Context& ctx, const Reserve& r);
  void on(Context& ctx, const Release& r);
  void on(Context& ctx, const Purge& p);

  CellIndex index() const { return index_; }
  RobotId holder() const { return holder_; }
  bool holder_failed() const { return holder_failed_; }
  std::size_t queued() const { return queue_.size(); }
  std::uint64_t lamport() const { return lamport_; }

 private:
  struct Request {
    std::uint64_t lamport;
    RobotId robot;
    std::uint32_t ticket;
    ActorRef ref;
    float priority;
    bool operator<(const Request& o) const { return lamport != o.lamport ? lamport < o.lamport : robot < o.robot; }
  };
  void grant_next(Context& ctx);
  /// The holder lets go: the next waiter gets the cell, the others learn who holds it now.
  void hand_over(Context& ctx);
  template <class M>
  void tell(Context& ctx, ActorRef to, RobotId robot, M&& m);
  void tell_waiters(Context& ctx);
  std::uint64_t stamp();

  CellIndex index_;
  RobotId holder_ = no_robot;
  ActorRef holder_ref_;
  std::uint32_t holder_ticket_ = 0;
  float holder_priority_ = 0;
  /// The holder was declared failed for silence while standing here (Purge with this cell as
  /// its body): waiters are told it is a body (Waiting::holder_failed). Cleared when the
  /// holder asks for the cell again (alive after all, or back with a swapped battery) or
  /// lets it go.
  bool holder_failed_ = false;
  std::vector<Request> queue_;  ///< sorted; usually 0-3 entries
  std::uint64_t lamport_ = 0;
  World* world_ = nullptr;
};

}  // namespace hac::fleet
