#include "hac/transport/shm_transport.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <spdlog/spdlog.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstring>
#include <deque>
#include <limits>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "hac/runtime/actor_system.hpp"
#include "hac/runtime/transport.hpp"
#include "hac/transport/batch_format.hpp"
#include "hac/transport/name_lock.hpp"
#include "hac/transport/roudi_guard.hpp"
#include "iceoryx_posh/mepoo/chunk_header.hpp"
#include "iceoryx_posh/popo/untyped_publisher.hpp"
#include "iceoryx_posh/popo/untyped_subscriber.hpp"
#include "iceoryx_posh/popo/user_trigger.hpp"
#include "iceoryx_posh/popo/wait_set.hpp"

namespace hac::transport {

InboxName inbox_name(const std::string& fleet, NodeId node) {
  return {"hacfrl", fleet, "node-" + std::to_string(node)};
}

namespace detail {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

std::int64_t to_ns(Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

iox::capro::ServiceDescription service_of(const std::string& fleet, NodeId node) {
  const InboxName n = inbox_name(fleet, node);
  return {iox::capro::IdString_t(iox::cxx::TruncateToCapacity, n.service.c_str()),
          iox::capro::IdString_t(iox::cxx::TruncateToCapacity, n.instance.c_str()),
          iox::capro::IdString_t(iox::cxx::TruncateToCapacity, n.event.c_str())};
}

std::uint32_t header_count(std::span<const std::byte> chunk) {
  BatchHeader h;
  std::memcpy(&h, chunk.data(), sizeof h);
  return h.count;
}

/// Why a batch is being published (statistics only).
enum class Reason : std::uint8_t { full, eager, timer, flush };

/// What became of one chunk handed to the publisher.
enum class Published : std::uint8_t {
  sent,     ///< in the peer's queue
  failed,   ///< no chunk could be loaned in time: this chunk is lost (counted)
  gone,     ///< the peer's inbox is gone: everything pending for it was dropped (counted)
};

}  // namespace

/// One peer: its publisher and the batch being filled for it. Everything but the atomics is
/// guarded by `mutex`; the atomics let the flusher see without locking whether (and since
/// when) something waits.
struct Peer {
  Peer(NodeId n, std::size_t batch_bytes) : node(n), batch(batch_bytes) {}

  const NodeId node;
  std::mutex mutex;
  std::unique_ptr<iox::popo::UntypedPublisher> publisher;
  BatchWriter batch;
  std::deque<std::vector<std::byte>> backlog;  // finished chunks kept until the peer connects
  std::size_t backlog_bytes = 0;
  PeerState state = PeerState::connecting;
  Clock::time_point connect_started{};
  Clock::time_point last_publish{};  // the epoch: the first envelope may go eagerly
  std::uint64_t sequence = 0;
  // Counters (under mutex; summed by stats()).
  std::uint64_t envelopes_sent = 0, chunks_sent = 0, bytes_sent = 0, chunks_full = 0,
                chunks_eager = 0, dropped = 0, loan_retries = 0;

  std::uint64_t heard_at_publish = 0;  // `heard` when the last chunk to the peer was published

  std::atomic<bool> pending{false};           // batch or backlog holds envelopes
  std::atomic<std::int64_t> pending_since{0};  // steady ns of the oldest unpublished envelope
  std::atomic<std::uint64_t> heard{0};        // chunks received from this peer (receive thread)
};

class ShmLink final : public hac::Transport, public std::enable_shared_from_this<ShmLink> {
 public:
  ShmLink(ActorSystem& sys, ShmOptions opt) : sys_(sys), opt_(std::move(opt)), self_(sys.node()) {}
  ~ShmLink() override { close(); }

  std::expected<void, TransportError> start();
  bool send(NodeId node, std::span<const std::byte> envelope) override;
  std::expected<void, TransportError> connect(NodeId peer);
  std::expected<void, TransportError> wait_connected(Duration timeout,
                                                     const std::atomic<bool>* cancel);
  bool flush();
  /// The inbox, taken by a runtime worker (ShmOptions::worker_spin): true if it had chunks.
  bool poll();
  PeerState peer_state(NodeId peer) const;
  ShmStats stats() const;
  void close();
  bool send_control(NodeId peer, std::span<const std::byte> bytes);
  std::expected<std::vector<std::byte>, TransportError> receive_control(
      NodeId peer, Duration timeout, const std::atomic<bool>* cancel);

  NodeId node() const { return self_; }
  const ShmOptions& options() const { return opt_; }

 private:
  bool publish_pending_locked(Peer& p, Reason why);
  Published publish_bytes_locked(Peer& p, std::span<const std::byte> chunk);
  void drop_all_locked(Peer& p);
  bool send_large_locked(Peer& p, std::span<const std::byte> envelope);
  void mark_pending_locked(Peer& p, Clock::time_point now);
  void wake_flusher();
  void flush_loop();
  void receive_loop();
  bool drain_inbox();
  void handle_chunk(std::span<const std::byte> chunk);

  Peer* find(NodeId node) const {
    // acquire: pairs with the release store in connect(), so the Peer is fully built.
    return node <= max_node_id ? peers_[node].load(std::memory_order_acquire) : nullptr;
  }

  std::expected<void, TransportError> lock_node();

  ActorSystem& sys_;
  const ShmOptions opt_;
  const NodeId self_;
  std::optional<NameLock> node_lock_;  // held from start() to the end of close()

  std::unique_ptr<iox::popo::UntypedSubscriber> inbox_;
  std::unique_ptr<iox::popo::UserTrigger> stop_receiver_;
  std::unique_ptr<iox::popo::WaitSet<2>> waitset_;

