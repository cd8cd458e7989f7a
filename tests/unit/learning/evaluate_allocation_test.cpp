// evaluate(), adjustment(), update_memory(), forward() and backward() must not touch the heap:
// they run once per bid on every robot. Replaces malloc/calloc/realloc with counting wrappers
// around glibc's allocator (so this test lives in its own executable).
#include <gtest/gtest.h>

#include <atomic>
#include <cstddef>

#include "hac/learning/bid_policy.hpp"

#if !defined(HAC_SANITIZED) && defined(__GLIBC__)
#define HAC_COUNT_MALLOC 1
namespace {
std::atomic<long> allocations{0};
std::atomic<bool> counting{false};
}  // namespace
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* pointer, std::size_t size);
void* malloc(std::size_t size) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(count, size);
}
void* realloc(void* pointer, std::size_t size) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(pointer, size);
}
}
#endif

namespace hac::learning {
namespace {

TEST(EvaluateAllocation, HotPathsNeverAllocate) {
#ifndef HAC_COUNT_MALLOC
  GTEST_SKIP() << "malloc cannot be replaced in this build (sanitizers or non-glibc)";
#else
  PolicyConfig config;
  config.zero_output_init = false;
  auto policy = BidPolicy::create(config, 1);
  ASSERT_TRUE(policy);
  OutcomeMemory memory = policy->initial_memory();
  const StateVector s = BidState{12.0, 1.5, 0.6, 2.0, 0.8, 4.0}.as_vector();
  Eigen::VectorXd gradient =
      Eigen::VectorXd::Zero(static_cast<Eigen::Index>(policy->parameter_count()));
  Rng rng(1);

  // The counter itself works.
  counting = true;
  void* probe = std::malloc(64);
  counting = false;
  std::free(probe);
  ASSERT_EQ(allocations.load(), 1);
  allocations = 0;

  double sink = 0.0;
  counting = true;
  for (int i = 0; i < 100; ++i) {
    policy->update_memory(memory, TaskOutcome{1.2, 0.3, i % 7 == 0});
    const PolicyOutput out = policy->evaluate(s, memory);
    sink += out.mean + out.value + policy->adjustment(s, memory);
    sink += policy->sample(s, memory, rng).action;
    ForwardCache cache;
    policy->forward(s, memory, cache);
    policy->backward(cache, OutputGradient{1.0, 0.5, 0.25}, gradient);
  }
  counting = false;
  EXPECT_EQ(allocations.load(), 0);
  EXPECT_TRUE(std::isfinite(sink));
#endif
}

}  // namespace
}  // namespace hac::learning
