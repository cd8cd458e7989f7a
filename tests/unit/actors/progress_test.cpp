#include "hac/fleet/progress.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>

namespace hac::fleet {
namespace {

/// Everything written to `f` so far.
std::string contents(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string s;
  for (int c; (c = std::fgetc(f)) != EOF;) s += static_cast<char>(c);
  return s;
}

TEST(ProgressLine, ShowsBarPercentTasksTimesAndEta) {
  const std::string line = format_progress(2260, 5000, 565, 12, 100);
  EXPECT_EQ(line.front(), '[');
  for (const char* part :
       {"] ", " 45.2%", "2260/5000 tasks", "sim 0:09:25", "wall 0:00:12", "ETA 0:00:15"})
    EXPECT_NE(line.find(part), std::string::npos) << part << " in " << line;
  EXPECT_LE(line.size(), 99u);
  const auto filled = std::count(line.begin(), line.end(), '#');
  const auto empty = std::count(line.begin(), line.end(), '.');
  EXPECT_GT(filled, 0);
  EXPECT_GT(empty, filled / 2);
}

TEST(ProgressLine, KeepsItsLengthAndFitsNarrowTerminals) {
  EXPECT_EQ(format_progress(7, 5000, 1, 1, 100).size(),
            format_progress(4999, 5000, 1, 1, 100).size());
  EXPECT_NE(format_progress(7, 5000, 1, 1, 100).find("   7/5000"), std::string::npos);
  const std::string narrow = format_progress(10, 100, 5, 1, 50);
  EXPECT_LE(narrow.size(), 49u);
  EXPECT_EQ(narrow.find('['), std::string::npos) << narrow;  // no room for a bar
  EXPECT_LE(format_progress(10, 100, 5, 1, 10).size(), 9u);
}

TEST(ProgressLine, UnknownEtaEmptyTotalAndFinish) {
  EXPECT_NE(format_progress(0, 100, 0, 3, 100).find("ETA -"), std::string::npos);
  EXPECT_NE(format_progress(0, 0, 0, 3, 100).find("  0.0%"), std::string::npos);
  EXPECT_NE(format_progress(100, 100, 50, 3, 100).find("100.0%"), std::string::npos);
  const std::string done = format_progress(100, 100, 50, 3, 100, true);
  EXPECT_NE(done.find("done"), std::string::npos);
  EXPECT_EQ(done.find("ETA"), std::string::npos);
  EXPECT_NE(format_progress(200, 100, 50, 3, 100).find("ETA -"),
            std::string::npos);  // done > total
}

TEST(ProgressBar, SilentWhenNotATerminal) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    ProgressBar automatic(ProgressMode::automatic, f);
    EXPECT_FALSE(automatic.enabled());
    automatic.update(1, 2, 3);
    automatic.finish();
    ProgressBar never(ProgressMode::never, f);
    never.update(1, 2, 3);
  }
  EXPECT_EQ(contents(f), "");
  std::fclose(f);
}

TEST(ProgressBar, ForcedDrawsInPlaceAtMostOncePerInterval) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    ProgressBar bar(ProgressMode::always, f, std::chrono::hours(1));
    EXPECT_TRUE(bar.enabled());
    for (std::uint64_t i = 0; i <= 1000; ++i) bar.update(i, 1000, static_cast<double>(i));
    bar.finish();
    bar.finish();            // idempotent
    bar.update(5, 1000, 5);  // ignored after finish
  }
  const std::string out = contents(f);
  EXPECT_EQ(std::count(out.begin(), out.end(), '\r'), 2) << out;  // the first and the final
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1);
  EXPECT_EQ(out.back(), '\n');
  EXPECT_NE(out.find("   0/1000 tasks"), std::string::npos) << out;
  EXPECT_NE(out.find("1000/1000 tasks"), std::string::npos) << out;
  EXPECT_NE(out.find("done"), std::string::npos) << out;
  std::fclose(f);
}

TEST(ProgressBar, NothingWhenNeverUpdated) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  { ProgressBar bar(ProgressMode::always, f); }
  EXPECT_EQ(contents(f), "");
  std::fclose(f);
}

}  // namespace
}  // namespace hac::fleet
