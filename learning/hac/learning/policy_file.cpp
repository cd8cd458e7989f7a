#include "hac/learning/policy_file.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <system_error>

namespace hac::learning {
namespace {

constexpr std::array<char, 8> magic = {'H', 'A', 'C', 'P', 'H', 'I', '\r', '\n'};
constexpr std::size_t header_size = 132;
constexpr std::size_t crc_size = 4;

constexpr std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1U) != 0 ? 0xEDB88320U ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}
constexpr std::array<std::uint32_t, 256> crc_table = make_crc_table();

class Writer {
 public:
  void u32(std::uint32_t v) {
    for (int k = 0; k < 4; ++k) bytes_.push_back(static_cast<std::byte>((v >> (8 * k)) & 0xFFU));
  }
  void u64(std::uint64_t v) {
    for (int k = 0; k < 8; ++k) bytes_.push_back(static_cast<std::byte>((v >> (8 * k)) & 0xFFU));
  }
  void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
  void raw(std::span<const char> text) {
    for (char ch : text) bytes_.push_back(static_cast<std::byte>(ch));
  }
  std::vector<std::byte>& bytes() { return bytes_; }

 private:
  std::vector<std::byte> bytes_;
};

class Reader {
 public:
  explicit Reader(std::span<const std::byte> bytes, std::size_t at = 0) : bytes_(bytes), at_(at) {}
  std::uint32_t u32() {
    std::uint32_t v = 0;
    for (int k = 0; k < 4; ++k) v |= std::to_integer<std::uint32_t>(bytes_[at_++]) << (8 * k);
    return v;
  }
  std::uint64_t u64() {
    std::uint64_t v = 0;
    for (int k = 0; k < 8; ++k) v |= std::to_integer<std::uint64_t>(bytes_[at_++]) << (8 * k);
    return v;
  }
  double f64() { return std::bit_cast<double>(u64()); }

 private:
  std::span<const std::byte> bytes_;
  std::size_t at_;
};

std::string hex(std::uint32_t v) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%08x", v);
  return text;
}

Error file_error(ErrorCode code, const std::string& name, const std::string& what) {
  return Error{code, name + ": " + what};
}

}  // namespace

std::uint32_t crc32(std::span<const std::byte> bytes, std::uint32_t crc) noexcept {
  crc = ~crc;
  for (std::byte b : bytes)
    crc = crc_table[(crc ^ std::to_integer<std::uint32_t>(b)) & 0xFFU] ^ (crc >> 8);
  return ~crc;
}

std::vector<std::byte> encode_policy(const PolicyConfig& c, std::span<const double> parameters) {
  Writer w;
  w.raw(magic);
  w.u32(policy_file_version);
  w.u32(static_cast<std::uint32_t>(c.gru_hidden));
  w.u32(static_cast<std::uint32_t>(c.mlp_hidden));
  w.u32(static_cast<std::uint32_t>(c.mlp_layers));
  w.u32(c.zero_output_init ? 1U : 0U);
  const StateScales& s = c.state_scales;
  for (double v : {s.distance, s.speed, s.battery, s.queued_tasks, s.priority, s.congestion})
    w.f64(v);
  w.f64(c.outcome_scales.completion_ratio);
  w.f64(c.outcome_scales.energy);
  w.f64(c.input_clip);
  w.f64(c.initial_log_std);
  w.f64(c.log_std_min);
  w.f64(c.log_std_max);
  w.u64(parameters.size());
  for (double p : parameters) w.f64(p);
  w.u32(crc32(w.bytes()));
  return std::move(w.bytes());
}

