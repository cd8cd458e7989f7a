// The second process of a transport benchmark: the program re-runs itself as a child with
// `--child ...` arguments. The child reports "READY <value>" on stdout and leaves when its
// stdin reaches EOF (the parent closed it or died).
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

extern char** environ;

namespace bench {

class Child {
 public:
  /// Starts /proc/self/exe with `args`.
  explicit Child(const std::vector<std::string>& args) {
    int in[2], out[2];
    if (::pipe2(in, O_CLOEXEC) != 0 || ::pipe2(out, O_CLOEXEC) != 0) return;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, in[0], 0);
    posix_spawn_file_actions_adddup2(&fa, out[1], 1);
    std::vector<std::string> all{"/proc/self/exe"};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (::posix_spawn(&pid_, "/proc/self/exe", &fa, nullptr, argv.data(), environ) != 0) pid_ = 0;
    posix_spawn_file_actions_destroy(&fa);
    ::close(in[0]);
    ::close(out[1]);
    stdin_ = in[1];
    stdout_ = out[0];
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    if (stdin_ >= 0) ::close(stdin_);
    if (pid_ > 0) {
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      while (::waitpid(pid_, nullptr, WNOHANG) != pid_) {
        if (std::chrono::steady_clock::now() > deadline) {
          ::kill(pid_, SIGKILL);
          ::waitpid(pid_, nullptr, 0);
          break;
        }
        ::usleep(2000);
      }
    }
    if (stdout_ >= 0) ::close(stdout_);
  }
  bool started() const { return pid_ > 0; }

  /// The value of the child's "READY <value>" line, or nullopt after 20 s or at EOF.
  std::optional<std::uint64_t> ready() {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    std::string buf;
    for (;;) {
      if (auto nl = buf.find('\n'); nl != std::string::npos) {
        if (buf.rfind("READY ", 0) != 0) return std::nullopt;
        return std::stoull(buf.substr(6, nl - 6));
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd p{stdout_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char c[128];
      const ssize_t n = ::read(stdout_, c, sizeof c);
      if (n <= 0) return std::nullopt;
      buf.append(c, static_cast<std::size_t>(n));
    }
  }

 private:
  pid_t pid_ = 0;
  int stdin_ = -1;
  int stdout_ = -1;
};

/// Blocks until stdin reaches EOF (the child's way to learn that the parent is done).
inline void wait_for_stdin_eof() {
  char buf[64];
  while (::read(0, buf, sizeof buf) > 0) {
  }
}

inline void print_ready(std::uint64_t value) {
  std::printf("READY %llu\n", static_cast<unsigned long long>(value));
  std::fflush(stdout);
}

/// The q-quantile (0..1) of `v` (sorted in place).
inline double quantile(std::vector<double>& v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

inline double median(std::vector<double> v) { return quantile(v, 0.5); }

/// A fleet name no other run uses at the same time.
inline std::string unique_fleet(const char* prefix) {
  std::string s = std::to_string(::getpid());
  s.insert(0, prefix);
  return s;
}

}  // namespace bench
