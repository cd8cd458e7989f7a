#pragma once
/// \file
/// The shared-memory transport between ActorSystems in different processes of one machine,
/// over iceoryx 2.0 (zero-copy pub/sub through RouDi's shared memory):
///
///     hac::ActorSystem sys({.node = 1});
///     auto rx = hac::transport::ShmTransport::open(sys, {.fleet = "demo"});  // inbox of node 1
///     rx->connect(2);              // route node 2's actors through its inbox
///     rx->wait_connected(5s);      // optional: until node 2's inbox is up
///     sys.send(actor_on_node_2, Hello{});
///
/// Each node has one inbox (an iceoryx subscriber, service {"hacfrl", fleet, "node-<id>"})
/// and one publisher per peer it sends to, because iceoryx ports are few (about 506
/// publishers machine-wide: N nodes that all talk use N*(N-1)). Envelopes are batched per
/// destination into chunks of up to 64 KiB; a batch is published when it is full, when it
/// has waited `linger`, on flush(), or at once when it holds a lone envelope for a peer that
/// was quiet for `eager_gap` (so a request/reply exchange does not wait for the timer).
/// Delivery is lossless (publisher WAIT_FOR_CONSUMER plus subscriber BLOCK_PRODUCER), in
/// order per destination, and so FIFO per sender. A receive thread validates every chunk
/// and hands each envelope to ActorSystem::deliver_envelope. docs/design/transport.md
/// explains the choices and the measured costs.
///
/// Lifetime: declare the ShmTransport after its ActorSystem, so that it closes (stopping its
/// receive thread) before the system is destroyed. The system keeps the route object alive;
/// after close() sends to the peers fail and become the system's dead letters.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <expected>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hac/runtime/actor_id.hpp"
#include "hac/runtime/process_group.hpp"
#include "hac/runtime/time.hpp"
#include "hac/transport/transport_error.hpp"

namespace hac {
class ActorSystem;
}