  mutable std::mutex connect_mutex_;  // connect() and close() against each other
  std::vector<std::unique_ptr<Peer>> peer_owner_;
  std::array<std::atomic<Peer*>, max_node_id + 1> peers_{};
  std::array<Peer*, max_node_id + 1> peer_list_{};  // peer_list_[0, peer_count_) are set
  std::atomic<std::size_t> peer_count_{0};

  std::thread receiver_;
  std::thread flusher_;
  std::atomic<bool> closed_{false};
  std::atomic<bool> stop_{false};     // the flusher's
  std::atomic<bool> stop_rx_{false};  // the receive thread's
  std::atomic<bool> flusher_idle_{false};

  // Receive side: written by the receive thread only, read by stats().
  std::atomic<std::uint64_t> chunks_received_{0}, envelopes_received_{0}, envelopes_rejected_{0},
      chunks_rejected_{0}, sequence_gaps_{0};
  std::atomic<std::uint64_t> send_refused_{0};
  std::array<std::uint64_t, max_node_id + 1> next_sequence_{};  // receive thread only
  std::vector<std::span<const std::byte>> envelopes_;           // receive thread only

  // The inbox is drained by the receive thread, or by a thread waiting for a control
  // message (it polls the inbox itself for a while: a lockstep round then costs no thread
  // hand-over). One drainer at a time.
  std::mutex inbox_mutex_;
  // Control messages received, per source node (drainers push, receive_control pops).
  std::mutex control_mutex_;
  std::array<std::deque<std::vector<std::byte>>, max_node_id + 1> control_{};
};

/// Envelope kind that marks a control message (above every MailKind).
constexpr std::uint8_t control_kind = 0xC0;
constexpr std::uint32_t control_type = 0x314C5443;  // "CTL1"

// ---------------------------------------------------------------------------------------
// Set-up and tear-down.

std::expected<void, TransportError> ShmLink::lock_node() {
  // Two inboxes of one node would each get part of its traffic, and both would send as
  // it: the second opener is refused instead. The lock goes with its process, however it
  // ends, so a killed member's node can be opened again at once.
  auto lock = NameLock::acquire("shm-" + opt_.fleet + "-node-" + std::to_string(self_));
  if (!lock && lock.error().holder_pid.empty())
    return std::unexpected(TransportError{TransportErrc::io_error, lock.error().what});
  if (!lock)
    return std::unexpected(
        TransportError{TransportErrc::node_in_use,
                       "node " + std::to_string(self_) + " of fleet '" + opt_.fleet +
                           "' is already open in process " + lock.error().holder_pid +
                           " (two processes were given the same member index or node id?)"});
  node_lock_.emplace(std::move(*lock));
  return {};
}

std::expected<void, TransportError> ShmLink::start() {
  if (auto l = lock_node(); !l) return l;
  if (auto rt = ensure_iceoryx_runtime(); !rt) return rt;
  iox::popo::SubscriberOptions so;
  so.queueCapacity = opt_.inbox_capacity;
  so.historyRequest = 0;
  // Lossless needs both sides to ask (see connect()): a full queue makes publishers wait.
  so.queueFullPolicy = iox::popo::QueueFullPolicy::BLOCK_PRODUCER;
  inbox_ = std::make_unique<iox::popo::UntypedSubscriber>(service_of(opt_.fleet, self_), so);
  stop_receiver_ = std::make_unique<iox::popo::UserTrigger>();
  waitset_ = std::make_unique<iox::popo::WaitSet<2>>();
  if ((opt_.receive_poll == Duration::zero() &&
       waitset_->attachState(*inbox_, iox::popo::SubscriberState::HAS_DATA).has_error()) ||
      waitset_->attachEvent(*stop_receiver_).has_error()) {
    return std::unexpected(TransportError{TransportErrc::io_error, "cannot attach the inbox to a WaitSet"});
  }
  receiver_ = std::thread([this] { receive_loop(); });
  flusher_ = std::thread([this] { flush_loop(); });
  return {};
}

void ShmLink::close() {
  if (closed_.exchange(true, std::memory_order_acq_rel)) return;  // acq_rel: one closer
  if (opt_.worker_spin > Duration::zero()) sys_.set_idle_poll({}, Duration::zero());
  if (!inbox_) {  // start() failed before anything ran
    node_lock_.reset();
    return;
  }
  // release: the threads' acquire loads of stop_ see everything written before.
  stop_.store(true, std::memory_order_release);
  flusher_idle_.store(false, std::memory_order_seq_cst);
  flusher_idle_.notify_one();
  if (flusher_.joinable()) flusher_.join();
  {
    // Last batches out, then no more sends. The receive thread still drains our inbox, so
    // two nodes closing at once cannot block each other on full queues.
    std::lock_guard guard(connect_mutex_);
    for (auto& p : peer_owner_) {
      std::lock_guard lock(p->mutex);
      publish_pending_locked(*p, Reason::flush);
      drop_all_locked(*p);
      p->state = PeerState::closed;
      p->publisher.reset();
    }
  }
  // release: as for stop_.
  stop_rx_.store(true, std::memory_order_release);
  stop_receiver_->trigger();
  if (receiver_.joinable()) receiver_.join();
  waitset_.reset();  // detaches the inbox and the trigger, which must outlive it
  stop_receiver_.reset();
  {
    std::lock_guard lock(inbox_mutex_);  // a worker may be polling it (worker_spin)
    inbox_.reset();
  }
  node_lock_.reset();  // the node may be opened again
}

bool ShmLink::poll() {
  if (closed_.load(std::memory_order_acquire) || !inbox_mutex_.try_lock()) return false;
  const bool got = inbox_ && !closed_.load(std::memory_order_acquire) && drain_inbox();
  inbox_mutex_.unlock();
  return got;
}

std::expected<void, TransportError> ShmLink::connect(NodeId peer) {
  if (peer == 0 || peer > max_node_id || peer == self_) {
    return std::unexpected(TransportError{
        TransportErrc::invalid_node, "peer node " + std::to_string(peer) + " is not in 1.." +
                                         std::to_string(max_node_id) + " or is this node"});
  }
  std::lock_guard guard(connect_mutex_);
  if (closed_.load(std::memory_order_acquire))
    return std::unexpected(TransportError{TransportErrc::closed, "the transport is closed"});
  if (Peer* p = find(peer)) {
    std::lock_guard lock(p->mutex);
    if (p->state == PeerState::gone) {  // a restarted peer process: try again
      p->state = PeerState::connecting;
      p->connect_started = Clock::now();
    }
    return {};
  }
  auto p = std::make_unique<Peer>(peer, opt_.batch_bytes);
  iox::popo::PublisherOptions po;
  po.historyCapacity = 0;
  // Lossless: wait while the peer's inbox is full instead of overwriting its oldest chunk.
  po.subscriberTooSlowPolicy = iox::popo::ConsumerTooSlowPolicy::WAIT_FOR_CONSUMER;
  p->publisher = std::make_unique<iox::popo::UntypedPublisher>(service_of(opt_.fleet, peer), po);
  p->connect_started = Clock::now();
  Peer* raw = p.get();
  const std::size_t n = peer_count_.load(std::memory_order_relaxed);  // writers hold connect_mutex_
  peer_list_[n] = raw;
  peer_owner_.push_back(std::move(p));
  // release: the flusher, which loads the count with acquire, sees the filled slot.
  peer_count_.store(n + 1, std::memory_order_release);
  // release: senders that load the pointer see a constructed Peer.
  peers_[peer].store(raw, std::memory_order_release);
  sys_.add_route(peer, shared_from_this());
  return {};
}

std::expected<void, TransportError> ShmLink::wait_connected(Duration timeout,
                                                            const std::atomic<bool>* cancel) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    std::string missing;
    // acquire: pairs with connect()'s release store of the count.
    const std::size_t n = peer_count_.load(std::memory_order_acquire);
    for (std::size_t i = 0; i < n; ++i) {
      Peer& p = *peer_list_[i];
      std::lock_guard lock(p.mutex);
      if (p.state == PeerState::connecting && p.publisher && p.publisher->hasSubscribers()) {
        p.state = PeerState::connected;
        if (!p.backlog.empty() || !p.batch.empty()) publish_pending_locked(p, Reason::flush);
      }
      if (p.state != PeerState::connected) {
        if (!missing.empty()) missing += ", ";
        missing += std::to_string(p.node);
      }
    }
    if (missing.empty()) return {};
    if (cancel && cancel->load(std::memory_order_relaxed))
      return std::unexpected(
          TransportError{TransportErrc::cancelled, "gave up waiting for node(s) " + missing});
    if (Clock::now() >= deadline) {
      return std::unexpected(TransportError{
          TransportErrc::not_connected,
          "no inbox for node(s) " + missing + " of fleet '" + opt_.fleet + "' after " +
              std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count()) +
              " ms (are those processes running, with this fleet name?)"});
    }
    std::this_thread::sleep_for(1ms);
  }
}

