#include "hac/runtime/actor_system.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <bit>
#include <cassert>
#include <map>
#include <queue>
#include <thread>
#include <unordered_map>
#include <unordered_set>

#include <sys/mman.h>

#include "hac/runtime/run_queue.hpp"
#include "hac/runtime/transport.hpp"

namespace hac {

std::string_view to_string(RuntimeErrc e) {
  switch (e) {
    case RuntimeErrc::dead_actor: return "dead actor";
    case RuntimeErrc::unknown_node: return "unknown node";
    case RuntimeErrc::not_serialisable: return "message type is not serialisable";
    case RuntimeErrc::malformed_envelope: return "malformed envelope";
    case RuntimeErrc::unknown_type: return "unknown message type";
    case RuntimeErrc::request_failed: return "request failed";
    case RuntimeErrc::timeout: return "timeout";
    case RuntimeErrc::wrong_mode: return "not available in this clock mode";
  }
  return "unknown error";
}

// Down and RequestError carry strings; they cross processes with a small codec.
bool Codec<Down>::encode(const Down& d, ByteWriter& w) {
    const auto n = static_cast<std::uint32_t>(d.reason.what.size());
    return w.write(d.source.bits()) && w.write(static_cast<std::uint8_t>(d.reason.kind)) &&
           w.write(n) && w.write(d.reason.what.data(), n);
}
bool Codec<Down>::decode(ByteReader& r, Down& d) {
    std::uint64_t bits = 0;
    std::uint8_t kind = 0;
    std::uint32_t n = 0;
    if (!r.read(bits) || !r.read(kind) || !r.read(n) || n != r.remaining()) return false;
    if (kind > static_cast<std::uint8_t>(ExitReason::Kind::shutdown)) return false;
    d.source = ActorRef::from_bits(bits);
    d.reason.kind = static_cast<ExitReason::Kind>(kind);
    d.reason.what.resize(n);
    return r.read(d.reason.what.data(), n);
}
bool Codec<RequestError>::encode(const RequestError& e, ByteWriter& w) {
    const auto n = static_cast<std::uint32_t>(e.what.size());
    return w.write(static_cast<std::uint8_t>(e.code)) && w.write(n) && w.write(e.what.data(), n);
}
bool Codec<RequestError>::decode(ByteReader& r, RequestError& e) {
    std::uint8_t code = 0;
    std::uint32_t n = 0;
    if (!r.read(code) || !r.read(n) || n != r.remaining()) return false;
    if (code > static_cast<std::uint8_t>(RuntimeErrc::wrong_mode)) return false;
    e.code = static_cast<RuntimeErrc>(code);
    e.what.resize(n);
    return r.read(e.what.data(), n);
}

namespace detail {

namespace {

/// Type id -> metadata, for decoding envelopes. Open addressing over atomic slots:
/// lock-free lookups on the receive path; inserts are rare (actor types, first use).
class TypeRegistry {
 public:
  static TypeRegistry& get() {
    static TypeRegistry* r = new TypeRegistry;  // leaked: used until process exit
    return *r;
  }
  void insert(const MessageMeta* meta) {
    std::size_t i = meta->id & mask;
    for (std::size_t probes = 0; probes < size; ++probes, i = (i + 1) & mask) {
      // acquire: a non-null slot's metadata is fully visible.
      const MessageMeta* cur = slots_[i].load(std::memory_order_acquire);
      if (cur == meta) return;
      if (cur == nullptr) {
        // acq_rel: publish meta to lookups; on failure see the winner's meta.
        if (slots_[i].compare_exchange_strong(cur, meta, std::memory_order_acq_rel)) return;
        if (cur == meta) return;
      }
      if (cur->id == meta->id && cur->name != meta->name) {
        spdlog::critical("hac: message types '{}' and '{}' have the same type id {:#x}; give one "
                         "a `static constexpr std::string_view hac_type_name`",
                         cur->name, meta->name, meta->id);
        std::abort();
      }
    }
    spdlog::critical("hac: message type registry full");
    std::abort();
  }
  const MessageMeta* find(TypeId id) const {
    std::size_t i = id & mask;
    for (std::size_t probes = 0; probes < size; ++probes, i = (i + 1) & mask) {
      const MessageMeta* cur = slots_[i].load(std::memory_order_acquire);
      if (cur == nullptr) return nullptr;
      if (cur->id == id) return cur;
    }
    return nullptr;
  }

 private:
  static constexpr std::size_t size = 8192;
  static constexpr std::size_t mask = size - 1;
  std::array<std::atomic<const MessageMeta*>, size> slots_{};
};

/// Owner-written counter that other threads may read.
struct Counter {
  std::atomic<std::uint64_t> v{0};
  // relaxed load+store, not fetch_add: a single writer, so no locked instruction is needed.
  void inc(std::uint64_t n = 1) { v.store(v.load(std::memory_order_relaxed) + n, std::memory_order_relaxed); }
  std::uint64_t get() const { return v.load(std::memory_order_relaxed); }
};

thread_local Worker* tl_worker = nullptr;

bool mail_before(const MailNode* a, const MailNode* b) {
  if (a->time != b->time) return a->time < b->time;
  if (a->from_logical != b->from_logical) return a->from_logical < b->from_logical;
  return a->seq < b->seq;
}
bool mail_after(const MailNode* a, const MailNode* b) { return mail_before(b, a); }  // heaps

std::uint64_t delivery_hash(const ActorCell* c, const MailNode* n) {
  std::uint64_t h = mix64(c->logical_id);
  h = mix64(h ^ static_cast<std::uint64_t>(n->time));
  h = mix64(h ^ n->from_logical);
  h = mix64(h ^ n->seq);
  h = mix64(h ^ n->meta->id ^ (static_cast<std::uint64_t>(n->kind) << 32));
  if (n->meta->hash) h = mix64(h ^ n->meta->hash(n->payload()));
  return h;
}

}  // namespace

/// Per-worker delivery counts by message type: open addressing on the metadata pointer.
/// The owner counts without locking; a new type (rare) takes the lock that stats() holds.
class TypeCounter {
 public:
  void add(const MessageMeta* m) {
    for (;;) {
      if (size_ == 0) {
        std::lock_guard lock(mutex_);
        resize(64);
      }
      std::size_t i = slot_of(m);
      for (std::size_t probes = 0; probes < size_; ++probes, i = (i + 1) & (size_ - 1)) {
        Slot& s = slots_[i];
        if (s.meta == m) {
          s.count.store(s.count.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
          return;
        }
        if (s.meta == nullptr) {
          std::lock_guard lock(mutex_);
          s.meta = m;
          s.count.store(1, std::memory_order_relaxed);
          if (++used_ * 2 > size_) resize(size_ * 2);
          return;
        }
      }
      std::lock_guard lock(mutex_);
      resize(size_ * 2);
    }
  }
  void merge_into(std::map<std::string_view, TypeStats>& out) const {
    std::lock_guard lock(mutex_);
    for (std::size_t i = 0; i < size_; ++i) {
      const Slot& s = slots_[i];
      if (!s.meta) continue;
      TypeStats& t = out[s.meta->name];
      t.name = s.meta->name;
      // relaxed: a counter; the caller accepts an approximate value while running.
      const std::uint64_t c = s.count.load(std::memory_order_relaxed);
      t.count += c;
      t.payload_bytes += c * s.meta->size;
    }
  }

 private:
  struct Slot {
    const MessageMeta* meta = nullptr;
    std::atomic<std::uint64_t> count{0};  // owner-written, read by stats()
  };
  std::size_t slot_of(const MessageMeta* m) const {
    return (reinterpret_cast<std::uintptr_t>(m) >> 4) & (size_ - 1);
  }
  void resize(std::size_t n) {  // owner only, with mutex_ held
    std::unique_ptr<Slot[]> old = std::move(slots_);
    const std::size_t old_size = size_;
    slots_ = std::make_unique<Slot[]>(n);
    size_ = n;
    used_ = 0;
    for (std::size_t k = 0; k < old_size; ++k) {
      if (!old[k].meta) continue;
      std::size_t i = slot_of(old[k].meta);
      while (slots_[i].meta) i = (i + 1) & (size_ - 1);
      slots_[i].meta = old[k].meta;
      slots_[i].count.store(old[k].count.load(std::memory_order_relaxed), std::memory_order_relaxed);
      ++used_;
    }
  }
  std::unique_ptr<Slot[]> slots_;
  std::size_t size_ = 0;
  std::size_t used_ = 0;
  mutable std::mutex mutex_;
};

/// One scheduler thread (or, in virtual and manual mode, worker 0 is the calling thread).
struct alignas(64) Worker {
  ActorSystem* sys = nullptr;
  unsigned index = 0;
  StealableRing<ActorCell> ring;
  /// The actor made ready last: runs next on this worker. The owner and the watchdog take
  /// it with exchange, so a hand-off stuck behind a long handler can be moved elsewhere.
  std::atomic<ActorCell*> lifo{nullptr};
  unsigned lifo_streak = 0;
  /// Actor turns started; the watchdog reads it to tell a stuck worker from a busy one.
  std::atomic<std::uint64_t> turns{0};
  std::uint32_t tick = 0;
  std::atomic<std::uint32_t> wake{0};
  SplitMix64 rng{1};
  Context ctx;
  Counter delivered, dead_letters, unhandled, failed, stale_timers;
  std::atomic<std::uint64_t> trace{0};  // owner-written sum of delivery hashes
  TypeCounter types;
  std::vector<std::pair<std::int64_t, ActorCell*>> due_buf;  // virtual: registrations
  std::vector<MailNode*> batch;                              // virtual: this epoch's mail
  std::thread thread;

