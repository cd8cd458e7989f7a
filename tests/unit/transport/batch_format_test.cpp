#include "hac/transport/batch_format.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <random>

namespace hac::transport {
namespace {

std::vector<std::byte> bytes_of(std::size_t n, std::uint8_t seed) {
  std::vector<std::byte> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<std::byte>(seed + i);
  return v;
}

/// A finished chunk from node 3 to node 1 holding envelopes of the given sizes.
std::vector<std::byte> chunk_of(std::initializer_list<std::size_t> sizes, std::size_t capacity = 4096) {
  BatchWriter w(capacity);
  std::uint8_t seed = 1;
  for (std::size_t s : sizes) {
    auto e = bytes_of(s, seed++);
    EXPECT_TRUE(w.fits(e.size()));
    w.append(e);
  }
  auto c = w.finish(3, 1, 42);
  return {c.begin(), c.end()};
}

BatchHeader header_of(const std::vector<std::byte>& c) {
  BatchHeader h;
  std::memcpy(&h, c.data(), sizeof h);
  return h;
}
void set_header(std::vector<std::byte>& c, const BatchHeader& h) { std::memcpy(c.data(), &h, sizeof h); }

std::expected<BatchHeader, BatchErrc> parse(const std::vector<std::byte>& c,
                                            std::vector<std::span<const std::byte>>& out) {
  return parse_batch(c, 1, out);
}

TEST(BatchFormat, RoundTripKeepsEnvelopesAndOrder) {
  const auto c = chunk_of({64, 65, 71, 72, 200});
  std::vector<std::span<const std::byte>> out;
  auto h = parse(c, out);
  ASSERT_TRUE(h) << to_string(h.error());
  EXPECT_EQ(h->source_node, 3);
  EXPECT_EQ(h->dest_node, 1);
  EXPECT_EQ(h->sequence, 42u);
  EXPECT_EQ(h->count, 5u);
  ASSERT_EQ(out.size(), 5u);
  std::uint8_t seed = 1;
  for (std::size_t i = 0; i < out.size(); ++i) {
    auto want = bytes_of(out[i].size(), seed++);
    EXPECT_TRUE(std::equal(out[i].begin(), out[i].end(), want.begin()));
    EXPECT_EQ((out[i].data() - c.data() - static_cast<std::ptrdiff_t>(sizeof(RecordPrefix))) % 8, 0);
  }
  EXPECT_EQ(out[0].size(), 64u);
  EXPECT_EQ(out[4].size(), 200u);
}

TEST(BatchFormat, PaddingIsZeroAndSizesAreExact) {
  EXPECT_EQ(record_size(64), 72u);
  EXPECT_EQ(record_size(65), 80u);
  const auto c = chunk_of({65});
  EXPECT_EQ(c.size(), sizeof(BatchHeader) + 80);
  for (std::size_t i = sizeof(BatchHeader) + 8 + 65; i < c.size(); ++i) EXPECT_EQ(c[i], std::byte{0});
}

TEST(BatchFormat, WriterReportsWhenFull) {
  BatchWriter w(1024);
  auto e = bytes_of(64, 0);
  std::size_t n = 0;
  while (w.fits(e.size())) {
    w.append(e);
    ++n;
  }
  EXPECT_EQ(n, (1024 - sizeof(BatchHeader)) / record_size(64));
  EXPECT_LE(w.size_bytes(), 1024u);
  w.clear();
  EXPECT_TRUE(w.empty());
  EXPECT_EQ(w.size_bytes(), sizeof(BatchHeader));
}

TEST(BatchFormat, EmptyBatchParses) {
  BatchWriter w(256);
  auto c = w.finish(2, 1, 0);
  std::vector<std::span<const std::byte>> out;
  auto h = parse_batch(c, 1, out);
  ASSERT_TRUE(h);
  EXPECT_EQ(h->count, 0u);
  EXPECT_TRUE(out.empty());
}

struct Case {
  const char* name;
  BatchErrc expected;
  void (*mutate)(std::vector<std::byte>&);
};

TEST(BatchFormat, MalformedChunksAreRejectedWithTheirReason) {
  const Case cases[] = {
      {"too short", BatchErrc::too_short, [](auto& c) { c.resize(31); }},
      {"bad magic", BatchErrc::bad_magic,
       [](auto& c) {
         auto h = header_of(c);
         h.magic ^= 1;
         set_header(c, h);
       }},
      {"bad version", BatchErrc::bad_version,
       [](auto& c) {
         auto h = header_of(c);
         h.version = 2;
         set_header(c, h);
       }},
      {"flags set", BatchErrc::bad_reserved,
       [](auto& c) {
         auto h = header_of(c);
         h.flags = 1;
         set_header(c, h);
       }},
      {"other destination", BatchErrc::wrong_destination,
       [](auto& c) {
         auto h = header_of(c);
         h.dest_node = 2;
         set_header(c, h);
       }},
      {"source node 0", BatchErrc::wrong_destination,
       [](auto& c) {
         auto h = header_of(c);
         h.source_node = 0;
         set_header(c, h);
       }},
      {"bytes beyond the chunk", BatchErrc::bad_size,
       [](auto& c) {
         auto h = header_of(c);
         h.bytes = static_cast<std::uint32_t>(c.size() + 8);
         set_header(c, h);
       }},
      {"bytes below a header", BatchErrc::bad_size,
       [](auto& c) {
         auto h = header_of(c);
         h.bytes = 16;
         set_header(c, h);
       }},
      {"count too high", BatchErrc::count_mismatch,
       [](auto& c) {
         auto h = header_of(c);
         h.count += 1;
         set_header(c, h);
       }},
      {"count too low", BatchErrc::count_mismatch,
       [](auto& c) {
         auto h = header_of(c);
         h.count -= 1;
         set_header(c, h);
       }},
      {"absurd count", BatchErrc::count_mismatch,
       [](auto& c) {
         auto h = header_of(c);
         h.count = 0xFFFFFFFF;
         set_header(c, h);
       }},
      {"record of length 0", BatchErrc::bad_record,
       [](auto& c) {
         RecordPrefix p{0, 0};
         std::memcpy(c.data() + sizeof(BatchHeader), &p, sizeof p);
       }},
      {"record past the end", BatchErrc::bad_record,
       [](auto& c) {
         RecordPrefix p{4000, 0};
         std::memcpy(c.data() + sizeof(BatchHeader), &p, sizeof p);
       }},
      {"record length huge", BatchErrc::bad_record,
       [](auto& c) {
         RecordPrefix p{0xFFFFFFF0u, 0};
         std::memcpy(c.data() + sizeof(BatchHeader), &p, sizeof p);
       }},
      {"record reserved set", BatchErrc::bad_record,
       [](auto& c) {
         RecordPrefix p;
         std::memcpy(&p, c.data() + sizeof(BatchHeader), sizeof p);
         p.reserved = 1;
         std::memcpy(c.data() + sizeof(BatchHeader), &p, sizeof p);
       }},
      {"trailing bytes", BatchErrc::bad_record,
       [](auto& c) {
         c.resize(c.size() + 4);
         auto h = header_of(c);
         h.bytes = static_cast<std::uint32_t>(c.size());
         set_header(c, h);
       }},
  };
  for (const Case& k : cases) {
    auto c = chunk_of({64, 100});
    k.mutate(c);
    std::vector<std::span<const std::byte>> out;
    auto h = parse(c, out);
    ASSERT_FALSE(h) << k.name;
    EXPECT_EQ(h.error(), k.expected) << k.name << ": got " << to_string(h.error());
    EXPECT_TRUE(out.empty()) << k.name;
  }
}

TEST(BatchFormat, MisalignedChunkIsRejected) {
  const auto c = chunk_of({64});
  std::vector<std::byte> shifted(c.size() + 4);
  std::memcpy(shifted.data() + 4, c.data(), c.size());
  std::vector<std::span<const std::byte>> out;
  auto h = parse_batch(std::span<const std::byte>(shifted).subspan(4), 1, out);
  ASSERT_FALSE(h);
  EXPECT_EQ(h.error(), BatchErrc::misaligned);
}

TEST(BatchFormat, RandomCorruptionNeverEscapesTheChunk) {
  std::mt19937_64 rng(7);
  const auto pristine = chunk_of({64, 72, 9, 300, 64});
  std::size_t accepted = 0;
  for (int i = 0; i < 20000; ++i) {
    auto c = pristine;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int f = 0; f < flips; ++f) c[rng() % c.size()] = static_cast<std::byte>(rng());
    if (rng() % 8 == 0) c.resize(rng() % c.size());
    std::vector<std::span<const std::byte>> out;
    auto h = parse_batch(c, 1, out);
    if (!h) {
      EXPECT_TRUE(out.empty());
      continue;
    }
    ++accepted;
    EXPECT_EQ(out.size(), h->count);
    for (auto e : out) {
      EXPECT_GE(e.data(), c.data());
      EXPECT_LE(e.data() + e.size(), c.data() + h->bytes);
    }
  }
  EXPECT_GT(accepted, 0u);  // payload flips keep the framing valid
}

}  // namespace
}  // namespace hac::transport
