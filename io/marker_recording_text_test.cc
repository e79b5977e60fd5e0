// The marker file readers' text helpers (io/marker_recording_text.h): lines with either line
// end, fields, numbers as other writers print them, quoting for messages, whole files.

#include "io/marker_recording_text.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <random>

#include "core/error.h"

namespace mocap::io::internal {
namespace {

// Random lines joined by LF or CRLF (chosen per line), the last one with or without an end: the
// reader gives them back in order, numbered from 1, and says whether the last was unterminated.
TEST(MarkerRecordingText, LineReaderGivesEveryLineBackWhateverItsEnd) {
  std::mt19937_64 rng(81);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + static_cast<int>(rng() % 8);
    std::vector<std::string> lines;
    std::string text;
    const bool terminated = rng() % 2 == 0;
    for (int i = 0; i < n; ++i) {
      std::string line;
      const int length = static_cast<int>(rng() % 12);
      for (int k = 0; k < length; ++k) line += static_cast<char>('a' + rng() % 26);
      lines.push_back(line);
      text += line;
      if (i + 1 < n || terminated) text += rng() % 2 == 0 ? "\n" : "\r\n";
    }
    if (!terminated && lines.back().empty()) continue;  // an empty unterminated line is no line
    LineReader reader(text);
    std::string_view got;
    for (int i = 0; i < n; ++i) {
      ASSERT_TRUE(reader.Next(&got)) << "trial " << trial << " line " << i + 1;
      EXPECT_EQ(got, lines[i]);
      EXPECT_EQ(reader.line_number(), i + 1);
    }
    EXPECT_EQ(reader.last_line_unterminated(), !terminated) << "trial " << trial;
    EXPECT_FALSE(reader.Next(&got));
  }
}

TEST(MarkerRecordingText, SplitGivesEveryFieldEmptyOnesIncluded) {
  std::mt19937_64 rng(82);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<std::string> fields(1 + rng() % 6);
    std::string line;
    for (size_t i = 0; i < fields.size(); ++i) {
      for (int k = static_cast<int>(rng() % 4); k > 0; --k)
        fields[i] += static_cast<char>('0' + rng() % 10);
      line += (i > 0 ? "\t" : "") + fields[i];
    }
    const std::vector<std::string_view> got = Split(line, '\t');
    ASSERT_EQ(got.size(), fields.size()) << line;
    for (size_t i = 0; i < fields.size(); ++i) EXPECT_EQ(got[i], fields[i]);
  }
  EXPECT_EQ(Split("", ',').size(), 1u);
  EXPECT_EQ(Split("a,,b", ',').size(), 3u);
}

// Random doubles printed as writers print them (shortest, %.17g, a leading '+', exponents) read
// back exactly; anything that is not one whole finite number is refused.
TEST(MarkerRecordingText, NumbersReadBackExactlyAndAnythingElseIsRefused) {
  std::mt19937_64 rng(83);
  std::uniform_real_distribution<double> mantissa(-1, 1);
  for (int trial = 0; trial < 500; ++trial) {
    const int exponent = static_cast<int>(rng() % 20) - 10;  // drawn first, in every build
    const double x = mantissa(rng) * std::pow(10.0, exponent);
    char text[64];
    for (const char* format : {"%.17g", "%+.17g", "%.17e"}) {
      std::snprintf(text, sizeof text, format, x);
      double got = 0;
      ASSERT_TRUE(ParseDouble(text, &got)) << text;
      EXPECT_EQ(got, x) << text;
    }
    const int shift = static_cast<int>(rng() % 60);
    const int64_t n = static_cast<int64_t>(rng()) >> shift;
    int64_t back = 0;
    ASSERT_TRUE(ParseInt64(std::to_string(n), &back));
    EXPECT_EQ(back, n);
  }
  double d = 0;
  int64_t i = 0;
  for (const char* bad :
       {"", "+", "+-1", "1.5x", " 1", "1 ", "nan", "inf", "-inf", "1e999", "0x10", ","}) {
    EXPECT_FALSE(ParseDouble(bad, &d)) << "'" << bad << "'";
  }
  for (const char* bad : {"", "1.0", "1e3", "+", "99999999999999999999", " 7", "7 "}) {
    EXPECT_FALSE(ParseInt64(bad, &i)) << "'" << bad << "'";
  }
}

TEST(MarkerRecordingText, TrimWhereAndQuoteMakeMessagesSafe) {
  EXPECT_EQ(Trim(" \t x y \t"), "x y");
  EXPECT_EQ(Trim(" \t "), "");
  EXPECT_EQ(Where("take.trc", 12), "take.trc:12: ");
  EXPECT_EQ(Quote("RKNE"), "'RKNE'");
  // Bytes a terminal would act on become '?'; a long field is cut at 40 characters.
  EXPECT_EQ(Quote(std::string("a\x1b[2Jb\n", 7)), "'a?[2Jb?'");
  const std::string quoted = Quote(std::string(100, 'x'));
  EXPECT_EQ(quoted, "'" + std::string(40, 'x') + "...'");
}

TEST(MarkerRecordingText, WholeFilesRoundTripAndFailuresNameThePath) {
  const std::string dir = testing::TempDir() + "/marker_recording_text_" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  std::string bytes;
  std::mt19937_64 rng(84);
  for (int k = 0; k < 5000; ++k) bytes += static_cast<char>(rng() % 256);  // any byte, NULs too
  WriteWholeFile(dir + "/a.bin", bytes);
  EXPECT_EQ(ReadWholeFile(dir + "/a.bin"), bytes);
  try {
    ReadWholeFile(dir + "/missing.trc");
    ADD_FAILURE() << "a missing file was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(dir + "/missing.trc"), std::string::npos) << e.what();
  }
  try {
    WriteWholeFile(dir + "/no/such/folder/b.c3d", "x");
    ADD_FAILURE() << "a file in a missing folder was written";
  } catch (const RuntimeFailure& e) {
    EXPECT_NE(std::string(e.what()).find("b.c3d"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mocap::io::internal
