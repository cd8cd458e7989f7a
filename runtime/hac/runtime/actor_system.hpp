#pragma once
/// \file
/// The actor system: spawn actors from plain state structs, send them messages, request
/// replies, run timers and monitors, in wall time or deterministic virtual time.
///
/// An actor is a struct that lists the messages it handles and has an `on` overload for
/// each; the handler may take the Context first, and may return a value, which becomes the
/// reply when the message was a request:
///
///     struct Counter {
///       using Handles = hac::Handles<Add, Get>;
///       int value = 0;
///       void on(const Add& a) { value += a.n; }
///       int on(hac::Context&, const Get&) { return value; }
///     };
///     hac::ActorSystem sys;
///     auto c = sys.spawn<Counter>();
///     sys.send(c, Add{2});
///
/// Optional hooks: `void on_start(hac::Context&)`, `void on_stop(hac::Context&, const
/// hac::ExitReason&)`. The design is explained in docs/design/runtime.md.

#include <atomic>
#include <concepts>
#include <condition_variable>
#include <cstdint>
#include <expected>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "hac/runtime/actor_id.hpp"
#include "hac/runtime/detail/actor_cell.hpp"
#include "hac/runtime/errors.hpp"
#include "hac/runtime/message.hpp"
#include "hac/runtime/process_group.hpp"
#include "hac/runtime/message_pool.hpp"
#include "hac/runtime/time.hpp"

namespace hac {

class ActorSystem;
class Transport;

/// The list of message types an actor handles: `using Handles = hac::Handles<A, B>;`.
template <class... Ms>
struct Handles {};

/// Asks an actor to stop after the messages queued before this one.
struct Stop {
  static constexpr bool hac_runtime_message = true;
  ExitReason::Kind kind = ExitReason::Kind::normal;
};

namespace detail {
struct Worker;
struct InitMsg {
  static constexpr bool hac_runtime_message = true;
};
struct MonitorRequest {
  static constexpr bool hac_runtime_message = true;
  ActorRef watcher;
};
struct DemonitorRequest {
  static constexpr bool hac_runtime_message = true;
  ActorRef watcher;
};
struct RequestTimeout {
  static constexpr bool hac_runtime_message = true;
  std::uint64_t request_id;
};
template <class S>
struct VTableFor;
}  // namespace detail

/// A small, fast deterministic generator (splitmix64, Steele, Lea and Flood 2014, as in
/// Vigna's reference code). Same seed, same sequence, on every platform, unlike the standard
/// distributions. Neighbouring seeds (1, 2, 3...) give unrelated streams.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    // mix64 adds the golden gamma itself: the k-th output is the finaliser of seed + k * gamma.
    const std::uint64_t x = state_;
    state_ += 0x9E3779B97F4A7C15ull;
    return detail::mix64(x);
  }
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform integer in [0, n), n > 0.
  std::uint64_t below(std::uint64_t n) {
    __extension__ using U128 = unsigned __int128;
    return static_cast<std::uint64_t>((static_cast<U128>(next()) * n) >> 64);
  }

 private:
  std::uint64_t state_;
};

template <class M>
class RequestBuilder;

/// What a handler sees of the runtime while it runs. One per worker; valid only during the
/// handler call. Thread contract: owner-only (the worker running the handler).
class Context {
 public:
  /// This actor.
  ActorRef self() const { return self_; }
  /// This actor's logical id: the same at any worker or process count.
  std::uint64_t self_logical() const;
  /// The sender of the message being handled (invalid for messages from outside actors).
  ActorRef sender() const;
  /// True if the current message is a request that has not been replied to yet.
  bool is_request() const;
  /// Current time (virtual or wall, by the system's clock mode).
  Time now() const;
  ActorSystem& system() const { return *sys_; }

