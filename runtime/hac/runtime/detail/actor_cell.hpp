#pragma once
/// \file
/// Internal: the control block of an actor (ActorCell), its lazily allocated extras, and
/// the per-type table of functions the scheduler calls. Not part of the public API.

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <string_view>
#include <vector>

#include "hac/runtime/actor_id.hpp"
#include "hac/runtime/errors.hpp"
#include "hac/runtime/mailbox.hpp"

namespace hac {
class Context;
}

namespace hac::detail {

/// Functions the runtime needs for one actor state type S (one static table per type).
struct ActorVTable {
  bool (*dispatch)(void* state, Context& ctx, MailNode& node);  ///< false: unhandled type
  void (*on_start)(void* state, Context& ctx);                   ///< may be null
  void (*on_stop)(void* state, Context& ctx, const ExitReason&);  ///< may be null
  void (*destroy)(void* state) noexcept;                          ///< runs ~S()
  void (*register_types)();  ///< registers the handled message types for remote decoding
  std::uint32_t state_size;
  std::uint32_t state_align;
  std::string_view name;
};

/// A reply continuation waiting for its response.
struct PendingRequest {
  std::function<void(Context&, MailNode&)> on_reply;  ///< response or error_response
  bool done = false;
  std::uint64_t timer = 0;  ///< wall time: timeout timer id + 1, cancelled by the reply
};

/// What only some actors need: watchers, outstanding requests, future mail (virtual time).
struct ActorExtras {
  std::vector<ActorRef> watchers;
  std::vector<MailNode*> future;  ///< virtual time: min-heap by (time, from_logical, seq)
  std::deque<PendingRequest> requests;  ///< index = request id - first_request_id
  std::uint64_t first_request_id = 1;
};

enum class Lifecycle : std::uint8_t { free, alive, stopping };

/// The control block of an actor: 88 bytes, kept in the node's actor table for the life
/// of the system (slots are recycled with a new generation, never freed), so a sender may
/// always push into a mailbox it looked up, even if the actor just stopped.
struct ActorCell {
  Mailbox mailbox;
  std::atomic<Lifecycle> lifecycle{Lifecycle::free};
  std::atomic<std::uint32_t> generation{1};
  const ActorVTable* vtable = nullptr;
  void* state = nullptr;
  std::uint64_t logical_id = 0;   ///< deterministic name (spawn tree), ordering key
  std::uint64_t send_seq = 0;     ///< messages sent and children spawned so far
  /// Virtual time: the earliest epoch this actor is registered for (INT64_MAX: none).
  std::atomic<std::int64_t> next_due{INT64_MAX};
  ActorExtras* extras = nullptr;
  std::atomic<ActorCell*> next_ready{nullptr};  ///< link in the injection queue

  ActorExtras& ensure_extras() {
    if (!extras) extras = new ActorExtras;
    return *extras;
  }
};

static_assert(sizeof(ActorCell) <= 96, "keep idle actors small");

/// 64-bit mixing (splitmix64 finaliser): names, hashes, seeds.
constexpr std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// The logical id of the `seq`-th child of `parent`.
constexpr std::uint64_t child_logical_id(std::uint64_t parent, std::uint64_t seq) {
  return mix64(parent ^ mix64(seq + 0x5851F42D4C957F2Dull));
}

}  // namespace hac::detail
