#pragma once
/// \file
/// Scheduling queues of ready actors. Each worker owns a bounded ring that it pushes to and
/// that every worker may pop from (FIFO, so a re-queued actor waits its turn); overflow and
/// submissions from non-worker threads go to the shared injection queue.

#include <array>
#include <atomic>
#include <cstdint>

namespace hac::detail {

/// Bounded single-producer multi-consumer ring of pointers (the owner pushes, the owner and
/// thieves pop). In the style of the Tokio and Go local run queues: head and tail are
/// 64-bit counters that never wrap in practice, so there is no ABA on the head CAS.
template <class T, std::uint32_t Capacity = 256>
class StealableRing {
  static_assert((Capacity & (Capacity - 1)) == 0, "capacity must be a power of two");

 public:
  /// Owner-only. False when full (the caller overflows elsewhere).
  bool push(T* item) noexcept {
    const std::uint64_t t = tail_.load(std::memory_order_relaxed);  // only we write tail
    // acquire: the slot we are about to overwrite was fully read by whoever advanced head.
    const std::uint64_t h = head_.load(std::memory_order_acquire);
    if (t - h >= Capacity) return false;
    // relaxed: published by the release store of tail below.
    slots_[t & (Capacity - 1)].store(item, std::memory_order_relaxed);
    tail_.store(t + 1, std::memory_order_release);
    return true;
  }

  /// Thread-safe: the owner and thieves. Null when empty.
  T* pop() noexcept {
    std::uint64_t h = head_.load(std::memory_order_acquire);
    for (;;) {
      // acquire: pairs with push's release, so slot h is written.
      const std::uint64_t t = tail_.load(std::memory_order_acquire);
      if (h >= t) return nullptr;
      // relaxed: if the slot was overwritten after we read h, the CAS below fails.
      T* item = slots_[h & (Capacity - 1)].load(std::memory_order_relaxed);
      // acq_rel: claims slot h; release tells the owner the slot may be reused.
      if (head_.compare_exchange_weak(h, h + 1, std::memory_order_acq_rel,
                                      std::memory_order_acquire))
        return item;
    }
  }

  /// Approximate number of items (exact for the owner when no thief is active).
  std::uint64_t size_hint() const noexcept {
    const std::uint64_t t = tail_.load(std::memory_order_acquire);
    const std::uint64_t h = head_.load(std::memory_order_acquire);
    return t > h ? t - h : 0;
  }

 private:
  alignas(64) std::atomic<std::uint64_t> head_{0};
  alignas(64) std::atomic<std::uint64_t> tail_{0};
  std::array<std::atomic<T*>, Capacity> slots_{};
};

/// Unbounded intrusive MPSC queue (Vyukov) over objects with a `std::atomic<T*> Link`
/// member; consumers take turns through a try-lock flag, so producers never wait and the
/// consumer side needs no mutex. Used as the global injection queue of ready actors.
template <class T, std::atomic<T*> T::*Link>
class InjectionQueue {
 public:
  InjectionQueue() : head_(&stub_), tail_(&stub_) {}

  /// Thread-safe, wait-free.
  void push(T* item) noexcept {
    (item->*Link).store(nullptr, std::memory_order_relaxed);
    // acq_rel: as in Mailbox::push.
    T* prev = head_.exchange(item, std::memory_order_acq_rel);
    (prev->*Link).store(item, std::memory_order_release);
    // relaxed: a hint only; the queue itself is the source of truth.
    size_.fetch_add(1, std::memory_order_relaxed);
  }

  /// Thread-safe: returns null when empty, busy, or another consumer holds the turn.
  T* try_pop() noexcept {
    if (size_.load(std::memory_order_relaxed) == 0) return nullptr;
    // acquire: this consumer sees the previous consumer's update of tail_.
    if (consuming_.exchange(true, std::memory_order_acquire)) return nullptr;
    T* item = pop_locked();
    // release: hands tail_ to the next consumer.
    consuming_.store(false, std::memory_order_release);
    if (item) size_.fetch_sub(1, std::memory_order_relaxed);
    return item;
  }

  bool empty_hint() const noexcept { return size_.load(std::memory_order_relaxed) == 0; }

 private:
  T* pop_locked() noexcept {
    T* tail = tail_;
    T* next = (tail->*Link).load(std::memory_order_acquire);
    if (tail == &stub_) {
      if (next == nullptr) return nullptr;
      tail_ = next;
      tail = next;
      next = (next->*Link).load(std::memory_order_acquire);
    }
    if (next) {
      tail_ = next;
      return tail;
    }
    if (tail != head_.load(std::memory_order_acquire)) return nullptr;  // producer mid-push
    (stub_.*Link).store(nullptr, std::memory_order_relaxed);
    T* prev = head_.exchange(&stub_, std::memory_order_acq_rel);
    (prev->*Link).store(&stub_, std::memory_order_release);
    next = (tail->*Link).load(std::memory_order_acquire);
    if (next) {
      tail_ = next;
      return tail;
    }
    return nullptr;
  }

  alignas(64) std::atomic<T*> head_;
  alignas(64) T* tail_;  // guarded by consuming_
  std::atomic<bool> consuming_{false};
  std::atomic<std::int64_t> size_{0};
  T stub_{};
};

}  // namespace hac::detail