// ---------------------------------------------------------------------------------------
// Sending.

bool ShmLink::send(NodeId node, std::span<const std::byte> envelope) {
  Peer* p = find(node);
  if (p == nullptr || envelope.empty() || envelope.size() > max_envelope_bytes) {
    send_refused_.fetch_add(1, std::memory_order_relaxed);  // relaxed: a counter
    return false;
  }
  std::unique_lock lock(p->mutex);
  if (p->state == PeerState::gone || p->state == PeerState::closed) {
    lock.unlock();
    send_refused_.fetch_add(1, std::memory_order_relaxed);  // relaxed: a counter
    return false;
  }
  if (sizeof(BatchHeader) + record_size(envelope.size()) > p->batch.capacity()) {
    const bool ok = send_large_locked(*p, envelope);
    lock.unlock();
    if (!ok) send_refused_.fetch_add(1, std::memory_order_relaxed);  // relaxed: a counter
    return ok;
  }
  if (!p->batch.fits(envelope.size())) {
    publish_pending_locked(*p, Reason::full);
    if (p->state == PeerState::gone) {
      lock.unlock();
      send_refused_.fetch_add(1, std::memory_order_relaxed);  // relaxed: a counter
      return false;
    }
  }
  const bool first = p->batch.empty() && p->backlog.empty();
  p->batch.append(envelope);
  if (!first) return true;  // the flusher already knows about this peer
  const Clock::time_point now = Clock::now();
  // relaxed: the receive thread counted the chunk before delivering its envelopes, and the
  // handler that sends now was reached through the mailbox, which orders the two.
  const bool answered = p->heard.load(std::memory_order_relaxed) != p->heard_at_publish;
  if (opt_.eager_gap > Duration::zero() && p->state == PeerState::connected &&
      (answered || now - p->last_publish >= opt_.eager_gap)) {
    // A lone envelope after a quiet spell, or in an exchange (the peer sent us something since
    // our last chunk): latency matters more than batching here. A dense one-way stream sends
    // again sooner and batches; lone chunks are bounded by 1/eager_gap plus the chunks heard.
    if (publish_pending_locked(*p, Reason::eager)) return true;
    if (p->state == PeerState::gone) {
      lock.unlock();
      send_refused_.fetch_add(1, std::memory_order_relaxed);  // relaxed: a counter
      return false;
    }
    return true;  // kept (backlog) or dropped and counted
  }
  mark_pending_locked(*p, now);
  lock.unlock();
  wake_flusher();
  return true;
}

