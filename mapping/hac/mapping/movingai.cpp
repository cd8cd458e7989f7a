#include "hac/mapping/movingai.hpp"

#include <array>
#include <charconv>
#include <cstdint>
#include <fstream>
#include <limits>
#include <utility>
#include <vector>

#include "hac/mapping/text_file.hpp"

namespace hac::mapping {
namespace {

/// Marks a byte that is not a map character in the lookup table.
constexpr std::uint8_t not_a_terrain = 0xFF;

constexpr std::array<std::uint8_t, 256> make_char_table() {
  std::array<std::uint8_t, 256> t{};
  t.fill(not_a_terrain);
  auto set = [&t](char c, Terrain v) {
    t[static_cast<unsigned char>(c)] = static_cast<std::uint8_t>(v);
  };
  set('.', Terrain::free);
  set('G', Terrain::free);
  set('@', Terrain::obstacle);
  set('O', Terrain::obstacle);
  set('T', Terrain::obstacle);
  set('W', Terrain::obstacle);
  set('E', Terrain::pick);
  set('S', Terrain::drop);
  set('C', Terrain::charger);  // hacfrl extension
  return t;
}
constexpr std::array<std::uint8_t, 256> char_table = make_char_table();

/// A byte for an error message: 'x' when printable, else its hex code.
std::string describe(char c) {
  const auto u = static_cast<unsigned char>(c);
  if (u >= 0x20 && u < 0x7F) return std::string{'\'', c, '\''};
  constexpr char hex[] = "0123456789abcdef";
  return std::string{"byte 0x"} + hex[u >> 4] + hex[u & 0xF];
}

/// Quotes a line for an error message, cut to 40 characters.
std::string quote(std::string_view s) {
  std::string q{"'"};
  q.append(s.substr(0, 40));
  if (s.size() > 40) q += "...";
  return q + "'";
}

bool is_blank(std::string_view s) {
  return s.find_first_not_of(" \t\r\n\f\v") == std::string_view::npos;
}

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

/// A header line split into its keyword and the (trimmed) rest.
struct HeaderLine {
  std::string_view key;
  std::string_view value;
};

HeaderLine split_header(std::string_view line) {
  line = trim(line);
  const auto sp = line.find_first_of(" \t");
  if (sp == std::string_view::npos) return {line, {}};
  return {line.substr(0, sp), trim(line.substr(sp))};
}

class Parser {
 public:
  Parser(std::string_view text, const std::string& source, std::string name)
      : reader_(text), source_(source), name_(std::move(name)) {}

  std::expected<GridMap, LoadError> run() {
    if (auto e = expect_header("type", true); !e) return std::unexpected(e.error());
    auto height = dimension("height");
    if (!height) return std::unexpected(height.error());
    auto width = dimension("width");
    if (!width) return std::unexpected(width.error());
    const std::size_t cells = static_cast<std::size_t>(*height) * static_cast<std::size_t>(*width);
    if (cells > max_map_cells)
      return fail(LoadErrc::bad_value, reader_.line(), "width",
                  std::to_string(*height) + " x " + std::to_string(*width) + " = " +
                      std::to_string(cells) + " cells exceeds the limit of " +
                      std::to_string(max_map_cells));
    if (auto e = expect_header("map", false); !e) return std::unexpected(e.error());
    return rows(*height, *width);
  }

 private:
  std::unexpected<LoadError> fail(LoadErrc code, std::size_t line, std::string field,
                                  std::string what) const {
    return std::unexpected(LoadError{code, source_, line, std::move(field), std::move(what)});
  }

  /// Reads the next header line, which must be `key` (with a value iff `with_value`).
  std::expected<std::string_view, LoadError> expect_header(std::string_view key, bool with_value) {
    const std::string k{key};
    const std::string form = with_value ? "'" + k + " <value>'" : "'" + k + "'";
    const auto line = reader_.next();
    if (!line)
      return fail(LoadErrc::bad_header, reader_.line() + 1, k,
                  "the input ends before the " + form + " header line");
    const HeaderLine h = split_header(*line);
    if (h.key != key)
      return fail(LoadErrc::bad_header, reader_.line(), k,
                  "expected " + form + ", found " + quote(*line));
    if (with_value && h.value.empty())
      return fail(LoadErrc::bad_header, reader_.line(), k, "'" + k + "' needs a value");
    if (!with_value && !h.value.empty())
      return fail(LoadErrc::bad_header, reader_.line(), k,
                  "expected " + form + " alone, found " + quote(*line));
    return h.value;
  }

  /// Reads `height N` or `width N`; N must be a positive decimal integer.
  std::expected<std::int32_t, LoadError> dimension(std::string_view key) {
    auto value = expect_header(key, true);
    if (!value) return std::unexpected(value.error());
    const std::string k{key};
    std::uint64_t n = 0;
    const char* first = value->data();
    const char* last = first + value->size();
    const auto [ptr, ec] = std::from_chars(first, last, n);
    if (ec == std::errc::result_out_of_range ||
        (ec == std::errc{} && ptr == last && n > max_map_cells))
      return fail(
          LoadErrc::bad_value, reader_.line(), k,
          quote(*value) + " is too large (at most " + std::to_string(max_map_cells) + " cells)");
    if (ec != std::errc{} || ptr != last)
      return fail(LoadErrc::bad_value, reader_.line(), k,
                  "expected a positive integer, found " + quote(*value));
    if (n == 0) return fail(LoadErrc::bad_value, reader_.line(), k, "must be at least 1");
    return static_cast<std::int32_t>(n);
  }

