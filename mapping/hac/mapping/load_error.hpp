#pragma once
/// \file
/// The one error type of the mapping module: where in which file, and what is wrong.
/// Every fallible function of hac::mapping returns `std::expected<T, LoadError>`; no exception
/// escapes the module.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace hac::mapping {

/// What went wrong while loading a map or instance file.
enum class LoadErrc : std::uint8_t {
  cannot_open,       ///< the file does not exist or cannot be read
  bad_header,        ///< a header line is missing or malformed
  bad_value,         ///< a number or field is out of range or unparsable
  wrong_row_length,  ///< a map row is shorter or longer than the declared width
  unknown_char,      ///< a map character that is not part of the format
  truncated,         ///< fewer rows or entries than declared
  on_obstacle,       ///< an agent or task location is not a passable cell
  bad_json,          ///< a LoRR instance json is not valid or lacks a field
  bad_param,         ///< a generator or 3D-map parameter is out of range (`field` names it)
};

/// The enumerator's name, e.g. "on_obstacle".
constexpr std::string_view to_string(LoadErrc e) {
  switch (e) {
    case LoadErrc::cannot_open:
      return "cannot_open";
    case LoadErrc::bad_header:
      return "bad_header";
    case LoadErrc::bad_value:
      return "bad_value";
    case LoadErrc::wrong_row_length:
      return "wrong_row_length";
    case LoadErrc::unknown_char:
      return "unknown_char";
    case LoadErrc::truncated:
      return "truncated";
    case LoadErrc::on_obstacle:
      return "on_obstacle";
    case LoadErrc::bad_json:
      return "bad_json";
    case LoadErrc::bad_param:
      return "bad_param";
  }
  return "unknown";
}

/// An error naming the file, the 1-based line (0 when not line-specific), the field and a
/// sentence; `message()` formats them as `file:line: field: what`. Errors that concern no file
/// (parameter checks) leave `file` empty. In `field`, rows and columns are 0-based grid
/// coordinates (as in Cell); `line` is the 1-based line of the file.
struct LoadError {
  LoadErrc code = LoadErrc::bad_value;  ///< the kind of problem
  std::string file;                     ///< path or source name; empty for parameter errors
  std::size_t line = 0;                 ///< 1-based line, 0 when not line-specific
  std::string field;                    ///< e.g. "height", "row 17", "agent 3", "teamSize"
  std::string what;                     ///< one sentence saying what is wrong

  /// `file:line: field: what`, leaving out the parts that are empty or zero.
  std::string message() const {
    std::string m = file;  // appends only: GCC 12 warns (-Wrestrict) about "x" + string
    if (line > 0) {
      m += ':';
      m += std::to_string(line);
    }
    if (!m.empty()) m += ": ";
    if (!field.empty()) {
      m += field;
      m += ": ";
    }
    m += what;
    return m;
  }
};

}  // namespace hac::mapping
