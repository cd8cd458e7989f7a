#pragma once
/// \file
/// One holder per name across the machine: an exclusive flock on a file in /tmp, held
/// while the object lives and released when its process ends, however it ends. For the
/// names a process must not share with another (a transport's node, a telemetry topic).

#include <expected>
#include <string>

namespace hac::transport {

class NameLock {
 public:
  /// Why acquire() failed: `holder_pid` is the holder's pid as it wrote it ("" if unknown,
  /// or if the lock file could not be opened or locked at all: then `what` says why).
  struct Refusal {
    std::string holder_pid;
    std::string what;
  };
  /// Locks `/tmp/hacfrl-<name>.lock` (created if need be) and writes this process's pid into
  /// it. `name` must be a valid file name. Thread-safe.
  static std::expected<NameLock, Refusal> acquire(const std::string& name);

  NameLock(NameLock&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  NameLock& operator=(NameLock&& o) noexcept;
  NameLock(const NameLock&) = delete;
  NameLock& operator=(const NameLock&) = delete;
  ~NameLock();

 private:
  explicit NameLock(int fd) : fd_(fd) {}
  int fd_ = -1;
};

}  // namespace hac::transport