  std::expected<GridMap, LoadError> rows(std::int32_t height, std::int32_t width) {
    const auto w = static_cast<std::size_t>(width);
    const std::size_t cells = static_cast<std::size_t>(height) * w;
    std::vector<Terrain> terrain;
    // Reserve no more than the input could hold, so a lying header cannot make us allocate.
    terrain.reserve(std::min(cells, reader_.rest().size()));
    for (std::int32_t r = 0; r < height; ++r) {
      const std::string row_field = "row " + std::to_string(r);
      const auto line = reader_.next();
      if (!line || (line->empty() && is_blank(reader_.rest())))
        return fail(
            LoadErrc::truncated, line ? reader_.line() : reader_.line() + 1, row_field,
            "the map ends after " + std::to_string(r) + " of " + std::to_string(height) + " rows");
      if (line->size() != w)
        return fail(
            LoadErrc::wrong_row_length, reader_.line(), row_field,
            "expected " + std::to_string(w) + " characters, found " + std::to_string(line->size()));
      for (std::size_t c = 0; c < w; ++c) {
        const std::uint8_t t = char_table[static_cast<unsigned char>((*line)[c])];
        if (t == not_a_terrain)
          return fail(
              LoadErrc::unknown_char, reader_.line(),
              "character " + describe((*line)[c]) + " at column " + std::to_string(c),
              "not a map character in row " + std::to_string(r) + " (known: . G @ O T W E S C)");
        terrain.push_back(static_cast<Terrain>(t));
      }
    }
    while (const auto line = reader_.next())
      if (!is_blank(*line))
        return fail(LoadErrc::bad_value, reader_.line(), "height",
                    "the header declares " + std::to_string(height) +
                        " rows, but more map data follows the last one");
    GridMap map(height, width, std::move(name_));
    for (std::size_t i = 0; i < cells; ++i) map.set_terrain(static_cast<CellIndex>(i), terrain[i]);
    return map;
  }

  LineReader reader_;
  const std::string& source_;
  std::string name_;
};

std::expected<GridMap, LoadError> parse(std::string_view text, const std::string& source,
                                        std::string name) {
  try {
    return Parser(text, source, std::move(name)).run();
  } catch (const std::exception& e) {  // bad_alloc is the only one that can reach here
    return std::unexpected(LoadError{LoadErrc::bad_value, source, 0, "map", e.what()});
  }
}

}  // namespace

std::expected<GridMap, LoadError> load_movingai_map(const std::filesystem::path& file) {
  auto text = read_text_file(file);
  if (!text) return std::unexpected(std::move(text.error()));
  return parse(text->text, text->path.string(), file.stem().string());
}

std::expected<GridMap, LoadError> parse_movingai_map(std::istream& in,
                                                     const std::string& source_name) {
  std::string text;
  try {
    constexpr std::size_t chunk = std::size_t{64} * 1024;
    while (in) {
      const std::size_t old_size = text.size();
      text.resize(old_size + chunk);
      in.read(text.data() + old_size, static_cast<std::streamsize>(chunk));
      text.resize(old_size + static_cast<std::size_t>(in.gcount()));
    }
  } catch (const std::exception& e) {
    return std::unexpected(LoadError{LoadErrc::cannot_open, source_name, 0, {}, e.what()});
  }
  if (in.bad())
    return std::unexpected(
        LoadError{LoadErrc::cannot_open, source_name, 0, {}, "stream read failed"});
  return parse(text, source_name, source_name);
}

std::expected<GridMap, LoadError> parse_movingai_text(std::string_view text,
                                                      const std::string& source_name,
                                                      std::string map_name) {
  if (map_name.empty()) map_name = source_name;
  return parse(text, source_name, std::move(map_name));
}

char movingai_char(Terrain t) {
  switch (t) {
    case Terrain::free:
      return '.';
    case Terrain::obstacle:
      return '@';
    case Terrain::pick:
      return 'E';
    case Terrain::drop:
      return 'S';
    case Terrain::charger:
      return 'C';
  }
  return '@';
}

std::ostream& write_movingai_map(const GridMap& map, std::ostream& out) {
  out << "type octile\nheight " << map.rows() << "\nwidth " << map.cols() << "\nmap\n";
  const auto terrain = map.terrain();
  std::string row(static_cast<std::size_t>(map.cols()) + 1, '\n');
  for (std::size_t r = 0; r < static_cast<std::size_t>(map.rows()); ++r) {
    for (std::size_t c = 0; c + 1 < row.size(); ++c)
      row[c] = movingai_char(terrain[r * (row.size() - 1) + c]);
    out.write(row.data(), static_cast<std::streamsize>(row.size()));
  }
  return out;
}

std::expected<void, LoadError> save_movingai_map(const GridMap& map,
                                                 const std::filesystem::path& file) {
  try {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    if (!out)
      return std::unexpected(
          LoadError{LoadErrc::cannot_open, file.string(), 0, {}, "cannot create the file"});
    write_movingai_map(map, out);
    out.close();
    if (!out)
      return std::unexpected(
          LoadError{LoadErrc::cannot_open, file.string(), 0, {}, "write failed"});
    return {};
  } catch (const std::exception& e) {
    return std::unexpected(LoadError{LoadErrc::cannot_open, file.string(), 0, {}, e.what()});
  }
}

}  // namespace hac::mapping
