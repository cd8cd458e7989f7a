// The lock-free queues beyond the unit tests: more producers than cores, injected
// preemption, tiny rings that wrap constantly, and the Pony scheduling hand-off done for
// real (the producer that finds the mailbox empty becomes its consumer).
#include <gtest/gtest.h>

#include <atomic>
#include <random>
#include <thread>
#include <vector>

#include "hac/runtime/mailbox.hpp"
#include "hac/runtime/message_pool.hpp"
#include "hac/runtime/run_queue.hpp"
#include "stress_support.hpp"

namespace hac {
namespace {

using namespace std::chrono_literals;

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

// Eight producers on two cores, a dedicated consumer, random yields inside the producers'
// loops and random preemption anywhere: no loss, no duplicate, FIFO per producer, the busy
// state is seen and survived, and one "schedule" per time the consumer went idle.
TEST(MailboxStress, EightPreemptedProducersOneConsumer) {
  constexpr std::uint32_t producers = 8;
  const std::uint32_t per = static_cast<std::uint32_t>(stress::scaled(150'000, 20'000, 50'000));
  stress::ChaosPreempter chaos(100us, 20us);
  Mailbox mb;
  std::atomic<std::uint64_t> schedules{0};
  std::vector<std::thread> threads;
  for (std::uint32_t p = 0; p < producers; ++p) {
    threads.emplace_back([&, p] {
      std::minstd_rand rng(p + 1);
      for (std::uint32_t i = 0; i < per; ++i) {
        if (mb.push(make(p, i))) schedules.fetch_add(1);
        if (rng() % 512 == 0) std::this_thread::yield();
      }
    });
  }
  std::vector<std::uint32_t> next(producers, 0);
  std::uint64_t got = 0, idles = 0, busy = 0;
  const std::uint64_t total = std::uint64_t{producers} * per;
  while (got < total) {
    MailNode* n = nullptr;
    switch (mb.pop(n)) {
      case Mailbox::Pop::item: {
        const Item it = n->as<Item>();
        ASSERT_LT(it.producer, producers);
        ASSERT_EQ(it.n, next[it.producer]) << "producer " << it.producer;
        ++next[it.producer];
        ++got;
        MessagePool::release(n);
        break;
      }
      case Mailbox::Pop::empty:
        if (mb.try_mark_empty()) ++idles;
        break;
      case Mailbox::Pop::busy:
        ++busy;
        break;
    }
  }
  for (auto& t : threads) t.join();
  MailNode* n = nullptr;
  EXPECT_EQ(mb.pop(n), Mailbox::Pop::empty);
  EXPECT_EQ(schedules.load(), idles + 1);
  stress::report("mailbox_busy_pops", static_cast<double>(busy), "pops");
}

// The real protocol: no dedicated consumer. Whichever producer's push reports "schedule"
// becomes the consumer and drains until try_mark_empty succeeds; then it goes back to
// producing. The consumer-only state (tail_) moves between threads through the tag, so
// TSan checks the hand-off's memory order; at most one consumer may ever be active.
TEST(MailboxStress, ProducerThatSchedulesBecomesTheConsumer) {
  constexpr std::uint32_t producers = 6;
  const std::uint32_t per = static_cast<std::uint32_t>(stress::scaled(100'000, 15'000, 40'000));
  stress::ChaosPreempter chaos(100us, 20us);
  Mailbox mb;
  std::atomic<int> consumers{0};
  std::atomic<std::uint64_t> got{0}, overlap{0}, order_errors{0};
  std::vector<std::uint32_t> next(producers, 0);  // consumer-only, handed off with the turn
  auto consume = [&] {
    if (consumers.fetch_add(1) != 0) overlap.fetch_add(1);
    int spins = 0;
    for (;;) {
      MailNode* n = nullptr;
      const auto r = mb.pop(n);
      if (r == Mailbox::Pop::item) {
        const Item it = n->as<Item>();
        if (it.n != next[it.producer]) order_errors.fetch_add(1);
        next[it.producer] = it.n + 1;
        got.fetch_add(1, std::memory_order_relaxed);
        MessagePool::release(n);
      } else if (r == Mailbox::Pop::empty) {
        consumers.fetch_sub(1);
        if (mb.try_mark_empty()) return;
        if (consumers.fetch_add(1) != 0) overlap.fetch_add(1);
      } else if (++spins % 64 == 0) {
        std::this_thread::yield();  // a producer is mid-push; we stay the consumer
      }
    }
  };
  std::vector<std::thread> threads;
  for (std::uint32_t p = 0; p < producers; ++p) {
    threads.emplace_back([&, p] {
      for (std::uint32_t i = 0; i < per; ++i)
        if (mb.push(make(p, i))) consume();
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(got.load(), std::uint64_t{producers} * per);
  EXPECT_EQ(overlap.load(), 0u) << "two consumers at once";
  EXPECT_EQ(order_errors.load(), 0u);
  EXPECT_TRUE(mb.empty_hint());
}

struct Job {
  std::atomic<Job*> link{nullptr};
  std::uint32_t id = 0;
};

// A ring of 8 wraps every few pushes; the owner pops too and three thieves race it. Every
// item is taken exactly once.
TEST(RingStress, TinyRingWrapsUnderThreeThievesAndTheOwner) {
  const std::uint32_t total = static_cast<std::uint32_t>(stress::scaled(2'000'000, 200'000, 500'000));
  stress::ChaosPreempter chaos(100us, 20us);
  detail::StealableRing<Job, 8> ring;
  std::vector<Job> jobs(total);
  std::vector<std::atomic<std::uint8_t>> taken(total);
  std::atomic<std::uint64_t> done{0};
  std::atomic<bool> producing{true};
  auto take = [&](Job* j) {
    taken[j->id].fetch_add(1, std::memory_order_relaxed);
    done.fetch_add(1, std::memory_order_relaxed);
  };
  std::vector<std::thread> thieves;
  for (int t = 0; t < 3; ++t)
    thieves.emplace_back([&] {
      while (producing.load(std::memory_order_relaxed) || ring.size_hint() > 0)
        if (Job* j = ring.pop()) take(j);
    });
  std::minstd_rand rng(7);
  for (std::uint32_t i = 0; i < total; ++i) {
    jobs[i].id = i;
    while (!ring.push(&jobs[i]))
      if (Job* j = ring.pop()) take(j);
    if (rng() % 4 == 0)
      if (Job* j = ring.pop()) take(j);
  }
  producing.store(false);
  for (auto& t : thieves) t.join();
  while (Job* j = ring.pop()) take(j);
  EXPECT_EQ(done.load(), total);
  std::uint64_t wrong = 0;
  for (std::uint32_t i = 0; i < total; ++i) wrong += taken[i].load() != 1;
  EXPECT_EQ(wrong, 0u);
}

// Eight producers and three try-lock consumers on the injection queue; after the producers
// finish, the consumers must be able to drain everything (nothing stranded behind the
// consumer turn or the size hint).
TEST(InjectionStress, EightProducersThreeConsumersNothingStranded) {
  constexpr int producers = 8;
  const int per = static_cast<int>(stress::scaled(100'000, 10'000, 30'000));
  stress::ChaosPreempter chaos(100us, 20us);
  detail::InjectionQueue<Job, &Job::link> q;
  std::vector<Job> jobs(static_cast<std::size_t>(producers * per));
  std::vector<std::atomic<std::uint8_t>> seen(jobs.size());
  std::atomic<int> got{0}, producers_done{0};
  std::vector<std::thread> threads;
  for (int p = 0; p < producers; ++p)
    threads.emplace_back([&, p] {
      for (int i = 0; i < per; ++i) {
        Job& j = jobs[static_cast<std::size_t>(p * per + i)];
        j.id = static_cast<std::uint32_t>(p * per + i);
        q.push(&j);
      }
      producers_done.fetch_add(1);
    });
  for (int c = 0; c < 3; ++c)
    threads.emplace_back([&] {
      const auto deadline = std::chrono::steady_clock::now() + 60s;
      while (got.load() < producers * per && std::chrono::steady_clock::now() < deadline) {
        if (Job* j = q.try_pop()) {
          seen[j->id].fetch_add(1);
          got.fetch_add(1);
        } else if (producers_done.load() == producers && q.empty_hint()) {
          break;  // the hint says empty after every push finished: it must really be
        }
      }
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(got.load(), producers * per) << "items stranded in the injection queue";
  int wrong = 0;
  for (auto& s : seen) wrong += s.load() != 1;
  EXPECT_EQ(wrong, 0);
  EXPECT_EQ(q.try_pop(), nullptr);
  EXPECT_TRUE(q.empty_hint());
}

}  // namespace
}  // namespace hac
