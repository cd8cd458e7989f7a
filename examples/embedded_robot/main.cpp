// embedded_robot: a separate process standing for one robot's own control software. It hosts
// that robot's actor, bound to its own driver, and joins a fleet run over shared memory;
// the fleet auctions tasks to it, reserves cells with it and monitors its heartbeats like
// any other robot.
//
//   hacfrl run --procs 1 --embed 7 --group demo --set robots=60 --set tasks.count=150 &
//   embedded_robot --group demo --member 1 --procs 1 --embed 7 --set robots=60 --set tasks.count=150
//
// Both sides need the same configuration (--config FILE, --set KEY=VALUE), --procs and
// --embed: every process builds the same world from it (a mismatch is reported, not
// run). In simulation the body is the built-in SimDriver; RobotSoftware shows where a real
// robot's motion and handling commands would go (a fieldbus, ROS 2 ...), and logs them.
// docs/multiprocess.md, "Embedding a robot".
#include <signal.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <hac/fleet/config_io.hpp>
#include <hac/fleet/driver.hpp>
#include <hac/fleet/simulation.hpp>
#include <hac/fleet/telemetry_format.hpp>
#include <hac/fleet/world.hpp>
#include <hac/transport/shm_transport.hpp>
#include <memory>
#include <string>
#include <vector>

namespace {

/// The robot's own software behind the driver interface: every command the fleet's robot
/// actor gives goes through here. It moves the simulated body (SimDriver) and counts and
/// logs the commands.
class RobotSoftware final : public hac::fleet::Driver {
 public:
  RobotSoftware(hac::fleet::World& world, hac::fleet::RobotId robot, hac::fleet::CellIndex start, double battery,
                bool verbose)
      : body_(world, robot, start, battery), map_(world.map()), robot_(robot), verbose_(verbose) {}

  hac::fleet::CellIndex position() const override { return body_.position(); }
  double battery() const override { return body_.battery(); }
  Completion move_to(hac::Context& ctx, hac::fleet::CellIndex next, double load_kg) override {
    ++moves;
    if (verbose_) log(ctx, "move to " + cell(next) + (load_kg > 0 ? " carrying " + std::to_string(load_kg) + " kg" : ""));
    return body_.move_to(ctx, next, load_kg);
  }
  Completion handle_load(hac::Context& ctx) override {
    ++loads;
    log(ctx, "handle a load at " + cell(body_.position()));
    return body_.handle_load(ctx);
  }
  Completion charge(hac::Context& ctx, double seconds) override {
    ++charges;
    log(ctx, "charge " + std::to_string(seconds) + " s at " + cell(body_.position()));
    return body_.charge(ctx, seconds);
  }
  void settle(hac::Context& ctx) override { body_.settle(ctx); }
  void inject_drain(hac::Context& ctx, double joules_left) override { body_.inject_drain(ctx, joules_left); }

  static inline std::uint64_t moves = 0, loads = 0, charges = 0;  // this process hosts one robot

