// Google Benchmark of the mailbox alone: push+pop on one thread, and two producers
// feeding one consumer.
#include <benchmark/benchmark.h>
#include <hac/runtime/mailbox.hpp>
#include <hac/runtime/message_pool.hpp>

#include <atomic>
#include <thread>

namespace {

struct Payload {
  std::uint64_t v;
};

hac::MailNode* node(std::uint64_t v) {
  hac::MailNode* n = hac::MessagePool::local().allocate(sizeof(Payload));
  n->meta = hac::meta_of<Payload>();
  new (n->payload()) Payload{v};
  return n;
}

void BM_PushPopSingleThread(benchmark::State& state) {
  hac::Mailbox mb;
  for (auto _ : state) {
    mb.push(node(1));
    hac::MailNode* out = nullptr;
    mb.pop(out);
    benchmark::DoNotOptimize(out);
    hac::MessagePool::release(out);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PushPopSingleThread);

// Two producer threads push `per_producer` nodes each; the benchmark thread consumes.
void BM_TwoProducersOneConsumer(benchmark::State& state) {
  constexpr std::uint64_t per_producer = 200'000;
  for (auto _ : state) {
    hac::Mailbox mb;
    std::atomic<bool> go{false};
    auto produce = [&] {
      while (!go.load(std::memory_order_acquire)) {
      }
      for (std::uint64_t i = 0; i < per_producer; ++i) mb.push(node(i));
    };
    std::thread a(produce), b(produce);
    go.store(true, std::memory_order_release);
    std::uint64_t got = 0;
    while (got < 2 * per_producer) {
      hac::MailNode* out = nullptr;
      if (mb.pop(out) == hac::Mailbox::Pop::item) {
        hac::MessagePool::release(out);
        ++got;
      }
    }
    a.join();
    b.join();
  }
  state.SetItemsProcessed(state.iterations() * 2 * per_producer);
}
BENCHMARK(BM_TwoProducersOneConsumer)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