void ShmLink::mark_pending_locked(Peer& p, Clock::time_point now) {
  // relaxed: published to the flusher by the seq_cst store of `pending` just below.
  p.pending_since.store(to_ns(now), std::memory_order_relaxed);
  // seq_cst: Dekker with the flusher, which stores flusher_idle_ and then loads `pending`
  // (both seq_cst): either it sees this store or wake_flusher() sees it idle.
  p.pending.store(true, std::memory_order_seq_cst);
}

void ShmLink::wake_flusher() {
  // seq_cst: the load that completes the Dekker pattern of mark_pending_locked().
  if (flusher_idle_.load(std::memory_order_seq_cst)) {
    flusher_idle_.store(false, std::memory_order_seq_cst);
    flusher_idle_.notify_one();
  }
}

bool ShmLink::send_large_locked(Peer& p, std::span<const std::byte> envelope) {
  const std::size_t bytes = sizeof(BatchHeader) + record_size(envelope.size());
  if (bytes > opt_.max_chunk_bytes) return false;  // RouDi has no chunk that large
  publish_pending_locked(p, Reason::full);          // what was sent before goes first
  if (p.state != PeerState::connected && p.state != PeerState::connecting) return false;
  thread_local BatchWriter single(0);
  if (single.capacity() < bytes) single = BatchWriter(bytes);
  single.clear();
  single.append(envelope);
  const std::span<const std::byte> chunk = single.finish(self_, p.node, p.sequence++);
  if (p.state == PeerState::connecting) {  // behind the backlog, like any other chunk
    if (p.backlog_bytes + chunk.size() > opt_.max_backlog_bytes) return false;
    p.backlog.emplace_back(chunk.begin(), chunk.end());
    p.backlog_bytes += chunk.size();
    mark_pending_locked(p, Clock::now());
    wake_flusher();  // it takes the peer lock only after waking
    return true;
  }
  return publish_bytes_locked(p, chunk) != Published::gone;
}

void ShmLink::drop_all_locked(Peer& p) {
  for (const auto& c : p.backlog) p.dropped += header_count(c);
  p.dropped += p.batch.count();
  p.backlog.clear();
  p.backlog_bytes = 0;
  p.batch.clear();
  p.pending.store(false, std::memory_order_relaxed);  // relaxed: a hint, written under the lock
}

bool ShmLink::publish_pending_locked(Peer& p, Reason why) {
  if (p.state == PeerState::closed || !p.publisher) {
    drop_all_locked(p);
    return false;
  }
  if (p.state == PeerState::connecting) {
    if (p.publisher->hasSubscribers()) {
      p.state = PeerState::connected;
    } else if (Clock::now() - p.connect_started > opt_.connect_timeout) {
      spdlog::warn("hac::transport: node {} has no inbox after {} ms; envelopes to it are dropped",
                   p.node, std::chrono::duration_cast<std::chrono::milliseconds>(opt_.connect_timeout).count());
      drop_all_locked(p);
      p.state = PeerState::gone;
      return false;
    } else {
      // Keep the envelopes until the peer's inbox appears (the flusher polls for it).
      if (!p.batch.empty()) {
        const auto chunk = p.batch.finish(self_, p.node, p.sequence++);
        if (p.backlog_bytes + chunk.size() > opt_.max_backlog_bytes) {
          p.dropped += p.batch.count();
        } else {
          p.backlog.emplace_back(chunk.begin(), chunk.end());
          p.backlog_bytes += chunk.size();
        }
        p.batch.clear();
      }
      if (p.backlog.empty()) p.pending.store(false, std::memory_order_relaxed);  // relaxed: under the lock
      return false;
    }
  }
  if (p.state != PeerState::connected) {
    drop_all_locked(p);
    return false;
  }
  while (!p.backlog.empty()) {
    if (publish_bytes_locked(p, p.backlog.front()) == Published::gone) return false;  // all dropped
    p.backlog_bytes -= p.backlog.front().size();
    p.backlog.pop_front();
  }
  bool ok = true;
  if (!p.batch.empty()) {
    const std::uint32_t count = p.batch.count();
    // The sequence advances even for a lost chunk: the receiver then counts a gap.
    const Published r = publish_bytes_locked(p, p.batch.finish(self_, p.node, p.sequence++));
    if (r == Published::gone) return false;  // all dropped
    ok = r == Published::sent;
    p.batch.clear();
    if (ok && why == Reason::full) ++p.chunks_full;
    if (ok && why == Reason::eager && count == 1) ++p.chunks_eager;
  }
  p.pending.store(false, std::memory_order_relaxed);  // relaxed: a hint, written under the lock
  return ok;
}

