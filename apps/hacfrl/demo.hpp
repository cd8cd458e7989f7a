#pragma once
/// \file
/// `hacfrl demo`: a runtime demonstration, a gossip workload in deterministic virtual time.

#include <cstdint>

namespace hacfrl_app {

/// Spawns `actors` gossiping actors on `workers` threads, runs them to quiescence and prints
/// the delivered messages, the rate, the virtual end time and the trace hash. Returns 0.
int run_demo(unsigned actors, unsigned workers, std::uint64_t seed);

}  // namespace hacfrl_app
