#pragma once
/// \file
/// The one error type of the transport module. Every fallible function of hac::transport
/// returns `std::expected<T, TransportError>`; no exception escapes the module.

#include <cstdint>
#include <string>
#include <string_view>

namespace hac::transport {

/// What went wrong while setting up or using the shared-memory transport.
enum class TransportErrc : std::uint8_t {
  roudi_not_running,   ///< no iceoryx RouDi daemon runs (start one: scripts/roudi.sh)
  roudi_start_failed,  ///< iox-roudi could not be started or did not become ready in time
  roudi_unresponsive,  ///< RouDi runs but is deadlocked (restart it: scripts/roudi.sh)
  shm_too_small,       ///< /dev/shm has too little free space for RouDi's segments
  bad_option,          ///< an option is out of range (the message names it)
  invalid_node,        ///< a node id is 0, above max_node_id, or this node itself
  wrong_process,       ///< iceoryx was initialised by the parent of a fork(): exec first
  closed,              ///< the transport was closed
  not_connected,       ///< a peer's inbox did not appear within the timeout
  io_error,            ///< a system call failed (the message says which)
  peer_gone,           ///< a peer's inbox went away (its process ended)
  node_in_use,         ///< another open transport (in any process) is this node of this fleet
  cancelled,           ///< a wait was given up because ShmOptions::cancel was set
};

/// The enumerator's name, e.g. "shm_too_small".
constexpr std::string_view to_string(TransportErrc e) {
  switch (e) {
    case TransportErrc::roudi_not_running:
      return "roudi_not_running";
    case TransportErrc::roudi_start_failed:
      return "roudi_start_failed";
    case TransportErrc::roudi_unresponsive:
      return "roudi_unresponsive";
    case TransportErrc::shm_too_small:
      return "shm_too_small";
    case TransportErrc::bad_option:
      return "bad_option";
    case TransportErrc::invalid_node:
      return "invalid_node";
    case TransportErrc::wrong_process:
      return "wrong_process";
    case TransportErrc::closed:
      return "closed";
    case TransportErrc::not_connected:
      return "not_connected";
    case TransportErrc::io_error:
      return "io_error";
    case TransportErrc::peer_gone:
      return "peer_gone";
    case TransportErrc::node_in_use:
      return "node_in_use";
    case TransportErrc::cancelled:
      return "cancelled";
  }
  return "unknown";
}

/// An error code and one sentence saying what is wrong and, where possible, what to do.
struct TransportError {
  TransportErrc code = TransportErrc::io_error;
  std::string what;

  /// `code: what`.
  std::string message() const {
    std::string m(to_string(code));
    m += ": ";
    m += what;
    return m;
  }
};

}  // namespace hac::transport
