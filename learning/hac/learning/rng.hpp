// A seeded random generator whose every output is fixed by this file, so training runs repeat
// bit for bit on any standard library: xoshiro256** (Blackman & Vigna 2018) seeded through
// SplitMix64, with our own uniform, Box-Muller normal and bounded-integer draws. The standard
// distributions (std::normal_distribution, std::uniform_int_distribution, std::shuffle) are
// implementation-defined and are not used anywhere in hac::learning.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>

namespace hac::learning {

/// SplitMix64 step: advances `state` and returns a well-mixed 64-bit value.
std::uint64_t splitmix64(std::uint64_t& state) noexcept;

/// Deterministic pseudo-random generator. Not thread-safe: one per thread or per stream.
/// Satisfies UniformRandomBitGenerator.
class Rng {
 public:
  using result_type = std::uint64_t;

  /// Seeds the 256-bit state from `seed` via SplitMix64 (any seed, including 0, is fine).
  explicit Rng(std::uint64_t seed = 0) noexcept;

  static constexpr result_type min() noexcept { return 0; }
  static constexpr result_type max() noexcept { return std::numeric_limits<result_type>::max(); }

  /// Next 64 random bits.
  result_type operator()() noexcept { return next(); }
  result_type next() noexcept;

  /// Uniform double in [0, 1) with 53 random bits.
  double uniform() noexcept;
  /// Uniform double in [lo, hi).
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }
  /// Standard normal draw (Box-Muller; the second value of each pair is kept for the next call).
  double normal() noexcept;
  /// Uniform integer in [0, n) without modulo bias (rejection); n must be > 0.
  std::uint64_t below(std::uint64_t n) noexcept;
  /// Fisher-Yates shuffle of `items` with draws from below().
  void shuffle(std::span<std::size_t> items) noexcept;

  /// An independent generator for sub-stream `stream` (e.g. one per candidate or per robot).
  Rng split(std::uint64_t stream) const noexcept;

 private:
  std::uint64_t state_[4];
  double spare_normal_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace hac::learning