namespace hac::transport {

namespace detail {
class ShmLink;
}

/// Settings of one node's shared-memory endpoint.
struct ShmOptions {
  /// Nodes see each other only within one fleet (the iceoryx service instance). Letters,
  /// digits and `-_.`, at most 64.
  std::string fleet = "default";
  /// Largest chunk payload of one batch, bytes (1 KiB .. max_chunk_bytes).
  std::size_t batch_bytes = 64 * 1024;
  /// A batch that is not full is published at the latest this long after its first envelope
  /// (by the flush thread): what a burst may wait. 20 µs keeps bursts quick and still packs
  /// hundreds of envelopes per chunk in a dense stream (docs/design/transport.md).
  Duration linger = std::chrono::microseconds(20);
  /// An envelope that finds its peer's batch empty is published at once, alone, if the last
  /// chunk to that peer went out at least this long ago or the peer has sent us a chunk
  /// since: request/reply and other sparse exchanges do not wait for the timer, while a
  /// dense one-way stream (next send sooner) batches. Lone chunks per peer are bounded by
  /// 1/eager_gap plus the chunks received from it. Zero disables it (always batch).
  Duration eager_gap = std::chrono::microseconds(5);
  /// Chunks the inbox queue holds (1..256); a full queue makes senders wait (lossless).
  std::uint32_t inbox_capacity = 64;
  /// How long envelopes for a peer whose inbox has not appeared yet are kept.
  Duration connect_timeout = std::chrono::seconds(10);
  /// Bytes kept per peer while it has not connected; beyond, sends to it fail.
  std::size_t max_backlog_bytes = std::size_t{8} << 20;
  /// How long a publisher waits for a free chunk when RouDi's pools are exhausted.
  Duration loan_timeout = std::chrono::seconds(10);
  /// Largest chunk ever loaned: must not exceed RouDi's largest mempool (iceoryx aborts the
  /// process otherwise). transport/roudi.toml and RouDi's built-in config have 1114112 B.
  std::size_t max_chunk_bytes = 1114112;
  /// The receive thread polls this long for more chunks before it sleeps (0: sleep at once).
  Duration receive_spin = Duration::zero();
  /// Zero: the receive thread sleeps until a chunk arrives (an iceoryx WaitSet: every
  /// publish to this inbox then wakes it). Above zero: it looks every `receive_poll`
  /// instead, and publishes cost the senders no wake-up. For a process group in lockstep,
  /// whose members take the inbox themselves while they wait (receive_control).
  Duration receive_poll = Duration::zero();
  /// Wall time: a runtime worker that runs out of work takes the inbox itself for up to this
  /// long before it sleeps (ActorSystem::set_idle_poll), and runs what arrives at once: a
  /// round trip then costs no thread wake-up while traffic flows, at the price of a busy
  /// core for `worker_spin` after each burst. The receive thread then looks every
  /// `receive_poll`, or every `worker_spin` if that is zero, instead of being woken by each
  /// publish (a wake-up onto a core a worker spins on costs more than it saves): a message
  /// that comes while every worker sleeps waits up to that long. Zero (the default): only the
  /// receive thread takes the inbox, woken by each publish. One transport per system should
  /// set it. Measured in docs/benchmarks.md (bench_transport_pingpong, actor_busy_*).
  Duration worker_spin = Duration::zero();
};

/// Counters of one endpoint (approximate while traffic flows).
struct ShmStats {
  std::uint64_t envelopes_sent = 0;      ///< published in chunks
  std::uint64_t chunks_sent = 0;
  std::uint64_t bytes_sent = 0;          ///< chunk payload bytes
  std::uint64_t chunks_full = 0;         ///< of chunks_sent: published because full
  std::uint64_t chunks_eager = 0;        ///< of chunks_sent: lone envelopes published at once
  std::uint64_t send_refused = 0;        ///< send() returned false (the system's dead letters)
  std::uint64_t envelopes_dropped = 0;   ///< accepted, then lost: the peer went away or never came
  std::uint64_t loan_retries = 0;        ///< RouDi's chunk pool was empty for a moment
  std::uint64_t chunks_received = 0;     ///< valid chunks taken from the inbox
  std::uint64_t envelopes_received = 0;  ///< envelopes the system accepted
  std::uint64_t envelopes_rejected = 0;  ///< envelopes the system rejected (deliver_envelope)
  std::uint64_t chunks_rejected = 0;     ///< malformed chunks, dropped whole
  std::uint64_t sequence_gaps = 0;       ///< chunks whose sequence number was not the next
};

/// Where the endpoint stands with one peer.
enum class PeerState : std::uint8_t {
  unknown,     ///< connect() was not called for it
  connecting,  ///< its inbox has not appeared yet: envelopes are kept (up to the timeout)
  connected,   ///< envelopes flow
  gone,        ///< its inbox disappeared (process ended) or never came: sends fail
  closed,      ///< this endpoint was closed
};

/// One node's endpoint: its inbox, publishers to its peers, a receive and a flush thread.
/// Move-only RAII handle; closes on destruction. Thread contract: every method is
/// thread-safe except destruction and move-assignment (owner-only); none may be called
/// from a message handler while close() runs.
class ShmTransport {
 public:
  /// Registers the process with RouDi (ensure_iceoryx_runtime), creates the inbox of
  /// `system`'s node and starts the threads. Errors: bad_option, roudi_not_running,
  /// wrong_process, invalid_node, node_in_use (another open transport, in this process or
  /// another, is the same node of the same fleet: /tmp/hacfrl-shm-<fleet>-node-<id>.lock is
  /// held while a transport is open). Thread-safe.
  static std::expected<ShmTransport, TransportError> open(ActorSystem& system, ShmOptions options = {});

  ShmTransport(ShmTransport&&) noexcept;
  ShmTransport& operator=(ShmTransport&&) noexcept;
  ShmTransport(const ShmTransport&) = delete;
  ShmTransport& operator=(const ShmTransport&) = delete;
  /// close().
  ~ShmTransport();

  /// This endpoint's node (the system's). Thread-safe.
  NodeId node() const;
  /// The options it was opened with. Thread-safe.
  const ShmOptions& options() const;

  /// Creates the publisher to `peer`'s inbox and routes the system's messages for `peer`
  /// through this endpoint. Idempotent; a `gone` peer starts connecting again (a restarted
  /// process). Errors: invalid_node (0, too large, or this node), closed. Thread-safe
  /// (creates an iceoryx port: a round trip to RouDi, not for hot paths).
  std::expected<void, TransportError> connect(NodeId peer);
  /// connect() for each of `peers`; stops at the first error. Thread-safe.
  std::expected<void, TransportError> connect(std::span<const NodeId> peers);

  /// Blocks until every connected peer's inbox is up (envelopes flow), or `timeout`, or
  /// `*cancel` is true (a flag a signal handler sets, say). Errors: not_connected, naming
  /// the missing peers; cancelled. Thread-safe.
  std::expected<void, TransportError> wait_connected(
      Duration timeout, const std::atomic<bool>* cancel = nullptr) const;