  /// Sends `m` to `to`. Never blocks; a message to a stopped actor is a counted dead letter.
  template <class M>
  void send(ActorRef to, M&& m);
  /// Sends `m` to `to` after `delay`.
  template <class M>
  void send_after(Duration delay, ActorRef to, M&& m);
  /// A self-addressed timer: delivers `m` to this actor after `delay`.
  template <class M>
  void schedule(Duration delay, M&& m) {
    send_after(delay, self_, std::forward<M>(m));
  }
  /// Sends `m` as a request; attach the reply handler with `.then(...)`, which sends it.
  template <class M>
  [[nodiscard]] RequestBuilder<std::remove_cvref_t<M>> request(ActorRef to, M&& m);
  /// Replies to the current request now (instead of returning a value from the handler).
  template <class R>
  void reply(R&& r);

  /// Spawns a child actor; its logical id derives from this actor's.
  template <class S, class... Args>
  ActorRef spawn(Args&&... args);
  /// The watcher (this actor) receives hac::Down when `target` stops, or at once if it is
  /// already gone (reason kind `unknown`).
  void monitor(ActorRef target);
  void demonitor(ActorRef target);
  /// Stops this actor after the current handler returns.
  void stop(ExitReason reason = {});

  /// A generator seeded from (system seed, this actor, this message, the number of earlier
  /// calls in this handler): deterministic in virtual time whatever the worker count.
  SplitMix64 rng() const;

 private:
  friend class ActorSystem;
  friend struct detail::Worker;
  template <class M>
  friend class RequestBuilder;

  std::uint64_t next_seq();
  std::uint64_t add_request(std::function<void(Context&, MailNode&)> on_reply);
  void arm_request_timeout(std::uint64_t request_id, Duration d);

  ActorSystem* sys_ = nullptr;
  detail::Worker* worker_ = nullptr;
  detail::ActorCell* cell_ = nullptr;
  MailNode* msg_ = nullptr;
  ActorRef self_;
  bool replied_ = false;
  bool stop_requested_ = false;
  mutable std::uint32_t rng_calls_ = 0;  ///< rng() calls in this handler
  ExitReason stop_reason_;
};

/// Settings of one ActorSystem.
struct SystemConfig {
  ClockMode mode = ClockMode::wall;
  /// Worker threads; 0 = hardware threads. Virtual mode: the thread calling run() is one.
  unsigned workers = 0;
  /// This system's node id (unique among the processes of one fleet), 1..1023.
  NodeId node = 1;
  /// Seeds Context::rng() (and nothing else).
  std::uint64_t seed = 1;
  /// Messages an actor handles per turn before other actors get the worker (fairness).
  std::uint32_t max_batch = 64;
  /// Virtual time: minimum delivery delay (the lookahead that lets epochs run in parallel).
  Duration min_delay = std::chrono::microseconds(1);
  /// Virtual time: epochs with fewer due actors run on the calling thread alone.
  std::uint32_t parallel_threshold = 64;
  /// Log name of this system.
  std::string name = "hac";
  /// Count deliveries per message type (SystemStats::by_type); a few ns per message.
  bool count_by_type = false;
};

/// Deliveries of one message type.
struct TypeStats {
  std::string_view name;
  std::uint64_t count = 0;
  std::uint64_t payload_bytes = 0;  ///< sizeof the payload type, summed
};

/// Counters of one system (sums over workers; approximate while running).
struct SystemStats {
  std::uint64_t delivered = 0;        ///< messages handed to a handler
  std::uint64_t dead_letters = 0;     ///< messages whose receiver was gone
  std::uint64_t stale_timers = 0;     ///< an actor's own timers that fired after it stopped
  std::uint64_t unhandled = 0;        ///< messages whose type the receiver does not handle
  std::uint64_t actors_spawned = 0;
  std::uint64_t actors_alive = 0;
  std::uint64_t actors_failed = 0;    ///< stopped by an exception
  std::uint64_t envelopes_in = 0;     ///< accepted from transports
  std::uint64_t envelopes_out = 0;    ///< handed to transports
  std::uint64_t envelopes_rejected = 0;
  std::uint64_t epochs = 0;           ///< virtual time
  std::vector<TypeStats> by_type;     ///< with SystemConfig::count_by_type, by name
};

