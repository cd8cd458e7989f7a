#pragma once
/// \file
/// Reading whole text files, gzip'd or not, and walking them line by line: the shared input
/// layer of the MovingAI and LoRR loaders.

#include <cstddef>
#include <expected>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "hac/mapping/load_error.hpp"

namespace hac::mapping {

/// The largest text read_text_file accepts, after decompression (a guard against gzip bombs).
inline constexpr std::size_t max_text_file_bytes = std::size_t{1} << 30;

/// A file's contents and the path they were actually read from.
struct TextFile {
  std::filesystem::path path;  ///< `file`, or `file` + ".gz" when only the latter exists
  std::string text;            ///< the decompressed bytes
};

/// Reads all of `file`. Gzip'd content is decompressed transparently (zlib); when `file` does
/// not exist but `file.gz` does, that is read instead. Errors: LoadErrc::cannot_open (missing,
/// not a regular file, unreadable, corrupt gzip) and LoadErrc::bad_value (over
/// max_text_file_bytes). Thread-safe (no shared state).
std::expected<TextFile, LoadError> read_text_file(const std::filesystem::path& file);

/// Walks a text buffer line by line, without copying. Lines end at '\n'; one trailing '\r' is
/// dropped (Windows line ends); a last line without '\n' still counts. Owner-only: one thread.
class LineReader {
 public:
  /// Reads `text`, which must outlive the reader.
  explicit LineReader(std::string_view text) : rest_(text) {}

  /// The next line without its terminator, or nullopt at the end of the text.
  std::optional<std::string_view> next() {
    if (rest_.empty()) return std::nullopt;
    const std::size_t nl = rest_.find('\n');
    std::string_view line = rest_.substr(0, nl);
    rest_ = nl == std::string_view::npos ? std::string_view{} : rest_.substr(nl + 1);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    ++line_;
    return line;
  }

  /// 1-based number of the line next() returned last (0 before the first call).
  std::size_t line() const { return line_; }

  /// The text not yet read.
  std::string_view rest() const { return rest_; }

 private:
  std::string_view rest_;
  std::size_t line_ = 0;
};

}  // namespace hac::mapping