std::expected<BidPolicy, PolicyFileError> decode_policy(std::span<const std::byte> image,
                                                        const std::string& name) {
  const std::size_t size = image.size();
  if (size < magic.size() + 4) {
    return std::unexpected(file_error(ErrorCode::truncated, name,
                                      "truncated (" + std::to_string(size) +
                                          " bytes, a policy file has at least " +
                                          std::to_string(header_size + crc_size) + ")"));
  }
  if (std::memcmp(image.data(), magic.data(), magic.size()) != 0) {
    return std::unexpected(
        file_error(ErrorCode::bad_magic, name, "not a hacfrl policy file (bad magic)"));
  }
  Reader r(image, magic.size());
  const std::uint32_t version = r.u32();
  if (version != policy_file_version) {
    return std::unexpected(file_error(ErrorCode::unsupported_version, name,
                                      "unsupported version " + std::to_string(version) +
                                          " (this build reads " +
                                          std::to_string(policy_file_version) + ")"));
  }
  if (size < header_size + crc_size) {
    return std::unexpected(file_error(ErrorCode::truncated, name,
                                      "truncated (" + std::to_string(size) +
                                          " bytes, the header alone needs " +
                                          std::to_string(header_size + crc_size) + ")"));
  }
  PolicyConfig c;
  c.gru_hidden = static_cast<int>(std::min<std::uint32_t>(r.u32(), 1U << 20));
  c.mlp_hidden = static_cast<int>(std::min<std::uint32_t>(r.u32(), 1U << 20));
  c.mlp_layers = static_cast<int>(std::min<std::uint32_t>(r.u32(), 1U << 20));
  c.zero_output_init = (r.u32() & 1U) != 0;
  StateScales& s = c.state_scales;
  for (double* v : {&s.distance, &s.speed, &s.battery, &s.queued_tasks, &s.priority, &s.congestion})
    *v = r.f64();
  c.outcome_scales.completion_ratio = r.f64();
  c.outcome_scales.energy = r.f64();
  c.input_clip = r.f64();
  c.initial_log_std = r.f64();
  c.log_std_min = r.f64();
  c.log_std_max = r.f64();
  const std::uint64_t count = r.u64();
  const std::uint64_t room = (size - header_size - crc_size) / 8;  // parameters that fit
  if (count != room || header_size + 8 * count + crc_size != size) {
    const bool short_file = count > room;
    std::string what = short_file ? "truncated" : "trailing bytes";
    what += " (" + std::to_string(size) + " bytes, parameter count " + std::to_string(count);
    if (short_file && count > room + (1U << 20)) {
      what += " cannot fit)";
    } else {
      what += " needs " + std::to_string(header_size + 8 * count + crc_size) + ")";
    }
    return std::unexpected(file_error(ErrorCode::truncated, name, what));
  }
  const std::size_t body = size - crc_size;
  const std::uint32_t stored = Reader(image, body).u32();
  const std::uint32_t computed = crc32(image.first(body));
  if (stored != computed) {
    return std::unexpected(file_error(
        ErrorCode::checksum_mismatch, name,
        "checksum mismatch (stored " + hex(stored) + ", computed " + hex(computed) + ")"));
  }
  if (auto ok = validate(c); !ok) {
    return std::unexpected(file_error(ErrorCode::invalid_config, name, ok.error().message));
  }
  const std::size_t expected = parameter_count(c);
  if (count != expected) {
    return std::unexpected(file_error(ErrorCode::parameter_count_mismatch, name,
                                      "parameter count " + std::to_string(count) +
                                          " does not match config (expected " +
                                          std::to_string(expected) + ")"));
  }
  Eigen::VectorXd params(static_cast<Eigen::Index>(count));
  for (Eigen::Index i = 0; i < params.size(); ++i) {
    params[i] = r.f64();
    if (!std::isfinite(params[i])) {
      return std::unexpected(file_error(ErrorCode::non_finite_parameter, name,
                                        "parameter " + std::to_string(i) + " is not finite"));
    }
  }
  auto policy = BidPolicy::from_parameters(c, std::move(params));
  if (!policy)
    return std::unexpected(file_error(policy.error().code, name, policy.error().message));
  return policy;
}

std::expected<void, PolicyFileError> save_policy(const BidPolicy& policy,
                                                 const std::filesystem::path& path) {
  const std::string name = path.string();
  const auto& p = policy.parameters();
  const std::vector<std::byte> image = encode_policy(
      policy.config(), std::span<const double>(p.data(), static_cast<std::size_t>(p.size())));
  std::filesystem::path temporary = path;
  temporary += ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) {
      return std::unexpected(
          file_error(ErrorCode::io_error, name,
                     "cannot create " + temporary.string() + " (" + std::strerror(errno) + ")"));
    }
    out.write(reinterpret_cast<const char*>(image.data()),
              static_cast<std::streamsize>(image.size()));
    out.flush();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(temporary, ignored);
      return std::unexpected(file_error(ErrorCode::io_error, name, "write failed"));
    }
  }
  std::error_code ec;
  std::filesystem::rename(temporary, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    return std::unexpected(
        file_error(ErrorCode::io_error, name, "rename failed (" + ec.message() + ")"));
  }
  return {};
}

std::expected<BidPolicy, PolicyFileError> load_policy(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec))
    return std::unexpected(file_error(ErrorCode::io_error, name, "is not a regular file"));
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return std::unexpected(file_error(ErrorCode::io_error, name,
                                      std::string("cannot open (") + std::strerror(errno) + ")"));
  }
  std::vector<char> text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return std::unexpected(file_error(ErrorCode::io_error, name, "read failed"));
  return decode_policy(std::as_bytes(std::span<const char>(text)), name);
}

}  // namespace hac::learning