/// Result of ActorSystem::run() in virtual time.
struct RunSummary {
  Time end_time{};          ///< virtual time when the run returned
  std::uint64_t epochs = 0; ///< distinct delivery times processed
  bool quiescent = false;   ///< true if no mail is left at all
  bool group_failed = false;  ///< a member of the process group broke (ProcessGroup::error())
};

/// Spawn options for the rare cases that need them.
struct SpawnOptions {
  /// An explicit logical id (for example a robot number), so that the id is the same in
  /// every process layout. 0 = derive from the spawner.
  std::uint64_t logical_id = 0;
};

/// One actor system per node. Thread contract: spawn, send, stop and request are
/// thread-safe; run() (virtual) and the fixture calls (manual) are owner-only.
class ActorSystem {
 public:
  explicit ActorSystem(SystemConfig config = {});
  ~ActorSystem();
  ActorSystem(const ActorSystem&) = delete;
  ActorSystem& operator=(const ActorSystem&) = delete;

  const SystemConfig& config() const { return config_; }
  NodeId node() const { return config_.node; }
  ClockMode mode() const { return config_.mode; }
  unsigned worker_count() const { return static_cast<unsigned>(workers_.size()); }

  /// Spawns an actor whose state is `S{args...}`.
  template <class S, class... Args>
  ActorRef spawn(Args&&... args) {
    return spawn_with<S>(SpawnOptions{}, std::forward<Args>(args)...);
  }
  template <class S, class... Args>
  ActorRef spawn_with(const SpawnOptions& opt, Args&&... args);

  /// Sends from outside any actor (the sender is invalid).
  template <class M>
  void send(ActorRef to, M&& m) {
    send_after(Duration::zero(), to, std::forward<M>(m));
  }
  template <class M>
  void send_after(Duration delay, ActorRef to, M&& m);
  /// Asks `target` to stop after the mail queued before this request.
  void stop(ActorRef target) { send(target, Stop{}); }

  /// Wall time only: sends a request from outside and blocks for the reply of type R.
  template <class R, class M>
  std::expected<R, RequestError> request(ActorRef to, M&& m, Duration timeout);

  /// Wall time: blocks until no actor is alive.
  void await_all_actors_done();
  /// Wall time: blocks until no actor is running or scheduled and no timer is pending, or
  /// until `timeout`; returns true if idle was reached.
  bool await_idle(Duration timeout = std::chrono::hours(24));

  /// Virtual time: processes epochs until no mail is left or the next delivery is later
  /// than `until`. Owner-only; not reentrant.
  RunSummary run(Time until = Time::max());
  /// Virtual time: runs in lockstep with the other members of `group` (one system per
  /// process): epoch times are agreed with them (see process_group.hpp). With a
  /// `lookahead` L, every message to another member must be due at least L after it is sent
  /// (a program error, and the process aborts, if not); then after an agreement on time t
  /// each member runs its epochs before t + L without agreeing again. Owner-only, before the
  /// first run(); `group` must outlive the runs. Null leaves the group.
  void join_group(ProcessGroup* group, Duration lookahead = Duration::zero());

  /// Wall time: a worker that runs out of work calls `poll` again and again for up to
  /// `spin` before it sleeps, and runs what it delivers at once on the same thread. For a
  /// transport whose latency matters more than a busy core while traffic flows (the
  /// shared-memory one: ShmOptions::worker_spin): a message that arrives while a worker
  /// spins costs no wake-up. `poll` returns true if it delivered anything; it may be called
  /// by several workers at once. Thread-safe; an empty `poll` or zero `spin` turns it off.
  /// What `poll` uses must outlive the system or the next call of this.
  void set_idle_poll(std::function<bool()> poll, Duration spin);

  /// Current time of this system's clock.
  Time now() const;
  /// Counters (see SystemStats).
  SystemStats stats() const;
  /// Virtual and manual time: an order-independent sum of one hash per delivery (receiver,
  /// time, sender, sequence, type, payload). Equal traces give equal hashes.
  std::uint64_t trace_hash() const;

