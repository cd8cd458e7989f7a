#include "hac/learning/error.hpp"

namespace hac::learning {

std::string_view to_string(ErrorCode code) noexcept {
  switch (code) {
    case ErrorCode::invalid_config:
      return "invalid_config";
    case ErrorCode::invalid_argument:
      return "invalid_argument";
    case ErrorCode::io_error:
      return "io_error";
    case ErrorCode::bad_magic:
      return "bad_magic";
    case ErrorCode::unsupported_version:
      return "unsupported_version";
    case ErrorCode::truncated:
      return "truncated";
    case ErrorCode::checksum_mismatch:
      return "checksum_mismatch";
    case ErrorCode::parameter_count_mismatch:
      return "parameter_count_mismatch";
    case ErrorCode::non_finite_parameter:
      return "non_finite_parameter";
    case ErrorCode::gnuplot_not_found:
      return "gnuplot_not_found";
    case ErrorCode::gnuplot_failed:
      return "gnuplot_failed";
  }
  return "unknown";
}

}  // namespace hac::learning
