// Median cost of one phi_theta evaluation (mean, log-std and value) with the default shape, over
// rounds of many evaluations on varied states. Prints one JSON line, e.g.
// {"bench":"policy_inference","ns_per_eval_median":180,"ns_per_adjustment_median":95,...}
#include <algorithm>
#include <chrono>
#include <vector>

#include "hac/learning/bid_policy.hpp"
#include "peer_util.hpp"

namespace {

using hac::learning::BidPolicy;
using hac::learning::BidState;
using hac::learning::PolicyConfig;
using hac::learning::StateVector;

template <typename Body>
double median_ns(std::uint64_t rounds, std::uint64_t evals, Body body) {
  std::vector<double> per_eval;
  for (std::uint64_t r = 0; r < rounds; ++r) {
    const auto start = std::chrono::steady_clock::now();
    for (std::uint64_t i = 0; i < evals; ++i) body(i);
    const std::chrono::duration<double, std::nano> took = std::chrono::steady_clock::now() - start;
    per_eval.push_back(took.count() / static_cast<double>(evals));
  }
  std::sort(per_eval.begin(), per_eval.end());
  return per_eval[per_eval.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  peer::Cli cli("bench_policy_inference", "Median ns per phi_theta evaluation (default shape).");
  std::uint64_t& evals = cli.add("--evals", 200000, "evaluations per round");
  std::uint64_t& rounds = cli.add("--rounds", 21, "rounds (the median is reported)");
  cli.parse(argc, argv);

  PolicyConfig config;
  config.zero_output_init = false;  // realistic weights: no shortcut through zeros
  auto policy = BidPolicy::create(config, 1);
  if (!policy) {
    std::fprintf(stderr, "bench_policy_inference: %s\n", policy.error().message.c_str());
    return 1;
  }
  hac::learning::Rng rng(2);
  auto memory = policy->initial_memory();
  policy->update_memory(memory, hac::learning::TaskOutcome{1.3, 0.5, false});
  std::vector<StateVector> states;
  for (int i = 0; i < 1024; ++i) {
    states.push_back(BidState{rng.uniform(0, 50), rng.uniform(0.5, 2), rng.uniform(),
                              rng.uniform(0, 5), rng.uniform(0.1, 1), rng.uniform(0, 10)}
                         .as_vector());
  }
  volatile double sink = 0.0;
  const double eval_ns = median_ns(rounds, evals, [&](std::uint64_t i) {
    const auto out = policy->evaluate(states[i & 1023], memory);
    sink = sink + out.mean + out.value;
  });
  const double adjustment_ns = median_ns(rounds, evals, [&](std::uint64_t i) {
    sink = sink + policy->adjustment(states[i & 1023], memory);
  });
  const double memory_ns = median_ns(rounds, evals / 4 + 1, [&](std::uint64_t) {
    policy->update_memory(memory, hac::learning::TaskOutcome{1.1, 0.4, false});
  });

  peer::JsonLine()
      .add("bench", "policy_inference")
      .add("ns_per_eval_median", eval_ns)
      .add("evals", evals * rounds)
      .add("ns_per_adjustment_median", adjustment_ns)
      .add("ns_per_memory_update_median", memory_ns)
      .add("parameters", static_cast<std::uint64_t>(policy->parameter_count()))
      .add("target_ns", 2000.0)
      .add("within_target", static_cast<std::uint64_t>(eval_ns <= 2000.0 ? 1 : 0))
      .print();
  return 0;
}
