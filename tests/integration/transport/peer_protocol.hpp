#pragma once
/// \file
/// What the integration tests and their peer process (transport_peer) say to each other,
/// and the helpers to start that process. Message types carry explicit wire names, so both
/// programs agree on the type ids.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "hac/runtime/actor_system.hpp"

extern char** environ;

namespace hac::transport::test {

struct Add {
  static constexpr std::string_view hac_type_name = "tt.Add";
  std::int64_t n = 0;
};
struct GetSum {
  static constexpr std::string_view hac_type_name = "tt.GetSum";
  std::int64_t unused = 0;
};
struct Sum {
  static constexpr std::string_view hac_type_name = "tt.Sum";
  std::int64_t value = 0;
};
/// One item of a stream: sender `sender`'s item number `n` (from 0).
struct Seq {
  static constexpr std::string_view hac_type_name = "tt.Seq";
  std::uint32_t sender = 0;
  std::uint32_t pad = 0;
  std::uint64_t n = 0;
};
/// Asks the peer's service to stream `per_sender` Seq items from each of `senders` actors.
struct StreamTo {
  static constexpr std::string_view hac_type_name = "tt.StreamTo";
  ActorRef target;
  std::uint32_t senders = 1;
  std::uint32_t pad = 0;
  std::uint64_t per_sender = 0;
};
/// Asks the peer's service to request Ping from `target` and to send the answer back as Report.
struct AskBack {
  static constexpr std::string_view hac_type_name = "tt.AskBack";
  ActorRef target;
};
struct Ping {
  static constexpr std::string_view hac_type_name = "tt.Ping";
  std::uint64_t k = 0;
};
struct Pong {
  static constexpr std::string_view hac_type_name = "tt.Pong";
  std::uint64_t k = 0;
};
struct Report {
  static constexpr std::string_view hac_type_name = "tt.Report";
  std::uint64_t value = 0;
};

/// A large message (its own chunk when bigger than a batch): the peer answers the byte sum.
struct Blob {
  static constexpr std::string_view hac_type_name = "tt.Blob";
  std::vector<std::uint8_t> bytes;
};

}  // namespace hac::transport::test

template <>
struct hac::Codec<hac::transport::test::Blob> {
  static bool encode(const hac::transport::test::Blob& b, ByteWriter& w) {
    const auto n = static_cast<std::uint32_t>(b.bytes.size());
    return w.write(n) && w.write(b.bytes.data(), n);
  }
  static bool decode(ByteReader& r, hac::transport::test::Blob& b) {
    std::uint32_t n = 0;
    if (!r.read(n) || n > r.remaining()) return false;
    b.bytes.resize(n);
    return r.read(b.bytes.data(), n);
  }
};

namespace hac::transport::test {

/// A child process with a pipe to its stdin (closing it asks the child to exit) and one
/// from its stdout. Owner-only.
class ChildProcess {
 public:
  /// Starts `program` with `args` (argv[0] is added).
  static std::optional<ChildProcess> spawn(const std::string& program, const std::vector<std::string>& args) {
    int in[2], out[2];
    if (::pipe2(in, O_CLOEXEC) != 0) return std::nullopt;
    if (::pipe2(out, O_CLOEXEC) != 0) return std::nullopt;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, in[0], 0);
    posix_spawn_file_actions_adddup2(&fa, out[1], 1);
    std::vector<std::string> all{program};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    const int rc = ::posix_spawn(&pid, program.c_str(), &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    ::close(in[0]);
    ::close(out[1]);
    if (rc != 0) {
      ::close(in[1]);
      ::close(out[0]);
      return std::nullopt;
    }
    ChildProcess c;
    c.pid_ = pid;
    c.stdin_ = in[1];
    c.stdout_ = out[0];
    return c;
  }

  ChildProcess(ChildProcess&& o) noexcept
      : pid_(std::exchange(o.pid_, 0)), stdin_(std::exchange(o.stdin_, -1)),
        stdout_(std::exchange(o.stdout_, -1)), buffer_(std::move(o.buffer_)) {}
  ChildProcess& operator=(ChildProcess&&) = delete;
  ~ChildProcess() {
    close_stdin();
    if (pid_ > 0) {
      // Bounded: a child that does not leave on EOF is killed.
      if (!wait_exit(std::chrono::seconds(10))) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, nullptr, 0);
      }
    }
    if (stdout_ >= 0) ::close(stdout_);
  }

  pid_t pid() const { return pid_; }

  /// The next line of the child's stdout, or nullopt after `timeout` or at EOF.
  std::optional<std::string> read_line(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      if (auto nl = buffer_.find('\n'); nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd p{stdout_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char buf[256];
      const ssize_t n = ::read(stdout_, buf, sizeof buf);
      if (n <= 0) return std::nullopt;
      buffer_.append(buf, static_cast<std::size_t>(n));
    }
  }

  /// Asks the child to exit (it watches its stdin for EOF).
  void close_stdin() {
    if (stdin_ >= 0) ::close(stdin_);
    stdin_ = -1;
  }

  /// Waits for the child to exit; true if it did within `timeout`. Sets exit_status().
  bool wait_exit(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (pid_ > 0) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        status_ = status;
        pid_ = 0;
        return true;
      }
      if (std::chrono::steady_clock::now() > deadline) return false;
      ::usleep(5000);
    }
    return true;
  }
  int exit_status() const { return status_; }

 private:
  ChildProcess() = default;
  pid_t pid_ = 0;
  int stdin_ = -1;
  int stdout_ = -1;
  int status_ = 0;
  std::string buffer_;
};

}  // namespace hac::transport::test
