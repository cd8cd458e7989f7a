#pragma once
/// \file
/// The actor mailbox: Vyukov's intrusive multi-producer single-consumer queue, with Pony's
/// tag on the head pointer that marks the mailbox "empty and not scheduled", so the one
/// push that finds it empty learns that it must schedule the actor, exactly once.
///
/// D. Vyukov, "Intrusive MPSC node-based queue" (1024cores.net, 2010); S. Clebsch et al.,
/// "Deny capabilities for safe, fast actors" (Pony runtime, messageq.c). One atomic
/// exchange per push, no read-modify-write on the consumer's fast path, no locks.

#include <atomic>
#include <cstdint>

#include "hac/runtime/message.hpp"

namespace hac {

class Mailbox {
 public:
  /// Result of a pop attempt.
  enum class Pop : std::uint8_t {
    item,  ///< a node was returned
    empty, ///< nothing queued
    busy,  ///< a producer is between its exchange and its link: retry shortly. The node
           ///< queued just before that producer's is withheld too until the link is made.
  };

  /// A new mailbox is empty and marked unscheduled: the first push schedules the actor.
  Mailbox() : head_(tagged(&stub_)), tail_(&stub_) {}
  Mailbox(const Mailbox&) = delete;
  Mailbox& operator=(const Mailbox&) = delete;

  /// Appends `node`. Thread-safe (any number of producers), wait-free. Returns true when the
  /// mailbox was marked empty and unscheduled: the caller must then schedule the actor.
  bool push(MailNode* node) noexcept {
    node->next.store(nullptr, std::memory_order_relaxed);  // published by the release below
    // acq_rel: release publishes the node's contents and its null link to whoever follows;
    // acquire orders our write to prev->next after the previous producer's initialisation
    // of prev (and, when prev is tagged, after the consumer's last turn: see try_mark_empty).
    const std::uintptr_t prev_bits =
        head_.exchange(reinterpret_cast<std::uintptr_t>(static_cast<MailLink*>(node)),
                       std::memory_order_acq_rel);
    MailLink* prev = untag(prev_bits);
    // release: the consumer's acquire load of prev->next then sees the whole node.
    prev->next.store(node, std::memory_order_release);
    return (prev_bits & 1u) != 0;
  }

  /// Takes the oldest node. Consumer-only (the worker running the actor).
  Pop pop(MailNode*& out) noexcept {
    MailLink* tail = tail_;
    // acquire: pairs with the producer's release store of the link; the node is complete.
    MailLink* next = tail->next.load(std::memory_order_acquire);
    if (tail == &stub_) {
      if (next == nullptr) {
        return untag(head_.load(std::memory_order_acquire)) == &stub_ ? Pop::empty : Pop::busy;
      }
      tail_ = next;
      tail = next;
      next = next->next.load(std::memory_order_acquire);
    }
    if (next != nullptr) {
      tail_ = next;
      out = static_cast<MailNode*>(tail);
      return Pop::item;
    }
    // `tail` is the last node unless a producer has swapped head but not linked yet.
    if (tail != untag(head_.load(std::memory_order_acquire))) return Pop::busy;
    // Re-insert the stub behind the last node so that node can be handed out.
    push_stub();
    next = tail->next.load(std::memory_order_acquire);
    if (next != nullptr) {
      tail_ = next;
      out = static_cast<MailNode*>(tail);
      return Pop::item;
    }
    return Pop::busy;
  }

  /// After pop() said empty: marks the mailbox empty and unscheduled. Consumer-only. Returns
  /// false when a producer pushed in the meantime (the actor must keep running).
  bool try_mark_empty() noexcept {
    auto expected = reinterpret_cast<std::uintptr_t>(&stub_);
    // acq_rel: release makes this turn's writes to the actor state visible to the worker
    // that runs the actor next (via the producer that sees the tag and schedules it).
    return head_.compare_exchange_strong(expected, tagged(&stub_), std::memory_order_acq_rel,
                                         std::memory_order_relaxed);
  }

  /// True if nothing is queued. Approximate unless called by the consumer while no producer
  /// runs (tests, shutdown).
  bool empty_hint() const noexcept {
    return untag(head_.load(std::memory_order_acquire)) == &stub_ &&
           stub_.next.load(std::memory_order_acquire) == nullptr && tail_ == &stub_;
  }

 private:
  static std::uintptr_t tagged(const MailLink* p) { return reinterpret_cast<std::uintptr_t>(p) | 1u; }
  static MailLink* untag(std::uintptr_t bits) {
    return reinterpret_cast<MailLink*>(bits & ~std::uintptr_t{1});
  }
  void push_stub() noexcept {
    stub_.next.store(nullptr, std::memory_order_relaxed);
    // acq_rel: as in push(); the consumer is active, so head is never tagged here.
    MailLink* prev = untag(head_.exchange(reinterpret_cast<std::uintptr_t>(&stub_),
                                          std::memory_order_acq_rel));
    prev->next.store(&stub_, std::memory_order_release);
  }

  std::atomic<std::uintptr_t> head_;  // producers; bit 0 = empty and unscheduled
  MailLink* tail_;                    // consumer-only
  MailLink stub_;
};

}  // namespace hac