  void add_trace(std::uint64_t h) {
    trace.store(trace.load(std::memory_order_relaxed) + h, std::memory_order_relaxed);
  }
};

}  // namespace detail

using detail::ActorCell;
using detail::Counter;
using detail::Lifecycle;
using detail::Worker;

// ---------------------------------------------------------------------------------------

/// Wall-time timers: one thread, a heap of due nodes. Not on the send path of actors that
/// do not use timers.
class TimerService {
 public:
  explicit TimerService(ActorSystem& sys) : sys_(sys) {}
  ~TimerService() { stop(); }

  /// Schedules `node`; returns an id for cancel().
  std::uint64_t add(Time due, MailNode* node, std::function<void(MailNode*)> fire) {
    std::unique_lock lock(mutex_);
    const std::uint64_t id = order_++;
    if (stopping_) {  // the system is going down (an actor still running arms a timer): drop it
      node->destroy_payload();
      MessagePool::release(node);
      return id;
    }
    if (!fire_) fire_ = std::move(fire);
    if (!thread_.joinable()) thread_ = std::thread([this] { loop(); });
    heap_.push(Entry{due.count(), id, node});
    pending_.store(heap_.size() - cancelled_.size(), std::memory_order_relaxed);
    cv_.notify_one();
    return id;
  }
  /// Drops a timer that has not fired yet (no-op otherwise). Thread-safe.
  void cancel(std::uint64_t id) {
    std::lock_guard lock(mutex_);
    if (id >= order_) return;
    cancelled_.insert(id);
    pending_.store(heap_.size() > cancelled_.size() ? heap_.size() - cancelled_.size() : 0,
                   std::memory_order_relaxed);
  }
  std::size_t pending() const { return pending_.load(std::memory_order_relaxed); }
  void stop() {
    std::thread timer;
    {
      // Under the lock, so that no add() starts the thread again after this (workers may
      // still run while the system is destroyed).
      std::lock_guard lock(mutex_);
      stopping_ = true;
      cv_.notify_one();
      timer = std::move(thread_);
    }
    if (timer.joinable()) timer.join();
    std::lock_guard lock(mutex_);
    while (!heap_.empty()) {
      MailNode* n = heap_.top().node;
      heap_.pop();
      n->destroy_payload();
      MessagePool::release(n);
    }
    cancelled_.clear();
    pending_.store(0, std::memory_order_relaxed);
  }

 private:
  struct Entry {
    std::int64_t due;
    std::uint64_t order;
    MailNode* node;
    bool operator>(const Entry& o) const { return due != o.due ? due > o.due : order > o.order; }
  };
  void loop() {
    std::unique_lock lock(mutex_);
    while (!stopping_) {
      if (heap_.empty()) {
        cv_.wait(lock);
        continue;
      }
      const Time now = sys_.now();
      if (heap_.top().due > now.count()) {
        cv_.wait_for(lock, Time{heap_.top().due} - now);
        continue;
      }
      const Entry e = heap_.top();
      heap_.pop();
      if (cancelled_.erase(e.order) != 0) {  // cancelled: drop it quietly
        e.node->destroy_payload();
        MessagePool::release(e.node);
        pending_.store(heap_.size() - cancelled_.size(), std::memory_order_relaxed);
        continue;
      }
      pending_.store(heap_.size() - cancelled_.size() + 1, std::memory_order_relaxed);  // firing
      lock.unlock();
      fire_(e.node);
      lock.lock();
      pending_.store(heap_.size() - cancelled_.size(), std::memory_order_relaxed);
    }
  }

  ActorSystem& sys_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> heap_;
  std::unordered_set<std::uint64_t> cancelled_;  // ids still in heap_ that must not fire
  std::uint64_t order_ = 0;
  std::atomic<std::size_t> pending_{0};
  std::function<void(MailNode*)> fire_;
  bool stopping_ = false;
  std::thread thread_;
};

struct ActorSystem::Impl {
  explicit Impl(ActorSystem& s) : timers(s) {}

  // Actor table: chunks of cells, allocated on demand, never freed before the system.
  static constexpr std::uint32_t chunk_bits = 14;
  static constexpr std::uint32_t chunk_size = 1u << chunk_bits;
  static constexpr std::uint32_t max_chunks = 4096;  // 67 M actors
  std::array<std::atomic<ActorCell*>, max_chunks> chunks{};
  std::mutex spawn_mutex;  // spawn and stop only, never the send or receive path
  std::vector<std::uint32_t> free_slots;
  std::uint32_t next_slot = 1;  // slot 0 unused
  /// Cells constructed so far (slots 1..slot_count-1); finders ignore indices beyond it.
  std::atomic<std::uint32_t> slot_count{1};
  static constexpr std::size_t chunk_bytes = sizeof(ActorCell) * chunk_size;

  // Actor states: size classes of 16 bytes up to 256, carved from 64 KiB slabs.
  static constexpr std::size_t state_classes = 16;
  std::array<void*, state_classes> state_free{};
  std::vector<void*> state_slabs;

  std::atomic<std::uint64_t> spawned{0}, alive{0}, failed_ext{0}, dead_ext{0}, stale_ext{0};
  std::atomic<std::uint64_t> env_in{0}, env_out{0}, env_rejected{0}, epochs{0};
  std::atomic<std::uint64_t> ext_seq{0}, ext_spawn_seq{0};
  std::mutex ext_seq_mutex;
  std::unordered_map<std::uint64_t, std::uint64_t> ext_seq_by_receiver;  // virtual time, by logical id

  // Wall-time scheduling.
  detail::InjectionQueue<ActorCell, &ActorCell::next_ready> injection;
  std::atomic<std::uint64_t> sleepers{0};   // bit i: worker i is parked
  struct IdlePoll {
    std::function<bool()> poll;
    std::int64_t spin_ns = 0;
  };
  std::atomic<IdlePoll*> idle_poll{nullptr};
  std::mutex idle_poll_mutex;
  std::vector<std::unique_ptr<IdlePoll>> idle_polls;  // kept: a worker may still be in an old one
  std::atomic<std::uint32_t> searching{0};  // workers looking for work
  std::atomic<bool> stopping{false};
  std::thread watchdog;
  std::mutex watchdog_mutex;
  std::condition_variable watchdog_cv;
  WallClock wall_clock;
  TimerService timers;

  // Virtual time.
  VirtualClock virtual_clock;
  std::map<std::int64_t, std::vector<ActorCell*>> calendar;
  std::mutex external_mutex;  // registrations from non-worker threads
  std::vector<std::pair<std::int64_t, ActorCell*>> external_due;
  std::vector<MailNode*> external_mail;  // sent from outside during a run, not yet stamped
  std::vector<ActorCell*> due;
  std::atomic<std::size_t> due_next{0};
  std::size_t due_chunk = 1;
  /// The epoch being processed; atomic because transports read it from their threads.
  std::atomic<std::int64_t> epoch_time{0};
  bool epoch_done = false;
  bool quiescent = false;
  Time run_until{};
  std::uint64_t run_epochs = 0;
  /// Fork-join of the big epochs: the coordinator bumps epoch_seq to release the helpers,
  /// each helper decrements helpers_busy when its share is done.
  std::atomic<std::uint64_t> epoch_seq{0};
  std::atomic<std::uint32_t> helpers_busy{0};
  std::atomic<bool> running{false};  ///< inside run(): read by senders on any thread
  /// Lockstep with other processes (join_group), and the earliest delivery time of the
  /// envelopes sent to them since the last agreement.
  ProcessGroup* group = nullptr;
  std::int64_t lookahead = 0;            // ns (join_group)
  std::int64_t window_end = INT64_MIN;   // epochs before it need no agreement
  std::atomic<std::int64_t> remote_min{INT64_MAX};
  bool group_failed = false;

  // Manual time.
  struct Timed {
    std::int64_t due;
    std::uint64_t order;
    MailNode* node;
  };
  std::vector<Timed> manual_timers;
  std::uint64_t manual_order = 0;
  std::int64_t manual_now = 0;

  // Transports, by destination node.
  std::mutex route_mutex;
  std::vector<std::shared_ptr<Transport>> route_owner;
  std::array<std::atomic<Transport*>, max_node_id + 1> routes{};

