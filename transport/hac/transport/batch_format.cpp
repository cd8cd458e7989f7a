#include "hac/transport/batch_format.hpp"

#include <algorithm>
#include <cstring>

namespace hac::transport {

std::string_view to_string(BatchErrc e) {
  switch (e) {
    case BatchErrc::too_short:
      return "too_short";
    case BatchErrc::misaligned:
      return "misaligned";
    case BatchErrc::bad_magic:
      return "bad_magic";
    case BatchErrc::bad_version:
      return "bad_version";
    case BatchErrc::bad_reserved:
      return "bad_reserved";
    case BatchErrc::wrong_destination:
      return "wrong_destination";
    case BatchErrc::bad_size:
      return "bad_size";
    case BatchErrc::bad_record:
      return "bad_record";
    case BatchErrc::count_mismatch:
      return "count_mismatch";
  }
  return "unknown";
}

std::expected<BatchHeader, BatchErrc> parse_batch(std::span<const std::byte> chunk, NodeId self,
                                                  std::vector<std::span<const std::byte>>& envelopes) {
  envelopes.clear();
  auto fail = [&](BatchErrc e) -> std::expected<BatchHeader, BatchErrc> {
    envelopes.clear();
    return std::unexpected(e);
  };
  if (chunk.size() < sizeof(BatchHeader)) return fail(BatchErrc::too_short);
  if (reinterpret_cast<std::uintptr_t>(chunk.data()) % record_alignment != 0)
    return fail(BatchErrc::misaligned);
  BatchHeader h;
  std::memcpy(&h, chunk.data(), sizeof h);
  if (h.magic != BatchHeader::magic_value) return fail(BatchErrc::bad_magic);
  if (h.version != BatchHeader::current_version) return fail(BatchErrc::bad_version);
  if (h.flags != 0 || h.reserved != 0) return fail(BatchErrc::bad_reserved);
  if (h.dest_node != self || h.source_node == 0 || h.source_node > max_node_id)
    return fail(BatchErrc::wrong_destination);
  if (h.bytes < sizeof(BatchHeader) || h.bytes > chunk.size()) return fail(BatchErrc::bad_size);
  // Every record takes at least a prefix: a larger count cannot be honest (and would make
  // the reserve below an allocation the sender controls).
  if (h.count > (h.bytes - sizeof(BatchHeader)) / sizeof(RecordPrefix))
    return fail(BatchErrc::count_mismatch);
  envelopes.reserve(h.count);
  std::size_t off = sizeof(BatchHeader);
  const std::size_t end = h.bytes;
  while (off < end) {
    if (end - off < sizeof(RecordPrefix)) return fail(BatchErrc::bad_record);
    RecordPrefix p;
    std::memcpy(&p, chunk.data() + off, sizeof p);
    if (p.reserved != 0 || p.length == 0 || p.length > max_envelope_bytes)
      return fail(BatchErrc::bad_record);
    const std::size_t rs = record_size(p.length);
    if (rs > end - off) return fail(BatchErrc::bad_record);
    if (envelopes.size() == h.count) return fail(BatchErrc::count_mismatch);
    envelopes.push_back(chunk.subspan(off + sizeof(RecordPrefix), p.length));
    off += rs;
  }
  if (envelopes.size() != h.count) return fail(BatchErrc::count_mismatch);
  return h;
}

BatchWriter::BatchWriter(std::size_t capacity)
    : buf_(std::max(capacity, sizeof(BatchHeader) + record_size(0))) {}

void BatchWriter::append(std::span<const std::byte> envelope) {
  const std::size_t rs = record_size(envelope.size());
  const RecordPrefix p{static_cast<std::uint32_t>(envelope.size()), 0};
  std::byte* at = buf_.data() + used_;
  std::memcpy(at, &p, sizeof p);
  if (!envelope.empty()) std::memcpy(at + sizeof p, envelope.data(), envelope.size());
  // Zero padding: no stale bytes of earlier batches reach the other process.
  std::memset(at + sizeof p + envelope.size(), 0, rs - sizeof p - envelope.size());
  used_ += rs;
  ++count_;
}

std::span<const std::byte> BatchWriter::finish(NodeId source, NodeId dest, std::uint64_t sequence) {
  BatchHeader h;
  h.source_node = source;
  h.dest_node = dest;
  h.count = count_;
  h.bytes = static_cast<std::uint32_t>(used_);
  h.sequence = sequence;
  std::memcpy(buf_.data(), &h, sizeof h);
  return std::span<const std::byte>(buf_).first(used_);
}

}  // namespace hac::transport
