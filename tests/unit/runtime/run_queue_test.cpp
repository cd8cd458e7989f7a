#include "hac/runtime/run_queue.hpp"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

namespace hac::detail {
namespace {

struct Job {
  std::atomic<Job*> link{nullptr};
  int id = 0;
};

TEST(StealableRing, FifoAndBounded) {
  StealableRing<Job, 4> ring;
  Job j[5];
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(ring.push(&j[i]));
  EXPECT_FALSE(ring.push(&j[4]));  // full
  for (int i = 0; i < 4; ++i) EXPECT_EQ(ring.pop(), &j[i]);
  EXPECT_EQ(ring.pop(), nullptr);
}

// The owner pushes while three thieves pop: every item is taken exactly once.
TEST(StealableRing, ConcurrentThievesTakeEachItemOnce) {
  constexpr int total = 200'000;
  StealableRing<Job, 256> ring;
  std::vector<Job> jobs(total);
  std::vector<std::atomic<int>> taken(total);
  std::atomic<int> done{0};
  std::atomic<bool> producing{true};
  auto consume = [&] {
    while (producing.load() || ring.size_hint() > 0) {
      if (Job* j = ring.pop()) {
        taken[static_cast<std::size_t>(j->id)].fetch_add(1);
        done.fetch_add(1);
      }
    }
  };
  std::vector<std::thread> thieves;
  for (int t = 0; t < 3; ++t) thieves.emplace_back(consume);
  for (int i = 0; i < total; ++i) {
    jobs[static_cast<std::size_t>(i)].id = i;
    while (!ring.push(&jobs[static_cast<std::size_t>(i)])) {
      if (Job* j = ring.pop()) {  // the owner pops too when full
        taken[static_cast<std::size_t>(j->id)].fetch_add(1);
        done.fetch_add(1);
      }
    }
  }
  producing.store(false);
  for (auto& t : thieves) t.join();
  EXPECT_EQ(done.load(), total);
  for (int i = 0; i < total; ++i) ASSERT_EQ(taken[static_cast<std::size_t>(i)].load(), 1) << i;
}

TEST(InjectionQueue, ConcurrentProducersAndConsumers) {
  constexpr int producers = 3, per = 50'000;
  InjectionQueue<Job, &Job::link> q;
  std::vector<Job> jobs(producers * per);
  std::vector<std::atomic<int>> seen(jobs.size());
  std::atomic<int> got{0};
  std::vector<std::thread> threads;
  for (int p = 0; p < producers; ++p)
    threads.emplace_back([&, p] {
      for (int i = 0; i < per; ++i) {
        Job& j = jobs[static_cast<std::size_t>(p * per + i)];
        j.id = p * per + i;
        q.push(&j);
      }
    });
  for (int c = 0; c < 2; ++c)
    threads.emplace_back([&] {
      while (got.load() < producers * per) {
        if (Job* j = q.try_pop()) {
          seen[static_cast<std::size_t>(j->id)].fetch_add(1);
          got.fetch_add(1);
        }
      }
    });
  for (auto& t : threads) t.join();
  for (auto& s : seen) ASSERT_EQ(s.load(), 1);
  EXPECT_EQ(q.try_pop(), nullptr);
}

}  // namespace
}  // namespace hac::detail
