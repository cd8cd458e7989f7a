#include "hac/runtime/message_pool.hpp"

#include <cstdlib>
#include <mutex>
#include <new>

namespace hac {

namespace {

constexpr std::size_t slab_bytes = 64 * 1024;
constexpr std::size_t heap_align = 64;  // heap nodes: one alignment for every payload

std::size_t class_for(std::size_t bytes) {
  for (std::size_t c = 0; c < MessagePool::class_sizes.size(); ++c)
    if (bytes <= MessagePool::class_sizes[c]) return c;
  return MailNode::heap_class;
}

}  // namespace

/// Every pool ever made, indexed by MessagePool::index_. Pools are never destroyed.
struct PoolRegistry {
  std::array<std::atomic<MessagePool*>, MessagePool::max_pools> pools{};
  std::atomic<std::uint32_t> count{0};
  std::mutex create_mutex;  // thread start only, never on the send path

  static PoolRegistry& get() {
    static PoolRegistry* r = new PoolRegistry;  // leaked on purpose: outlives all threads
    return *r;
  }

  MessagePool* acquire() {
    std::lock_guard lock(create_mutex);
    const std::uint32_t n = count.load(std::memory_order_relaxed);
    for (std::uint32_t i = 0; i < n; ++i) {
      MessagePool* p = pools[i].load(std::memory_order_relaxed);
      bool expected = false;
      // acq_rel: adopting a pool must see everything its previous owner wrote to it.
      if (p->in_use_.compare_exchange_strong(expected, true, std::memory_order_acq_rel))
        return p;
    }
    if (n >= MessagePool::max_pools) std::abort();  // more live threads than pools: fatal
    auto* p = new MessagePool(static_cast<std::uint16_t>(n));
    // release: a releasing thread that reads this slot sees a fully built pool.
    pools[n].store(p, std::memory_order_release);
    count.store(n + 1, std::memory_order_release);
    return p;
  }
};

namespace {
// Trivial TLS (no init-order questions): the pool of this thread, null before first use
// and again after the thread's PoolHandle is gone.
thread_local MessagePool* tl_pool = nullptr;
}  // namespace

/// Ties a pool to the current thread; hands it back for adoption when the thread exits.
struct PoolHandle {
  MessagePool* pool = PoolRegistry::get().acquire();
  ~PoolHandle() {
    tl_pool = nullptr;
    // release: the next adopter sees this thread's last writes to the pool.
    pool->in_use_.store(false, std::memory_order_release);
  }
};

namespace {
thread_local PoolHandle tl_pool_handle;
}  // namespace

MessagePool& MessagePool::local() {
  if (tl_pool == nullptr) tl_pool = tl_pool_handle.pool;
  return *tl_pool;
}

MailNode* MessagePool::allocate(std::size_t payload_size, std::size_t align) {
  const std::size_t total = sizeof(MailNode) + payload_size;
  const std::size_t cls = align <= alignof(MailNode) ? class_for(total) : MailNode::heap_class;
  void* mem;
  if (cls == MailNode::heap_class) {
    mem = ::operator new(total, std::align_val_t{heap_align});
  } else {
    if (free_[cls] == nullptr) {
      // acquire: pairs with the release CAS in release_remote, so the nodes' links are visible.
      free_[cls] = remote_[cls].exchange(nullptr, std::memory_order_acquire);
      if (free_[cls] == nullptr) refill(cls);
    }
    MailLink* head = free_[cls];
    // relaxed: the free list is owner-only here; `next` is atomic only for mailbox use.
    free_[cls] = head->next.load(std::memory_order_relaxed);
    mem = head;
  }
  auto* node = new (mem) MailNode;
  node->pool = index_;
  node->size_class = static_cast<std::uint8_t>(cls);
  return node;
}

void MessagePool::refill(std::size_t cls) {
  const std::size_t sz = class_sizes[cls];
  const std::size_t n = slab_bytes / sz;
  auto* slab = static_cast<std::byte*>(::operator new(slab_bytes, std::align_val_t{64}));
  slabs_.push_back(slab);
  MailLink* head = nullptr;
  for (std::size_t i = n; i-- > 0;) {
    auto* link = new (slab + i * sz) MailLink;
    link->next.store(head, std::memory_order_relaxed);
    head = link;
  }
  free_[cls] = head;
  nodes_created_ += n;
}

void MessagePool::release(MailNode* node) noexcept {
  if (node->size_class == MailNode::heap_class) {
    node->~MailNode();
    ::operator delete(node, std::align_val_t{heap_align});
    return;
  }
  MessagePool* owner = PoolRegistry::get().pools[node->pool].load(std::memory_order_acquire);
  if (tl_pool == owner) {
    owner->release_local(node);
  } else {
    owner->release_remote(node);
  }
}

void MessagePool::release_local(MailNode* node) noexcept {
  const std::uint8_t cls = node->size_class;
  node->~MailNode();
  auto* link = new (node) MailLink;
  link->next.store(free_[cls], std::memory_order_relaxed);  // owner-only list
  free_[cls] = link;
}

void MessagePool::release_remote(MailNode* node) noexcept {
  const std::uint8_t cls = node->size_class;
  node->~MailNode();
  auto* link = new (node) MailLink;
  MailLink* head = remote_[cls].load(std::memory_order_relaxed);
  do {
    link->next.store(head, std::memory_order_relaxed);
    // release: the owner's acquire exchange must see `link->next`.
  } while (!remote_[cls].compare_exchange_weak(head, link, std::memory_order_release,
                                               std::memory_order_relaxed));
}

}  // namespace hac
