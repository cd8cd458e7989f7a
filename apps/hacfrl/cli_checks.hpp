#pragma once
/// \file
/// Checks of command-line values that CLI11 does not make itself.

#include <CLI/CLI.hpp>
#include <charconv>
#include <cstdint>
#include <string>
#include <system_error>

namespace hacfrl_app {

/// A whole number of 0 to 2^64 - 1 in digits. CLI11 reads "-1" into an unsigned option as
/// 2^64 - 1 and clamps numbers beyond it; this refuses both.
inline CLI::Validator unsigned_number() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        std::uint64_t v = 0;
        const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
        if (s.empty() || ec != std::errc{} || ptr != s.data() + s.size())
          return "expected a whole number from 0 to 18446744073709551615, got '" + s + "'";
        return {};
      },
      "UINT");
}

/// Not "": an empty value would silently mean the option's default.
inline CLI::Validator non_empty() {
  return CLI::Validator([](std::string& s) -> std::string { return s.empty() ? "must not be empty" : ""; },
                        "");
}

}  // namespace hacfrl_app
