#pragma once
/// \file
/// Helpers shared by the runtime's stress tests: process memory and CPU readings, a scale
/// factor for sanitizer builds, bounded waits, and a "chaos preempter" that injects random
/// delays into random threads of the process (signals whose handler spins), which widens
/// the windows of races in lock-free code without touching the runtime's sources.

#include <gtest/gtest.h>

#include <dirent.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

namespace hac::stress {

using namespace std::chrono_literals;

/// True in TSan or ASan builds (GCC defines these macros).
constexpr bool sanitized() {
#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__) || defined(HAC_SANITIZED)
  return true;
#else
  return false;
#endif
}
constexpr bool thread_sanitized() {
#if defined(__SANITIZE_THREAD__)
  return true;
#else
  return false;
#endif
}

/// Workload sizes: full in Release, smaller under sanitizers (TSan runs ~10x slower).
inline std::uint64_t scaled(std::uint64_t full, std::uint64_t tsan, std::uint64_t asan) {
#if defined(__SANITIZE_THREAD__)
  (void)full; (void)asan;
  return tsan;
#elif defined(__SANITIZE_ADDRESS__) || defined(HAC_SANITIZED)
  (void)full; (void)tsan;
  return asan;
#else
  (void)tsan; (void)asan;
  return full;
#endif
}

/// Resident set size of this process in bytes (/proc/self/statm, second field).
inline std::uint64_t rss_bytes() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0;
  unsigned long size = 0, resident = 0;
  const int got = std::fscanf(f, "%lu %lu", &size, &resident);
  std::fclose(f);
  if (got != 2) return 0;
  return static_cast<std::uint64_t>(resident) * static_cast<std::uint64_t>(sysconf(_SC_PAGESIZE));
}

/// CPU time used by the whole process (all threads), in nanoseconds.
inline std::int64_t process_cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

/// Spins (yielding) until `pred` holds or `timeout` passes; returns pred().
template <class Pred>
bool wait_until(Pred pred, std::chrono::nanoseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() >= deadline) return pred();
    std::this_thread::sleep_for(50us);
  }
  return true;
}

/// Mail that reached no handler: dead letters, plus (where the runtime counts them apart)
/// self-addressed timers that outlived their actor.
template <class Stats>
std::uint64_t undelivered(const Stats& s) {
  if constexpr (requires { s.stale_timers; }) {
    return s.dead_letters + s.stale_timers;
  } else {
    return s.dead_letters;
  }
}

/// Reports a figure both in the test's XML properties and on stdout.
inline void report(const std::string& key, double value, const char* unit) {
  ::testing::Test::RecordProperty(key, std::to_string(value));
  std::printf("[ FIGURE   ] %s = %.3f %s\n", key.c_str(), value, unit);
  std::fflush(stdout);
}

/// Aborts the process with a message if not disarmed within `limit`: a hang (lost wakeup,
/// deadlock) becomes a prompt, named failure instead of a ctest timeout.
class Watchdog {
 public:
  Watchdog(std::chrono::seconds limit, std::string what) : what_(std::move(what)) {
    thread_ = std::thread([this, limit] {
      std::unique_lock lock(m_);
      if (!cv_.wait_for(lock, limit, [this] { return done_; })) {
        std::fprintf(stderr, "\n[ WATCHDOG ] hang: %s did not finish within %lld s\n", what_.c_str(),
                     static_cast<long long>(limit.count()));
        std::fflush(stderr);
        std::abort();
      }
    });
  }
  ~Watchdog() {
    {
      std::lock_guard lock(m_);
      done_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  Watchdog(const Watchdog&) = delete;
  Watchdog& operator=(const Watchdog&) = delete;

 private:
  std::string what_;
  std::mutex m_;
  std::condition_variable cv_;
  bool done_ = false;
  std::thread thread_;
};

// ---------------------------------------------------------------------------------------
// Chaos preemption.

namespace chaos_detail {
inline std::atomic<std::uint32_t> max_spin_ns{20'000};
inline std::atomic<std::uint64_t> hits{0};
inline void handler(int) {
  const int saved = errno;
  // A thread-local xorshift would need TLS in a handler; the address of a local and the
  // clock are random enough to vary the delay.
  timespec t0{};
  clock_gettime(CLOCK_MONOTONIC, &t0);
  const std::uint64_t spin = (static_cast<std::uint64_t>(t0.tv_nsec) * 2654435761u) %
                             (max_spin_ns.load(std::memory_order_relaxed) + 1);
  for (;;) {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    const std::int64_t el = (t.tv_sec - t0.tv_sec) * 1'000'000'000 + (t.tv_nsec - t0.tv_nsec);
    if (el >= static_cast<std::int64_t>(spin)) break;
  }
  hits.fetch_add(1, std::memory_order_relaxed);
  errno = saved;
}
}  // namespace chaos_detail

/// While alive, sends SIGURG (harmless if unhandled elsewhere) to random threads of this
/// process every `period`, each delivery spinning up to `max_spin` inside the thread it
/// interrupts: random preemption at random instructions. Disabled under TSan (which defers
/// asynchronous signals to safe points, so it would add noise but no coverage).
class ChaosPreempter {
 public:
  explicit ChaosPreempter(std::chrono::microseconds period = 200us,
                          std::chrono::nanoseconds max_spin = 20us)
      : period_(period) {
    if (thread_sanitized()) return;
    chaos_detail::max_spin_ns.store(static_cast<std::uint32_t>(max_spin.count()));
    struct sigaction sa {};
    sa.sa_handler = &chaos_detail::handler;
    sa.sa_flags = SA_RESTART;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGURG, &sa, &old_);
    installed_ = true;
    thread_ = std::thread([this] { loop(); });
  }
  ~ChaosPreempter() {
    if (!installed_) return;
    stop_.store(true);
    thread_.join();
    sigaction(SIGURG, &old_, nullptr);
  }
  ChaosPreempter(const ChaosPreempter&) = delete;
  ChaosPreempter& operator=(const ChaosPreempter&) = delete;
  std::uint64_t hits() const { return chaos_detail::hits.load(); }

 private:
  void loop() {
    const pid_t self = static_cast<pid_t>(syscall(SYS_gettid));
    const pid_t pid = getpid();
    std::uint64_t rng = 0x9E3779B97F4A7C15ull ^ static_cast<std::uint64_t>(self);
    std::vector<pid_t> tids;
    int refresh = 0;
    while (!stop_.load(std::memory_order_relaxed)) {
      if (refresh-- <= 0) {
        tids.clear();
        if (DIR* d = opendir("/proc/self/task")) {
          while (dirent* e = readdir(d)) {
            if (e->d_name[0] == '.') continue;
            const pid_t t = static_cast<pid_t>(std::atoi(e->d_name));
            if (t != self) tids.push_back(t);
          }
          closedir(d);
        }
        refresh = 50;
      }
      if (!tids.empty()) {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        syscall(SYS_tgkill, pid, tids[rng % tids.size()], SIGURG);
      }
      std::this_thread::sleep_for(period_);
    }
  }
  std::chrono::microseconds period_;
  struct sigaction old_ {};
  bool installed_ = false;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace hac::stress
