// RoudiGuard's checks that need no RouDi. Starting and sharing RouDi is exercised by the
// integration tests (which start one through RoudiGuard when none runs).
#include "hac/transport/roudi_guard.hpp"

#include <gtest/gtest.h>
#include <pthread.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <future>
#include <thread>

namespace hac::transport {
namespace {

TEST(RoudiGuard, TooSmallShmIsAClearError) {
  auto r = RoudiGuard::check_shm_space(std::uint64_t{1} << 60);  // an exabyte
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, TransportErrc::shm_too_small);
  EXPECT_NE(r.error().what.find("/dev/shm has"), std::string::npos) << r.error().what;
  EXPECT_NE(r.error().what.find("MiB"), std::string::npos) << r.error().what;
  EXPECT_NE(r.error().what.find("shm-size"), std::string::npos) << r.error().what;
}

TEST(RoudiGuard, MissingShmDirectoryIsAClearError) {
  auto r = RoudiGuard::check_shm_space(1, "/no/such/dir");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, TransportErrc::shm_too_small);
  EXPECT_NE(r.error().what.find("/no/such/dir"), std::string::npos);
}

TEST(RoudiGuard, EnoughShmPasses) { EXPECT_TRUE(RoudiGuard::check_shm_space(1)); }

TEST(RoudiGuard, RefusesToStartWhenAskedNotTo) {
  if (RoudiGuard::running()) GTEST_SKIP() << "a RouDi runs: nothing to refuse";
  RoudiOptions o;
  o.start_if_absent = false;
  auto g = RoudiGuard::acquire(o);
  ASSERT_FALSE(g);
  EXPECT_EQ(g.error().code, TransportErrc::roudi_not_running);
}

TEST(RoudiGuard, AMissingBinaryIsAClearError) {
  if (RoudiGuard::running()) GTEST_SKIP() << "a RouDi runs: acquire() would reuse it";
  RoudiOptions o;
  o.binary = "/no/such/iox-roudi";
  auto g = RoudiGuard::acquire(o);
  ASSERT_FALSE(g);
  EXPECT_EQ(g.error().code, TransportErrc::roudi_start_failed);
  EXPECT_NE(g.error().what.find("/no/such/iox-roudi"), std::string::npos);
}

// The deadlock check, on threads of this process: one blocked for good (as RouDi's monitoring
// thread is when it waits for a dead process's lock), one that wakes every 10 ms (as it does
// when healthy, every 100 ms).
TEST(RoudiGuard, AThreadBlockedForGoodIsStalledOneThatWakesIsNot) {
  using namespace std::chrono_literals;
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::promise<void> named_blocked, named_ticking;
  std::atomic<bool> stop{false};
  std::thread blocked([&] {
    pthread_setname_np(pthread_self(), "hacT-blocked");
    named_blocked.set_value();
    released.wait();
  });
  std::thread ticking([&] {
    pthread_setname_np(pthread_self(), "hacT-ticking");
    named_ticking.set_value();
    while (!stop.load(std::memory_order_acquire)) std::this_thread::sleep_for(10ms);
  });
  named_blocked.get_future().wait();
  named_ticking.get_future().wait();
  std::this_thread::sleep_for(50ms);  // the blocked one is asleep in its wait by now

  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(detail::thread_stalled(::getpid(), "hacT-ticking", 2000ms));
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 1000ms)
      << "it returns as soon as the thread runs";
  EXPECT_TRUE(detail::thread_stalled(::getpid(), "hacT-blocked", 300ms));
  EXPECT_FALSE(detail::thread_stalled(::getpid(), "hacT-no-such", 300ms))
      << "no thread: nothing stalled";

  release.set_value();
  stop.store(true, std::memory_order_release);
  blocked.join();
  ticking.join();
}

// A healthy RouDi passes, and no RouDi passes (nothing to be stuck).
TEST(RoudiGuard, AHealthyOrAbsentRoudiIsResponsive) {
  auto r = RoudiGuard::check_responsive();
  EXPECT_TRUE(r) << r.error().message();
}

}  // namespace
}  // namespace hac::transport