  /// Routes messages for actors on `node` through `transport`.
  void add_route(NodeId node, std::shared_ptr<Transport> transport);
  /// Accepts one envelope from a transport: validates it, then delivers it. Thread-safe.
  std::expected<void, RuntimeErrc> deliver_envelope(std::span<const std::byte> envelope);

  /// Manual mode (the deterministic fixture): the messages sent and not yet delivered.
  std::span<MailNode* const> manual_pending() const { return manual_pending_; }
  /// Manual mode: delivers pending message `i` on the calling thread.
  void manual_deliver(std::size_t i);
  /// Manual mode: advances the clock, moving due timers into the pending list.
  void manual_advance(Duration d);

  /// Unsafe inspection for tests and tools: the state of a live local actor, or null. Only
  /// while no worker may run it (between virtual runs, manual mode, or after it is idle).
  template <class S>
  S* unsafe_state(ActorRef ref);

  /// Registers a message type for decoding envelopes (done automatically for the types
  /// an actor handles and for reply types). Thread-safe.
  static void register_type(const MessageMeta* meta);

 private:
  friend class Context;
  friend struct detail::Worker;
  template <class M>
  friend class RequestBuilder;
  template <class S>
  friend struct detail::VTableFor;

  struct Impl;

  template <class T, class M>
  static MailNode* make_node(M&& m);
  /// Routes a filled node: local mailbox, timer, or transport. Consumes the node.
  void post(MailNode* node, Duration delay);
  /// A slot and state storage taken for an actor under construction.
  struct Reservation {
    detail::ActorCell* cell;
    std::uint32_t index;
    void* state;
  };
  Reservation reserve_actor(const detail::ActorVTable* vt);
  void unreserve_actor(const Reservation& r, const detail::ActorVTable* vt) noexcept;
  ActorRef publish_actor(const Reservation& r, const detail::ActorVTable* vt, std::uint64_t logical);
  void* alloc_state_locked(std::size_t size, std::size_t align);
  void free_state(void* p, std::size_t size, std::size_t align) noexcept;
  /// The sequence number of mail sent from outside any actor. In virtual time, to a local
  /// actor: counted per receiver, so it does not depend on what else this process runs (a
  /// fleet split over processes sends each robot the same numbers).
  std::uint64_t external_seq(ActorRef to);
  std::uint64_t external_spawn_logical();

  // Delivery (actor_system.cpp).
  void send_remote(MailNode* n, Duration delay);
  void dead_letter(MailNode* n);
  void process(detail::Worker& w, detail::ActorCell* c, MailNode* n);
  void fail(detail::Worker& w, Context& ctx, std::string_view what);
  void send_error_reply(Context& ctx, RuntimeErrc code, std::string what);
  void handle_system(Context& ctx, MailNode& n);
  void complete_request(Context& ctx, MailNode& n);
  void finalize_stop(detail::Worker& w, Context& ctx);
  detail::ActorCell* find_cell_for_inspection(ActorRef ref) const;
  // Wall-time scheduling.
  void schedule_wall(detail::ActorCell* c);
  void push_ready(detail::Worker& w, detail::ActorCell* c);
  void notify_work();
  detail::ActorCell* find_work(detail::Worker& w);
  detail::ActorCell* steal(detail::Worker& w);
  detail::ActorCell* steal_or_local(detail::Worker& w);
  void found_while_searching(detail::Worker& w, detail::ActorCell* c);
  bool work_visible() const;
  void park(detail::Worker& w);
  void wall_loop(detail::Worker& w);
  /// set_idle_poll: true if it found work (and ran it).
  bool spin_poll(detail::Worker& w);
  void watchdog_loop();
  void run_wall(detail::Worker& w, detail::ActorCell* c);
  // Virtual time.
  void register_due(detail::ActorCell* c, std::int64_t t);
  void coordinate() noexcept;
  void merge_registrations();
  void coordinate_group();
  /// Claims the cells of the calendar's earliest entry (a cell once) for the next epoch.
  void claim_front();
  /// Starts the epoch at `t`: clock, counters, the workers' share of the due list.
  void open_epoch(std::int64_t t);
  void virtual_work(detail::Worker& w);
  void run_virtual(detail::Worker& w, detail::ActorCell* c, std::int64_t t);
  void virtual_helper_loop(detail::Worker& w);

