#pragma once
/// \file
/// Messages between nodes (processes) travel as envelopes: a fixed, trivially copyable
/// header followed by the encoded payload. A Transport moves envelopes; the receiving
/// ActorSystem validates and delivers them (ActorSystem::deliver_envelope). The in-process
/// LoopbackNetwork serialises exactly like a real transport, for tests and for single-
/// process multi-node setups; the shared-memory transport (iceoryx) implements the same.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

#include "hac/runtime/actor_id.hpp"
#include "hac/runtime/message.hpp"

namespace hac {

class ActorSystem;

/// Wire header of one envelope. Little-endian, packed by construction (no padding).
struct EnvelopeHeader {
  static constexpr std::uint32_t magic_value = 0x45434148;  // "HACE"
  static constexpr std::uint16_t current_version = 1;
  static constexpr std::uint32_t max_payload = 1u << 20;

  std::uint32_t magic = magic_value;
  std::uint16_t version = current_version;
  std::uint8_t kind = 0;  ///< MailKind
  std::uint8_t reserved = 0;
  std::uint32_t type_id = 0;
  std::uint32_t payload_size = 0;
  std::uint64_t to = 0;    ///< ActorRef bits
  std::uint64_t from = 0;  ///< ActorRef bits
  std::uint64_t from_logical = 0;
  std::uint64_t seq = 0;
  std::int64_t time = 0;  ///< virtual delivery time, ns (0 in wall time)
  std::uint64_t request_id = 0;
};
static_assert(sizeof(EnvelopeHeader) == 64);
static_assert(std::has_unique_object_representations_v<EnvelopeHeader>);

/// Moves envelopes to other nodes. Thread contract: send() is thread-safe.
class Transport {
 public:
  virtual ~Transport() = default;
  /// Sends one envelope (header and payload) to `node`. Returns false if it cannot be
  /// delivered (no such node, route closed); the caller counts it as a dead letter.
  virtual bool send(NodeId node, std::span<const std::byte> envelope) = 0;
};

/// Connects ActorSystems in one process: every send copies the envelope bytes and hands
/// them to the destination's deliver_envelope, as a network would.
class LoopbackNetwork {
 public:
  /// Joins `sys` to the network and routes every other member's node to it (both ways).
  void join(ActorSystem& sys);
  /// Envelopes carried so far.
  std::uint64_t carried() const;

 private:
  class Link;
  mutable std::mutex mutex_;
  std::vector<ActorSystem*> members_;
  std::shared_ptr<Link> link_;
};

}  // namespace hac
