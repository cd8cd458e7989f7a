// RoudiGuard's checks that need no RouDi. Starting and sharing RouDi is exercised by the
// integration tests (which start one through RoudiGuard when none runs).
#include "hac/transport/roudi_guard.hpp"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace hac::transport
