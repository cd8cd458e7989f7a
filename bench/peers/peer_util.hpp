// Runtime-agnostic helpers for the peer benchmarks: a tiny flag parser, a stopwatch,
// resident-set size from /proc and the one JSON line each program prints on stdout.
// Nothing here knows CAF, so the hacfrl programs may include it too.
#pragma once

#include <unistd.h>

#include <chrono>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <string>

namespace peer {

/// Parses `--flag N` and `--flag=N` (N an unsigned integer, at least the flag's minimum);
/// `--help` prints usage and exits 0, anything else prints usage to stderr and exits 2.
class Cli {
 public:
  Cli(const char* program, const char* summary) : program_(program), summary_(summary) {}

  /// Registers a flag; the returned reference stays valid and holds the parsed value.
  std::uint64_t& add(const char* flag, std::uint64_t fallback, const char* help,
                     std::uint64_t minimum = 1) {
    flags_.push_back(Flag{flag, help, fallback, minimum});
    return flags_.back().value;
  }

  void parse(int argc, char** argv) {
    for (int i = 1; i < argc; ++i) {
      std::string arg = argv[i];
      if (arg == "--help" || arg == "-h") {
        usage(stdout);
        std::exit(0);
      }
      std::string name = arg;
      std::string text;
      if (auto eq = arg.find('='); eq != std::string::npos) {
        name = arg.substr(0, eq);
        text = arg.substr(eq + 1);
      } else if (i + 1 < argc) {
        text = argv[++i];
      }
      Flag* flag = find(name);
      if (flag == nullptr) fail("unknown flag '" + name + "'");
      char* end = nullptr;
      unsigned long long value = std::strtoull(text.c_str(), &end, 10);
      if (text.empty() || *end != '\0' || text[0] == '-' || value < flag->minimum)
        fail("flag " + name + " needs an integer >= " + std::to_string(flag->minimum) +
             ", got '" + text + "'");
      flag->value = value;
    }
  }

 private:
  struct Flag {
    const char* name;
    const char* help;
    std::uint64_t value;
    std::uint64_t minimum;
  };

  Flag* find(const std::string& name) {
    for (auto& flag : flags_)
      if (name == flag.name) return &flag;
    return nullptr;
  }

  void usage(std::FILE* out) const {
    std::fprintf(out, "usage: %s [flags]\n%s\nPrints one JSON line on stdout.\n", program_,
                 summary_);
    for (const auto& flag : flags_)
      std::fprintf(out, "  %-12s %s (default %" PRIu64 ")\n", flag.name, flag.help, flag.value);
  }

  [[noreturn]] void fail(const std::string& why) const {
    std::fprintf(stderr, "%s: %s\n", program_, why.c_str());
    usage(stderr);
    std::exit(2);
  }

  const char* program_;
  const char* summary_;
  std::deque<Flag> flags_;  // deque: add() hands out references that must stay valid
};

/// Wall-clock seconds since construction (steady clock).
class Stopwatch {
 public:
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

/// Resident set size of this process in bytes (second field of /proc/self/statm), 0 on error.
inline std::uint64_t resident_bytes() {
  std::FILE* statm = std::fopen("/proc/self/statm", "r");
  if (statm == nullptr) return 0;
  unsigned long long size = 0, resident = 0;
  int fields = std::fscanf(statm, "%llu %llu", &size, &resident);
  std::fclose(statm);
  if (fields != 2) return 0;
  return resident * static_cast<std::uint64_t>(sysconf(_SC_PAGESIZE));
}

/// Builds the single-line JSON result, e.g.
/// {"bench":"pingpong","impl":"caf","threads":2,"round_trips_per_s":1.26e+06,"seconds":0.79}
class JsonLine {
 public:
  JsonLine& add(const char* key, const char* value) {
    append_key(key);
    text_ += '"';
    text_ += value;  // values are fixed identifiers: no escaping needed
    text_ += '"';
    return *this;
  }
  JsonLine& add(const char* key, std::uint64_t value) {
    append_key(key);
    text_ += std::to_string(value);
    return *this;
  }
  JsonLine& add(const char* key, double value) {
    char number[32];
    std::snprintf(number, sizeof number, "%.6g", value);
    append_key(key);
    text_ += number;
    return *this;
  }
  /// Prints the line and flushes, so a crash during shutdown cannot lose it.
  void print() const {
    std::printf("{%s}\n", text_.c_str());
    std::fflush(stdout);
  }

 private:
  void append_key(const char* key) {
    if (!text_.empty()) text_ += ',';
    text_ += '"';
    text_ += key;
    text_ += "\":";
  }
  std::string text_;
};

}  // namespace peer
