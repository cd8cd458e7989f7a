// The versioned weights file of phi_theta. Binary, little-endian, format version 1:
//
//   offset  size   field
//   0       8      magic "HACPHI\r\n" (the CR LF catches text-mode transfers)
//   8       4      u32 format version (1)
//   12      16     u32 gru_hidden, u32 mlp_hidden, u32 mlp_layers, u32 flags (bit 0:
//                  zero_output_init)
//   28      96     f64 state scales [6], outcome scales [2], input_clip, initial_log_std,
//                  log_std_min, log_std_max
//   124     8      u64 parameter count N
//   132     8 N    f64 parameters (BidPolicy layout)
//   132+8N  4      u32 CRC-32 (IEEE 802.3, as zlib's crc32) of every preceding byte
//
// load_policy() checks, in order: readable, magic, version, length, checksum, config,
// parameter count, finite parameters; each failure names the file and the field.
#pragma once

#include <cstddef>
#include <cstdint>
#include <expected>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "hac/learning/bid_policy.hpp"
#include "hac/learning/error.hpp"

namespace hac::learning {

inline constexpr std::uint32_t policy_file_version = 1;  ///< the version this build writes/reads

/// Errors of save_policy()/load_policy() (an alias: the module has one error type).
using PolicyFileError = Error;

/// CRC-32 (polynomial 0xEDB88320, init and final xor 0xFFFFFFFF), chainable via `crc`.
std::uint32_t crc32(std::span<const std::byte> bytes, std::uint32_t crc = 0) noexcept;

/// The file image of a config and parameters. Does not check that they fit each other (tests
/// use that to build corrupt files); save_policy() always writes a consistent pair.
std::vector<std::byte> encode_policy(const PolicyConfig& config,
                                     std::span<const double> parameters);
/// Parses a file image; `name` prefixes every error message (usually the path).
std::expected<BidPolicy, PolicyFileError> decode_policy(std::span<const std::byte> image,
                                                        const std::string& name);

/// Writes `policy` to `path` atomically (a sibling temporary file, then rename).
std::expected<void, PolicyFileError> save_policy(const BidPolicy& policy,
                                                 const std::filesystem::path& path);
/// Reads a policy written by save_policy(), e.g. fails with "policy.bin: checksum mismatch".
std::expected<BidPolicy, PolicyFileError> load_policy(const std::filesystem::path& path);

}  // namespace hac::learning
