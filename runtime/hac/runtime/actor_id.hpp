#pragma once
/// \file
/// Actor addresses: a node (OS process) and a slot in that node's actor table.

#include <compare>
#include <cstdint>
#include <functional>

namespace hac {

/// Identifies one ActorSystem (one OS process, or one system in a test). 10 bits.
using NodeId = std::uint16_t;
inline constexpr NodeId max_node_id = 1023;

/// The address of an actor: node, slot index and the slot's generation. The generation
/// makes a reference to a stopped actor stale even after its slot is reused, so a late
/// message becomes a dead letter instead of reaching the wrong actor. Trivially
/// copyable: it crosses process boundaries inside envelopes. Bits: node (10), generation
/// (22), index (32). The value 0 is "no actor".
class ActorRef {
 public:
  constexpr ActorRef() = default;
  constexpr ActorRef(NodeId node, std::uint32_t index, std::uint32_t generation)
      : bits_((std::uint64_t{node} << 54) | (std::uint64_t{generation & generation_mask} << 32) |
              index) {}
  static constexpr ActorRef from_bits(std::uint64_t bits) {
    ActorRef r;
    r.bits_ = bits;
    return r;
  }

  constexpr NodeId node() const { return static_cast<NodeId>(bits_ >> 54); }
  constexpr std::uint32_t index() const { return static_cast<std::uint32_t>(bits_); }
  constexpr std::uint32_t generation() const {
    return static_cast<std::uint32_t>(bits_ >> 32) & generation_mask;
  }
  constexpr std::uint64_t bits() const { return bits_; }
  constexpr bool valid() const { return bits_ != 0; }
  constexpr explicit operator bool() const { return valid(); }

  friend constexpr auto operator<=>(ActorRef, ActorRef) = default;

  static constexpr std::uint32_t generation_mask = (1u << 22) - 1;

 private:
  std::uint64_t bits_ = 0;
};

}  // namespace hac

template <>
struct std::hash<hac::ActorRef> {
  std::size_t operator()(hac::ActorRef r) const noexcept {
    return std::hash<std::uint64_t>{}(r.bits());
  }
};
