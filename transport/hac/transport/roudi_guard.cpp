#include "hac/transport/roudi_guard.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <sys/statvfs.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include "iceoryx_hoofs/log/logmanager.hpp"
#include "iceoryx_posh/runtime/posh_runtime.hpp"

extern char** environ;

namespace hac::transport {
namespace {

using namespace std::chrono_literals;

// iceoryx 2.0 on Linux: RouDi's socket and lock (platform_settings.hpp, iceoryx_posh_types.hpp).
constexpr const char* roudi_socket_path = "/tmp/roudi";
constexpr const char* roudi_lock_path = "/tmp/iox-unique-roudi.lock";
// Ours (scripts/roudi.sh uses the start lock and the owner record too).
constexpr const char* start_lock_path = "/tmp/hacfrl-roudi-start.lock";
constexpr const char* users_lock_path = "/tmp/hacfrl-roudi-users.lock";
constexpr const char* owner_record_path = "/tmp/hacfrl-roudi-guard.pid";

TransportError sys_error(std::string what) {
  what += ": ";
  what += std::strerror(errno);
  return {TransportErrc::io_error, std::move(what)};
}

int open_lock_file(const char* path) {
  // 0660: the group that may use RouDi may take the locks; nobody else can touch them.
  return ::open(path, O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0660);
}

/// Holds /tmp/hacfrl-roudi-start.lock exclusively while alive.
class StartLock {
 public:
  StartLock() {
    fd_ = open_lock_file(start_lock_path);
    if (fd_ < 0) return;
    // Bounded: a start or stop holds it for seconds at most.
    const auto deadline = std::chrono::steady_clock::now() + 60s;
    for (;;) {
      if (::flock(fd_, LOCK_EX | LOCK_NB) == 0) {
        locked_ = true;
        return;
      }
      if ((errno != EWOULDBLOCK && errno != EINTR) || std::chrono::steady_clock::now() > deadline) return;
      std::this_thread::sleep_for(5ms);
    }
  }
  ~StartLock() {
    if (fd_ >= 0) ::close(fd_);  // closing drops the lock
  }
  StartLock(const StartLock&) = delete;
  StartLock& operator=(const StartLock&) = delete;
  bool locked() const { return locked_; }

 private:
  int fd_ = -1;
  bool locked_ = false;
};

bool socket_answers() {
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, roudi_socket_path, sizeof(addr.sun_path) - 1);
  // A datagram connect only checks that someone is bound to the name: RouDi sees nothing.
  const bool ok = ::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0;
  ::close(fd);
  return ok;
}

bool roudi_lock_held() {
  const int fd = ::open(roudi_lock_path, O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) return false;
  bool held = false;
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    held = errno == EWOULDBLOCK;
  }
  ::close(fd);
  return held;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string tail(const std::string& s, std::size_t n) { return s.size() <= n ? s : s.substr(s.size() - n); }

bool is_roudi_process(pid_t pid) {
  if (pid <= 0) return false;
  std::string comm = read_file("/proc/" + std::to_string(pid) + "/comm");
  while (!comm.empty() && (comm.back() == '\n' || comm.back() == ' ')) comm.pop_back();
  if (comm != "iox-roudi") return false;
  // A zombie has exited already (its parent has not reaped it yet).
  const std::string stat = read_file("/proc/" + std::to_string(pid) + "/stat");
  const auto paren = stat.rfind(')');
  return paren == std::string::npos || paren + 2 >= stat.size() || stat[paren + 2] != 'Z';
}

/// The pid of a live iox-roudi process visible here, or 0.
pid_t find_roudi_pid() {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/proc", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    const auto pid = static_cast<pid_t>(std::stol(name));
    if (is_roudi_process(pid)) return pid;
  }
  return 0;
}