  ActorCell* find(std::uint32_t index) const {
    // acquire: pairs with the release in register_actor; the cell is constructed.
    if (index >= slot_count.load(std::memory_order_acquire)) return nullptr;
    const std::uint32_t ci = index >> chunk_bits;
    // acquire: pairs with the release store that published the chunk.
    ActorCell* chunk = chunks[ci].load(std::memory_order_acquire);
    return chunk ? &chunk[index & (chunk_size - 1)] : nullptr;
  }
};

// ---------------------------------------------------------------------------------------
// Construction.

ActorSystem::ActorSystem(SystemConfig config) : config_(std::move(config)), impl_(new Impl(*this)) {
  if (config_.node == 0 || config_.node > max_node_id) {
    spdlog::warn("{}: node id {} out of range 1..{}, using 1", config_.name, config_.node, max_node_id);
    config_.node = 1;
  }
  unsigned n = config_.workers ? config_.workers : std::max(1u, std::thread::hardware_concurrency());
  if (config_.mode == ClockMode::manual) n = 1;
  n = std::min(n, 64u);
  if (config_.max_batch == 0) config_.max_batch = 1;
  if (config_.min_delay <= Duration::zero()) config_.min_delay = Duration{1};
  for (unsigned i = 0; i < n; ++i) {
    auto w = std::make_unique<Worker>();
    w->sys = this;
    w->index = i;
    w->rng = SplitMix64(detail::mix64(config_.seed ^ (i + 1)));
    w->ctx.sys_ = this;
    w->ctx.worker_ = w.get();
    workers_.push_back(std::move(w));
  }
  register_type(meta_of<Down>());
  register_type(meta_of<RequestError>());
  register_type(meta_of<Unit>());
  register_type(meta_of<Stop>());
  register_type(meta_of<detail::MonitorRequest>());
  register_type(meta_of<detail::DemonitorRequest>());

  if (config_.mode == ClockMode::wall) {
    for (auto& w : workers_) {
      Worker* wp = w.get();
      wp->thread = std::thread([this, wp] { wall_loop(*wp); });
    }
    impl_->watchdog = std::thread([this] { watchdog_loop(); });
  } else if (config_.mode == ClockMode::virtual_) {
    for (unsigned i = 1; i < n; ++i) {
      Worker* wp = workers_[i].get();
      wp->thread = std::thread([this, wp] { virtual_helper_loop(*wp); });
    }
  }
}

ActorSystem::~ActorSystem() {
  impl_->stopping.store(true, std::memory_order_seq_cst);
  impl_->timers.stop();
  if (impl_->watchdog.joinable()) {
    {
      std::lock_guard lock(impl_->watchdog_mutex);
      impl_->watchdog_cv.notify_all();
    }
    impl_->watchdog.join();
  }
  for (auto& w : workers_) {
    w->wake.store(1, std::memory_order_release);
    w->wake.notify_one();
  }
  impl_->epoch_seq.fetch_add(1, std::memory_order_release);
  impl_->epoch_seq.notify_all();
  for (auto& w : workers_)
    if (w->thread.joinable()) w->thread.join();
  // Every actor still alive stops with reason `shutdown`; no handler runs any more.
  detail::tl_worker = nullptr;
  for (std::uint32_t i = 1; i < impl_->next_slot; ++i) {
    ActorCell* c = impl_->find(i);
    MailNode* n = nullptr;
    while (true) {
      const auto r = c->mailbox.pop(n);
      if (r != Mailbox::Pop::item) break;
      n->destroy_payload();
      MessagePool::release(n);
    }
    if (c->extras) {
      for (MailNode* f : c->extras->future) {
        f->destroy_payload();
        MessagePool::release(f);
      }
      delete c->extras;
      c->extras = nullptr;
    }
    if (c->lifecycle.load(std::memory_order_acquire) == Lifecycle::alive) {
      c->vtable->destroy(c->state);
      free_state(c->state, c->vtable->state_size, c->vtable->state_align);
      c->lifecycle.store(Lifecycle::free, std::memory_order_release);
    }
  }
  for (auto& t : impl_->manual_timers) {
    t.node->destroy_payload();
    MessagePool::release(t.node);
  }
  for (MailNode* n : manual_pending_) {
    n->destroy_payload();
    MessagePool::release(n);
  }
  for (void* slab : impl_->state_slabs) ::operator delete(slab, std::align_val_t{64});
  for (auto& chunk : impl_->chunks) {
    ActorCell* c = chunk.load(std::memory_order_relaxed);
    if (c == nullptr) continue;
    // Cells are trivially destructible apart from their atomics; unmapping ends them.
    ::munmap(c, Impl::chunk_bytes);
  }
}

void ActorSystem::register_type(const MessageMeta* meta) { detail::TypeRegistry::get().insert(meta); }

std::uint64_t ActorSystem::external_seq(ActorRef to) {
  if (config_.mode == ClockMode::virtual_ && to.node() == config_.node && to.valid()) {
    if (ActorCell* c = impl_->find(to.index())) {
      std::lock_guard lock(impl_->ext_seq_mutex);
      return ++impl_->ext_seq_by_receiver[c->logical_id];
    }
  }
  // relaxed: uniqueness is all that is needed.
  return impl_->ext_seq.fetch_add(1, std::memory_order_relaxed) + 1;
}

std::uint64_t ActorSystem::external_spawn_logical() {
  const std::uint64_t seq = impl_->ext_spawn_seq.fetch_add(1, std::memory_order_relaxed) + 1;
  return detail::child_logical_id(0x6861632D726F6F74ull /* "hac-root" */, seq);
}

Time ActorSystem::now() const {
  switch (config_.mode) {
    case ClockMode::wall: return impl_->wall_clock.now();
    case ClockMode::virtual_: return impl_->virtual_clock.now();
    case ClockMode::manual: return Time{impl_->manual_now};
  }
  return {};
}

SystemStats ActorSystem::stats() const {
  SystemStats s;
  for (const auto& w : workers_) {
    s.delivered += w->delivered.get();
    s.dead_letters += w->dead_letters.get();
    s.unhandled += w->unhandled.get();
    s.actors_failed += w->failed.get();
    s.stale_timers += w->stale_timers.get();
  }
  s.stale_timers += impl_->stale_ext.load(std::memory_order_relaxed);
  s.dead_letters += impl_->dead_ext.load(std::memory_order_relaxed);
  s.actors_failed += impl_->failed_ext.load(std::memory_order_relaxed);
  s.actors_spawned = impl_->spawned.load(std::memory_order_relaxed);
  s.actors_alive = impl_->alive.load(std::memory_order_relaxed);
  s.envelopes_in = impl_->env_in.load(std::memory_order_relaxed);
  s.envelopes_out = impl_->env_out.load(std::memory_order_relaxed);
  s.envelopes_rejected = impl_->env_rejected.load(std::memory_order_relaxed);
  s.epochs = impl_->epochs.load(std::memory_order_relaxed);
  if (config_.count_by_type) {
    std::map<std::string_view, TypeStats> by;
    for (const auto& w : workers_) w->types.merge_into(by);
    for (auto& [name, t] : by) s.by_type.push_back(t);
  }
  return s;
}

std::uint64_t ActorSystem::trace_hash() const {
  std::uint64_t h = 0;
  for (const auto& w : workers_) h += w->trace.load(std::memory_order_relaxed);
  return h;
}

// ---------------------------------------------------------------------------------------
// Spawning and state storage.

void* ActorSystem::alloc_state_locked(std::size_t size, std::size_t align) {
  if (size == 0) size = 1;
  if (align > 16 || size > Impl::state_classes * 16) {
    return ::operator new(size, std::align_val_t{std::max<std::size_t>(align, 16)});
  }
  const std::size_t cls = (size - 1) / 16;
  void*& head = impl_->state_free[cls];
  if (head == nullptr) {
    constexpr std::size_t slab_bytes = 64 * 1024;
    const std::size_t sz = (cls + 1) * 16;
    auto* slab = static_cast<std::byte*>(::operator new(slab_bytes, std::align_val_t{64}));
    impl_->state_slabs.push_back(slab);
    for (std::size_t off = 0; off + sz <= slab_bytes; off += sz) {
      void* p = slab + off;
      *static_cast<void**>(p) = head;
      head = p;
    }
  }
  void* p = head;
  head = *static_cast<void**>(p);
  return p;
}

void ActorSystem::free_state(void* p, std::size_t size, std::size_t align) noexcept {
  if (size == 0) size = 1;
  if (align > 16 || size > Impl::state_classes * 16) {
    ::operator delete(p, std::align_val_t{std::max<std::size_t>(align, 16)});
    return;
  }
  const std::size_t cls = (size - 1) / 16;
  std::lock_guard lock(impl_->spawn_mutex);
  *static_cast<void**>(p) = impl_->state_free[cls];
  impl_->state_free[cls] = p;
}

ActorSystem::Reservation ActorSystem::reserve_actor(const detail::ActorVTable* vt) {
  vt->register_types();
  std::uint32_t index;
  ActorCell* cell;
  void* state;
  {
    // One lock for slot and state storage: spawn, never the send or receive path.
    std::lock_guard lock(impl_->spawn_mutex);
    state = alloc_state_locked(vt->state_size, vt->state_align);
    if (!impl_->free_slots.empty()) {
      index = impl_->free_slots.back();
      impl_->free_slots.pop_back();
      cell = &impl_->chunks[index >> Impl::chunk_bits].load(std::memory_order_relaxed)
                  [index & (Impl::chunk_size - 1)];
    } else {
      index = impl_->next_slot++;
      const std::uint32_t ci = index >> Impl::chunk_bits;
      if (ci >= Impl::max_chunks) {
        spdlog::critical("{}: actor table full ({} actors)", config_.name, index);
        std::abort();
      }
      ActorCell* chunk = impl_->chunks[ci].load(std::memory_order_relaxed);
      if (chunk == nullptr) {
        // Anonymous memory: pages become resident only as cells are constructed in them,
        // so an idle actor costs its cell, not a share of a whole chunk.
        void* mem = ::mmap(nullptr, Impl::chunk_bytes, PROT_READ | PROT_WRITE,
                           MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
        if (mem == MAP_FAILED) {
          spdlog::critical("{}: cannot map actor table chunk", config_.name);
          std::abort();
        }
        chunk = static_cast<ActorCell*>(mem);
        // relaxed: publication to finders happens through slot_count below.
        impl_->chunks[ci].store(chunk, std::memory_order_relaxed);
      }
      cell = new (&chunk[index & (Impl::chunk_size - 1)]) ActorCell;
      // release: finders that see the new count see the constructed cell and its chunk.
      impl_->slot_count.store(index + 1, std::memory_order_release);
    }
  }
  return {cell, index, state};
}

void ActorSystem::unreserve_actor(const Reservation& r, const detail::ActorVTable* vt) noexcept {
  free_state(r.state, vt->state_size, vt->state_align);
  std::lock_guard lock(impl_->spawn_mutex);
  impl_->free_slots.push_back(r.index);
}

ActorRef ActorSystem::publish_actor(const Reservation& r, const detail::ActorVTable* vt,
                                    std::uint64_t logical) {
  ActorCell* cell = r.cell;
  void* state = r.state;
  const std::uint32_t index = r.index;
  cell->vtable = vt;
  cell->state = state;
  cell->logical_id = logical;
  cell->send_seq = 0;
  cell->extras = nullptr;
  const std::uint32_t gen = cell->generation.load(std::memory_order_relaxed);
  impl_->spawned.fetch_add(1, std::memory_order_relaxed);
  impl_->alive.fetch_add(1, std::memory_order_relaxed);
  // release: a worker that sees `alive` (acquire) also sees the fields written above.
  cell->lifecycle.store(Lifecycle::alive, std::memory_order_release);
  const ActorRef ref(config_.node, index, gen);
  if (vt->on_start) {
    MailNode* n = make_node<detail::InitMsg>(detail::InitMsg{});
    n->to = ref;
    n->from = ref;
    n->from_logical = logical;
    n->seq = 0;
    post(n, Duration::zero());
  }
  return ref;
}

// ---------------------------------------------------------------------------------------
// Posting: where a filled node goes.

namespace {
void release_node(MailNode* n) {
  n->destroy_payload();
  MessagePool::release(n);
}
}  // namespace

void ActorSystem::post(MailNode* n, Duration delay) {
  if (n->to.node() != config_.node) {
    send_remote(n, delay);
    return;
  }
  ActorCell* c = n->to.valid() ? impl_->find(n->to.index()) : nullptr;
  if (c == nullptr) {
    dead_letter(n);
    return;
  }
  switch (config_.mode) {
    case ClockMode::wall: {
      // Early rejection is only an optimisation here: a racing stop still dead-letters at
      // delivery. (Not in virtual time, where it would make timing depend on threads.)
      if (c->lifecycle.load(std::memory_order_relaxed) != Lifecycle::alive ||
          c->generation.load(std::memory_order_relaxed) != n->to.generation()) {
        dead_letter(n);
        return;
      }
      if (delay > Duration::zero()) {
        impl_->timers.add(now() + delay, n, [this](MailNode* due) { post(due, Duration::zero()); });
        return;
      }
      if (c->mailbox.push(n)) schedule_wall(c);
      return;
    }
    case ClockMode::virtual_: {
      Worker* w = detail::tl_worker;
      // relaxed: a sender outside the run only needs to know whether one is under way; the
      // mutex below orders its buffered mail with the coordinator.
      if (impl_->running.load(std::memory_order_relaxed) && !(w && w->sys == this)) {
        // From outside the run (another thread, a transport): the coordinator stamps it
        // at the next epoch boundary, so no one can register mail in the past.
        n->time = delay.count();  // the delay, for now
        std::lock_guard lock(impl_->external_mutex);
        impl_->external_mail.push_back(n);
        return;
      }
      n->time = (now() + std::max(delay, config_.min_delay)).count();
      c->mailbox.push(n);  // the tag protocol is unused in virtual time
      register_due(c, n->time);
      return;
    }
    case ClockMode::manual: {
      if (delay > Duration::zero()) {
        n->time = impl_->manual_now + delay.count();
        impl_->manual_timers.push_back({n->time, impl_->manual_order++, n});
      } else {
        n->time = impl_->manual_now;
        manual_pending_.push_back(n);
      }
      return;
    }
  }
}

void ActorSystem::dead_letter(MailNode* n) {
  Worker* w = detail::tl_worker;
  // A self-addressed message (a timer) that outlived its actor lost nothing for anyone:
  // count it apart, so that dead letters mean mail another actor sent in vain.
  const bool stale_timer = n->from == n->to && n->kind == MailKind::plain;
  if (w && w->sys == this) {
    (stale_timer ? w->stale_timers : w->dead_letters).inc();
  } else {
    (stale_timer ? impl_->stale_ext : impl_->dead_ext).fetch_add(1, std::memory_order_relaxed);
  }
  SPDLOG_TRACE("{}: dead letter {} to {:#x}", config_.name, n->meta->name, n->to.bits());
  // Nobody may wait forever: a request gets an error reply, a monitor an immediate Down.
  const ActorRef dead = n->to;
  const std::uint64_t logical = detail::mix64(n->from_logical ^ detail::mix64(n->seq));
  if (n->kind == MailKind::request && n->from.valid()) {
    MailNode* e = make_node<RequestError>(RequestError{RuntimeErrc::dead_actor, "receiver is not alive"});
    e->to = n->from;
    e->from = dead;
    e->from_logical = logical;
    e->kind = MailKind::error_response;
    e->request_id = n->request_id;
    post(e, Duration::zero());
  } else if (n->meta == meta_of<detail::MonitorRequest>()) {
    MailNode* d = make_node<Down>(Down{dead, ExitReason{ExitReason::Kind::unknown, "not alive"}});
    d->to = n->as<detail::MonitorRequest>().watcher;
    d->from = dead;
    d->from_logical = logical;
    post(d, Duration::zero());
  }
  release_node(n);
}

// ---------------------------------------------------------------------------------------
// Wall-time scheduling: LIFO slot, stealable ring, injection queue, parking.

void ActorSystem::schedule_wall(ActorCell* c) {
  Worker* w = detail::tl_worker;
  if (w && w->sys == this) {
    // The newly ready actor runs next on this worker (ping-pong stays on one core); the one
    // it displaces becomes stealable.
    // acq_rel: release hands c to whoever takes the slot (owner or watchdog); acquire
    // pairs with the release of the previous occupant's placement.
    ActorCell* displaced = w->lifo.exchange(c, std::memory_order_acq_rel);
    if (displaced) push_ready(*w, displaced);
    return;
  }
  impl_->injection.push(c);
  notify_work();
}

void ActorSystem::push_ready(Worker& w, ActorCell* c) {
  if (!w.ring.push(c)) impl_->injection.push(c);
  notify_work();
}

void ActorSystem::notify_work() {
  // seq_cst fence: orders "work published" before "read sleepers"; pairs with the fence in
  // park() (Dekker), so either we see the sleeper or the sleeper sees the work.
  std::atomic_thread_fence(std::memory_order_seq_cst);
  if (impl_->searching.load(std::memory_order_relaxed) != 0) return;  // a searcher will find it
  std::uint64_t m = impl_->sleepers.load(std::memory_order_relaxed);
  while (m != 0) {
    const std::uint64_t bit = m & (~m + 1);
    // acq_rel: claim exactly one sleeper; only the claimer wakes it.
    if (impl_->sleepers.compare_exchange_weak(m, m & ~bit, std::memory_order_acq_rel,
                                              std::memory_order_relaxed)) {
      impl_->searching.fetch_add(1, std::memory_order_acq_rel);  // it wakes up searching
      Worker& target = *workers_[static_cast<std::size_t>(std::countr_zero(bit))];
      // release: the woken worker sees the published work through its own acquire loads.
      target.wake.store(1, std::memory_order_release);
      target.wake.notify_one();
      return;
    }
  }
}

ActorCell* ActorSystem::find_work(Worker& w) {
  // relaxed load first: the slot is usually empty, and an exchange costs a locked operation.
  if (w.lifo.load(std::memory_order_relaxed) != nullptr) {
    // acquire: pairs with the release in schedule_wall; the cell's scheduling is ours.
    ActorCell* c = w.lifo.exchange(nullptr, std::memory_order_acquire);
    if (c == nullptr) return find_work(w);  // the watchdog took it
    if (++w.lifo_streak <= 32) return c;
    // A chain of hand-offs has run long enough: let the ring's actors have a turn.
    w.lifo_streak = 0;
    push_ready(w, c);
  } else {
    w.lifo_streak = 0;
  }
  if ((++w.tick & 63) == 0) {  // now and then the shared queue first, so it cannot starve
    if (ActorCell* c = impl_->injection.try_pop()) return c;
  }
  if (ActorCell* c = w.ring.pop()) return c;
  return impl_->injection.try_pop();
}

ActorCell* ActorSystem::steal(Worker& w) {
  const std::size_t n = workers_.size();
  const std::size_t start = static_cast<std::size_t>(w.rng.below(n));
  for (std::size_t k = 0; k < n; ++k) {
    Worker& victim = *workers_[(start + k) % n];
    if (&victim == &w) continue;
    if (ActorCell* c = victim.ring.pop()) {
      // Take up to half of what is left as well, so one steal balances a burst.
      for (std::uint64_t more = victim.ring.size_hint() / 2; more > 0; --more) {
        ActorCell* extra = victim.ring.pop();
        if (!extra) break;
        if (!w.ring.push(extra)) {
          impl_->injection.push(extra);
          break;
        }
      }
      return c;
    }
  }
  return impl_->injection.try_pop();
}

bool ActorSystem::work_visible() const {
  if (!impl_->injection.empty_hint()) return true;
  for (const auto& w : workers_)
    if (w->ring.size_hint() != 0) return true;
  return false;
}

void ActorSystem::park(Worker& w) {
  const std::uint64_t bit = std::uint64_t{1} << w.index;
  w.wake.store(0, std::memory_order_relaxed);
  impl_->sleepers.fetch_or(bit, std::memory_order_seq_cst);
  // seq_cst fence: pairs with notify_work's fence (see there).
  std::atomic_thread_fence(std::memory_order_seq_cst);
  if (work_visible() || impl_->stopping.load(std::memory_order_seq_cst)) {
    // Withdraw. If our bit is still set nobody claimed us: done.
    const std::uint64_t before = impl_->sleepers.fetch_and(~bit, std::memory_order_acq_rel);
    if ((before & bit) != 0) return;
    // A waker claimed us and counted us as searching; its wake store is on its way. Take it
    // here, in this park, and carry on as a woken searcher: a wake left for a later park
    // would be mistaken there for a new claim and undo the count twice.
  }
  // acquire: pairs with the waker's release store; then the work is visible to us.
  while (w.wake.load(std::memory_order_acquire) == 0) w.wake.wait(0, std::memory_order_acquire);
  if (impl_->stopping.load(std::memory_order_acquire)) {
    impl_->sleepers.fetch_and(~bit, std::memory_order_acq_rel);
    return;
  }
  // Woken by notify_work, which cleared our bit and counted us as searching.
  if (ActorCell* c = steal_or_local(w)) {
    found_while_searching(w, c);
  } else {
    impl_->searching.fetch_sub(1, std::memory_order_acq_rel);
  }
}

ActorCell* ActorSystem::steal_or_local(Worker& w) {
  const auto start = std::chrono::steady_clock::now();
  for (int round = 0; round < 64; ++round) {
    if (ActorCell* c = w.ring.pop()) return c;
    if (ActorCell* c = steal(w)) return c;
    if (round > 8) {
      std::this_thread::yield();
      // On a loaded machine a yield can hand the core over for a whole time slice, and 55 of
      // them kept an idle worker searching for tens of milliseconds. Past 100 us, park
      // instead (a stress test of 2,000 idle transitions took 1.9 s alone and over 120 s
      // beside two busy processes).
      if (std::chrono::steady_clock::now() - start > std::chrono::microseconds(100)) break;
    }
  }
  return nullptr;
}

void ActorSystem::found_while_searching(Worker& w, ActorCell* c) {
  // The last searcher to find work wakes another, so parallelism ramps up with the load.
  if (impl_->searching.fetch_sub(1, std::memory_order_acq_rel) == 1) notify_work();
  run_wall(w, c);
}

void ActorSystem::watchdog_loop() {
  // Like Go's sysmon: a hand-off parked in a worker's LIFO slot while that worker runs one
  // long handler would wait for the whole handler. Every 2 ms, a slot that is occupied by
  // the same actor while its worker started no new turn is moved to the shared queue, where
  // another worker (woken if needed) takes it. When every worker sleeps, so does this.
  const std::size_t n = workers_.size();
  const std::uint64_t all = n == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << n) - 1;
  std::vector<std::uint64_t> last_turns(n, 0);
  std::vector<ActorCell*> last_lifo(n, nullptr);
  while (!impl_->stopping.load(std::memory_order_acquire)) {
    // Every 2 ms while a worker is busy; every 50 ms while all sleep (20 wake-ups a second
    // of a few microseconds each: an idle system still uses ~0% CPU). Waking workers does
    // not notify the watchdog, so that the send path has no extra system call.
    const bool all_asleep = impl_->sleepers.load(std::memory_order_acquire) == all;
    std::unique_lock lock(impl_->watchdog_mutex);
    impl_->watchdog_cv.wait_for(lock, std::chrono::milliseconds(all_asleep ? 50 : 2),
                                [&] { return impl_->stopping.load(std::memory_order_acquire); });
    lock.unlock();
    for (std::size_t i = 0; i < n; ++i) {
      Worker& w = *workers_[i];
      ActorCell* c = w.lifo.load(std::memory_order_acquire);
      const std::uint64_t t = w.turns.load(std::memory_order_relaxed);
      if (c != nullptr && c == last_lifo[i] && t == last_turns[i]) {
        // acquire: we now hold the actor's scheduling token (see schedule_wall).
        if (ActorCell* taken = w.lifo.exchange(nullptr, std::memory_order_acquire)) {
          impl_->injection.push(taken);
          notify_work();
        }
        c = nullptr;
      }
      last_lifo[i] = c;
      last_turns[i] = t;
    }
  }
}

void ActorSystem::wall_loop(Worker& w) {
  detail::tl_worker = &w;
  while (!impl_->stopping.load(std::memory_order_relaxed)) {
    if (ActorCell* c = find_work(w)) {
      run_wall(w, c);
      continue;
    }
    if (spin_poll(w)) continue;  // set_idle_poll: the transport first, without yielding the core
    // Search a little before sleeping (other workers' rings, the injection queue).
    impl_->searching.fetch_add(1, std::memory_order_acq_rel);
    if (ActorCell* c = steal_or_local(w)) {
      found_while_searching(w, c);
      continue;
    }
    impl_->searching.fetch_sub(1, std::memory_order_acq_rel);
    park(w);
  }
  detail::tl_worker = nullptr;
}

void ActorSystem::set_idle_poll(std::function<bool()> poll, Duration spin) {
  std::lock_guard lock(impl_->idle_poll_mutex);
  Impl::IdlePoll* p = nullptr;
  if (poll && spin > Duration::zero()) {
    impl_->idle_polls.push_back(std::make_unique<Impl::IdlePoll>(Impl::IdlePoll{std::move(poll), spin.count()}));
    p = impl_->idle_polls.back().get();
  }
  impl_->idle_poll.store(p, std::memory_order_release);
}

bool ActorSystem::spin_poll(Worker& w) {
  // acquire: pairs with set_idle_poll's release; the function is complete.
  Impl::IdlePoll* p = impl_->idle_poll.load(std::memory_order_acquire);
  if (p == nullptr) return false;
  const auto until = std::chrono::steady_clock::now() + std::chrono::nanoseconds(p->spin_ns);
  for (std::uint32_t i = 0;; ++i) {
    p->poll();
    ActorCell* c = find_work(w);
    if (c == nullptr && (i & 15) == 15) c = steal(w);
    if (c != nullptr) {
      run_wall(w, c);
      return true;
    }
    if (impl_->stopping.load(std::memory_order_relaxed)) return false;
    if ((i & 15) == 15 && std::chrono::steady_clock::now() >= until) return false;
  }
}

void ActorSystem::run_wall(Worker& w, ActorCell* c) {
  // relaxed: a progress signal for the watchdog only (single writer).
  w.turns.store(w.turns.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  std::uint32_t processed = 0;
  int spins = 0;
  while (processed < config_.max_batch) {
    MailNode* n = nullptr;
    switch (c->mailbox.pop(n)) {
      case Mailbox::Pop::item:
        process(w, c, n);
        ++processed;
        continue;
      case Mailbox::Pop::empty:
        if (c->mailbox.try_mark_empty()) return;  // unscheduled; the next push reschedules
        continue;
      case Mailbox::Pop::busy:
        if (++spins > 64) break;  // a producer was preempted mid-push: come back later
        continue;
    }
    break;
  }
  push_ready(w, c);  // still scheduled: back of the queue, after the others (fairness)
}

// ---------------------------------------------------------------------------------------
// Processing one message (all modes).

void detail::reply_unit(Context& ctx) {
  if (ctx.is_request()) ctx.reply(Unit{});
}

void ActorSystem::process(Worker& w, ActorCell* c, MailNode* n) {
  if (c->lifecycle.load(std::memory_order_acquire) != Lifecycle::alive ||
      c->generation.load(std::memory_order_relaxed) != n->to.generation()) {
    dead_letter(n);
    return;
  }
  Context& ctx = w.ctx;
  ctx.cell_ = c;
  ctx.msg_ = n;
  ctx.self_ = n->to;
  ctx.replied_ = false;
  ctx.stop_requested_ = false;
  ctx.rng_calls_ = 0;
  w.delivered.inc();
  if (config_.count_by_type) w.types.add(n->meta);
  if (config_.mode != ClockMode::wall) w.add_trace(detail::delivery_hash(c, n));
  try {
    if (n->kind == MailKind::response || n->kind == MailKind::error_response) {
      complete_request(ctx, *n);
    } else if (n->meta->system) {
      handle_system(ctx, *n);
      detail::reply_unit(ctx);  // a runtime message sent as a request is answered too
    } else if (!c->vtable->dispatch(c->state, ctx, *n)) {
      w.unhandled.inc();
      SPDLOG_DEBUG("{}: {} does not handle {}", config_.name, c->vtable->name, n->meta->name);
      if (ctx.is_request()) {
        ctx.replied_ = true;
        send_error_reply(ctx, RuntimeErrc::request_failed, "message type not handled");
      }
    }
  } catch (const std::exception& e) {
    fail(w, ctx, e.what());
  } catch (...) {
    fail(w, ctx, "non-standard exception");
  }
  if (ctx.stop_requested_) finalize_stop(w, ctx);
  release_node(n);
  ctx.msg_ = nullptr;
  ctx.cell_ = nullptr;
}

void ActorSystem::fail(Worker& w, Context& ctx, std::string_view what) {
  w.failed.inc();
  spdlog::warn("{}: actor {} ({}) failed: {}", config_.name, ctx.self_.bits(),
               ctx.cell_->vtable->name, what);
  if (ctx.is_request()) {
    ctx.replied_ = true;
    send_error_reply(ctx, RuntimeErrc::request_failed, std::string(what));
  }
  ctx.stop_requested_ = true;
  ctx.stop_reason_ = ExitReason::error(std::string(what));
}

void ActorSystem::send_error_reply(Context& ctx, RuntimeErrc code, std::string what) {
  MailNode* e = make_node<RequestError>(RequestError{code, std::move(what)});
  e->to = ctx.msg_->from;
  e->from = ctx.self_;
  e->from_logical = ctx.self_logical();
  e->seq = ctx.next_seq();
  e->kind = MailKind::error_response;
  e->request_id = ctx.msg_->request_id;
  post(e, Duration::zero());
}

void ActorSystem::handle_system(Context& ctx, MailNode& n) {
  ActorCell* c = ctx.cell_;
  if (n.meta == meta_of<detail::InitMsg>()) {
    c->vtable->on_start(c->state, ctx);
  } else if (n.meta == meta_of<Stop>()) {
    ctx.stop(ExitReason{n.as<Stop>().kind, {}});
  } else if (n.meta == meta_of<detail::MonitorRequest>()) {
    c->ensure_extras().watchers.push_back(n.as<detail::MonitorRequest>().watcher);
  } else if (n.meta == meta_of<detail::DemonitorRequest>()) {
    if (c->extras) std::erase(c->extras->watchers, n.as<detail::DemonitorRequest>().watcher);
  } else if (n.meta == meta_of<detail::RequestTimeout>()) {
    const std::uint64_t id = n.as<detail::RequestTimeout>().request_id;
    MailNode* e = make_node<RequestError>(RequestError{RuntimeErrc::timeout, "request timed out"});
    e->kind = MailKind::error_response;
    e->request_id = id;
    complete_request(ctx, *e);
    release_node(e);
  }
}

void ActorSystem::complete_request(Context& ctx, MailNode& n) {
  detail::ActorExtras* x = ctx.cell_->extras;
  if (!x || n.request_id < x->first_request_id) return;  // already completed (or timed out)
  const std::uint64_t slot = n.request_id - x->first_request_id;
  if (slot >= x->requests.size() || x->requests[slot].done) return;
  auto fn = std::move(x->requests[slot].on_reply);
  x->requests[slot].done = true;
  if (x->requests[slot].timer != 0) impl_->timers.cancel(x->requests[slot].timer - 1);
  while (!x->requests.empty() && x->requests.front().done) {
    x->requests.pop_front();
    ++x->first_request_id;
  }
  fn(ctx, n);
}

void ActorSystem::finalize_stop(Worker& w, Context& ctx) {
  ActorCell* c = ctx.cell_;
  const ExitReason reason = ctx.stop_reason_;
  if (c->vtable->on_stop) {
    try {
      c->vtable->on_stop(c->state, ctx, reason);
    } catch (const std::exception& e) {
      spdlog::warn("{}: on_stop of {} threw: {}", config_.name, c->vtable->name, e.what());
    } catch (...) {
      spdlog::warn("{}: on_stop of {} threw", config_.name, c->vtable->name);
    }
  }
  if (c->extras) {
    try {
      for (ActorRef watcher : c->extras->watchers) ctx.send(watcher, Down{ctx.self_, reason});
    } catch (const std::exception& e) {
      spdlog::error("{}: could not tell the watchers of {}: {}", config_.name, c->vtable->name, e.what());
    }
    c->extras->watchers.clear();
    c->extras->requests.clear();
    if (config_.mode == ClockMode::virtual_) {
      // Mail for later stays registered and becomes a dead letter at its own delivery
      // time: dead-lettering it now would depend on which concurrent sends had landed.
      if (c->extras->future.empty()) {
        delete c->extras;
        c->extras = nullptr;
      }
    } else {
      for (MailNode* f : c->extras->future) dead_letter(f);
      delete c->extras;
      c->extras = nullptr;
    }
  }
  c->vtable->destroy(c->state);
  free_state(c->state, c->vtable->state_size, c->vtable->state_align);
  c->state = nullptr;
  c->vtable = nullptr;
  // Next generation first, then `free` (release): later senders and runs see both.
  const std::uint32_t next_gen = (c->generation.load(std::memory_order_relaxed) + 1) & ActorRef::generation_mask;
  c->generation.store(next_gen == 0 ? 1 : next_gen, std::memory_order_relaxed);
  c->lifecycle.store(Lifecycle::free, std::memory_order_release);
  // A slot is recycled only in wall and manual time, and never once its generation would
  // come round again (a stale reference could then reach a new actor): such a slot is
  // retired for good, 88 bytes per 4 million reuses. In virtual time no slot is reused:
  // stale mail may still be due in a later epoch, and reuse would make ActorRef values
  // depend on the order of stops and spawns across workers.
  (void)w;
  if (config_.mode != ClockMode::virtual_ && next_gen != 0) {
    std::lock_guard lock(impl_->spawn_mutex);
    impl_->free_slots.push_back(ctx.self_.index());
  }
  ctx.stop_requested_ = false;
  // acq_rel: the last decrement publishes everything to await_all_actors_done.
  if (impl_->alive.fetch_sub(1, std::memory_order_acq_rel) == 1) impl_->alive.notify_all();
}

// ---------------------------------------------------------------------------------------
// Virtual time: epochs, each processed in parallel when it is big enough, with a fork-join
// between the coordinator (the thread calling run()) and the helper threads.

void ActorSystem::register_due(ActorCell* c, std::int64_t t) {
  std::int64_t cur = c->next_due.load(std::memory_order_relaxed);
  while (t < cur) {
    // acq_rel: the lowering CAS is unique per (cell, lower time): only its winner records.
    if (c->next_due.compare_exchange_weak(cur, t, std::memory_order_acq_rel, std::memory_order_relaxed)) {
      Worker* w = detail::tl_worker;
      if (w && w->sys == this && impl_->running.load(std::memory_order_relaxed)) {
        w->due_buf.emplace_back(t, c);
      } else {
        std::lock_guard lock(impl_->external_mutex);
        impl_->external_due.emplace_back(t, c);
      }
      return;
    }
  }
}

void ActorSystem::merge_registrations() {
  Impl& im = *impl_;
  for (auto& w : workers_) {
    for (auto [t, c] : w->due_buf) im.calendar[t].push_back(c);
    w->due_buf.clear();
  }
  {
    std::lock_guard lock(im.external_mutex);
    for (auto [t, c] : im.external_due) im.calendar[t].push_back(c);
    im.external_due.clear();
    // Mail from outside the run: due after the epoch just finished, plus its delay.
    for (MailNode* n : im.external_mail) {
      const std::int64_t delay = std::max<std::int64_t>(n->time, config_.min_delay.count());
      n->time = im.epoch_time.load(std::memory_order_relaxed) + delay;
      ActorCell* c = im.find(n->to.index());
      c->mailbox.push(n);
      if (n->time < c->next_due.load(std::memory_order_relaxed)) {
        c->next_due.store(n->time, std::memory_order_relaxed);
        im.calendar[n->time].push_back(c);
      }
    }
    im.external_mail.clear();
  }
}

void ActorSystem::coordinate() noexcept {
  Impl& im = *impl_;
  merge_registrations();
  im.due.clear();
  if (im.group) {
    coordinate_group();
    return;
  }
  while (im.due.empty()) {
    if (im.calendar.empty()) {
      im.epoch_done = true;
      im.quiescent = true;
      return;
    }
    auto it = im.calendar.begin();
    if (Time{it->first} > im.run_until) {
      im.epoch_done = true;
      im.quiescent = false;
      return;
    }
    claim_front();
  }
  open_epoch(im.epoch_time.load(std::memory_order_relaxed));
}

void ActorSystem::claim_front() {
  Impl& im = *impl_;
  auto it = im.calendar.begin();
  const std::int64_t t = it->first;
  for (ActorCell* c : it->second) {
    std::int64_t expected = t;
    // Claim: a cell appears once per epoch even if registered several times.
    if (c->next_due.compare_exchange_strong(expected, INT64_MAX, std::memory_order_acq_rel)) im.due.push_back(c);
  }
  im.calendar.erase(it);
  im.epoch_time.store(t, std::memory_order_relaxed);
}

void ActorSystem::open_epoch(std::int64_t t) {
  Impl& im = *impl_;
  im.epoch_done = false;
  im.epoch_time.store(t, std::memory_order_relaxed);
  im.virtual_clock.advance_to(Time{t});
  im.epochs.fetch_add(1, std::memory_order_relaxed);
  ++im.run_epochs;
  im.due_next.store(0, std::memory_order_relaxed);
  im.due_chunk = std::max<std::size_t>(1, im.due.size() / (workers_.size() * 8));
}

void ActorSystem::coordinate_group() {
  Impl& im = *impl_;
  // The earliest time with live work: calendar entries whose cells were claimed or lowered
  // since are stale and would make the group stop at a time nobody has mail for.
  auto front = [&im]() -> std::int64_t {
    while (!im.calendar.empty()) {
      auto it = im.calendar.begin();
      for (ActorCell* c : it->second)
        if (c->next_due.load(std::memory_order_relaxed) == it->first) return it->first;
      im.calendar.erase(it);
    }
    return INT64_MAX;
  };
  // Inside the window of this run's last agreement nothing from another member can arrive
  // (everything they send is due `lookahead` later): run on without agreeing.
  const std::int64_t next = front();
  if (next < im.window_end && Time{next} <= im.run_until) {
    claim_front();
    open_epoch(next);
    return;
  }
  // The window reaches past this run and nothing local is left in the run: every member is in
  // the same position (the window and `until` are the same for all), so all return.
  if (Time{im.window_end} > im.run_until && Time{next} > im.run_until) {
    im.epoch_done = true;
    im.quiescent = false;
    return;
  }
  // acq_rel: the workers' min updates happened before the epoch's join.
  const std::int64_t proposal = std::min(next, im.remote_min.exchange(INT64_MAX, std::memory_order_acq_rel));
  // Asked again if a member is lost meanwhile: what it sent before it went is registered.
  const std::function<std::int64_t()> refresh = [&] {
    merge_registrations();
    return std::min({proposal, front(), im.remote_min.exchange(INT64_MAX, std::memory_order_acq_rel)});
  };
  const std::optional<std::int64_t> agreed = im.group->agree_next(proposal, refresh);
  im.epoch_done = true;
  im.quiescent = false;
  if (!agreed) {
    im.group_failed = true;
    return;
  }
  // Every envelope the others sent before their proposals has arrived (control messages
  // travel behind them): it is registered now, and none is earlier than the agreed time.
  merge_registrations();
  const std::int64_t t = *agreed;
  if (t == INT64_MAX) {
    im.quiescent = true;
    return;
  }
  im.window_end = t > INT64_MAX - im.lookahead ? INT64_MAX : t + im.lookahead;
  if (Time{t} > im.run_until) return;
  const std::int64_t local = front();
  if (local < t) {
    spdlog::critical("{}: lockstep broken: local mail at {} ns before the agreed epoch {} ns", config_.name, local, t);
    std::abort();
  }
  if (local == t) claim_front();
  open_epoch(t);  // possibly an empty epoch here: some other member has mail at t
}

void ActorSystem::join_group(ProcessGroup* group, Duration lookahead) {
  impl_->group = group;
  impl_->lookahead = std::max<std::int64_t>(0, lookahead.count());
  impl_->window_end = INT64_MIN;
}

void ActorSystem::virtual_work(Worker& w) {
  Impl& im = *impl_;
  const std::size_t n = im.due.size();
  for (;;) {
    // relaxed: the fork (epoch_seq release/acquire) orders the epoch setup before these.
    const std::size_t i = im.due_next.fetch_add(im.due_chunk, std::memory_order_relaxed);
    if (i >= n) return;
    const std::size_t end = std::min(n, i + im.due_chunk);
    const std::int64_t t = im.epoch_time.load(std::memory_order_relaxed);
    for (std::size_t j = i; j < end; ++j) run_virtual(w, im.due[j], t);
  }
}

void ActorSystem::run_virtual(Worker& w, ActorCell* c, std::int64_t t) {
  auto& batch = w.batch;
  batch.clear();
  detail::ActorExtras* x = c->extras;
  for (;;) {
    MailNode* n = nullptr;
    const Mailbox::Pop r = c->mailbox.pop(n);
    if (r == Mailbox::Pop::empty) break;
    if (r == Mailbox::Pop::busy) {
      // A producer is between its exchange and its link. The node before its node may be
      // mail due now, and Vyukov's queue cannot hand that one out until the link is made,
      // so wait: every push of this epoch completes in a few instructions.
      std::this_thread::yield();
      continue;
    }
    if (n->time <= t) {
      batch.push_back(n);
    } else {
      x = &c->ensure_extras();
      x->future.push_back(n);
      std::push_heap(x->future.begin(), x->future.end(), detail::mail_after);
    }
  }
  if (x) {
    while (!x->future.empty() && x->future.front()->time <= t) {
      std::pop_heap(x->future.begin(), x->future.end(), detail::mail_after);
      batch.push_back(x->future.back());
      x->future.pop_back();
    }
  }
  // The order of one actor's mail at one time depends only on senders, never on threads.
  std::sort(batch.begin(), batch.end(), detail::mail_before);
  for (MailNode* n : batch) process(w, c, n);
  batch.clear();
  if (c->extras && !c->extras->future.empty()) {
    register_due(c, c->extras->future.front()->time);  // alive or not: it must come due
  } else if (c->extras && c->lifecycle.load(std::memory_order_relaxed) != Lifecycle::alive) {
    delete c->extras;  // a dead cell's last future mail is gone
    c->extras = nullptr;
  }
}

void ActorSystem::virtual_helper_loop(Worker& w) {
  detail::tl_worker = &w;
  std::uint64_t seen = 0;
  for (;;) {
    // Spin briefly (consecutive big epochs come quickly), then sleep on the futex.
    std::uint64_t now = seen;
    for (int spin = 0; spin < 256; ++spin) {
      // acquire: pairs with the coordinator's release bump; the epoch setup is visible.
      now = impl_->epoch_seq.load(std::memory_order_acquire);
      if (now != seen) break;
    }
    if (now == seen) {
      impl_->epoch_seq.wait(seen, std::memory_order_acquire);
      now = impl_->epoch_seq.load(std::memory_order_acquire);
    }
    seen = now;
    if (impl_->stopping.load(std::memory_order_acquire)) break;
    virtual_work(w);
    // acq_rel: the release publishes this helper's sends and registrations to the
    // coordinator, which merges them after it sees the count reach zero.
    if (impl_->helpers_busy.fetch_sub(1, std::memory_order_acq_rel) == 1) impl_->helpers_busy.notify_one();
  }
  detail::tl_worker = nullptr;
}

RunSummary ActorSystem::run(Time until) {
  RunSummary summary;
  if (config_.mode != ClockMode::virtual_) {
    spdlog::error("{}: run() needs virtual time", config_.name);
    return summary;
  }
  Impl& im = *impl_;
  im.run_until = until;
  im.run_epochs = 0;
  // A window ends with its run: between runs the owner may send mail from outside (due at
  // once) that the last agreement did not know of.
  im.window_end = INT64_MIN;
  im.epoch_done = false;
  im.running.store(true, std::memory_order_relaxed);
  Worker& w0 = *workers_[0];
  Worker* saved = detail::tl_worker;
  detail::tl_worker = &w0;
  const auto helpers = static_cast<std::uint32_t>(workers_.size() - 1);
  for (;;) {
    coordinate();
    if (im.epoch_done) break;
    if (helpers == 0 || im.due.size() < config_.parallel_threshold) {
      virtual_work(w0);  // small epoch: waking the helpers would cost more than it saves
      continue;
    }
    im.helpers_busy.store(helpers, std::memory_order_relaxed);
    // release: the helpers see the epoch (due list, time, chunk) set up by coordinate().
    im.epoch_seq.fetch_add(1, std::memory_order_release);
    im.epoch_seq.notify_all();
    virtual_work(w0);
    // acquire: pairs with the helpers' decrements; their registrations are visible.
    for (std::uint32_t busy = im.helpers_busy.load(std::memory_order_acquire); busy != 0;
         busy = im.helpers_busy.load(std::memory_order_acquire)) {
      im.helpers_busy.wait(busy, std::memory_order_acquire);
    }
  }
  im.running.store(false, std::memory_order_relaxed);
  detail::tl_worker = saved;
  if (!im.quiescent && until != Time::max()) im.virtual_clock.advance_to(std::max(now(), until));
  summary.end_time = now();
  summary.epochs = im.run_epochs;
  summary.quiescent = im.quiescent;
  summary.group_failed = im.group_failed;
  return summary;
}

// ---------------------------------------------------------------------------------------
// Manual time (the deterministic fixture).

void ActorSystem::manual_deliver(std::size_t i) {
  if (config_.mode != ClockMode::manual || i >= manual_pending_.size()) return;
  MailNode* n = manual_pending_[i];
  manual_pending_.erase(manual_pending_.begin() + static_cast<std::ptrdiff_t>(i));
  Worker& w0 = *workers_[0];
  Worker* saved = detail::tl_worker;
  detail::tl_worker = &w0;
  ActorCell* c = impl_->find(n->to.index());
  if (c) {
    process(w0, c, n);
  } else {
    dead_letter(n);
  }
  detail::tl_worker = saved;
}

void ActorSystem::manual_advance(Duration d) {
  if (config_.mode != ClockMode::manual) return;
  impl_->manual_now += d.count();
  auto& timers = impl_->manual_timers;
  std::stable_sort(timers.begin(), timers.end(), [](const Impl::Timed& a, const Impl::Timed& b) {
    return a.due != b.due ? a.due < b.due : a.order < b.order;
  });
  std::size_t k = 0;
  while (k < timers.size() && timers[k].due <= impl_->manual_now) manual_pending_.push_back(timers[k++].node);
  timers.erase(timers.begin(), timers.begin() + static_cast<std::ptrdiff_t>(k));
}

// ---------------------------------------------------------------------------------------
// Waiting (wall time).

void ActorSystem::await_all_actors_done() {
  for (std::uint64_t a = impl_->alive.load(std::memory_order_acquire); a != 0;
       a = impl_->alive.load(std::memory_order_acquire)) {
    impl_->alive.wait(a, std::memory_order_acquire);
  }
}

bool ActorSystem::await_idle(Duration timeout) {
  if (config_.mode != ClockMode::wall) return true;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  const std::uint64_t all = workers_.size() == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << workers_.size()) - 1;
  int stable = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    const bool idle = impl_->sleepers.load(std::memory_order_acquire) == all &&
                      impl_->timers.pending() == 0 && !work_visible();
    // Twice in a row, a little apart: a worker between claiming and running is not idle.
    stable = idle ? stable + 1 : 0;
    if (stable >= 2) return true;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return false;
}

detail::ActorCell* ActorSystem::find_cell_for_inspection(ActorRef ref) const {
  if (ref.node() != config_.node) return nullptr;
  ActorCell* c = impl_->find(ref.index());
  if (!c || c->lifecycle.load(std::memory_order_acquire) != Lifecycle::alive ||
      c->generation.load(std::memory_order_relaxed) != ref.generation())
    return nullptr;
  return c;
}

// ---------------------------------------------------------------------------------------
// Envelopes: encoding for transports, validation and decoding on arrival.

void ActorSystem::add_route(NodeId node, std::shared_ptr<Transport> transport) {
  if (node > max_node_id) return;
  std::lock_guard lock(impl_->route_mutex);
  // release: senders that load the pointer see a constructed transport.
  impl_->routes[node].store(transport.get(), std::memory_order_release);
  impl_->route_owner.push_back(std::move(transport));
}

void ActorSystem::send_remote(MailNode* n, Duration delay) {
  Transport* t = impl_->routes[n->to.node()].load(std::memory_order_acquire);
  if (t == nullptr || n->meta->encode == nullptr) {
    if (t && !n->meta->encode)
      spdlog::warn("{}: {} cannot cross processes (no Codec)", config_.name, n->meta->name);
    dead_letter(n);
    return;
  }
  if (config_.mode == ClockMode::virtual_) {
    n->time = (now() + std::max(delay, config_.min_delay)).count();
    if (impl_->group) {
      if (n->time < now().count() + impl_->lookahead) {
        spdlog::critical("{}: {} to node {} is due {} ns after it is sent, less than the group's lookahead of {} ns",
                         config_.name, n->meta->name, n->to.node(), n->time - now().count(), impl_->lookahead);
        std::abort();
      }
      // relaxed: read by the coordinator after the epoch's join (which orders it).
      std::int64_t cur = impl_->remote_min.load(std::memory_order_relaxed);
      while (n->time < cur && !impl_->remote_min.compare_exchange_weak(cur, n->time, std::memory_order_relaxed)) {
      }
    }
  }
  thread_local std::vector<std::byte> buf(sizeof(EnvelopeHeader) + EnvelopeHeader::max_payload);
  ByteWriter payload(std::span<std::byte>(buf).subspan(sizeof(EnvelopeHeader)));
  if (!n->meta->encode(n->payload(), payload)) {
    spdlog::warn("{}: {} larger than an envelope allows", config_.name, n->meta->name);
    dead_letter(n);
    return;
  }
  EnvelopeHeader h;
  h.kind = static_cast<std::uint8_t>(n->kind);
  h.type_id = n->meta->id;
  h.payload_size = static_cast<std::uint32_t>(payload.size());
  h.to = n->to.bits();
  h.from = n->from.bits();
  h.from_logical = n->from_logical;
  h.seq = n->seq;
  h.time = n->time;
  h.request_id = n->request_id;
  std::memcpy(buf.data(), &h, sizeof h);
  if (t->send(n->to.node(), std::span<const std::byte>(buf).first(sizeof h + payload.size()))) {
    impl_->env_out.fetch_add(1, std::memory_order_relaxed);
    release_node(n);
  } else {
    dead_letter(n);
  }
}

std::expected<void, RuntimeErrc> ActorSystem::deliver_envelope(std::span<const std::byte> bytes) {
  auto reject = [&](std::string_view why) -> std::expected<void, RuntimeErrc> {
    impl_->env_rejected.fetch_add(1, std::memory_order_relaxed);
    SPDLOG_DEBUG("{}: envelope rejected: {}", config_.name, why);
    (void)why;
    return std::unexpected(RuntimeErrc::malformed_envelope);
  };
  if (bytes.size() < sizeof(EnvelopeHeader)) return reject("shorter than a header");
  EnvelopeHeader h;
  std::memcpy(&h, bytes.data(), sizeof h);
  if (h.magic != EnvelopeHeader::magic_value) return reject("bad magic");
  if (h.version != EnvelopeHeader::current_version) return reject("unsupported version");
  if (h.kind > static_cast<std::uint8_t>(MailKind::error_response)) return reject("bad kind");
  if (h.payload_size > EnvelopeHeader::max_payload || h.payload_size != bytes.size() - sizeof h)
    return reject("payload size does not match");
  const ActorRef to = ActorRef::from_bits(h.to);
  if (to.node() != config_.node) return reject("addressed to another node");
  if (to.index() == 0 || impl_->find(to.index()) == nullptr) return reject("destination out of range");
  const MessageMeta* meta = detail::TypeRegistry::get().find(h.type_id);
  if (meta == nullptr || meta->decode == nullptr) {
    impl_->env_rejected.fetch_add(1, std::memory_order_relaxed);
    return std::unexpected(RuntimeErrc::unknown_type);
  }
  if (meta->system && meta != meta_of<Stop>() && meta != meta_of<detail::MonitorRequest>() &&
      meta != meta_of<detail::DemonitorRequest>())
    return reject("internal message type from outside");
  if (config_.mode == ClockMode::virtual_ && h.time < now().count()) return reject("arrives in the past");
  MailNode* n = MessagePool::local().allocate(meta->size, meta->align);
  ByteReader r(bytes.subspan(sizeof h));
  if (!meta->decode(r, n->payload())) {
    MessagePool::release(n);
    return reject("payload does not decode");
  }
  n->meta = meta;
  n->to = to;
  n->from = ActorRef::from_bits(h.from);
  n->from_logical = h.from_logical;
  n->seq = h.seq;
  n->kind = static_cast<MailKind>(h.kind);
  n->request_id = h.request_id;
  impl_->env_in.fetch_add(1, std::memory_order_relaxed);
  if (config_.mode == ClockMode::virtual_) {
    // The sender chose the delivery time; it must not lie in this system's past.
    std::lock_guard lock(impl_->external_mutex);
    // In a process group the epochs are agreed, so the sender's time is exact here and
    // never in this system's past: register it as it is, even during a run.
    if (impl_->running.load(std::memory_order_relaxed) && impl_->group == nullptr) {
      n->time = std::max<std::int64_t>(h.time - impl_->epoch_time.load(std::memory_order_relaxed), 0);
      impl_->external_mail.push_back(n);
    } else {
      ActorCell* c = impl_->find(to.index());
      n->time = h.time;
      c->mailbox.push(n);
      impl_->external_due.emplace_back(n->time, c);
      std::int64_t cur = c->next_due.load(std::memory_order_relaxed);
      while (n->time < cur && !c->next_due.compare_exchange_weak(cur, n->time)) {
      }
    }
  } else {
    post(n, Duration::zero());
  }
  return {};
}

// ---------------------------------------------------------------------------------------
// Context.

std::uint64_t Context::self_logical() const { return cell_->logical_id; }
ActorRef Context::sender() const { return msg_ ? msg_->from : ActorRef{}; }
bool Context::is_request() const { return msg_ && msg_->kind == MailKind::request && !replied_; }
Time Context::now() const { return sys_->now(); }
std::uint64_t Context::next_seq() { return ++cell_->send_seq; }
void Context::stop(ExitReason reason) {
  stop_requested_ = true;
  stop_reason_ = std::move(reason);
}
void Context::monitor(ActorRef target) { send(target, detail::MonitorRequest{self_}); }
void Context::demonitor(ActorRef target) { send(target, detail::DemonitorRequest{self_}); }

SplitMix64 Context::rng() const {
  std::uint64_t s = detail::mix64(sys_->config_.seed ^ detail::mix64(cell_->logical_id));
  if (msg_) s = detail::mix64(s ^ msg_->from_logical ^ detail::mix64(msg_->seq ^ static_cast<std::uint64_t>(msg_->time)));
  s = detail::mix64(s ^ rng_calls_++);  // a new stream for each call in one handler
  return SplitMix64(s);
}

std::uint64_t Context::add_request(std::function<void(Context&, MailNode&)> on_reply) {
  detail::ActorExtras& x = cell_->ensure_extras();
  x.requests.push_back(detail::PendingRequest{std::move(on_reply), false, 0});
  return x.first_request_id + x.requests.size() - 1;
}

void Context::arm_request_timeout(std::uint64_t request_id, Duration d) {
  if (sys_->config_.mode != ClockMode::wall) {
    // Virtual and manual time: the timeout is a message; a late one finds the request done.
    schedule(d, detail::RequestTimeout{request_id});
    return;
  }
  MailNode* n = ActorSystem::make_node<detail::RequestTimeout>(detail::RequestTimeout{request_id});
  n->to = self_;
  n->from = self_;
  n->from_logical = self_logical();
  n->seq = next_seq();
  const std::uint64_t timer =
      sys_->impl_->timers.add(sys_->now() + d, n, [s = sys_](MailNode* due) { s->post(due, Duration::zero()); });
  detail::ActorExtras& x = cell_->ensure_extras();
  const std::uint64_t slot = request_id - x.first_request_id;
  if (slot < x.requests.size()) x.requests[slot].timer = timer + 1;  // 0 = none
}

// ---------------------------------------------------------------------------------------
// Loopback network.

class LoopbackNetwork::Link final : public Transport {
 public:
  explicit Link(LoopbackNetwork& net) : net_(net) {}
  bool send(NodeId node, std::span<const std::byte> envelope) override {
    ActorSystem* target = nullptr;
    {
      std::lock_guard lock(net_.mutex_);
      for (ActorSystem* m : net_.members_)
        if (m->node() == node) target = m;
    }
    if (!target) return false;
    // A copy, as a network makes: the receiver never sees the sender's buffer.
    std::vector<std::byte> copy(envelope.begin(), envelope.end());
    carried_.fetch_add(1, std::memory_order_relaxed);
    return target->deliver_envelope(copy).has_value();
  }
  std::atomic<std::uint64_t> carried_{0};

 private:
  LoopbackNetwork& net_;
};

void LoopbackNetwork::join(ActorSystem& sys) {
  std::lock_guard lock(mutex_);
  if (!link_) link_ = std::make_shared<Link>(*this);
  for (ActorSystem* m : members_) {
    m->add_route(sys.node(), link_);
    sys.add_route(m->node(), link_);
  }
  members_.push_back(&sys);
}

std::uint64_t LoopbackNetwork::carried() const {
  return link_ ? link_->carried_.load(std::memory_order_relaxed) : 0;
}

}  // namespace hac
