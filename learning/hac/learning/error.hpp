// Errors of the learning module: one enum of codes and one value type carrying a message that
// names the file or field at fault. Nothing in hac::learning throws across its API.
#pragma once

#include <string>
#include <string_view>

namespace hac::learning {

/// What went wrong, for callers that branch on the kind of failure.
enum class ErrorCode {
  invalid_config,            ///< a configuration field is out of range
  invalid_argument,          ///< a call argument does not fit the object (size, empty input)
  io_error,                  ///< a file could not be opened, read, written or renamed
  bad_magic,                 ///< the file is not a hacfrl policy file
  unsupported_version,       ///< the policy file format version is not the one this build reads
  truncated,                 ///< the file ends before its declared content, or has extra bytes
  checksum_mismatch,         ///< the stored CRC-32 differs from the content's
  parameter_count_mismatch,  ///< the stored parameter count does not fit the stored config
  non_finite_parameter,      ///< a stored parameter is NaN or infinite
  gnuplot_not_found,         ///< the plot program is missing (the CSV is still written)
  gnuplot_failed,            ///< the plot program ran but did not produce the PNG
};

/// A failure with a message fit for a user, e.g. "policy.bin: checksum mismatch".
struct Error {
  ErrorCode code;
  std::string message;
};

/// The short name of a code, e.g. "checksum_mismatch".
std::string_view to_string(ErrorCode code) noexcept;

}  // namespace hac::learning