/// Context switches of both kinds so far of `pid`'s thread named `name`, or -1 if none.
long long thread_switches(pid_t pid, const std::string& name) {
  std::error_code ec;
  const std::string tasks = "/proc/" + std::to_string(pid) + "/task";
  for (const auto& entry : std::filesystem::directory_iterator(tasks, ec)) {
    std::string comm = read_file(entry.path().string() + "/comm");
    while (!comm.empty() && comm.back() == '\n') comm.pop_back();
    if (comm != name) continue;
    std::ifstream status(entry.path().string() + "/status");
    long long sum = 0;
    int found = 0;
    for (std::string line; std::getline(status, line);) {
      if (line.rfind("voluntary_ctxt_switches:", 0) == 0 ||
          line.rfind("nonvoluntary_ctxt_switches:", 0) == 0) {
        sum += std::atoll(line.c_str() + line.find(':') + 1);
        ++found;
      }
    }
    return found == 2 ? sum : -1;
  }
  return -1;
}

pid_t read_owner_record() {
  const std::string s = read_file(owner_record_path);
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  return (end != s.c_str() && v > 0) ? static_cast<pid_t>(v) : 0;
}

bool executable(const std::string& path) { return !path.empty() && ::access(path.c_str(), X_OK) == 0; }

std::string find_binary(const RoudiOptions& o) {
  if (!o.binary.empty()) return o.binary;
  if (const char* env = std::getenv("HAC_ROUDI_BIN"); env && *env) return env;
  if (const char* path = std::getenv("PATH")) {
    std::stringstream ss(path);
    std::string dir;
    while (std::getline(ss, dir, ':')) {
      if (dir.empty()) continue;
      std::string candidate = dir + "/iox-roudi";
      if (executable(candidate)) return candidate;
    }
  }
  return "/usr/bin/iox-roudi";
}

std::string find_config(const RoudiOptions& o) {
  if (!o.config.empty()) return o.config;
  if (const char* env = std::getenv("HAC_ROUDI_CONFIG"); env && *env) return env;
  for (const char* candidate : {HAC_TRANSPORT_SOURCE_CONFIG, HAC_TRANSPORT_INSTALLED_CONFIG}) {
    if (::access(candidate, R_OK) == 0) return candidate;
  }
  return {};
}

/// Stops the RouDi a guard started if nobody uses RouDi any more. Caller holds the start lock.
void stop_guard_roudi_if_unused() noexcept {
  const int fd = open_lock_file(users_lock_path);
  if (fd < 0) return;
  const bool last_user = ::flock(fd, LOCK_EX | LOCK_NB) == 0;
  if (last_user) {
    const pid_t pid = read_owner_record();
    if (is_roudi_process(pid)) {
      ::kill(pid, SIGTERM);
      // RouDi exits in about 2 s; reap it if it is our child, else watch its lock go.
      const auto deadline = std::chrono::steady_clock::now() + 15s;
      while (std::chrono::steady_clock::now() < deadline) {
        int status = 0;
        if (::waitpid(pid, &status, WNOHANG) == pid) break;
        if (!is_roudi_process(pid)) break;
        std::this_thread::sleep_for(20ms);
      }
      if (is_roudi_process(pid)) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, nullptr, WNOHANG);
      }
    }
    ::unlink(owner_record_path);
  }
  ::close(fd);  // drops the exclusive lock, if we got it
}

// The process's registration with RouDi (ensure_iceoryx_runtime).
std::mutex runtime_mutex;
pid_t runtime_pid = 0;
int runtime_users_fd = -1;

void at_exit_after_iceoryx() {
  // Runs after iceoryx's runtime was destroyed (registered before it was created), so this
  // process no longer counts for RouDi: if it was the last user, stop a guard's RouDi now.
  if (runtime_pid != ::getpid()) return;  // a fork child: the parent owns the registration
  StartLock lock;
  if (runtime_users_fd >= 0) ::close(runtime_users_fd);
  runtime_users_fd = -1;
  if (lock.locked()) stop_guard_roudi_if_unused();
}

}  // namespace

bool RoudiGuard::running() { return socket_answers() || roudi_lock_held(); }

bool detail::thread_stalled(pid_t pid, const std::string& name, std::chrono::milliseconds window) {
  const long long first = thread_switches(pid, name);
  if (first < 0) return false;
  const auto deadline = std::chrono::steady_clock::now() + window;
  while (std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(10ms);
    const long long now = thread_switches(pid, name);
    if (now != first) return false;  // it ran (or is gone)
  }
  return true;
}

