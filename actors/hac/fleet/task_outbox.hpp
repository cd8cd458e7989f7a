#pragma once
/// \file
/// Messages to task actors that must arrive over a lossy radio (Phase 3): each is kept until
/// its task acknowledges it (TaskAck), resent every T_out, and given up after
/// `max_attempts` (the task actor lingers longer than that after it ends). Used by robots
/// (Delivered, GiveBack) and edge servers (Assigned, GiveBack, RobotFailed). Owner-only.

#include <cstdint>
#include <variant>
#include <vector>

#include "hac/fleet/protocol.hpp"

namespace hac::fleet {

class TaskOutbox {
 public:
  using Message = std::variant<Delivered, GiveBack, Assigned, RobotFailed>;
  static constexpr std::uint32_t max_attempts = 30;

  /// `m` was just sent to `task` (task id `id`, at cell `at`) at time `now` (s).
  void add(ActorRef task, TaskId id, CellIndex at, Message m, double now) {
    entries_.push_back(Entry{task, id, at, std::move(m), now, 1});
  }
  /// The task acknowledged: nothing more to send it.
  void ack(TaskId id) {
    std::erase_if(entries_, [&](const Entry& e) { return e.id == id; });
  }
  /// Calls send(task, message, at) for every entry unacknowledged for `timeout` s, then drops
  /// those tried `max_attempts` times.
  template <class Send>
  void resend(double now, double timeout, Send&& send) {
    for (Entry& e : entries_) {
      if (now - e.sent < timeout) continue;
      std::visit([&](const auto& m) { send(e.task, m, e.at); }, e.message);
      e.sent = now;
      ++e.attempts;
    }
    std::erase_if(entries_, [](const Entry& e) { return e.attempts > max_attempts; });
  }
  bool empty() const { return entries_.empty(); }

 private:
  struct Entry {
    ActorRef task;
    TaskId id;
    CellIndex at;
    Message message;
    double sent;
    std::uint32_t attempts;
  };
  std::vector<Entry> entries_;
};

}  // namespace hac::fleet