Published ShmLink::publish_bytes_locked(Peer& p, std::span<const std::byte> chunk) {
  const auto size = static_cast<std::uint32_t>(chunk.size());
  const auto deadline = Clock::now() + opt_.loan_timeout;
  for (;;) {
    // The peer's inbox vanished (its process ended and RouDi noticed): nobody will read.
    if (!p.publisher->hasSubscribers()) {
      if (p.state == PeerState::connected) {
        spdlog::warn("hac::transport: node {}'s inbox is gone; envelopes to it are dropped", p.node);
      }
      // Counts the batch and the backlog (this chunk is one of them, or a large envelope
      // that the caller refuses instead).
      drop_all_locked(p);
      p.state = PeerState::gone;
      return Published::gone;
    }
    auto loaned = p.publisher->loan(size);
    if (!loaned.has_error()) {
      std::memcpy(loaned.value(), chunk.data(), chunk.size());
      // Before publishing: an answer that arrives while publish() still runs (its futex wake
      // can take 10+ µs on a VM) then counts as heard after this chunk.
      p.heard_at_publish = p.heard.load(std::memory_order_relaxed);  // relaxed: a heuristic
      // Blocks while the peer's queue is full (WAIT_FOR_CONSUMER); if the peer died, RouDi
      // removes its queue within about 1.5 s (process monitoring) and this returns.
      p.publisher->publish(loaned.value());
      p.last_publish = Clock::now();
      ++p.chunks_sent;
      p.bytes_sent += chunk.size();
      p.envelopes_sent += header_count(chunk);
      return Published::sent;
    }
    const auto err = loaned.get_error();
    if ((err != iox::popo::AllocationError::RUNNING_OUT_OF_CHUNKS &&
         err != iox::popo::AllocationError::TOO_MANY_CHUNKS_ALLOCATED_IN_PARALLEL) ||
        Clock::now() > deadline) {
      spdlog::warn("hac::transport: no {}-byte chunk for node {} (iceoryx error {}); envelopes dropped",
                   size, p.node, static_cast<int>(err));
      p.dropped += header_count(chunk);
      return Published::failed;
    }
    ++p.loan_retries;  // the pools refill as receivers release chunks: wait a little
    std::this_thread::sleep_for(50us);
  }
}

bool ShmLink::flush() {
  bool all = true;
  // acquire: pairs with connect()'s release store of the count.
  const std::size_t n = peer_count_.load(std::memory_order_acquire);
  for (std::size_t i = 0; i < n; ++i) {
    Peer& p = *peer_list_[i];
    std::lock_guard lock(p.mutex);
    if (!p.batch.empty() || !p.backlog.empty()) publish_pending_locked(p, Reason::flush);
    if (!p.batch.empty() || !p.backlog.empty()) all = false;
  }
  return all;
}

void ShmLink::flush_loop() {
  pthread_setname_np(pthread_self(), "hac-shm-flush");
  // 1 µs timer slack: the default 50 µs would make every linger twice as long.
  prctl(PR_SET_TIMERSLACK, 1000UL, 0UL, 0UL, 0UL);
  const std::int64_t linger = opt_.linger.count();
  constexpr std::int64_t connect_poll = 1'000'000;  // ns: a peer that is connecting
  // acquire: pairs with close()'s release store.
  while (!stop_.load(std::memory_order_acquire)) {
    const std::int64_t now = to_ns(Clock::now());
    std::int64_t next = std::numeric_limits<std::int64_t>::max();
    bool any = false;
    // acquire: pairs with connect()'s release store of the count.
    const std::size_t n = peer_count_.load(std::memory_order_acquire);
    for (std::size_t i = 0; i < n; ++i) {
      Peer& p = *peer_list_[i];
      // acquire: pairs with mark_pending_locked's seq_cst store, so pending_since is current.
      if (!p.pending.load(std::memory_order_acquire)) continue;
      any = true;
      // relaxed: ordered by the acquire load of `pending`.
      const std::int64_t since = p.pending_since.load(std::memory_order_relaxed);
      if (now - since >= linger) {
        std::lock_guard lock(p.mutex);
        publish_pending_locked(p, Reason::timer);
        if (p.pending.load(std::memory_order_relaxed)) next = std::min(next, now + connect_poll);  // relaxed: under the lock
      } else {
        next = std::min(next, since + linger);
      }
    }
    if (!any) {
      // seq_cst: Dekker with senders (mark_pending_locked, wake_flusher).
      flusher_idle_.store(true, std::memory_order_seq_cst);
      bool found = false;
      for (std::size_t i = 0; i < peer_count_.load(std::memory_order_acquire) && !found; ++i)
        found = peer_list_[i]->pending.load(std::memory_order_seq_cst);  // seq_cst: Dekker (above)
      // acquire: pairs with close()'s release store.
      if (!found && !stop_.load(std::memory_order_acquire)) flusher_idle_.wait(true, std::memory_order_seq_cst);
      flusher_idle_.store(false, std::memory_order_relaxed);  // relaxed: only this thread sets it true
      continue;
    }
    if (next != std::numeric_limits<std::int64_t>::max()) {
      timespec ts{static_cast<time_t>(next / 1'000'000'000), static_cast<long>(next % 1'000'000'000)};
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    }
  }
}

// ---------------------------------------------------------------------------------------
// Receiving.

void ShmLink::receive_loop() {
  pthread_setname_np(pthread_self(), "hac-shm-rx");
  // acquire: pairs with close()'s release store.
  while (!stop_rx_.load(std::memory_order_acquire)) {
    bool got = false;
    {
      std::lock_guard lock(inbox_mutex_);
      got = drain_inbox();
    }
    if (got && opt_.receive_spin > Duration::zero()) {
      auto until = Clock::now() + opt_.receive_spin;
      while (Clock::now() < until && !stop_rx_.load(std::memory_order_relaxed)) {  // relaxed: a poll
        if (inbox_->hasData()) {
          std::lock_guard lock(inbox_mutex_);
          drain_inbox();
          until = Clock::now() + opt_.receive_spin;
        }
      }
    }
    if (stop_rx_.load(std::memory_order_acquire)) break;  // acquire: as above
    // HAS_DATA is a state: wait() returns at once while chunks are queued, so none is missed
    // when several arrive during one drain.
    if (opt_.receive_poll == Duration::zero()) {
      waitset_->wait();
    } else {
      waitset_->timedWait(iox::units::Duration::fromNanoseconds(static_cast<unsigned long long>(opt_.receive_poll.count())));
    }
  }
}

