#include "telemetry.hpp"

#include <algorithm>
#include <hac/fleet/telemetry_format.hpp>
#include <hac/transport/name_lock.hpp>
#include <hac/transport/roudi_guard.hpp>
#include <optional>

#include "iceoryx_posh/popo/publisher.hpp"

namespace hacfrl_app {

struct TelemetryPublisher::Impl {
  std::optional<hac::transport::NameLock> name;  // one publisher per name on the machine
  std::optional<hac::transport::RoudiGuard> guard;
  std::unique_ptr<iox::popo::Publisher<hacfrl_telemetry::Tick>> publisher;
};

TelemetryPublisher::TelemetryPublisher() : impl_(std::make_unique<Impl>()) {}
TelemetryPublisher::~TelemetryPublisher() = default;

std::expected<std::unique_ptr<TelemetryPublisher>, std::string> TelemetryPublisher::open(const std::string& name) {
  if (!hacfrl_telemetry::valid_name(name))
    return std::unexpected("--telemetry " + name + ": a name of 1 to 64 letters, digits, '-', '_' or '.'");
  // Two runs under one name would interleave their samples in every monitor.
  auto lock = hac::transport::NameLock::acquire("telemetry-" + name);
  if (!lock && !lock.error().holder_pid.empty())
    return std::unexpected("--telemetry " + name + ": another run (process " +
                           lock.error().holder_pid + ") publishes under this name; choose another");
  if (!lock) return std::unexpected("--telemetry: " + lock.error().what);
  auto guard = hac::transport::RoudiGuard::acquire();
  if (!guard) return std::unexpected("--telemetry: " + guard.error().message());
  if (auto ok = hac::transport::ensure_iceoryx_runtime(); !ok)
    return std::unexpected("--telemetry: " + ok.error().message());
  std::unique_ptr<TelemetryPublisher> p(new TelemetryPublisher());
  p->impl_->name.emplace(std::move(*lock));
  p->impl_->guard.emplace(std::move(*guard));
  iox::popo::PublisherOptions options;
  options.historyCapacity = 1;  // a monitor that joins late gets the latest sample at once
  p->impl_->publisher = std::make_unique<iox::popo::Publisher<hacfrl_telemetry::Tick>>(
      iox::capro::ServiceDescription{hacfrl_telemetry::service, hacfrl_telemetry::instance,
                                     iox::capro::IdString_t(iox::cxx::TruncateToCapacity, name.c_str())},
      options);
  return p;
}

void TelemetryPublisher::publish(const hac::fleet::TickView& v) {
  auto loan = impl_->publisher->loan();
  if (loan.has_error()) return;  // no chunk free: this sample is skipped (telemetry is lossy)
  auto& sample = loan.value();
  hacfrl_telemetry::Tick& t = *sample;
  t = hacfrl_telemetry::Tick{};
  t.flags = v.last ? hacfrl_telemetry::Tick::flag_last : 0;
  t.tick = v.tick;
  t.time = v.time;
  t.robots = static_cast<std::uint32_t>(v.positions.size());
  if (v.sample) {
    t.moving = v.sample->moving;
    t.idle = v.sample->idle;
    t.charging = v.sample->charging;
    t.tasks_open = v.sample->open_tasks;
    t.vertex_conflicts = v.sample->vertex_conflicts;
    t.edge_conflicts = v.sample->edge_conflicts;
  }
  t.map_rows = v.map_rows;
  t.map_cols = v.map_cols;
  t.tasks_created = v.tasks_created;
  t.tasks_completed = v.tasks_completed;
  t.tasks_expired = v.tasks_expired;
  t.deadlocks = v.deadlocks;
  t.failures = v.failures;
  t.pose_count = static_cast<std::uint32_t>(std::min<std::size_t>(v.positions.size(), hacfrl_telemetry::Tick::max_poses));
  std::copy_n(v.positions.begin(), t.pose_count, t.cells);
  sample.publish();
  ++published_;
}

}  // namespace hacfrl_app
