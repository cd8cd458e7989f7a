#pragma once
/// \file
/// A group of actor systems, one per process, that run one deterministic virtual-time
/// simulation together (conservative lockstep). Between two epochs each member's
/// coordinator calls agree_next(): every member proposes the earliest time it has mail for
/// (including mail it has sent to other members), all of them learn the minimum, and the
/// next epoch runs at that time everywhere. Control messages (send_control,
/// receive_control) travel in order with the envelopes, so when a member has heard every
/// other member's proposal it has also received every envelope they sent before it.
///
/// The runtime defines the interface; a transport implements it (the shared-memory one:
/// hac::transport::ShmProcessGroup). Design: docs/design/runtime.md, "Virtual time across
/// processes".

#include <cstddef>
#include <cstdint>
#include <expected>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hac/runtime/actor_id.hpp"

namespace hac {

class ProcessGroup {
 public:
  virtual ~ProcessGroup() = default;
  /// This member's index, 0 .. size()-1 (0 leads: it writes the results).
  virtual std::uint32_t index() const = 0;
  virtual std::uint32_t size() const = 0;
  /// The actor-system node of member `i`.
  virtual NodeId node_of(std::uint32_t i) const = 0;
  /// Sends `bytes` to member `to`, after every envelope sent to it before. False if the
  /// member is gone.
  virtual bool send_control(std::uint32_t to, std::span<const std::byte> bytes) = 0;
  /// The next control message from member `from`, in order; blocks. An error names the
  /// member if it is gone or silent for longer than the group's timeout.
  virtual std::expected<std::vector<std::byte>, std::string> receive_control(std::uint32_t from) = 0;
  /// Called by ActorSystem::run() between epochs: sends `proposal` (ns, INT64_MAX = none)
  /// to every member, waits for theirs and returns the minimum; nullopt if the group broke
  /// (then error() says why).
  virtual std::optional<std::int64_t> agree_next(std::int64_t proposal) = 0;
  /// Why the group broke, empty while it works.
  virtual std::string error() const = 0;
  /// agree_next() calls so far.
  virtual std::uint64_t rounds() const = 0;
};

}  // namespace hac