  SystemConfig config_;
  std::unique_ptr<Impl> impl_;
  std::vector<std::unique_ptr<detail::Worker>> workers_;
  std::vector<MailNode*> manual_pending_;
};

// ---------------------------------------------------------------------------------------
// Typed dispatch: compile-time handler lookup over S::Handles.

namespace detail {

template <class S, class M>
concept HandlesWithContext = requires(S& s, Context& c, M& m) { s.on(c, m); };
template <class S, class M>
concept HandlesPlain = requires(S& s, M& m) { s.on(m); };

void reply_unit(Context& ctx);

template <class S, class M>
void invoke_handler(S& s, Context& ctx, MailNode& node) {
  M& m = node.as<M>();
  if constexpr (HandlesWithContext<S, M>) {
    using R = decltype(s.on(ctx, m));
    if constexpr (std::is_void_v<R>) {
      s.on(ctx, m);
      reply_unit(ctx);
    } else {
      ctx.reply(s.on(ctx, m));
    }
  } else {
    static_assert(HandlesPlain<S, M>, "S lists M in Handles but has no on(M) / on(Context&, M)");
    using R = decltype(s.on(m));
    if constexpr (std::is_void_v<R>) {
      s.on(m);
      reply_unit(ctx);
    } else {
      ctx.reply(s.on(m));
    }
  }
}

template <class S, class... Ms>
bool dispatch_over(S& s, Context& ctx, MailNode& node, Handles<Ms...>*) {
  [[maybe_unused]] const MessageMeta* meta = node.meta;
  return ((meta == meta_of<Ms>() ? (invoke_handler<S, Ms>(s, ctx, node), true) : false) || ...);
}

template <class... Ms>
void register_all(Handles<Ms...>*);

template <class S>
struct VTableFor {
  static_assert(requires { typename S::Handles; }, "an actor state needs `using Handles = ...`");
  static bool dispatch(void* p, Context& ctx, MailNode& node) {
    return dispatch_over(*static_cast<S*>(p), ctx, node, static_cast<typename S::Handles*>(nullptr));
  }
  static void on_start(void* p, Context& ctx) { static_cast<S*>(p)->on_start(ctx); }
  static void on_stop(void* p, Context& ctx, const ExitReason& r) { static_cast<S*>(p)->on_stop(ctx, r); }
  static void destroy(void* p) noexcept { static_cast<S*>(p)->~S(); }
  static void register_types() {
    // Once per type and process (thread-safe static initialisation).
    [[maybe_unused]] static const bool once =
        (register_all(static_cast<typename S::Handles*>(nullptr)), true);
  }

  static constexpr ActorVTable make() {
    ActorVTable vt{&dispatch, nullptr, nullptr, &destroy, &register_types,
                   static_cast<std::uint32_t>(sizeof(S)), static_cast<std::uint32_t>(alignof(S)),
                   message_type_name<S>()};
    if constexpr (requires(S& s, Context& c) { s.on_start(c); }) vt.on_start = &on_start;
    if constexpr (requires(S& s, Context& c, const ExitReason& r) { s.on_stop(c, r); })
      vt.on_stop = &on_stop;
    return vt;
  }
  static constexpr ActorVTable table = make();
};

template <class... Ms>
void register_all(Handles<Ms...>*) {
  (ActorSystem::register_type(meta_of<Ms>()), ...);
}

}  // namespace detail

// ---------------------------------------------------------------------------------------
// Requests.

