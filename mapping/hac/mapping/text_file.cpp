#include "hac/mapping/text_file.hpp"

#include <zlib.h>

#include <cerrno>
#include <cstring>
#include <system_error>

namespace hac::mapping {
namespace {

LoadError open_error(const std::filesystem::path& file, std::string what) {
  return LoadError{LoadErrc::cannot_open, file.string(), 0, {}, std::move(what)};
}

LoadError too_big(const std::filesystem::path& file) {
  return LoadError{LoadErrc::bad_value, file.string(), 0, "size",
                   "larger than 1 GiB after decompression"};
}

bool is_file(const std::filesystem::path& p) {
  std::error_code ec;  // the non-throwing overload
  return std::filesystem::is_regular_file(p, ec);
}

/// Closes a gzFile on every path out of read_gz.
struct GzCloser {
  gzFile f;
  ~GzCloser() { gzclose(f); }
};

std::expected<std::string, LoadError> read_gz(const std::filesystem::path& file) {
  gzFile f = gzopen(file.c_str(), "rb");
  if (f == nullptr) return std::unexpected(open_error(file, std::strerror(errno)));
  GzCloser closer{f};
  constexpr unsigned chunk = 256u * 1024u;
  gzbuffer(f, chunk);  // larger than the 8 KiB default: fewer read calls on big task files
  std::string text;
  std::error_code ec;
  const auto on_disk = std::filesystem::file_size(file, ec);
  if (!ec && on_disk < max_text_file_bytes) text.reserve(static_cast<std::size_t>(on_disk));
  for (;;) {  // read straight into the string: no second buffer, nothing big on the stack
    const std::size_t old_size = text.size();
    if (old_size > max_text_file_bytes) return std::unexpected(too_big(file));
    text.resize(old_size + chunk);
    const int n = gzread(f, text.data() + old_size, chunk);
    text.resize(old_size + static_cast<std::size_t>(n < 0 ? 0 : n));
    if (n < 0) {
      int errnum = 0;
      const char* msg = gzerror(f, &errnum);
      return std::unexpected(open_error(
          file, std::string("read failed: ") + (errnum == Z_ERRNO ? std::strerror(errno) : msg)));
    }
    if (n == 0) break;
  }
  if (text.size() > max_text_file_bytes) return std::unexpected(too_big(file));
  // gzread returns 0 both at a clean end and on a truncated gzip stream; gzerror tells them apart.
  int errnum = Z_OK;
  const char* msg = gzerror(f, &errnum);
  if (errnum != Z_OK && errnum != Z_STREAM_END)
    return std::unexpected(open_error(file, std::string("corrupt gzip data: ") + msg));
  return text;
}

}  // namespace

std::expected<TextFile, LoadError> read_text_file(const std::filesystem::path& file) {
  try {
    std::filesystem::path actual = file;
    if (!is_file(actual)) {
      std::filesystem::path gz = file;
      gz += ".gz";
      if (!is_file(gz)) {
        std::error_code ec;
        const bool exists = std::filesystem::exists(file, ec);
        return std::unexpected(
            open_error(file, exists ? "not a regular file"
                                    : "no such file (nor " + gz.filename().string() + ")"));
      }
      actual = std::move(gz);
    }
    auto text = read_gz(actual);  // zlib reads uncompressed files unchanged ("transparent" mode)
    if (!text) return std::unexpected(std::move(text.error()));
    return TextFile{std::move(actual), std::move(*text)};
  } catch (const std::exception& e) {  // bad_alloc, filesystem_error from path conversions
    return std::unexpected(open_error(file, e.what()));
  }
}

}  // namespace hac::mapping
