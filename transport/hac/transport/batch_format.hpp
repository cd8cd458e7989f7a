#pragma once
/// \file
/// The layout of one shared-memory chunk: a BatchHeader, then `count` records, each an
/// 8-byte RecordPrefix followed by one envelope (hac::EnvelopeHeader + payload) padded with
/// zeros to a multiple of 8 bytes. BatchWriter fills one in private memory; parse_batch
/// validates a received one completely (every length inside the chunk, alignment, count)
/// before any envelope of it is handed on, so a malformed chunk is rejected as a whole.
///
/// Everything here is trivially copyable, little-endian, offsets only: no pointers cross
/// processes. No iceoryx types; unit-testable without a RouDi.

#include <cstddef>
#include <cstdint>
#include <expected>
#include <span>
#include <string_view>
#include <vector>

#include "hac/runtime/actor_id.hpp"
#include "hac/runtime/transport.hpp"

namespace hac::transport {

/// Header of one chunk. Written last by BatchWriter::finish, read first by parse_batch.
struct BatchHeader {
  static constexpr std::uint32_t magic_value = 0x42434148;  // "HACB"
  static constexpr std::uint16_t current_version = 1;

  std::uint32_t magic = magic_value;
  std::uint16_t version = current_version;
  std::uint16_t flags = 0;        ///< reserved, 0
  std::uint16_t source_node = 0;  ///< the sending node (informational: not authenticated)
  std::uint16_t dest_node = 0;    ///< must be the receiving node
  std::uint32_t count = 0;        ///< records in the chunk
  std::uint32_t bytes = 0;        ///< header plus records; at most the chunk's payload size
  std::uint32_t reserved = 0;     ///< 0
  std::uint64_t sequence = 0;     ///< per (source, destination) pair, from 0: detects loss
};
static_assert(sizeof(BatchHeader) == 32);
static_assert(std::has_unique_object_representations_v<BatchHeader>);

/// Precedes each envelope in a chunk.
struct RecordPrefix {
  std::uint32_t length = 0;    ///< envelope bytes, without the padding
  std::uint32_t reserved = 0;  ///< 0
};
static_assert(sizeof(RecordPrefix) == 8);

/// Records start at multiples of this (from the chunk start, which iceoryx aligns to 8).
inline constexpr std::size_t record_alignment = 8;
/// The largest envelope a record may hold: a full header plus the runtime's largest payload.
inline constexpr std::size_t max_envelope_bytes = sizeof(EnvelopeHeader) + EnvelopeHeader::max_payload;

/// Bytes one envelope of `envelope_bytes` takes in a chunk (prefix and padding included).
constexpr std::size_t record_size(std::size_t envelope_bytes) {
  return sizeof(RecordPrefix) + ((envelope_bytes + record_alignment - 1) & ~(record_alignment - 1));
}

/// Why parse_batch rejected a chunk.
enum class BatchErrc : std::uint8_t {
  too_short,          ///< smaller than a BatchHeader
  misaligned,         ///< the chunk does not start at an 8-byte boundary
  bad_magic,          ///< not a hacfrl batch
  bad_version,        ///< a batch format this build does not know
  bad_reserved,       ///< flags or reserved fields are not 0
  wrong_destination,  ///< addressed to another node, or the source node id is out of range
  bad_size,           ///< `bytes` is smaller than the header or larger than the chunk
  bad_record,         ///< a record's length is 0, too large, or runs past `bytes`
  count_mismatch,     ///< the records found differ from `count`
};

/// The enumerator's name, e.g. "bad_record". Thread-safe.
std::string_view to_string(BatchErrc e);

/// Validates `chunk` (a private copy of a received chunk) addressed to node `self` and, on
/// success, replaces `envelopes` with one span per record (into `chunk`) and returns the
/// header. Reads each field once. On failure `envelopes` is left empty. Thread-safe (pure).
std::expected<BatchHeader, BatchErrc> parse_batch(std::span<const std::byte> chunk, NodeId self,
                                                  std::vector<std::span<const std::byte>>& envelopes);

/// Builds one chunk's bytes in private memory. Thread contract: owner-only (the transport
/// guards each peer's writer with that peer's lock).
class BatchWriter {
 public:
  /// A writer whose finished chunks are at most `capacity` bytes (at least one header and
  /// one empty record).
  explicit BatchWriter(std::size_t capacity);

  std::size_t capacity() const { return buf_.size(); }
  /// Bytes of the chunk so far, header included.
  std::size_t size_bytes() const { return used_; }
  std::uint32_t count() const { return count_; }
  bool empty() const { return count_ == 0; }
  /// True if an envelope of `envelope_bytes` fits in the remaining space.
  bool fits(std::size_t envelope_bytes) const {
    return record_size(envelope_bytes) <= buf_.size() - used_;
  }
  /// Appends one envelope. Precondition: fits(envelope.size()).
  void append(std::span<const std::byte> envelope);
  /// Writes the header and returns the finished chunk (valid until the next append or clear).
  std::span<const std::byte> finish(NodeId source, NodeId dest, std::uint64_t sequence);
  /// Empties the writer for the next chunk.
  void clear() {
    used_ = sizeof(BatchHeader);
    count_ = 0;
  }

 private:
  std::vector<std::byte> buf_;
  std::size_t used_ = sizeof(BatchHeader);
  std::uint32_t count_ = 0;
};

}  // namespace hac::transport
