#include "hac/runtime/message_pool.hpp"

#include <gtest/gtest.h>

#include <set>
#include <thread>
#include <vector>

namespace hac {
namespace {

TEST(MessagePool, ReusesReleasedNodes) {
  MessagePool& pool = MessagePool::local();
  MailNode* a = pool.allocate(16);
  MessagePool::release(a);
  MailNode* b = pool.allocate(16);
  EXPECT_EQ(a, b);  // LIFO free list: no new memory for a steady stream of messages
  MessagePool::release(b);
}

TEST(MessagePool, SizeClassesAndHeapFallback) {
  MessagePool& pool = MessagePool::local();
  MailNode* small = pool.allocate(8);
  MailNode* mid = pool.allocate(400);
  MailNode* huge = pool.allocate(100'000);
  EXPECT_EQ(huge->size_class, MailNode::heap_class);
  EXPECT_NE(small->size_class, mid->size_class);
  std::memset(huge->payload(), 0xAB, 100'000);  // the whole payload is usable
  for (MailNode* n : {small, mid, huge}) MessagePool::release(n);
}

// Nodes freed by another thread go back to their owner and are reused by it.
TEST(MessagePool, RemoteFreesReturnToOwner) {
  MessagePool& pool = MessagePool::local();
  std::vector<MailNode*> nodes;
  for (int i = 0; i < 1000; ++i) nodes.push_back(pool.allocate(32));
  const std::size_t created = pool.nodes_created();
  std::thread([&] {
    for (MailNode* n : nodes) MessagePool::release(n);
  }).join();
  std::set<MailNode*> before(nodes.begin(), nodes.end());
  // The local list may hold up to one slab's worth (511) of older nodes, handed out first;
  // after those come the 1000 returned by the other thread.
  std::vector<MailNode*> again;
  for (int i = 0; i < 1511; ++i) again.push_back(pool.allocate(32));
  int reused = 0;
  for (MailNode* n : again) reused += before.count(n) ? 1 : 0;
  EXPECT_EQ(reused, 1000);
  (void)created;
  for (MailNode* n : again) MessagePool::release(n);
}

}  // namespace
}  // namespace hac