  /// Publishes every pending batch now, on the calling thread (may wait while a peer's
  /// inbox is full). Returns true if nothing is left pending (a peer that has not connected
  /// yet keeps its envelopes). Thread-safe.
  bool flush();

  /// Control messages: bytes for the program on `peer`, not for an actor. They travel in
  /// the same ordered stream as the envelopes (after every envelope sent to `peer` before)
  /// and are published at once. At most EnvelopeHeader::max_payload bytes. False if the
  /// peer is unknown, gone or closed. Thread-safe.
  bool send_control(NodeId peer, std::span<const std::byte> bytes);
  /// The oldest control message from `peer` not yet taken; waits up to `timeout`, or until
  /// `*cancel` is true. Errors: not_connected (timeout, or the peer's inbox is gone: its
  /// process ended), closed, cancelled. Thread-safe (one taker per peer).
  std::expected<std::vector<std::byte>, TransportError> receive_control(
      NodeId peer, Duration timeout, const std::atomic<bool>* cancel = nullptr);

  /// Where the endpoint stands with `peer`. Thread-safe.
  PeerState peer_state(NodeId peer) const;
  /// The counters. Thread-safe (takes each peer's lock briefly).
  ShmStats stats() const;

  /// Publishes pending batches, stops the threads and releases the iceoryx ports. Later
  /// sends fail (dead letters). Idempotent. Thread-safe, but not from a message handler of
  /// this node's system while other calls are in flight on this object.
  void close();

 private:
  explicit ShmTransport(std::shared_ptr<detail::ShmLink> link);
  std::shared_ptr<detail::ShmLink> link_;
};

/// hac::ProcessGroup over shared memory: member i of the group is node `first_node + i`,
/// each a process with its own ShmTransport. Thread contract: owner-only (the coordinator
/// of the member's system and the program's main thread, which take turns).
class ShmProcessGroup final : public hac::LockstepGroup {
 public:
  /// Connects `transport` to the other members' nodes and waits up to `connect_timeout`
  /// for their inboxes. `silence` bounds how long one wait for another member may take
  /// (a member that stops answering breaks the group instead of hanging it). A member
  /// whose inbox goes (its process ended) is lost and the others go on
  /// (hac::LockstepGroup), unless `tolerate_loss` is false: then it breaks the group.
  /// Waiting for the others to join gives up once `*cancel` is true (TransportErrc::cancelled).
  static std::expected<std::unique_ptr<ShmProcessGroup>, TransportError> join(
      ShmTransport& transport, std::uint32_t index, std::uint32_t size, NodeId first_node,
      Duration connect_timeout = std::chrono::seconds(30),
      Duration silence = std::chrono::seconds(120), bool tolerate_loss = true,
      const std::atomic<bool>* cancel = nullptr);

  NodeId node_of(std::uint32_t i) const override { return static_cast<NodeId>(first_ + i); }

 private:
  ShmProcessGroup(ShmTransport& t, std::uint32_t index, std::uint32_t size, NodeId first, Duration silence,
                  bool tolerate_loss)
      : LockstepGroup(index, size, tolerate_loss), transport_(t), first_(first), silence_(silence) {}
  bool post(std::uint32_t to, std::span<const std::byte> bytes) override;
  std::expected<std::vector<std::byte>, LinkError> take(std::uint32_t from) override;
  ShmTransport& transport_;
  NodeId first_;
  Duration silence_;
};

/// Member `index` of a group of `size` over shared memory, in one call: opens a
/// ShmTransport on `system` (node index + 1) in fleet `fleet` and joins the group over it.
/// The members take their inbox themselves while they wait for each other
/// (receive_control), so the transport's receive thread only looks every millisecond
/// (receive_poll) and publishes wake nobody. The returned object owns both and closes the
/// transport when destroyed: destroy it before `system`. What a process that hosts part of
/// a fleet (hacfrl run --procs, an embedded robot) needs. Errors as open() and
/// ShmProcessGroup::join() (`cancel` as there).
std::expected<std::unique_ptr<hac::ProcessGroup>, TransportError> open_process_group(
    ActorSystem& system, const std::string& fleet, std::uint32_t index, std::uint32_t size,
    Duration connect_timeout = std::chrono::seconds(60), const std::atomic<bool>* cancel = nullptr);

/// The name of a node's inbox service, as {service, instance, event}: {"hacfrl", fleet,
/// "node-<id>"}. For tools and tests that publish to an inbox directly. Thread-safe.
struct InboxName {
  std::string service;
  std::string instance;
  std::string event;
};
InboxName inbox_name(const std::string& fleet, NodeId node);

}  // namespace hac::transport
