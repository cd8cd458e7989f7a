#pragma once
/// \file
/// Pooled storage for MailNodes so that sending does not call malloc on the hot path.
///
/// Each thread owns one pool (mimalloc's "thread-delayed free" idea): it allocates from its
/// own free lists; a node freed by another thread is pushed onto the owner's lock-free
/// return stack, which the owner takes whole when its local list runs dry. Pools live for
/// the whole process and are adopted by new threads when their first owner exits.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "hac/runtime/message.hpp"

namespace hac {

class MessagePool {
 public:
  /// Node sizes of the pooled classes (header included); bigger payloads use the heap.
  static constexpr std::array<std::size_t, 5> class_sizes{96, 128, 256, 512, 2048};
  static constexpr std::size_t max_pools = 4096;

  /// Largest payload that fits the pooled classes.
  static constexpr std::size_t max_pooled_payload = class_sizes.back() - sizeof(MailNode);

  /// The calling thread's pool (created or adopted on first use). Owner-only use.
  static MessagePool& local();

  /// A node with room for `payload_size` bytes aligned to `align` (<= 16 pooled; up to 64
  /// from the heap). Header fields are reset, `meta` is null. Owner-only.
  MailNode* allocate(std::size_t payload_size, std::size_t align = alignof(std::max_align_t));

  /// Returns a node to its owning pool. Thread-safe: callable from any thread. The payload
  /// must already be destroyed.
  static void release(MailNode* node) noexcept;

  /// Nodes this pool has carved from slabs so far (for tests and memory reports).
  std::size_t nodes_created() const { return nodes_created_; }

  MessagePool(const MessagePool&) = delete;
  MessagePool& operator=(const MessagePool&) = delete;

 private:
  MessagePool(std::uint16_t index) : index_(index) {}
  friend struct PoolRegistry;
  friend struct PoolHandle;

  void refill(std::size_t cls);
  void release_local(MailNode* node) noexcept;
  void release_remote(MailNode* node) noexcept;

  std::array<MailLink*, class_sizes.size()> free_{};  // owner-only singly linked lists
  // Pushed by other threads (CAS loop), taken whole by the owner (exchange): push-only plus
  // take-all has no ABA problem.
  std::array<std::atomic<MailLink*>, class_sizes.size()> remote_{};
  std::vector<void*> slabs_;  // never freed: nodes may still be referenced process-wide
  std::size_t nodes_created_ = 0;
  std::uint16_t index_;
  std::atomic<bool> in_use_{true};
};

}  // namespace hac
