// The C3D reader on broken and bent files (io/c3d_reader.cc): every truncation refused naming
// its byte or read up to its last whole frame, corrupt bytes never a crash, named corruptions
// refused and bends read with a warning (or refused with --strict), any float fourth word.

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <sstream>

#include "core/error.h"
#include "io/c3d.h"
#include "io/marker_recording.h"
#include "io/test_recordings.h"

namespace mocap::io {
namespace {

// Every truncation in the header, the parameters or the first frame is an InputError naming
// the file and a byte offset; reading strictly, so is every one short of the data's end.
// Otherwise a file cut in its data reads its whole frames, with a warning naming the cut.
TEST(C3d, TruncatedAtAnyOffsetIsAnInputErrorOrItsWholeFrames) {
  const MarkerRecording in = MakeRecording(30, 4, 6);
  const std::string bytes = EncodeC3d(in);
  const size_t data_start =
      (static_cast<uint8_t>(bytes[16]) | static_cast<uint8_t>(bytes[17]) << 8) - 1;
  const size_t frame_bytes = 4 * 16;
  const size_t data_end = data_start * 512 + 30 * frame_bytes;
  ASSERT_LE(data_end, bytes.size());
  for (size_t n = 0; n < data_end; ++n) {
    const std::string_view cut = std::string_view(bytes).substr(0, n);
    try {
      ParseC3d(cut, "cut.c3d", {.strict = true});
      FAIL() << "truncated at " << n << " of " << data_end << " bytes: no error reading strictly";
    } catch (const InputError& e) {
      ASSERT_NE(std::string(e.what()).find("cut.c3d: byte "), std::string::npos) << e.what();
    }
    std::vector<std::string> warnings;
    const size_t whole = n >= data_start * 512 ? (n - data_start * 512) / frame_bytes : 0;
    try {
      const MarkerRecording out = ParseC3d(cut, "cut.c3d", {}, &warnings);
      ASSERT_GT(whole, 0u) << "truncated at " << n << ": read without one whole frame";
      ASSERT_EQ(out.frames.size(), whole);
      ASSERT_EQ(warnings.size(), 1u);
      EXPECT_NE(warnings[0].find("read the " + std::to_string(whole) + " whole frames"),
                std::string::npos)
          << warnings[0];
      for (size_t f = 0; f < whole; ++f) ASSERT_EQ(out.frames[f].markers.size(), in.labels.size());
    } catch (const InputError& e) {
      ASSERT_EQ(whole, 0u) << "truncated at " << n << ": " << e.what();
      ASSERT_NE(std::string(e.what()).find("cut.c3d: byte "), std::string::npos) << e.what();
    }
  }
  std::vector<std::string> warnings;
  EXPECT_NO_THROW(ParseC3d(std::string_view(bytes).substr(0, data_end), "exact.c3d",
                           {.strict = true}, &warnings));
  EXPECT_TRUE(warnings.empty());
}

// Corrupt bytes in the header and parameters: an InputError or a recording, never a crash or a
// read outside the buffer (run under ASan in the sanitizer build).
TEST(C3d, CorruptBytesNeverCrash) {
  const std::string bytes = EncodeC3d(MakeRecording(10, 3, 7));
  std::mt19937 rng(8);
  int errors = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string bad = bytes;
    const int flips = 1 + trial % 4;
    for (int k = 0; k < flips; ++k) bad[rng() % 1536] = static_cast<char>(rng());
    try {
      ParseC3d(bad, "bad.c3d");
    } catch (const InputError&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, 0);
}

// What cannot be read is refused however it is read; the bends of the guide are read with a
// warning naming the byte, and refused reading strictly.
TEST(C3d, NamedCorruptionsAreRefusedAndBendsAreWarnings) {
  const MarkerRecording in = MakeRecording(10, 3, 9);
  const std::string good = EncodeC3d(in);
  auto expect_error = [&](const std::string& bad, const std::string& words, bool strict) {
    try {
      ParseC3d(bad, "x.c3d", {.strict = strict});
      ADD_FAILURE() << "no error for: " << words;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  // Read with one warning naming `words`, and the same positions as the good file.
  auto expect_bend = [&](const std::string& bad, const std::string& words) {
    expect_error(bad, words, true);
    std::vector<std::string> warnings;
    const MarkerRecording out = ParseC3d(bad, "x.c3d", {}, &warnings);
    ASSERT_EQ(warnings.size(), 1u) << words;
    EXPECT_NE(warnings[0].find(words), std::string::npos) << warnings[0];
    EXPECT_NE(warnings[0].find("x.c3d: byte "), std::string::npos) << warnings[0];
    ASSERT_EQ(out.frames.size(), in.frames.size());
    for (size_t f = 0; f < in.frames.size(); ++f) {
      for (size_t m = 0; m < in.labels.size(); ++m) {
        EXPECT_EQ(out.frames[f].markers[m].state == MarkerSampleState::kMissing,
                  in.frames[f].markers[m].state == MarkerSampleState::kMissing);
      }
    }
  };
  std::string bad = good;
  bad[1] = 0x51;
  expect_error(bad, "not a C3D file", false);
  bad = good;
  bad[512 + 3] = 99;
  expect_bend(bad, "processor type 99 is none of 84 (Intel), 85 (DEC), 86 (MIPS): read as Intel");
  bad = good;
  bad[0] = 9;  // parameter block past the end
  expect_error(bad, "runs past the end of the file", false);
  // POINT:FRAMES says 65000 frames: more data than the file has.
  bad = good;
  const size_t frames_at = bad.find("FRAMES");
  ASSERT_NE(frames_at, std::string::npos);
  bad[frames_at + 6 + 4] = static_cast<char>(0xe8);
  bad[frames_at + 6 + 5] = static_cast<char>(0xfd);
  expect_error(bad, "the data section", true);
  // The first record's offset to the next points backwards: its own length is taken.
  bad = good;
  bad[512 + 4 + 2 + 5] = static_cast<char>(0xff);
  bad[512 + 4 + 2 + 5 + 1] = static_cast<char>(0xff);
  expect_bend(bad, "is not past its own content");
  // A label given twice: the second made unique.
  bad = good;
  const MarkerRecording four = MakeRecording(10, 4, 9);  // labels M0 ... M3
  bad = EncodeC3d(four);
  const size_t labels_at = bad.find(four.labels[3] + " ");
  ASSERT_NE(labels_at, std::string::npos);
  bad.replace(labels_at, 2, four.labels[0]);
  std::vector<std::string> warnings;
  EXPECT_EQ(ParseC3d(bad, "x.c3d", {}, &warnings).labels[3], four.labels[0] + "_2");
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("names '" + four.labels[0] + "' again for point 4: read as '" +
                             four.labels[0] + "_2'"),
            std::string::npos)
      << warnings[0];
  expect_error(bad, "again for point 4", true);
  // The parameter section's block count 0.
  bad = good;
  bad[512 + 2] = 0;
  expect_bend(bad, "the parameter section has 0 blocks");
}

// A float file's fourth word that is not a 16-bit word as a float: negative is a gap, a whole
// number up to 65535 is decoded, other bits are read as the word in their first half.
TEST(C3d, AnyFloatFourthWordIsRead) {
  MarkerRecording in = MakeRecording(1, 4, 10);
  for (MarkerSample& s : in.frames[0].markers) {
    s.state = MarkerSampleState::kMeasured;
    s.residual_mm = 0.5;
    s.cameras = {0, 1};
    s.camera_count = 2;
  }
  std::string bytes = EncodeC3d(in, {.scale_mm = 0.1});
  const size_t data = (static_cast<uint8_t>(bytes[16]) - 1) * 512;
  auto set_word = [&](int m, uint32_t bits) {
    for (int k = 0; k < 4; ++k) bytes[data + 16 * m + 12 + k] = static_cast<char>(bits >> (8 * k));
  };
  set_word(0, std::bit_cast<uint32_t>(32767.0f));  // cameras 0-6 and 255 steps
  set_word(1, std::bit_cast<uint32_t>(65535.0f));  // the 16-bit -1 stored unsigned: a gap
  set_word(2, 0x7f007f00u);                        // two 16-bit words 0x7f00: cameras 0-6
  set_word(3, std::bit_cast<uint32_t>(0.25f));     // a fraction: its first half is 0
  std::vector<std::string> warnings;
  const MarkerRecording out = ParseC3d(bytes, "w.c3d", {}, &warnings);
  const std::vector<MarkerSample>& s = out.frames[0].markers;
  EXPECT_EQ(s[0].state, MarkerSampleState::kMeasured);
  EXPECT_NEAR(s[0].residual_mm, 25.5, 1e-6);
  EXPECT_EQ(s[0].cameras, (std::vector<int>{0, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(s[1].state, MarkerSampleState::kMissing);
  EXPECT_EQ(s[2].state, MarkerSampleState::kMeasured);  // cameras, residual not stored
  EXPECT_EQ(s[2].cameras, (std::vector<int>{0, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(s[3].state, MarkerSampleState::kFilled);
  for (int m : {0, 2, 3})
    EXPECT_LT((s[m].position_m - in.frames[0].markers[m].position_m).norm(), 1e-6);
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_NE(warnings[0].find("65535 is a negative 16-bit word stored unsigned: a gap"),
            std::string::npos)
      << warnings[0];
  EXPECT_NE(warnings[1].find("is not a 16-bit word as a float"), std::string::npos) << warnings[1];
  EXPECT_NE(warnings[1].find("(and 1 more like it)"), std::string::npos) << warnings[1];
  EXPECT_THROW(ParseC3d(bytes, "w.c3d", {.strict = true}), InputError);
}

}  // namespace
}  // namespace mocap::io
