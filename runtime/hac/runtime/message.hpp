#pragma once
/// \file
/// Messages: a stable type id per message type, per-type metadata (how to destroy, encode,
/// decode and hash a payload) and the pooled MailNode that carries one message.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <new>
#include <span>
#include <string_view>
#include <type_traits>
#include <utility>

#include "hac/runtime/actor_id.hpp"

namespace hac {

/// Stable 32-bit id of a message type: the same in every process built from the same
/// sources, so it can name a type inside an envelope.
using TypeId = std::uint32_t;

namespace detail {

constexpr std::uint32_t fnv1a32(std::string_view s) {
  std::uint32_t h = 2166136261u;
  for (char c : s) {
    h ^= static_cast<std::uint8_t>(c);
    h *= 16777619u;
  }
  return h;
}

template <class T>
constexpr std::string_view pretty_type_name() {
  // "constexpr std::string_view hac::detail::pretty_type_name() [with T = X; ...]"
  std::string_view p = __PRETTY_FUNCTION__;
  const auto b = p.find("T = ") + 4;
  const auto e = p.find_first_of(";]", b);
  return p.substr(b, e - b);
}

}  // namespace detail

/// The name a message type is known by across processes: `T::hac_type_name` when the type
/// declares one (recommended for wire types), else the compiler's spelling of the type.
template <class T>
constexpr std::string_view message_type_name() {
  if constexpr (requires { T::hac_type_name; }) {
    return T::hac_type_name;
  } else {
    return detail::pretty_type_name<T>();
  }
}

template <class T>
inline constexpr TypeId type_id_v = detail::fnv1a32(message_type_name<T>());

/// Bounded byte writer for encoding payloads into envelopes. Owner-only.
class ByteWriter {
 public:
  explicit ByteWriter(std::span<std::byte> buf) : buf_(buf) {}
  bool write(const void* p, std::size_t n) {
    if (n > buf_.size() - used_) return false;
    std::memcpy(buf_.data() + used_, p, n);
    used_ += n;
    return true;
  }
  template <class T>
    requires std::is_trivially_copyable_v<T>
  bool write(const T& v) {
    return write(&v, sizeof(T));
  }
  std::size_t size() const { return used_; }

 private:
  std::span<std::byte> buf_;
  std::size_t used_ = 0;
};

/// Bounded byte reader for decoding payloads from envelopes; every read is checked.
class ByteReader {
 public:
  explicit ByteReader(std::span<const std::byte> buf) : buf_(buf) {}
  bool read(void* p, std::size_t n) {
    if (n > buf_.size() - used_) return false;
    std::memcpy(p, buf_.data() + used_, n);
    used_ += n;
    return true;
  }
  template <class T>
    requires std::is_trivially_copyable_v<T>
  bool read(T& v) {
    return read(&v, sizeof(T));
  }
  std::size_t remaining() const { return buf_.size() - used_; }

