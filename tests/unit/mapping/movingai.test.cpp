#include "hac/mapping/movingai.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "hac/mapping/map_stats.hpp"
#include "hac/mapping/text_file.hpp"
#include "test_files.hpp"

namespace hac::mapping {
namespace {

using test::read_all;
using test::shared_dir;

std::string header(int h, int w) {
  return "type octile\nheight " + std::to_string(h) + "\nwidth " + std::to_string(w) + "\nmap\n";
}

// --- the shipped maps -------------------------------------------------------------------------

struct ShippedMap {
  const char* file;
  std::int32_t rows;
  std::int32_t cols;
};

// Names the case in test listings instead of dumping its bytes.
void PrintTo(const ShippedMap& v, std::ostream* os) {
  *os << v.file;
}

class ShippedMaps : public ::testing::TestWithParam<ShippedMap> {};

TEST_P(ShippedMaps, LoadWithTheSizeOfSourcesMd) {
  const ShippedMap m = GetParam();
  const auto map = load_movingai_map(shared_dir() / "maps" / m.file);
  ASSERT_TRUE(map.has_value()) << map.error().message();
  EXPECT_EQ(map->rows(), m.rows);
  EXPECT_EQ(map->cols(), m.cols);
  EXPECT_EQ(map->size(), static_cast<std::size_t>(m.rows) * static_cast<std::size_t>(m.cols));
  EXPECT_EQ(map->name(), std::filesystem::path(m.file).stem().string());
  EXPECT_GT(map->passable_count(), 0u);
  EXPECT_LT(map->passable_count(), map->size());
}

// The table of maps/SOURCES.md.
INSTANTIATE_TEST_SUITE_P(Mapping, ShippedMaps,
                         ::testing::Values(ShippedMap{"warehouse-10-20-10-2-1.map", 63, 161},
                                           ShippedMap{"warehouse-10-20-10-2-2.map", 84, 170},
                                           ShippedMap{"warehouse-20-40-10-2-1.map", 123, 321},
                                           ShippedMap{"random-32-32-20.map", 32, 32},
                                           ShippedMap{"room-32-32-4.map", 32, 32},
                                           ShippedMap{"room-64-64-8.map", 64, 64},
                                           ShippedMap{"warehouse_large.map", 140, 500},
                                           ShippedMap{"sortation_large.map", 140, 500}));

TEST(MovingAi, EveryMapFileInTheSharedFolderLoads) {
  std::size_t n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(shared_dir() / "maps")) {
    if (entry.path().extension() != ".map") continue;
    const auto map = load_movingai_map(entry.path());
    EXPECT_TRUE(map.has_value()) << map.error().message();
    ++n;
  }
  EXPECT_EQ(n, 8u);
}

TEST(MovingAi, LorrMapsHaveTheCellCountsOfSourcesMd) {
  const auto warehouse = load_movingai_map(shared_dir() / "maps" / "warehouse_large.map");
  ASSERT_TRUE(warehouse.has_value()) << warehouse.error().message();
  const TerrainCounts w = count_terrain(*warehouse);
  EXPECT_EQ(w[Terrain::free], 12985u);
  EXPECT_EQ(w[Terrain::obstacle], 31414u);
  EXPECT_EQ(w[Terrain::pick], 352u);    // 'E'
  EXPECT_EQ(w[Terrain::drop], 25249u);  // 'S'
  EXPECT_EQ(w[Terrain::charger], 0u);
  EXPECT_EQ(warehouse->passable_count(), 12985u + 352u + 25249u);

  const auto sortation = load_movingai_map(shared_dir() / "maps" / "sortation_large.map");
  ASSERT_TRUE(sortation.has_value()) << sortation.error().message();
  const TerrainCounts s = count_terrain(*sortation);
  EXPECT_EQ(s[Terrain::free], 22404u);
  EXPECT_EQ(s[Terrain::obstacle], 15680u);
  EXPECT_EQ(s[Terrain::pick], 620u);
  EXPECT_EQ(s[Terrain::drop], 31296u);
}

TEST(MovingAi, CellsAreRowMajorAsInTheFile) {
  // warehouse_large's first row starts "@@@@....@@@".
  const auto map = load_movingai_map(shared_dir() / "maps" / "warehouse_large.map");
  ASSERT_TRUE(map.has_value());
  EXPECT_EQ(map->terrain(0), Terrain::obstacle);
  EXPECT_EQ(map->terrain(3), Terrain::obstacle);
  EXPECT_EQ(map->terrain(4), Terrain::free);
  EXPECT_EQ(map->terrain(8), Terrain::obstacle);
  const std::string text = read_all(shared_dir() / "maps" / "warehouse_large.map");
  const std::size_t row1 = text.find("map\n") + 4 + 501;  // second map line
  for (std::int32_t c = 0; c < 500; ++c)
    EXPECT_EQ(movingai_char(map->terrain(map->index({1, c}))),
              text[row1 + static_cast<std::size_t>(c)])
        << c;
}

TEST(MovingAi, WritingALoadedLorrMapGivesTheOriginalBytes) {
  const auto path = shared_dir() / "maps" / "warehouse_large.map";
  const auto map = load_movingai_map(path);
  ASSERT_TRUE(map.has_value());
  std::ostringstream out;
  write_movingai_map(*map, out);
  EXPECT_EQ(out.str(), read_all(path));
}

// --- accepted variations ----------------------------------------------------------------------

TEST(MovingAi, ReadsEveryCharacterOfTheFormat) {
  const auto map = parse_movingai_text(header(1, 9) + ".G@OTWESC\n", "all");
  ASSERT_TRUE(map.has_value()) << map.error().message();
  const Terrain expected[] = {Terrain::free,     Terrain::free,     Terrain::obstacle,
                              Terrain::obstacle, Terrain::obstacle, Terrain::obstacle,
                              Terrain::pick,     Terrain::drop,     Terrain::charger};
  for (CellIndex i = 0; i < 9; ++i) EXPECT_EQ(map->terrain(i), expected[i]) << i;
}

TEST(MovingAi, ToleratesCrLfTrailingBlankLinesAndNoFinalNewline) {
  const std::string lf = header(2, 3) + ".@.\nE.S\n";
  const auto a = parse_movingai_text(lf, "lf");
  ASSERT_TRUE(a.has_value()) << a.error().message();
  std::string crlf;
  for (char c : lf) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  for (const std::string& text : {crlf, lf + "\n\n  \n", header(2, 3) + ".@.\nE.S"}) {
    const auto b = parse_movingai_text(text, "variant");
    ASSERT_TRUE(b.has_value()) << b.error().message();
    EXPECT_TRUE(std::ranges::equal(a->terrain(), b->terrain()));
  }
}

TEST(MovingAi, TypeTakesAnyValueAndHeaderSpacingIsFree) {
  const auto map =
      parse_movingai_text("type  anything-at-all\nheight\t2\nwidth   1 \nmap\n.\n@\n", "x");
  ASSERT_TRUE(map.has_value()) << map.error().message();
  EXPECT_EQ(map->rows(), 2);
  EXPECT_EQ(map->cols(), 1);
}

TEST(MovingAi, StreamParseNamesTheSource) {
  std::istringstream in(header(1, 2) + ".@\n");
  const auto map = parse_movingai_map(in, "from-stream");
  ASSERT_TRUE(map.has_value());
  EXPECT_EQ(map->name(), "from-stream");
  std::istringstream bad(header(1, 2) + ".x\n");
  const auto err = parse_movingai_map(bad, "from-stream");
  ASSERT_FALSE(err.has_value());
  EXPECT_EQ(err.error().file, "from-stream");
}

// --- malformed input: code, line and field -----------------------------------------------------

struct Malformed {
  const char* name;
  std::string text;
  LoadErrc code;
  std::size_t line;
  std::string field;
};

// Names the case in test listings instead of dumping its bytes.
void PrintTo(const Malformed& v, std::ostream* os) {
  *os << v.name;
}

class MalformedMaps : public ::testing::TestWithParam<Malformed> {};

TEST_P(MalformedMaps, AreRejectedWithLineAndField) {
  const Malformed& m = GetParam();
  const auto map = parse_movingai_text(m.text, "bad.map");
  ASSERT_FALSE(map.has_value()) << m.name;
  const LoadError& e = map.error();
  EXPECT_EQ(e.code, m.code) << to_string(e.code) << ": " << e.message();
  EXPECT_EQ(e.file, "bad.map");
  EXPECT_EQ(e.line, m.line) << e.message();
  EXPECT_EQ(e.field, m.field) << e.message();
  EXPECT_FALSE(e.what.empty());
  EXPECT_NE(e.message().find("bad.map:"), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(
    Mapping, MalformedMaps,
    ::testing::Values(
        Malformed{"empty", "", LoadErrc::bad_header, 1, "type"},
        Malformed{"misspelt_type", "typ octile\nheight 1\nwidth 1\nmap\n.\n", LoadErrc::bad_header,
                  1, "type"},
        Malformed{"type_without_value", "type\nheight 1\nwidth 1\nmap\n.\n", LoadErrc::bad_header,
                  1, "type"},
        Malformed{"width_before_height", "type octile\nwidth 1\nheight 1\nmap\n.\n",
                  LoadErrc::bad_header, 2, "height"},
        Malformed{"header_only_type", "type octile\n", LoadErrc::bad_header, 2, "height"},
        Malformed{"height_not_a_number", "type octile\nheight abc\nwidth 1\nmap\n.\n",
                  LoadErrc::bad_value, 2, "height"},
        Malformed{"height_trailing_garbage", "type octile\nheight 3x\nwidth 1\nmap\n",
                  LoadErrc::bad_value, 2, "height"},
        Malformed{"height_negative", "type octile\nheight -3\nwidth 1\nmap\n", LoadErrc::bad_value,
                  2, "height"},
        Malformed{"height_zero", "type octile\nheight 0\nwidth 1\nmap\n", LoadErrc::bad_value, 2,
                  "height"},
        Malformed{"height_overflows", "type octile\nheight 99999999999999999999999\nwidth 1\nmap\n",
                  LoadErrc::bad_value, 2, "height"},
        Malformed{"width_zero", "type octile\nheight 1\nwidth 0\nmap\n", LoadErrc::bad_value, 3,
                  "width"},
        Malformed{"too_many_cells", "type octile\nheight 100000\nwidth 100000\nmap\n",
                  LoadErrc::bad_value, 3, "width"},
        Malformed{"map_line_missing", "type octile\nheight 1\nwidth 1\n.\n", LoadErrc::bad_header,
                  4, "map"},
        Malformed{"map_line_with_value", "type octile\nheight 1\nwidth 1\nmap 2\n.\n",
                  LoadErrc::bad_header, 4, "map"},
        Malformed{"row_too_short", header(3, 4) + "....\n...\n....\n", LoadErrc::wrong_row_length,
                  6, "row 1"},
        Malformed{"row_too_long", header(3, 4) + "....\n....\n.....\n", LoadErrc::wrong_row_length,
                  7, "row 2"},
        Malformed{"row_with_trailing_space", header(1, 2) + ".. \n", LoadErrc::wrong_row_length, 5,
                  "row 0"},
        Malformed{"blank_row_inside", header(3, 2) + "..\n\n..\n", LoadErrc::wrong_row_length, 6,
                  "row 1"},
        Malformed{"unknown_char", header(3, 5) + ".....\n.....\n...x.\n", LoadErrc::unknown_char, 7,
                  "character 'x' at column 3"},
        Malformed{"control_char", header(1, 2) + std::string(".\x01\n"), LoadErrc::unknown_char, 5,
                  "character byte 0x01 at column 1"},
        Malformed{"truncated", header(3, 2) + "..\n..\n", LoadErrc::truncated, 7, "row 2"},
        Malformed{"truncated_then_blank_lines", header(3, 2) + "..\n..\n\n\n", LoadErrc::truncated,
                  7, "row 2"},
        Malformed{"no_rows", header(2, 2), LoadErrc::truncated, 5, "row 0"},
        Malformed{"extra_rows", header(2, 2) + "..\n..\n..\n", LoadErrc::bad_value, 7, "height"}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

TEST(MovingAi, MissingFileIsCannotOpenNamingIt) {
  const auto map = load_movingai_map("/nonexistent/dir/nothing.map");
  ASSERT_FALSE(map.has_value());
  EXPECT_EQ(map.error().code, LoadErrc::cannot_open);
  EXPECT_EQ(map.error().file, "/nonexistent/dir/nothing.map");
}

TEST(MovingAi, DirectoryIsNotAMap) {
  const auto map = load_movingai_map(shared_dir() / "maps");
  ASSERT_FALSE(map.has_value());
  EXPECT_EQ(map.error().code, LoadErrc::cannot_open);
}

// Never crash, never throw: random bytes and random mutations of a valid map.
TEST(MovingAi, SurvivesRandomMutations) {
  std::mt19937 rng(12345);
  const std::string valid = header(4, 6) + "..@@..\n.E..S.\n..@@..\nC.....\n";
  const std::string alphabet = ".@ESCx\n\r 0123456789-typehiwdmaoc\t";
  std::size_t accepted = 0;
  for (int round = 0; round < 5000; ++round) {
    std::string text = valid;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) {
      const std::size_t pos = rng() % (text.size() + 1);
      switch (rng() % 3) {
        case 0:
          text.insert(pos, 1, alphabet[rng() % alphabet.size()]);
          break;
        case 1:
          if (pos < text.size()) text.erase(pos, 1);
          break;
        default:
          if (pos < text.size()) text[pos] = static_cast<char>(rng() % 256);
          break;
      }
    }
    const auto map = parse_movingai_text(text, "fuzz");
    if (map) {
      ++accepted;
      EXPECT_EQ(map->size(),
                static_cast<std::size_t>(map->rows()) * static_cast<std::size_t>(map->cols()));
    } else {
      EXPECT_FALSE(map.error().what.empty());
    }
  }
  EXPECT_GT(accepted, 0u);  // some mutations (e.g. '.' -> '@') stay valid
}

// --- writing ----------------------------------------------------------------------------------

TEST(MovingAi, WriteThenReadGivesTheSameTerrain) {
  GridMap map(3, 4, "hand");
  map.set_terrain(map.index({0, 1}), Terrain::obstacle);
  map.set_terrain(map.index({1, 2}), Terrain::pick);
  map.set_terrain(map.index({2, 0}), Terrain::drop);
  map.set_terrain(map.index({2, 3}), Terrain::charger);
  std::ostringstream out;
  write_movingai_map(map, out);
  EXPECT_EQ(out.str(), header(3, 4) + ".@..\n..E.\nS..C\n");
  const auto back = parse_movingai_text(out.str(), "hand");
  ASSERT_TRUE(back.has_value()) << back.error().message();
  EXPECT_EQ(back->rows(), 3);
  EXPECT_EQ(back->cols(), 4);
  EXPECT_TRUE(std::ranges::equal(map.terrain(), back->terrain()));
}

class MovingAiFiles : public test::ScratchDir {};

TEST_F(MovingAiFiles, SaveThenLoad) {
  GridMap map(2, 2, "tiny");
  map.set_terrain(3, Terrain::charger);
  const auto path = dir() / "tiny.map";
  ASSERT_TRUE(save_movingai_map(map, path).has_value());
  const auto back = load_movingai_map(path);
  ASSERT_TRUE(back.has_value()) << back.error().message();
  EXPECT_EQ(back->name(), "tiny");
  EXPECT_EQ(back->terrain(3), Terrain::charger);
  const auto fail = save_movingai_map(map, dir() / "no_such_dir" / "x.map");
  ASSERT_FALSE(fail.has_value());
  EXPECT_EQ(fail.error().code, LoadErrc::cannot_open);
}

TEST_F(MovingAiFiles, ErrorsNameTheFileAndLine) {
  const auto path = write("broken.map", header(2, 2) + "..\n.?\n");
  const auto map = load_movingai_map(path);
  ASSERT_FALSE(map.has_value());
  EXPECT_EQ(map.error().file, path.string());
  EXPECT_EQ(map.error().line, 6u);
  EXPECT_EQ(map.error().message(),
            path.string() + ":6: character '?' at column 1: " + map.error().what);
}

// --- text files and gzip ----------------------------------------------------------------------

TEST(TextFile, ReadsTheGzWhenOnlyItExists) {
  // lorr/SOURCES.md: the 2024 tasks files are stored as .tasks.gz.
  const auto plain = shared_dir() / "lorr" / "mr24_warehouse" / "tasks" / "warehouse_large.tasks";
  ASSERT_FALSE(std::filesystem::exists(plain));
  const auto f = read_text_file(plain);
  ASSERT_TRUE(f.has_value()) << f.error().message();
  EXPECT_EQ(f->path.extension(), ".gz");
  EXPECT_TRUE(f->text.starts_with("# version for LoRR 2024\n100000\n69250,51948\n"));
  EXPECT_EQ(std::ranges::count(f->text, '\n'), 100002);
  EXPECT_GT(f->text.size(), std::filesystem::file_size(f->path));  // it was decompressed
}

TEST(TextFile, ReadsPlainFilesUnchanged) {
  const auto path = shared_dir() / "maps" / "room-32-32-4.map";
  const auto f = read_text_file(path);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->path, path);
  EXPECT_EQ(f->text, read_all(path));
}

class GzFiles : public test::ScratchDir {};

TEST_F(GzFiles, TruncatedOrCorruptGzipIsAnError) {
  const std::string gz =
      read_all(shared_dir() / "lorr" / "mr24_warehouse" / "tasks" / "warehouse_large.tasks.gz");
  ASSERT_GT(gz.size(), 1000u);
  const auto cut = read_text_file(write("cut.tasks.gz", std::string_view(gz).substr(0, 1000)));
  ASSERT_FALSE(cut.has_value());
  EXPECT_EQ(cut.error().code, LoadErrc::cannot_open);
  std::string garbage = gz.substr(0, 20) + std::string(200, '\x55');
  const auto bad = read_text_file(write("bad.tasks.gz", garbage));
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().code, LoadErrc::cannot_open);
}

TEST(LineReader, SplitsLinesAndDropsOneCarriageReturn) {
  LineReader r("a\r\nb\n\nc\r\r\nd");
  std::vector<std::string> lines;
  while (auto l = r.next()) lines.emplace_back(*l);
  EXPECT_EQ(lines, (std::vector<std::string>{"a", "b", "", "c\r", "d"}));
  EXPECT_EQ(r.line(), 5u);
  EXPECT_FALSE(r.next().has_value());
}

}  // namespace
}  // namespace hac::mapping