std::expected<void, TransportError> RoudiGuard::check_responsive(std::chrono::milliseconds window) {
  const pid_t pid = find_roudi_pid();
  if (pid == 0 || !detail::thread_stalled(pid, "Mon+Discover", window)) return {};
  const std::string p = std::to_string(pid);
  return std::unexpected(TransportError{
      TransportErrc::roudi_unresponsive,
      "RouDi (pid " + p + ") is deadlocked: its monitoring thread has not run for " +
          std::to_string(window.count()) +
          " ms, so it would never answer this process (iceoryx 2.0 ends up so when a process "
          "is killed inside publish(), iceoryx issue 1711). Restart it: `scripts/roudi.sh "
          "stop <state-dir>` then `start` (or `kill -9 " +
          p +
          "`; a deadlocked RouDi ignores "
          "SIGTERM)"});
}

std::expected<void, TransportError> RoudiGuard::check_shm_space(std::uint64_t min_free_bytes,
                                                                const std::string& dir) {
  struct statvfs st{};
  if (::statvfs(dir.c_str(), &st) != 0) {
    return std::unexpected(TransportError{
        TransportErrc::shm_too_small,
        dir + " is not available (" + std::strerror(errno) + "); iceoryx needs a tmpfs there"});
  }
  const std::uint64_t free_bytes = static_cast<std::uint64_t>(st.f_bavail) * st.f_frsize;
  if (free_bytes < min_free_bytes) {
    return std::unexpected(TransportError{
        TransportErrc::shm_too_small,
        dir + " has " + std::to_string(free_bytes >> 20) + " MiB free, RouDi needs about " +
            std::to_string(min_free_bytes >> 20) +
            " MiB (enlarge it: `mount -o remount,size=512M " + dir +
            "`, or `docker run --shm-size=512m`)"});
  }
  return {};
}

std::expected<RoudiGuard, TransportError> RoudiGuard::acquire(const RoudiOptions& options) {
  StartLock lock;
  if (!lock.locked()) return std::unexpected(sys_error(std::string("cannot lock ") + start_lock_path));
  RoudiGuard g;
  g.users_fd_ = open_lock_file(users_lock_path);
  // On failure the share is dropped directly: release() would wait for the start lock,
  // which this thread holds.
  auto fail = [&g](TransportError e) -> std::expected<RoudiGuard, TransportError> {
    if (g.users_fd_ >= 0) ::close(g.users_fd_);
    g.users_fd_ = -1;
    return std::unexpected(std::move(e));
  };
  if (g.users_fd_ < 0 || ::flock(g.users_fd_, LOCK_SH) != 0)
    return fail(sys_error(std::string("cannot lock ") + users_lock_path));
  if (running()) return g;
  if (!options.start_if_absent) {
    return fail(TransportError{
        TransportErrc::roudi_not_running,
        "no RouDi runs (start one with `scripts/roudi.sh start <state-dir>`)"});
  }
  if (auto space = check_shm_space(options.min_free_shm_bytes); !space) return fail(space.error());
  const std::string binary = find_binary(options);
  if (!executable(binary)) {
    return fail(TransportError{TransportErrc::roudi_start_failed,
                                          "no RouDi program at '" + binary + "' (apt-get install iceoryx)"});
  }
  const std::string config = find_config(options);
  if (!config.empty() && ::access(config.c_str(), R_OK) != 0) {
    return fail(TransportError{TransportErrc::roudi_start_failed,
                                          "RouDi config '" + config + "' is not readable"});
  }
  const std::string log = options.log_file.empty() ? "/tmp/hacfrl-roudi.log" : options.log_file;

  std::vector<std::string> args{binary, "-m", "on", "-k", "2", "-l", "warning"};
  if (!config.empty()) {
    args.push_back("-c");
    args.push_back(config);
  }
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t fa;
  posix_spawnattr_t attr;
  posix_spawn_file_actions_init(&fa);
  posix_spawnattr_init(&attr);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0640);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  // RouDi outlives this process: it must not keep our pipes or sockets open.
  posix_spawn_file_actions_addclosefrom_np(&fa, 3);
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  for (int s : {SIGINT, SIGTERM, SIGPIPE, SIGHUP, SIGCHLD}) sigaddset(&defaults, s);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  // Its own session: a Ctrl-C meant for this program must not kill the shared RouDi.
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSID | POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  pid_t pid = 0;
  const int rc = ::posix_spawn(&pid, binary.c_str(), &fa, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) {
    errno = rc;
    return fail(sys_error("posix_spawn " + binary));
  }

  const auto deadline = std::chrono::steady_clock::now() + options.ready_timeout;
  for (;;) {
    const std::string out = read_file(log);
    if (out.find("RouDi is ready for clients") != std::string::npos) break;
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      return fail(TransportError{TransportErrc::roudi_start_failed,
                                            "iox-roudi exited during start-up; its log (" + log +
                                                ") ends with: " + tail(out, 600)});
    }
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGTERM);
      ::waitpid(pid, nullptr, 0);
      return fail(TransportError{
          TransportErrc::roudi_start_failed,
          "iox-roudi not ready after " + std::to_string(options.ready_timeout.count()) +
              " ms; its log (" + log + ") ends with: " + tail(out, 600)});
    }
    std::this_thread::sleep_for(20ms);
  }
  if (FILE* f = std::fopen(owner_record_path, "w")) {
    std::fprintf(f, "%d\n", static_cast<int>(pid));
    std::fclose(f);
  }
  g.started_ = true;
  g.pid_ = pid;
  return g;
}