bool ShmLink::drain_inbox() {
  bool any = false;
  for (;;) {
    auto taken = inbox_->take();
    if (taken.has_error()) return any;  // NO_CHUNK_AVAILABLE (one is released before the next)
    any = true;
    const void* payload = taken.value();
    const auto* header = iox::mepoo::ChunkHeader::fromUserPayload(payload);
    const std::size_t size = std::min<std::size_t>(header->userPayloadSize(), opt_.max_chunk_bytes);
    // Parsed in place: parse_batch reads each framing field once into locals and bounds every
    // span by them, so a sender that kept writing could garble envelopes (which
    // deliver_envelope validates) but never make us read outside the chunk.
    handle_chunk(std::span<const std::byte>(static_cast<const std::byte*>(payload), size));
    inbox_->release(payload);
  }
}

void ShmLink::handle_chunk(std::span<const std::byte> chunk) {
  auto h = parse_batch(chunk, self_, envelopes_);
  if (!h) {
    const std::uint64_t n = chunks_rejected_.fetch_add(1, std::memory_order_relaxed) + 1;  // relaxed: a counter
    if (n <= 10 || n % 1000 == 0)
      spdlog::warn("hac::transport: node {} rejected a malformed chunk ({}; {} so far)", self_,
                   to_string(h.error()), n);
    return;
  }
  chunks_received_.fetch_add(1, std::memory_order_relaxed);  // relaxed: a counter
  // relaxed: read by senders reached through the mailboxes of the envelopes delivered below.
  if (Peer* from = find(h->source_node)) from->heard.fetch_add(1, std::memory_order_relaxed);
  std::uint64_t& expected = next_sequence_[h->source_node];
  if (h->sequence != expected) sequence_gaps_.fetch_add(1, std::memory_order_relaxed);  // relaxed: a counter
  expected = h->sequence + 1;
  std::uint64_t ok = 0, bad = 0;
  for (const auto& e : envelopes_) {
    EnvelopeHeader eh;
    if (e.size() >= sizeof eh) std::memcpy(&eh, e.data(), sizeof eh);
    if (e.size() >= sizeof eh && eh.magic == EnvelopeHeader::magic_value && eh.kind == control_kind) {
      if (eh.version != EnvelopeHeader::current_version || eh.type_id != control_type ||
          eh.payload_size != e.size() - sizeof eh) {
        ++bad;
        continue;
      }
      std::lock_guard lock(control_mutex_);
      control_[h->source_node].emplace_back(e.begin() + sizeof eh, e.end());
      continue;
    }
    if (sys_.deliver_envelope(e)) {
      ++ok;
    } else {
      ++bad;
    }
  }
  envelopes_received_.fetch_add(ok, std::memory_order_relaxed);  // relaxed: a counter
  if (bad) envelopes_rejected_.fetch_add(bad, std::memory_order_relaxed);  // relaxed: a counter
}

// ---------------------------------------------------------------------------------------
// Control messages.

bool ShmLink::send_control(NodeId peer, std::span<const std::byte> bytes) {
  if (bytes.size() > EnvelopeHeader::max_payload) return false;
  thread_local std::vector<std::byte> buf;
  buf.resize(sizeof(EnvelopeHeader) + bytes.size());
  EnvelopeHeader h;
  h.kind = control_kind;
  h.type_id = control_type;
  h.payload_size = static_cast<std::uint32_t>(bytes.size());
  std::memcpy(buf.data(), &h, sizeof h);
  if (!bytes.empty()) std::memcpy(buf.data() + sizeof h, bytes.data(), bytes.size());
  if (!send(peer, buf)) return false;
  Peer* p = find(peer);
  std::lock_guard lock(p->mutex);
  publish_pending_locked(*p, Reason::flush);
  return p->state == PeerState::connected || p->state == PeerState::connecting;
}

std::expected<std::vector<std::byte>, TransportError> ShmLink::receive_control(
    NodeId peer, Duration timeout, const std::atomic<bool>* cancel) {
  if (peer > max_node_id)
    return std::unexpected(TransportError{TransportErrc::invalid_node, "node " + std::to_string(peer)});
  const auto start = Clock::now();
  const auto deadline = start + timeout;
  auto next_check = start + 100ms;
  // This thread takes the inbox itself while it waits: first yielding between looks (in
  // lockstep the other side usually answers within microseconds), after 200 us sleeping
  // 20 us between them. The receive thread may take chunks meanwhile.
  for (;;) {
    {
      std::lock_guard lock(control_mutex_);
      auto& q = control_[peer];
      if (!q.empty()) {
        std::vector<std::byte> out = std::move(q.front());
        q.pop_front();
        return out;
      }
    }
    if (poll()) continue;
    if (closed_.load(std::memory_order_acquire))
      return std::unexpected(TransportError{TransportErrc::closed, "the transport is closed"});
    if (cancel && cancel->load(std::memory_order_relaxed))
      return std::unexpected(TransportError{TransportErrc::cancelled,
                                            "gave up waiting for node " + std::to_string(peer)});
    const auto now = Clock::now();
    if (now >= deadline)
      return std::unexpected(TransportError{
          TransportErrc::not_connected,
          "node " + std::to_string(peer) + " sent nothing for " +
              std::to_string(std::chrono::duration_cast<std::chrono::seconds>(timeout).count()) + " s"});
    if (now >= next_check) {  // is the peer still there? (its inbox goes when its process ends)
      next_check = now + 100ms;
      bool gone = false;
      if (Peer* p = find(peer)) {
        std::lock_guard pl(p->mutex);
        gone = p->state == PeerState::gone ||
               (p->state == PeerState::connected && p->publisher && !p->publisher->hasSubscribers());
      }
      std::lock_guard lock(control_mutex_);
      if (gone && control_[peer].empty())
        return std::unexpected(TransportError{TransportErrc::peer_gone,
                                              "node " + std::to_string(peer) + "'s inbox is gone (its process ended)"});
    }
    if (now - start < 200us) {
      std::this_thread::yield();
    } else {
      std::this_thread::sleep_for(20us);
    }
  }
}

