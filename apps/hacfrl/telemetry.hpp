#pragma once
/// \file
/// The telemetry publisher of `hacfrl run --telemetry NAME`: one hacfrl_telemetry::Tick per
/// tick on the iceoryx service {"hacfrl", "telemetry", NAME}
/// (actors/hac/fleet/telemetry_format.hpp). Lossy on purpose: a slow subscriber loses old
/// samples, it never slows the fleet. Connects to the machine's RouDi or starts one.

#include <expected>
#include <memory>
#include <string>

#include <hac/fleet/simulation.hpp>

namespace hacfrl_app {

class TelemetryPublisher {
 public:
  /// Errors name the cause (bad NAME, /dev/shm too small, RouDi failed to start...).
  static std::expected<std::unique_ptr<TelemetryPublisher>, std::string> open(const std::string& name);
  ~TelemetryPublisher();
  void publish(const hac::fleet::TickView& v);
  std::uint64_t published() const { return published_; }

 private:
  TelemetryPublisher();
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::uint64_t published_ = 0;
};

}  // namespace hacfrl_app