RoudiGuard::RoudiGuard(RoudiGuard&& o) noexcept
    : users_fd_(std::exchange(o.users_fd_, -1)), started_(o.started_), pid_(o.pid_) {}

RoudiGuard& RoudiGuard::operator=(RoudiGuard&& o) noexcept {
  if (this != &o) {
    release();
    users_fd_ = std::exchange(o.users_fd_, -1);
    started_ = o.started_;
    pid_ = o.pid_;
  }
  return *this;
}

RoudiGuard::~RoudiGuard() { release(); }

void RoudiGuard::release() noexcept {
  if (users_fd_ < 0) return;
  StartLock lock;
  ::close(users_fd_);  // our share ends
  users_fd_ = -1;
  // If this process is registered with RouDi, its own share stays until exit, so this finds
  // another user and leaves RouDi running; at_exit_after_iceoryx() checks again then.
  if (lock.locked()) stop_guard_roudi_if_unused();
}

std::expected<void, TransportError> ensure_iceoryx_runtime() {
  std::lock_guard guard(runtime_mutex);
  const pid_t self = ::getpid();
  if (runtime_pid == self) return {};
  if (runtime_pid != 0) {
    return std::unexpected(TransportError{
        TransportErrc::wrong_process,
        "iceoryx was initialised before fork(); a child must exec a program to use it"});
  }
  StartLock lock;  // nobody may stop RouDi between the check and the registration
  if (!RoudiGuard::running()) {
    return std::unexpected(TransportError{
        TransportErrc::roudi_not_running,
        "no RouDi runs: start one with `scripts/roudi.sh start <state-dir>` or hold a "
        "hac::transport::RoudiGuard"});
  }
  if (auto ok = RoudiGuard::check_responsive(); !ok) return ok;
  runtime_users_fd = open_lock_file(users_lock_path);
  if (runtime_users_fd < 0 || ::flock(runtime_users_fd, LOCK_SH) != 0)
    return std::unexpected(sys_error(std::string("cannot lock ") + users_lock_path));
  static const bool registered = std::atexit(&at_exit_after_iceoryx) == 0;
  (void)registered;
  iox::log::LogManager::GetLogManager().SetDefaultLogLevel(iox::log::LogLevel::kWarn,
                                                           iox::log::LogLevelOutput::kHideLogLevel);
  const std::string name = "hacfrl_" + std::to_string(self);
  iox::runtime::PoshRuntime::initRuntime(iox::RuntimeName_t(iox::cxx::TruncateToCapacity, name.c_str()));
  runtime_pid = self;
  return {};
}

}  // namespace hac::transport