/// Builds a request; `.then(on_reply)` or `.then(on_reply, on_error)` sends it. `on_reply`
/// takes `(Context&, R&)` or `(R&)`; `on_error` takes `(Context&, const RequestError&)`.
template <class M>
class [[nodiscard]] RequestBuilder {
 public:
  RequestBuilder(Context& ctx, ActorRef to, M m) : ctx_(ctx), to_(to), msg_(std::move(m)) {}

  /// Fails the request with RuntimeErrc::timeout if no reply arrives within `d`.
  RequestBuilder& timeout(Duration d) {
    timeout_ = d;
    return *this;
  }

  template <class F>
  void then(F on_reply) {
    then(std::move(on_reply), [](Context&, const RequestError&) {});
  }

  template <class F, class E>
  void then(F on_reply, E on_error);

 private:
  Context& ctx_;
  ActorRef to_;
  M msg_;
  std::optional<Duration> timeout_;
};

namespace detail {
template <class F>
struct reply_arg;
template <class C, class R, class A>
struct reply_arg<R (C::*)(Context&, A) const> {
  using type = std::remove_cvref_t<A>;
  static constexpr bool with_context = true;
};
template <class C, class R, class A>
struct reply_arg<R (C::*)(A) const> {
  using type = std::remove_cvref_t<A>;
  static constexpr bool with_context = false;
};
template <class C, class R, class A>
struct reply_arg<R (C::*)(Context&, A)> : reply_arg<R (C::*)(Context&, A) const> {};
template <class C, class R, class A>
struct reply_arg<R (C::*)(A)> : reply_arg<R (C::*)(A) const> {};
template <class F>
using reply_traits = reply_arg<decltype(&F::operator())>;
}  // namespace detail

// ---------------------------------------------------------------------------------------
// Template definitions.

template <class T, class M>
MailNode* ActorSystem::make_node(M&& m) {
  static_assert(alignof(T) <= 64, "message types may be aligned to at most 64 bytes");
  MailNode* node = MessagePool::local().allocate(sizeof(T), alignof(T));
  try {
    new (node->payload()) T(std::forward<M>(m));
  } catch (...) {
    MessagePool::release(node);
    throw;
  }
  node->meta = meta_of<T>();
  return node;
}

template <class S, class... Args>
ActorRef ActorSystem::spawn_with(const SpawnOptions& opt, Args&&... args) {
  const detail::ActorVTable* vt = &detail::VTableFor<S>::table;
  const Reservation r = reserve_actor(vt);
  try {
    // A state is often built from its first few fields, the rest keeping their defaults.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
    new (r.state) S(std::forward<Args>(args)...);
#pragma GCC diagnostic pop
  } catch (...) {
    unreserve_actor(r, vt);
    throw;
  }
  const std::uint64_t logical = opt.logical_id ? opt.logical_id : external_spawn_logical();
  return publish_actor(r, vt, logical);
}

template <class M>
void ActorSystem::send_after(Duration delay, ActorRef to, M&& m) {
  using T = std::remove_cvref_t<M>;
  MailNode* node = make_node<T>(std::forward<M>(m));
  node->to = to;
  node->from_logical = 0;
  node->seq = external_seq(to);
  post(node, delay);
}

template <class M>
void Context::send(ActorRef to, M&& m) {
  send_after(Duration::zero(), to, std::forward<M>(m));
}

template <class M>
void Context::send_after(Duration delay, ActorRef to, M&& m) {
  using T = std::remove_cvref_t<M>;
  MailNode* node = ActorSystem::make_node<T>(std::forward<M>(m));
  node->to = to;
  node->from = self_;
  node->from_logical = self_logical();
  node->seq = next_seq();
  sys_->post(node, delay);
}

template <class M>
RequestBuilder<std::remove_cvref_t<M>> Context::request(ActorRef to, M&& m) {
  return RequestBuilder<std::remove_cvref_t<M>>(*this, to, std::forward<M>(m));
}

