#pragma once
/// \file
/// A deterministic fixture for testing actors message by message, in the spirit of CAF's
/// test_coordinator fixture: nothing runs until the test says so, and each step checks
/// who sent what to whom.
///
///     hac::testing::Fixture fx;
///     auto cell = fx.spawn<CellActor>(...);
///     fx.sys.send(cell, Reserve{...});
///     fx.expect<Reserve>().to(cell);                 // the next message, delivered
///     fx.expect<Granted>().from(cell).to(robot).with([](const Granted& g) { ... });
///     fx.prepone<Reserve>().from(r2).to(cell);       // out of order: race r2 ahead
///     EXPECT_TRUE(fx.no_mail_left());
///
/// Checks report through GoogleTest (ADD_FAILURE) at the end of the expression.

#include <gtest/gtest.h>

#include <functional>
#include <optional>
#include <sstream>
#include <string>

#include "hac/runtime/actor_system.hpp"

namespace hac::testing {

/// Runs an ActorSystem in manual mode: one thread, the test's thread, one message a step.
class Fixture {
 public:
  explicit Fixture(std::uint64_t seed = 1)
      : sys(SystemConfig{.mode = ClockMode::manual, .workers = 1, .seed = seed, .name = "fixture"}) {}

  ActorSystem sys;

  /// Spawns and runs the actor's on_start (if any) at once; older mail stays pending.
  template <class S, class... Args>
  ActorRef spawn(Args&&... args) {
    ActorRef r = sys.spawn<S>(std::forward<Args>(args)...);
    auto pending = sys.manual_pending();
    for (std::size_t i = pending.size(); i-- > 0;) {
      if (pending[i]->to == r && is_init(*pending[i])) {
        sys.manual_deliver(i);
        break;
      }
    }
    return r;
  }

  /// Builder for one expectation; evaluated at the end of the full expression.
  template <class M>
  class Expect {
   public:
    enum class Mode { next, prepone, allow, disallow };
    Expect(Fixture& fx, Mode mode) : fx_(fx), mode_(mode) {}
    Expect(const Expect&) = delete;
    Expect& from(ActorRef r) {
      from_ = r;
      return *this;
    }
    Expect& to(ActorRef r) {
      to_ = r;
      return *this;
    }
    Expect& with(std::function<bool(const M&)> pred) {
      pred_ = std::move(pred);
      return *this;
    }
    /// Reads the message's payload into `out` when it is delivered.
    Expect& capture(M& out) {
      capture_ = &out;
      return *this;
    }
    ~Expect() noexcept(false) { fx_.evaluate(*this); }

   private:
    friend class Fixture;
    bool matches(const MailNode& n) const {
      if (n.meta != meta_of<M>()) return false;
      if (from_ && n.from != *from_) return false;
      if (to_ && n.to != *to_) return false;
      if (pred_ && !pred_(const_cast<MailNode&>(n).as<M>())) return false;
      return true;
    }
    std::string describe() const {
      std::ostringstream os;
      os << message_type_name<M>();
      if (from_) os << " from " << std::hex << from_->bits();
      if (to_) os << " to " << std::hex << to_->bits();
      if (pred_) os << " (with predicate)";
      return os.str();
    }
    Fixture& fx_;
    Mode mode_;
    std::optional<ActorRef> from_, to_;
    std::function<bool(const M&)> pred_;
    M* capture_ = nullptr;
  };

  /// The oldest pending message must match; it is delivered.
  template <class M>
  Expect<M> expect() {
    return Expect<M>(*this, Expect<M>::Mode::next);
  }
  /// The first pending message that matches, wherever it is, is delivered (races).
  template <class M>
  Expect<M> prepone() {
    return Expect<M>(*this, Expect<M>::Mode::prepone);
  }
  /// If the oldest pending message matches it is delivered; otherwise nothing happens.
  template <class M>
  Expect<M> allow() {
    return Expect<M>(*this, Expect<M>::Mode::allow);
  }
  /// No pending message matches.
  template <class M>
  Expect<M> disallow() {
    return Expect<M>(*this, Expect<M>::Mode::disallow);
  }

  /// Delivers every pending message (and what they cause) until none is left or
  /// `max_steps`; returns the number delivered.
  std::size_t run(std::size_t max_steps = 1'000'000) {
    std::size_t k = 0;
    while (k < max_steps && !sys.manual_pending().empty()) {
      sys.manual_deliver(0);
      ++k;
    }
    return k;
  }
  /// Moves the clock; timers now due become pending messages.
  void advance_time(Duration d) { sys.manual_advance(d); }

  bool no_mail_left() const { return sys.manual_pending().empty(); }
  std::size_t pending() const { return sys.manual_pending().size(); }
  /// Pending messages, oldest first, as "Type from -> to" lines (for failure messages).
  std::string dump() const {
    std::ostringstream os;
    for (const MailNode* n : sys.manual_pending())
      os << "  " << n->meta->name << " " << std::hex << n->from.bits() << " -> " << n->to.bits() << "\n";
    return os.str();
  }

  template <class S>
  S& state(ActorRef r) {
    S* s = sys.unsafe_state<S>(r);
    if (!s) throw std::logic_error("fixture: no live actor of that type");
    return *s;
  }

 private:
  static bool is_init(const MailNode& n) { return n.meta == meta_of<detail::InitMsg>(); }
  /// Start messages of actors spawned by actors run when they reach the head of the queue
  /// (they are the runtime's business, not the test's); order is otherwise kept.
  void deliver_init() {
    while (!sys.manual_pending().empty() && is_init(*sys.manual_pending().front())) sys.manual_deliver(0);
  }

  template <class M>
  void evaluate(Expect<M>& e) {
    deliver_init();
    auto pending = sys.manual_pending();
    using Mode = typename Expect<M>::Mode;
    std::optional<std::size_t> hit;
    if (e.mode_ == Mode::next || e.mode_ == Mode::allow) {
      if (!pending.empty() && e.matches(*pending[0])) hit = 0;
    } else {
      for (std::size_t i = 0; i < pending.size(); ++i)
        if (e.matches(*pending[i])) {
          hit = i;
          break;
        }
    }
    switch (e.mode_) {
      case Mode::next:
      case Mode::prepone:
        if (!hit) {
          ADD_FAILURE() << "expected " << e.describe() << ", pending:\n" << (pending.empty() ? std::string("  (none)\n") : dump());
          return;
        }
        break;
      case Mode::allow:
        if (!hit) return;
        break;
      case Mode::disallow:
        if (hit) ADD_FAILURE() << "did not expect " << e.describe() << ", pending:\n" << dump();
        return;
    }
    if (e.capture_) *e.capture_ = pending[*hit]->template as<M>();
    sys.manual_deliver(*hit);
  }
};

}  // namespace hac::testing