 private:
  std::string cell(hac::fleet::CellIndex c) const {
    const auto rc = map_.cell(c);
    return "(" + std::to_string(rc.row) + "," + std::to_string(rc.col) + ")";
  }
  void log(hac::Context& ctx, const std::string& what) const {
    std::printf("[%9.1f s] robot %u: %s\n", static_cast<double>(ctx.now().count()) * 1e-9, robot_, what.c_str());
  }
  hac::fleet::SimDriver body_;
  const hac::mapping::GridMap& map_;
  hac::fleet::RobotId robot_;
  bool verbose_;
};

/// Ctrl-C or SIGTERM: stop after the current tick (or stop waiting for the run), so that
/// the process never dies inside a shared-memory publish (that can leave RouDi deadlocked).
std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) {
  g_stop.store(true);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"embedded_robot: one robot's control software, joining a hacfrl run over shared memory"};
  std::string group, config;
  std::vector<std::string> sets;
  std::uint32_t member = 0, procs = 1;
  std::vector<std::uint32_t> embed;
  bool verbose = false;
  app.add_option("--group", group, "the run's group name (hacfrl run --group)")->required();
  app.add_option("--member", member, "this process's member index (printed by hacfrl run)")->required();
  app.add_option("--procs", procs, "the run's --procs")->check(CLI::Range(1u, 63u));
  app.add_option("--embed", embed, "the run's --embed list, in its order")->required();
  app.add_option("--config", config, "the run's configuration file");
  app.add_option("--set", sets, "the run's --set KEY=VALUE overrides")->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app.add_flag("--verbose", verbose, "log every move, not only handling and charging");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints the message (or the help)
    return rc == 0 ? 0 : 2;
  }
  if (!hacfrl_telemetry::valid_name(group)) {
    std::fprintf(stderr,
                 "embedded_robot: --group %s: a name of 1 to 64 letters, digits, '-', '_' or '.'\n",
                 group.c_str());
    return 2;
  }

  hac::fleet::FleetConfig cfg;
  if (!config.empty()) {
    auto c = hac::fleet::load_config_yaml(config);
    if (!c) {
      std::fprintf(stderr, "embedded_robot: %s\n", c.error().message().c_str());
      return 2;
    }
    cfg = std::move(*c);
  }
  for (const std::string& s : sets)
    if (auto ok = hac::fleet::apply_config_override(cfg, s); !ok) {
      std::fprintf(stderr, "embedded_robot: %s\n", ok.error().message().c_str());
      return 2;
    }
  if (auto ok = hac::fleet::validate_config(cfg); !ok) {
    std::fprintf(stderr, "embedded_robot: %s\n", ok.error().message().c_str());
    return 2;
  }
  const auto total = static_cast<std::uint32_t>(procs + embed.size());
  if (member < procs || member >= total) {
    std::fprintf(stderr, "embedded_robot: --member %u: the embedded members are %u..%u\n", member, procs, total - 1);
    return 2;
  }
  // What can be checked here is, at once; the run checks the rest when we join it.
  for (std::size_t i = 0; i < embed.size(); ++i)
    if (embed[i] >= cfg.robots ||
        std::find(embed.begin(), embed.begin() + static_cast<std::ptrdiff_t>(i), embed[i]) !=
            embed.begin() + static_cast<std::ptrdiff_t>(i)) {
      std::fprintf(
          stderr,
          "embedded_robot: --embed %u: not a robot of this fleet (0 to %zu), or given twice\n",
          embed[i], cfg.robots - 1);
      return 2;
    }
  const std::uint32_t robot = embed[member - procs];

  hac::fleet::RunHooks hooks;
  hooks.procs = total;
  hooks.proc_index = member;
  hooks.embedded.assign(embed.begin(), embed.end());
  hooks.stop_requested = &g_stop;
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  hooks.join_group =
      [&](hac::ActorSystem& sys) -> std::expected<std::unique_ptr<hac::ProcessGroup>, std::string> {
    auto g = hac::transport::open_process_group(sys, group, member, total, std::chrono::seconds(60),
                                                &g_stop);
    if (!g && g.error().code == hac::transport::TransportErrc::cancelled)
      return std::unexpected("interrupted while waiting for the run (" + g.error().what + ")");
    if (!g) return std::unexpected(g.error().message());
    return std::move(*g);
  };
  hooks.make_driver = [verbose](hac::fleet::World& world, hac::fleet::RobotId r, hac::fleet::CellIndex start,
                                double battery) -> std::unique_ptr<hac::fleet::Driver> {
    return std::make_unique<RobotSoftware>(world, r, start, battery, verbose);
  };
  std::printf("embedded_robot: robot %u joins group %s as member %u of %u\n", robot, group.c_str(), member, total);
  auto out = hac::fleet::run_simulation(cfg, hooks);
  if (!out) {
    std::fprintf(stderr, "embedded_robot: %s\n", out.error().message.c_str());
    return out.error().bad_input ? 2 : 1;
  }
  std::printf("embedded_robot: robot %u done: %llu moves, %llu loads handled, %llu charges\n", robot,
              static_cast<unsigned long long>(RobotSoftware::moves), static_cast<unsigned long long>(RobotSoftware::loads),
              static_cast<unsigned long long>(RobotSoftware::charges));
  return 0;
}