 private:
  std::span<const std::byte> buf_;
  std::size_t used_ = 0;
};

/// How a message type crosses a process boundary. Trivially copyable types are copied
/// byte for byte; other types specialise Codec<T> with
/// `static bool encode(const T&, ByteWriter&)` and `static bool decode(ByteReader&, T&)`
/// (T default-constructible). Types with neither can only be sent within a process.
template <class T>
struct Codec;

template <class T>
concept Serialisable =
    std::is_trivially_copyable_v<T> || requires(const T& c, T& m, ByteWriter& w, ByteReader& r) {
      { Codec<T>::encode(c, w) } -> std::same_as<bool>;
      { Codec<T>::decode(r, m) } -> std::same_as<bool>;
    };

/// Per-type metadata; one static instance per message type (`meta_of<T>()`).
struct MessageMeta {
  TypeId id;
  std::string_view name;
  std::uint32_t size;
  std::uint32_t align;
  void (*destroy)(void* payload);                                  ///< null if trivial
  bool (*encode)(const void* payload, ByteWriter& out);            ///< null if local-only
  bool (*decode)(ByteReader& in, void* uninitialised_payload);     ///< null if local-only
  std::uint64_t (*hash)(const void* payload);                      ///< null: hash by type only
  bool system;  ///< handled by the runtime itself (marked `hac_runtime_message`)
};

namespace detail {

template <class T>
std::uint64_t hash_bytes(const void* p) {
  // FNV-1a 64 over the object representation; only used for types without padding.
  const auto* b = static_cast<const unsigned char*>(p);
  std::uint64_t h = 1469598103934665603ull;
  for (std::size_t i = 0; i < sizeof(T); ++i) {
    h ^= b[i];
    h *= 1099511628211ull;
  }
  return h;
}

template <class T>
constexpr MessageMeta make_meta() {
  MessageMeta m{type_id_v<T>, message_type_name<T>(), sizeof(T), alignof(T), nullptr, nullptr,
                nullptr, nullptr, requires { T::hac_runtime_message; }};
  if constexpr (!std::is_trivially_destructible_v<T>) {
    m.destroy = [](void* p) { static_cast<T*>(p)->~T(); };
  }
  if constexpr (std::is_trivially_copyable_v<T>) {
    m.encode = [](const void* p, ByteWriter& w) { return w.write(p, sizeof(T)); };
    m.decode = [](ByteReader& r, void* p) {
      if (r.remaining() != sizeof(T)) return false;
      return r.read(p, sizeof(T));
    };
  } else if constexpr (Serialisable<T>) {
    m.encode = [](const void* p, ByteWriter& w) { return Codec<T>::encode(*static_cast<const T*>(p), w); };
    m.decode = [](ByteReader& r, void* p) {
      T* obj = new (p) T();
      if (!Codec<T>::decode(r, *obj) || r.remaining() != 0) {
        obj->~T();
        return false;
      }
      return true;
    };
  }
  if constexpr (std::has_unique_object_representations_v<T>) {
    m.hash = &hash_bytes<T>;
  } else if constexpr (requires(const T& t) { { hac_hash(t) } -> std::convertible_to<std::uint64_t>; }) {
    m.hash = [](const void* p) -> std::uint64_t { return hac_hash(*static_cast<const T*>(p)); };
  }
  return m;
}

template <class T>
inline constexpr MessageMeta meta_v = make_meta<T>();

}  // namespace detail

/// The metadata of message type T (a unique object per program).
template <class T>
const MessageMeta* meta_of() {
  return &detail::meta_v<std::remove_cvref_t<T>>;
}

/// What a mail node carries besides its payload.
enum class MailKind : std::uint8_t {
  plain,          ///< a one-way message
  request,        ///< expects a reply carrying the same request id
  response,       ///< reply to a request
  error_response, ///< the request failed (payload: RequestError)
};

/// The intrusive link of a mailbox; a mailbox's stub is a bare MailLink.
struct MailLink {
  std::atomic<MailLink*> next{nullptr};
};

/// One message in flight: header plus inline payload. Allocated from the sending thread's
/// MessagePool; freed (returned to its pool) after the receiver handled it.
struct alignas(16) MailNode : MailLink {
  const MessageMeta* meta = nullptr;
  ActorRef to;
  ActorRef from;
  std::uint64_t from_logical = 0;  ///< sender's logical id: deterministic ordering key
  std::uint64_t seq = 0;           ///< sender's send counter: deterministic ordering key
  std::int64_t time = 0;           ///< delivery time, ns (virtual) or 0 (wall)
  std::uint64_t request_id = 0;    ///< for request / response kinds
  std::uint16_t pool = 0;          ///< owning pool (MessagePool index)
  std::uint8_t size_class = 0;     ///< pool size class, or heap_class
  MailKind kind = MailKind::plain;

  static constexpr std::uint8_t heap_class = 0xFF;

  void* payload() { return reinterpret_cast<std::byte*>(this) + sizeof(MailNode); }
  const void* payload() const { return reinterpret_cast<const std::byte*>(this) + sizeof(MailNode); }
  template <class T>
  T& as() {
    return *std::launder(static_cast<T*>(payload()));
  }
  /// Runs the payload's destructor (if any); the node memory stays allocated.
  void destroy_payload() {
    if (meta && meta->destroy) meta->destroy(payload());
    meta = nullptr;
  }
};

static_assert(sizeof(MailNode) % 16 == 0, "payload must start 16-byte aligned");

}  // namespace hac