template <class R>
void Context::reply(R&& r) {
  if (!is_request()) return;  // plain message: a handler's return value is discarded
  using T = std::remove_cvref_t<R>;
  MailNode* node = ActorSystem::make_node<T>(std::forward<R>(r));
  node->to = msg_->from;
  node->from = self_;
  node->from_logical = self_logical();
  node->seq = next_seq();
  node->kind = MailKind::response;
  node->request_id = msg_->request_id;
  replied_ = true;
  [[maybe_unused]] static const bool registered = (ActorSystem::register_type(meta_of<T>()), true);
  sys_->post(node, Duration::zero());
}

template <class S, class... Args>
ActorRef Context::spawn(Args&&... args) {
  return sys_->spawn_with<S>(SpawnOptions{detail::child_logical_id(self_logical(), next_seq())},
                             std::forward<Args>(args)...);
}

template <class M>
template <class F, class E>
void RequestBuilder<M>::then(F on_reply, E on_error) {
  using Traits = detail::reply_traits<F>;
  using R = typename Traits::type;
  [[maybe_unused]] static const bool registered = (ActorSystem::register_type(meta_of<R>()), true);
  // The message first: if building it throws, no continuation is left waiting.
  MailNode* request = ActorSystem::make_node<M>(std::move(msg_));
  auto fn = [f = std::move(on_reply), e = std::move(on_error)](Context& ctx, MailNode& node) mutable {
    if (node.kind == MailKind::response && node.meta == meta_of<R>()) {
      if constexpr (Traits::with_context) {
        f(ctx, node.as<R>());
      } else {
        f(node.as<R>());
      }
    } else if (node.kind == MailKind::error_response && node.meta == meta_of<RequestError>()) {
      e(ctx, node.as<RequestError>());
    } else {
      e(ctx, RequestError{RuntimeErrc::request_failed, "reply of an unexpected type"});
    }
  };
  std::uint64_t id = 0;
  try {
    id = ctx_.add_request(std::move(fn));
  } catch (...) {
    request->destroy_payload();
    MessagePool::release(request);
    throw;
  }
  request->to = to_;
  request->from = ctx_.self_;
  request->from_logical = ctx_.self_logical();
  request->seq = ctx_.next_seq();
  request->kind = MailKind::request;
  request->request_id = id;
  ctx_.sys_->post(request, Duration::zero());
  if (timeout_) ctx_.arm_request_timeout(id, *timeout_);
}

namespace detail {
/// The actor behind ActorSystem::request: sends one request, fulfils a promise, stops.
template <class R, class M>
struct RequestProxy {
  using Result = std::expected<R, RequestError>;
  using Handles = hac::Handles<>;
  ActorRef to;
  M msg;
  Duration timeout;
  std::shared_ptr<std::promise<Result>> promise;
  void on_start(Context& ctx) {
    ctx.request(to, std::move(msg))
        .timeout(timeout)
        .then(
            [this](Context& c, R& r) {
              promise->set_value(Result(std::move(r)));
              c.stop();
            },
            [this](Context& c, const RequestError& e) {
              promise->set_value(Result(std::unexpected(e)));
              c.stop();
            });
  }
};
}  // namespace detail

template <class R, class M>
std::expected<R, RequestError> ActorSystem::request(ActorRef to, M&& m, Duration timeout) {
  using Result = std::expected<R, RequestError>;
  if (config_.mode != ClockMode::wall)
    return Result(std::unexpected(RequestError{RuntimeErrc::wrong_mode, "blocking request needs wall time"}));
  auto promise = std::make_shared<std::promise<Result>>();
  auto future = promise->get_future();
  spawn<detail::RequestProxy<R, std::remove_cvref_t<M>>>(to, std::forward<M>(m), timeout, promise);
  return future.get();
}

template <class S>
S* ActorSystem::unsafe_state(ActorRef ref) {
  detail::ActorCell* cell = find_cell_for_inspection(ref);
  if (!cell || cell->vtable != &detail::VTableFor<S>::table) return nullptr;
  return static_cast<S*>(cell->state);
}

}  // namespace hac
