#include "procs.hpp"

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <hac/transport/shm_transport.hpp>
#include <thread>

extern char** environ;

namespace hacfrl_app {


std::expected<Members, std::string> Members::start(const std::vector<std::string>& argv, std::uint32_t procs,
                                                   const std::string& group) {
  Members m;
  // The program itself, by its real path (so that the members run the same build, and
  // show as hacfrl in ps, not as exe).
  std::error_code ec;
  const std::string self = std::filesystem::read_symlink("/proc/self/exe", ec).string();
  if (ec) return std::unexpected("--procs: cannot find this program's path: " + ec.message());
  for (std::uint32_t i = 1; i < procs; ++i) {
    std::vector<std::string> args;
    for (std::size_t k = 0; k < argv.size(); ++k) {  // without the user's --group, set below
      if (argv[k] == "--group" && k + 1 < argv.size()) {
        ++k;
        continue;
      }
      if (argv[k].rfind("--group=", 0) == 0) continue;
      args.push_back(argv[k]);
    }
    args.insert(args.end(), {"--member", std::to_string(i), "--group", group, "--no-progress"});
    std::vector<char*> cargs;
    for (std::string& a : args) cargs.push_back(a.data());
    cargs.push_back(nullptr);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, self.c_str(), nullptr, nullptr, cargs.data(), environ);
    if (rc != 0) return std::unexpected("--procs: cannot start member " + std::to_string(i) + ": " + std::strerror(rc));
    m.pids_.push_back(pid);
  }
  return m;
}

Members::Members(Members&& o) noexcept : pids_(std::move(o.pids_)) { o.pids_.clear(); }
Members& Members::operator=(Members&& o) noexcept {
  std::swap(pids_, o.pids_);
  return *this;
}

Members::~Members() {
  // SIGTERM: each stops after its current tick (or when it finds us gone); wait() kills
  // those still there after 10 s.
  for (pid_t p : pids_) kill(p, SIGTERM);
  (void)wait(std::chrono::seconds(10));
}

std::expected<void, std::string> Members::wait(std::chrono::seconds timeout, const std::vector<std::uint32_t>& lost,
                                               std::vector<std::string>* notes) {
  std::string first;
  for (std::size_t i = 0; i < pids_.size(); ++i) {
    int status = 0;
    // Poll: a member that hangs (for example on a RouDi that dropped it) must not hang us.
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    pid_t r = 0;
    while ((r = waitpid(pids_[i], &status, WNOHANG)) == 0 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (r == 0) {
      kill(pids_[i], SIGKILL);
      waitpid(pids_[i], &status, 0);
      if (first.empty())
        first = "--procs: member " + std::to_string(i + 1) + " did not exit within " + std::to_string(timeout.count()) +
                " s of the run's end; killed";
      continue;
    }
    if (r < 0) continue;
    std::string why;
    if (WIFEXITED(status) && WEXITSTATUS(status) != 0) why = "exited with status " + std::to_string(WEXITSTATUS(status));
    if (WIFSIGNALED(status)) why = std::string("was killed by signal ") + strsignal(WTERMSIG(status));
    const bool was_lost = std::find(lost.begin(), lost.end(), static_cast<std::uint32_t>(i + 1)) != lost.end();
    if (was_lost) {
      if (notes) notes->push_back("member " + std::to_string(i + 1) + " " + (why.empty() ? "exited" : why));
      continue;
    }
    if (!why.empty() && first.empty()) first = "--procs: member " + std::to_string(i + 1) + " " + why;
  }
  pids_.clear();
  if (!first.empty()) return std::unexpected(first);
  return {};
}

namespace {
std::atomic<bool> g_stop{false};
std::atomic<std::int64_t> g_first_signal_ns{0};
static_assert(std::atomic<bool>::is_always_lock_free);  // set from a signal handler
static_assert(std::atomic<std::int64_t>::is_always_lock_free);
extern "C" void on_stop_signal(int sig) {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);  // async-signal-safe
  const std::int64_t now = std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
  if (!g_stop.exchange(true)) {
    g_first_signal_ns.store(now);
    return;
  }
  // A second signal does as the default would, unless it comes within a second of the
  // first: then it is one request delivered twice (timeout(1), for one, sends it to its
  // child and again to its process group), and killing the run would lose its results.
  if (now - g_first_signal_ns.load() >= 1'000'000'000) {
    signal(sig, SIG_DFL);
    raise(sig);
  }
}
}  // namespace

const std::atomic<bool>& stop_requested() { return g_stop; }

void stop_at_a_safe_point_on_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

void join_over_shm(hac::fleet::RunHooks& hooks, std::uint32_t procs, std::uint32_t index, const std::string& group) {
  hooks.procs = procs;
  hooks.proc_index = index;
  hooks.join_group =
      [procs, index, group](
          hac::ActorSystem& sys) -> std::expected<std::unique_ptr<hac::ProcessGroup>, std::string> {
    auto g = hac::transport::open_process_group(sys, group, index, procs, std::chrono::seconds(60),
                                                &g_stop);
    if (!g && g.error().code == hac::transport::TransportErrc::cancelled)
      return std::unexpected("interrupted while waiting for the other members (" + g.error().what +
                             ")");
    if (!g) return std::unexpected(g.error().message());
    return std::move(*g);
  };
}

}  // namespace hacfrl_app
