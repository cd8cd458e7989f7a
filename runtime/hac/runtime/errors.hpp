#pragma once
/// \file
/// The runtime's error values and actor exit reasons.

#include <cstdint>
#include <string>
#include <string_view>

#include "hac/runtime/actor_id.hpp"
#include "hac/runtime/message.hpp"

namespace hac {

/// Every error the runtime reports, as one enum (see to_string).
enum class RuntimeErrc : std::uint8_t {
  dead_actor,        ///< the destination is not (or no longer) alive
  unknown_node,      ///< no transport route to the destination's node
  not_serialisable,  ///< the message type cannot cross a process boundary
  malformed_envelope,///< an envelope failed validation
  unknown_type,      ///< an envelope names a message type no local actor handles
  request_failed,    ///< the handler of a request threw or the receiver stopped
  timeout,           ///< a request timed out
  wrong_mode,        ///< the call is not available in this clock mode
};

std::string_view to_string(RuntimeErrc e);

/// Why an actor stopped.
struct ExitReason {
  enum class Kind : std::uint8_t {
    normal,   ///< it called stop() or was asked to stop
    error,    ///< a handler threw; `what` holds the exception message
    unknown,  ///< it was already gone when a monitor was set up
    shutdown, ///< the actor system shut down
  };
  Kind kind = Kind::normal;
  std::string what;

  static ExitReason normal() { return {}; }
  static ExitReason error(std::string w) { return {Kind::error, std::move(w)}; }
  bool is_error() const { return kind == Kind::error; }
};

/// Delivered to a watcher when an actor it monitors stops (see Context::monitor).
struct Down {
  ActorRef source;
  ExitReason reason;
};

/// Delivered to a requester's error handler when its request failed.
struct RequestError {
  RuntimeErrc code = RuntimeErrc::request_failed;
  std::string what;
};

/// The reply of a request whose handler returns void.
struct Unit {};

template <>
struct Codec<Down> {
  static bool encode(const Down& d, ByteWriter& w);
  static bool decode(ByteReader& r, Down& d);
};
template <>
struct Codec<RequestError> {
  static bool encode(const RequestError& e, ByteWriter& w);
  static bool decode(ByteReader& r, RequestError& e);
};

}  // namespace hac