// ---------------------------------------------------------------------------------------
// Inspection.

PeerState ShmLink::peer_state(NodeId peer) const {
  Peer* p = find(peer);
  if (!p) return PeerState::unknown;
  std::lock_guard lock(p->mutex);
  return p->state;
}

ShmStats ShmLink::stats() const {
  ShmStats s;
  // acquire: pairs with connect()'s release store of the count.
  const std::size_t n = peer_count_.load(std::memory_order_acquire);
  for (std::size_t i = 0; i < n; ++i) {
    Peer& p = *peer_list_[i];
    std::lock_guard lock(p.mutex);
    s.envelopes_sent += p.envelopes_sent;
    s.chunks_sent += p.chunks_sent;
    s.bytes_sent += p.bytes_sent;
    s.chunks_full += p.chunks_full;
    s.chunks_eager += p.chunks_eager;
    s.envelopes_dropped += p.dropped;
    s.loan_retries += p.loan_retries;
  }
  // relaxed: counters, approximate while traffic flows.
  s.send_refused = send_refused_.load(std::memory_order_relaxed);
  s.chunks_received = chunks_received_.load(std::memory_order_relaxed);
  s.envelopes_received = envelopes_received_.load(std::memory_order_relaxed);
  s.envelopes_rejected = envelopes_rejected_.load(std::memory_order_relaxed);
  s.chunks_rejected = chunks_rejected_.load(std::memory_order_relaxed);
  s.sequence_gaps = sequence_gaps_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace detail

// ---------------------------------------------------------------------------------------
// The handle.

namespace {

std::expected<void, TransportError> validate(const ShmOptions& o) {
  auto bad = [](std::string what) -> std::expected<void, TransportError> {
    return std::unexpected(TransportError{TransportErrc::bad_option, std::move(what)});
  };
  if (o.fleet.empty() || o.fleet.size() > 64 ||
      !std::all_of(o.fleet.begin(), o.fleet.end(), [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
               c == '_' || c == '.';
      }))
    return bad("fleet '" + o.fleet + "': 1 to 64 letters, digits or -_.");
  if (o.max_chunk_bytes < 1024 || o.max_chunk_bytes > (std::size_t{64} << 20))
    return bad("max_chunk_bytes " + std::to_string(o.max_chunk_bytes) + ": 1 KiB .. 64 MiB");
  if (o.batch_bytes < 1024 || o.batch_bytes > o.max_chunk_bytes)
    return bad("batch_bytes " + std::to_string(o.batch_bytes) + ": 1 KiB .. max_chunk_bytes");
  if (o.inbox_capacity < 1 || o.inbox_capacity > 256)
    return bad("inbox_capacity " + std::to_string(o.inbox_capacity) + ": 1 .. 256");
  if (o.linger <= Duration::zero() || o.linger > std::chrono::seconds(1))
    return bad("linger: more than 0, at most 1 s");
  if (o.eager_gap < Duration::zero() || o.receive_spin < Duration::zero() || o.receive_poll < Duration::zero() ||
      o.worker_spin < Duration::zero() ||
      o.connect_timeout < Duration::zero() || o.loan_timeout < Duration::zero())
    return bad("durations must not be negative");
  return {};
}

}  // namespace

std::expected<ShmTransport, TransportError> ShmTransport::open(ActorSystem& system, ShmOptions options) {
  if (auto v = validate(options); !v) return std::unexpected(v.error());
  if (system.node() == 0 || system.node() > max_node_id)
    return std::unexpected(TransportError{TransportErrc::invalid_node, "the system's node id is out of range"});
  // Busy workers take the inbox themselves: the receive thread then looks every worker_spin
  // (for when they sleep) instead of being woken by every publish onto a core they spin on.
  if (options.worker_spin > Duration::zero() && options.receive_poll == Duration::zero())
    options.receive_poll = options.worker_spin;
  auto link = std::make_shared<detail::ShmLink>(system, std::move(options));
  if (auto s = link->start(); !s) return std::unexpected(s.error());
  if (link->options().worker_spin > Duration::zero())
    system.set_idle_poll([weak = std::weak_ptr<detail::ShmLink>(link)] {
      const auto l = weak.lock();
      return l && l->poll();
    }, link->options().worker_spin);
  return ShmTransport(std::move(link));
}

ShmTransport::ShmTransport(std::shared_ptr<detail::ShmLink> link) : link_(std::move(link)) {}
ShmTransport::ShmTransport(ShmTransport&&) noexcept = default;
ShmTransport& ShmTransport::operator=(ShmTransport&& o) noexcept {
  if (this != &o) {
    close();
    link_ = std::move(o.link_);
  }
  return *this;
}
ShmTransport::~ShmTransport() { close(); }

NodeId ShmTransport::node() const { return link_->node(); }
const ShmOptions& ShmTransport::options() const { return link_->options(); }

std::expected<void, TransportError> ShmTransport::connect(NodeId peer) {
  if (!link_) return std::unexpected(TransportError{TransportErrc::closed, "moved-from transport"});
  return link_->connect(peer);
}

std::expected<void, TransportError> ShmTransport::connect(std::span<const NodeId> peers) {
  for (NodeId p : peers) {
    if (auto r = connect(p); !r) return r;
  }
  return {};
}

std::expected<void, TransportError> ShmTransport::wait_connected(
    Duration timeout, const std::atomic<bool>* cancel) const {
  if (!link_) return std::unexpected(TransportError{TransportErrc::closed, "moved-from transport"});
  return link_->wait_connected(timeout, cancel);
}

bool ShmTransport::flush() { return link_ ? link_->flush() : true; }
bool ShmTransport::send_control(NodeId peer, std::span<const std::byte> bytes) {
  return link_ ? link_->send_control(peer, bytes) : false;
}
std::expected<std::vector<std::byte>, TransportError> ShmTransport::receive_control(
    NodeId peer, Duration timeout, const std::atomic<bool>* cancel) {
  if (!link_) return std::unexpected(TransportError{TransportErrc::closed, "moved-from transport"});
  return link_->receive_control(peer, timeout, cancel);
}

// ---------------------------------------------------------------------------------------
// The process group.

std::expected<std::unique_ptr<ShmProcessGroup>, TransportError> ShmProcessGroup::join(
    ShmTransport& transport, std::uint32_t index, std::uint32_t size, NodeId first_node,
    Duration connect_timeout, Duration silence, bool tolerate_loss,
    const std::atomic<bool>* cancel) {
  if (size == 0 || index >= size || first_node == 0 || std::uint64_t{first_node} + size - 1 > max_node_id)
    return std::unexpected(TransportError{TransportErrc::bad_option,
                                          "process group: member " + std::to_string(index) + " of " +
                                              std::to_string(size) + " from node " + std::to_string(first_node)});
  if (transport.node() != first_node + index)
    return std::unexpected(TransportError{TransportErrc::invalid_node, "process group: the transport is node " +
                                                                           std::to_string(transport.node()) + ", member " +
                                                                           std::to_string(index) + " must be node " +
                                                                           std::to_string(first_node + index)});
  std::unique_ptr<ShmProcessGroup> g(new ShmProcessGroup(transport, index, size, first_node, silence, tolerate_loss));
  for (std::uint32_t i = 0; i < size; ++i) {
    if (i == index) continue;
    if (auto c = transport.connect(g->node_of(i)); !c) return std::unexpected(c.error());
  }
  if (auto w = transport.wait_connected(connect_timeout, cancel); !w)
    return std::unexpected(w.error());
  // A hello from everyone: the others' inboxes exist and their routes to us are made.
  const std::byte hello[4] = {std::byte{'H'}, std::byte{'E'}, std::byte{'L'}, std::byte{'O'}};
  for (std::uint32_t i = 0; i < size; ++i)
    if (i != index && !transport.send_control(g->node_of(i), hello))
      return std::unexpected(TransportError{TransportErrc::not_connected, "process group: member " + std::to_string(i) + " is gone"});
  for (std::uint32_t i = 0; i < size; ++i) {
    if (i == index) continue;
    auto m = transport.receive_control(g->node_of(i), connect_timeout, cancel);
    if (!m) return std::unexpected(m.error());
    if (m->size() != 4 || std::memcmp(m->data(), hello, 4) != 0)
      return std::unexpected(TransportError{TransportErrc::io_error, "process group: member " + std::to_string(i) +
                                                                         " did not say hello first"});
  }
  return g;
}

namespace {

/// A member's connection: its transport and the group over it (the transport closes when
/// this is destroyed).
class OwnedGroup final : public hac::ProcessGroup {
 public:
  std::optional<ShmTransport> transport;
  std::unique_ptr<ShmProcessGroup> group;

  ~OwnedGroup() override {
    group.reset();
    if (transport) transport->close();
  }
  std::uint32_t index() const override { return group->index(); }
  std::uint32_t size() const override { return group->size(); }
  NodeId node_of(std::uint32_t i) const override { return group->node_of(i); }
  std::optional<std::int64_t> agree_next(std::int64_t proposal, const std::function<std::int64_t()>& refresh) override {
    return group->agree_next(proposal, refresh);
  }
  std::optional<Gathered> exchange(std::span<const std::byte> bytes) override { return group->exchange(bytes); }
  std::vector<Loss> losses() const override { return group->losses(); }
  std::string error() const override { return group->error(); }
  std::uint64_t rounds() const override { return group->rounds(); }
};

}  // namespace

std::expected<std::unique_ptr<hac::ProcessGroup>, TransportError> open_process_group(
    ActorSystem& system, const std::string& fleet, std::uint32_t index, std::uint32_t size,
    Duration connect_timeout, const std::atomic<bool>* cancel) {
  auto owned = std::make_unique<OwnedGroup>();
  auto t = ShmTransport::open(system, {.fleet = fleet, .receive_poll = std::chrono::milliseconds(1)});
  if (!t) return std::unexpected(t.error());
  owned->transport.emplace(std::move(*t));
  auto g = ShmProcessGroup::join(*owned->transport, index, size, 1, connect_timeout,
                                 std::chrono::seconds(120), true, cancel);
  if (!g) return std::unexpected(g.error());
  owned->group = std::move(*g);
  return owned;
}

bool ShmProcessGroup::post(std::uint32_t to, std::span<const std::byte> bytes) {
  return to < size() && to != index() && transport_.send_control(node_of(to), bytes);
}

std::expected<std::vector<std::byte>, hac::LockstepGroup::LinkError> ShmProcessGroup::take(std::uint32_t from) {
  auto m = transport_.receive_control(node_of(from), silence_);
  if (!m) {
    // Gone: its inbox went (its process ended). Anything else (silence, a closed transport)
    // is not a loss the others could safely go on after.
    const bool gone = m.error().code == TransportErrc::peer_gone;
    return std::unexpected(LinkError{gone, m.error().message()});
  }
  return std::move(*m);
}

PeerState ShmTransport::peer_state(NodeId peer) const { return link_ ? link_->peer_state(peer) : PeerState::closed; }
ShmStats ShmTransport::stats() const { return link_ ? link_->stats() : ShmStats{}; }

void ShmTransport::close() {
  if (link_) link_->close();
}

}  // namespace hac::transport
