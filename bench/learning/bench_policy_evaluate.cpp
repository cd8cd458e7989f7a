// Google Benchmark of phi_theta: the per-bid inference (evaluate, adjustment), the per-task GRU
// step, and one training sample (forward + backward).
#include <benchmark/benchmark.h>

#include <optional>
#include <vector>

#include "hac/learning/bid_policy.hpp"

namespace {

using namespace hac::learning;

struct Fixture {
  explicit Fixture(int gru_hidden = 8, int mlp_hidden = 16, int layers = 2) {
    PolicyConfig config;
    config.gru_hidden = gru_hidden;
    config.mlp_hidden = mlp_hidden;
    config.mlp_layers = layers;
    config.zero_output_init = false;
    policy.emplace(std::move(*BidPolicy::create(config, 1)));
    Rng rng(2);
    memory = policy->initial_memory();
    policy->update_memory(memory, TaskOutcome{1.3, 0.5, false});
    for (int i = 0; i < 1024; ++i) {
      states.push_back(BidState{rng.uniform(0, 50), rng.uniform(0.5, 2), rng.uniform(),
                                rng.uniform(0, 5), rng.uniform(0.1, 1), rng.uniform(0, 10)}
                           .as_vector());
    }
  }
  std::optional<BidPolicy> policy;
  OutcomeMemory memory;
  std::vector<StateVector> states;
};

void bm_evaluate(benchmark::State& state) {
  Fixture f(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)),
            static_cast<int>(state.range(2)));
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.policy->evaluate(f.states[i++ & 1023], f.memory));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(bm_evaluate)->Args({8, 16, 2})->Args({8, 32, 2})->Args({16, 32, 2})->Args({32, 64, 3});

void bm_adjustment(benchmark::State& state) {
  Fixture f;
  std::size_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(f.policy->adjustment(f.states[i++ & 1023], f.memory));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(bm_adjustment);

void bm_update_memory(benchmark::State& state) {
  Fixture f;
  OutcomeMemory memory = f.memory;
  for (auto _ : state) {
    f.policy->update_memory(memory, TaskOutcome{1.1, 0.4, false});
    benchmark::DoNotOptimize(memory.hidden.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(bm_update_memory);

void bm_forward_backward(benchmark::State& state) {
  Fixture f;
  Eigen::VectorXd gradient =
      Eigen::VectorXd::Zero(static_cast<Eigen::Index>(f.policy->parameter_count()));
  ForwardCache cache;
  std::size_t i = 0;
  for (auto _ : state) {
    f.policy->forward(f.states[i++ & 1023], f.memory, cache);
    f.policy->backward(cache, OutputGradient{1.0, 0.1, 0.5}, gradient);
    benchmark::DoNotOptimize(gradient.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(bm_forward_backward);

}  // namespace

BENCHMARK_MAIN();
