#include "hac/runtime/mailbox.hpp"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "hac/runtime/message_pool.hpp"

namespace hac {
namespace {

struct Item {
  std::uint32_t producer;
  std::uint32_t n;
};

MailNode* make(std::uint32_t producer, std::uint32_t n) {
  MailNode* node = MessagePool::local().allocate(sizeof(Item), alignof(Item));
  new (node->payload()) Item{producer, n};
  node->meta = meta_of<Item>();
  return node;
}

TEST(Mailbox, FirstPushReportsScheduleAndLaterOnesDoNot) {
  Mailbox mb;
  EXPECT_TRUE(mb.push(make(0, 1)));   // was marked empty: caller schedules
  EXPECT_FALSE(mb.push(make(0, 2)));  // already scheduled
  MailNode* n = nullptr;
  ASSERT_EQ(mb.pop(n), Mailbox::Pop::item);
  EXPECT_EQ(n->as<Item>().n, 1u);
  MessagePool::release(n);
  ASSERT_EQ(mb.pop(n), Mailbox::Pop::item);
  EXPECT_EQ(n->as<Item>().n, 2u);
  MessagePool::release(n);
  EXPECT_EQ(mb.pop(n), Mailbox::Pop::empty);
  EXPECT_TRUE(mb.try_mark_empty());
  EXPECT_TRUE(mb.push(make(0, 3)));  // marked again: the next push schedules again
  ASSERT_EQ(mb.pop(n), Mailbox::Pop::item);
  MessagePool::release(n);
}

TEST(Mailbox, MarkEmptyFailsWhenMailArrived) {
  Mailbox mb;
  mb.push(make(0, 1));
  MailNode* n = nullptr;
  ASSERT_EQ(mb.pop(n), Mailbox::Pop::item);
  MessagePool::release(n);
  ASSERT_EQ(mb.pop(n), Mailbox::Pop::empty);
  EXPECT_FALSE(mb.push(make(0, 2)));  // consumer still active: no schedule
  EXPECT_FALSE(mb.try_mark_empty());  // and it must not go to sleep
  ASSERT_EQ(mb.pop(n), Mailbox::Pop::item);
  EXPECT_EQ(n->as<Item>().n, 2u);
  MessagePool::release(n);
}

// Four producers, one consumer: nothing lost, nothing duplicated, FIFO per producer, and
// exactly one "schedule" per time the consumer went idle.
TEST(Mailbox, ConcurrentProducersKeepPerProducerOrder) {
  constexpr std::uint32_t producers = 4, per = 50'000;
  Mailbox mb;
  std::atomic<int> schedules{0};
  std::vector<std::thread> threads;
  for (std::uint32_t p = 0; p < producers; ++p) {
    threads.emplace_back([&, p] {
      for (std::uint32_t i = 0; i < per; ++i)
        if (mb.push(make(p, i))) schedules.fetch_add(1);
    });
  }
  std::vector<std::uint32_t> next(producers, 0);
  std::uint32_t got = 0;
  int idles = 0;
  while (got < producers * per) {
    MailNode* n = nullptr;
    const auto r = mb.pop(n);
    if (r == Mailbox::Pop::item) {
      const Item it = n->as<Item>();
      ASSERT_LT(it.producer, producers);
      ASSERT_EQ(it.n, next[it.producer]) << "producer " << it.producer;
      ++next[it.producer];
      ++got;
      MessagePool::release(n);
    } else if (r == Mailbox::Pop::empty && mb.try_mark_empty()) {
      ++idles;  // a later push must report a schedule
    }
  }
  for (auto& t : threads) t.join();
  MailNode* n = nullptr;
  EXPECT_EQ(mb.pop(n), Mailbox::Pop::empty);
  // Initial mark + one per idle; every one of them is consumed by exactly one push.
  EXPECT_EQ(schedules.load(), idles + 1);
}

}  // namespace
}  // namespace hac
