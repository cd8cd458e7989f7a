#include "hac/transport/name_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

namespace hac::transport {

std::expected<NameLock, NameLock::Refusal> NameLock::acquire(const std::string& name) {
  const std::string path = "/tmp/hacfrl-" + name + ".lock";
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0666);
  if (fd < 0)
    return std::unexpected(Refusal{"", "cannot open " + path + ": " + std::strerror(errno)});
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    char pid[24] = {};
    const ssize_t n = ::pread(fd, pid, sizeof pid - 1, 0);
    ::close(fd);
    if (err != EWOULDBLOCK)
      return std::unexpected(Refusal{"", "cannot lock " + path + ": " + std::strerror(err)});
    return std::unexpected(Refusal{
        n > 0 ? std::string(pid, static_cast<std::size_t>(n)) : std::string(), path + " is held"});
  }
  // Only refusal messages read it: the lock itself is what counts.
  const std::string me = std::to_string(::getpid());
  if (::ftruncate(fd, 0) == 0) (void)!::pwrite(fd, me.data(), me.size(), 0);
  return NameLock(fd);
}

NameLock& NameLock::operator=(NameLock&& o) noexcept {
  std::swap(fd_, o.fd_);
  return *this;
}

NameLock::~NameLock() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace hac::transport
