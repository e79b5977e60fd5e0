// Marker files: markers.csv, C3D and TRC written and read back, broken files refused, and the
// C3D checked by an independent reader of the specification (io/c3d_spec_check.py).

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "core/error.h"
#include "io/c3d.h"
#include "io/marker_recording.h"
#include "io/markers_csv.h"
#include "io/trc.h"

namespace mocap::io {
namespace {

std::string Temp(const std::string& name) { return testing::TempDir() + "/marker_files_" + name; }

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

// A recording with every kind of sample: measured (residuals 0.05-3 mm, 2-6 of cameras 0..max_camera),
// filled, missing (runs of gaps), positions in a studio a few metres across.
MarkerRecording MakeRecording(int frames, int markers, uint32_t seed, int max_camera = 5) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> xy(-2.0, 2.0), z(0.0, 2.2), residual(0.05, 3.0), u(0, 1);
  MarkerRecording rec;
  rec.rate_hz = 262;
  rec.first_frame = 17;
  for (int m = 0; m < markers; ++m) {
    // Long labels too: C3D's are often 4 characters, ours are not.
    rec.labels.push_back(m % 3 == 0 ? "M" + std::to_string(m) : "LeftSuperiorIliacSpine_marker_" + std::to_string(m));
  }
  std::vector<int> gap(markers, 0);
  for (int f = 0; f < frames; ++f) {
    MarkerRecordingFrame frame;
    for (int m = 0; m < markers; ++m) {
      MarkerSample s;
      if (gap[m] == 0 && u(rng) < 0.02) gap[m] = 1 + static_cast<int>(u(rng) * 20);
      const double kind = u(rng);
      if (gap[m] > 0) {
        --gap[m];
        s.state = kind < 0.5 ? MarkerSampleState::kMissing : MarkerSampleState::kFilled;
      } else {
        s.state = MarkerSampleState::kMeasured;
      }
      if (s.state != MarkerSampleState::kMissing) s.position_m = Eigen::Vector3d(xy(rng), xy(rng), z(rng));
      if (s.state == MarkerSampleState::kMeasured) {
        s.residual_mm = residual(rng);
        for (int c = 0; c <= max_camera; ++c) {
          if (u(rng) < 0.6 || s.cameras.size() < 2) s.cameras.push_back(c);
        }
        s.camera_count = static_cast<int>(s.cameras.size());
      }
      frame.markers.push_back(s);
    }
    rec.frames.push_back(std::move(frame));
  }
  return rec;
}

float StoredMm(double m) { return static_cast<float>(1000 * m); }

// --- C3D -------------------------------------------------------------------------------------

// Float storage keeps positions as the exact floats (mm), states, camera masks and residuals
// to the step chosen.
void ExpectC3dRoundTrip(const MarkerRecording& in, const MarkerRecording& out, double step_mm) {
  ASSERT_EQ(out.labels, in.labels);
  EXPECT_EQ(out.rate_hz, static_cast<double>(static_cast<float>(in.rate_hz)));
  EXPECT_EQ(out.first_frame, in.first_frame);
  ASSERT_EQ(out.frames.size(), in.frames.size());
  for (size_t f = 0; f < in.frames.size(); ++f) {
    for (size_t m = 0; m < in.labels.size(); ++m) {
      const MarkerSample& a = in.frames[f].markers[m];
      const MarkerSample& b = out.frames[f].markers[m];
      SCOPED_TRACE("frame " + std::to_string(f) + " marker " + in.labels[m]);
      ASSERT_EQ(b.state, a.state);
      if (a.state == MarkerSampleState::kMissing) continue;
      for (int k = 0; k < 3; ++k) ASSERT_EQ(StoredMm(b.position_m[k]), StoredMm(a.position_m[k]));
      if (a.state == MarkerSampleState::kFilled) {
        EXPECT_EQ(b.residual_mm, 0);
        EXPECT_TRUE(b.cameras.empty());
        continue;
      }
      std::vector<int> seen;  // the mask holds cameras 0..6
      for (int c : a.cameras) {
        if (c < 7) seen.push_back(c);
      }
      EXPECT_EQ(b.cameras, seen);
      EXPECT_EQ(b.camera_count, static_cast<int>(seen.size()));
      const double steps = std::clamp(std::round(a.residual_mm / step_mm), 1.0, 255.0);
      EXPECT_NEAR(b.residual_mm, steps * step_mm, 1e-9);
    }
  }
}

TEST(C3d, RoundTripKeepsTheFloatsGapsFillsResidualsAndCameras) {
  const MarkerRecording in = MakeRecording(1200, 27, 1, /*max_camera=*/8);
  ASSERT_EQ(in.Validate(), "");
  const std::string path = Temp("round.c3d");
  C3dWriteOptions options;
  options.scale_mm = 0.02;
  WriteC3d(in, path, options);
  ExpectC3dRoundTrip(in, ReadC3d(path), static_cast<float>(0.02));
}

TEST(C3d, DefaultResidualStepKeepsSubMillimetreResiduals) {
  const MarkerRecording in = MakeRecording(300, 27, 2);
  const MarkerRecording out = ParseC3d(EncodeC3d(in), "mem.c3d");
  int measured = 0;
  for (size_t f = 0; f < in.frames.size(); ++f) {
    for (size_t m = 0; m < in.labels.size(); ++m) {
      const MarkerSample& a = in.frames[f].markers[m];
      if (a.state != MarkerSampleState::kMeasured) continue;
      ++measured;
      // At most 0.1 mm steps: within half a step.
      EXPECT_NEAR(out.frames[f].markers[m].residual_mm, a.residual_mm, 0.05 + 1e-6);
    }
  }
  EXPECT_GT(measured, 1000);
}

TEST(C3d, IntegerStorageAndOtherProcessorsRoundTrip) {
  const MarkerRecording in = MakeRecording(80, 6, 3);
  for (C3dProcessor processor : {C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kMips}) {
    SCOPED_TRACE(static_cast<int>(processor));
    C3dWriteOptions options;
    options.processor = processor;
    options.scale_mm = 0.1;
    const std::string bytes = EncodeC3d(in, options);
    EXPECT_EQ(static_cast<uint8_t>(bytes[512 + 3]), 83 + static_cast<int>(processor));
    ExpectC3dRoundTrip(in, ParseC3d(bytes, "mem.c3d"), static_cast<float>(0.1));

    options.integer_storage = true;
    const MarkerRecording out = ParseC3d(EncodeC3d(in, options), "int.c3d");
    ASSERT_EQ(out.frames.size(), in.frames.size());
    for (size_t f = 0; f < in.frames.size(); ++f) {
      for (size_t m = 0; m < in.labels.size(); ++m) {
        const MarkerSample& a = in.frames[f].markers[m];
        const MarkerSample& b = out.frames[f].markers[m];
        ASSERT_EQ(b.state, a.state);
        if (a.state != MarkerSampleState::kMissing) {
          EXPECT_LE((b.position_m - a.position_m).cwiseAbs().maxCoeff(), 0.05e-3 + 1e-9);  // half a 0.1 mm step
        }
      }
    }
  }
}

TEST(C3d, ManyMarkersUseLabels2AndManyFramesTheTrialRange) {
  MarkerRecording wide = MakeRecording(4, 600, 4);
  C3dWriteOptions options;
  options.scale_mm = 0.1;
  const std::string bytes = EncodeC3d(wide, options);
  EXPECT_NE(bytes.find("LABELS2"), std::string::npos);
  EXPECT_NE(bytes.find("LABELS3"), std::string::npos);
  ExpectC3dRoundTrip(wide, ParseC3d(bytes, "wide.c3d"), static_cast<float>(0.1));
}

TEST(C3d, MoreThan65535Frames) {
  MarkerRecording in;
  in.rate_hz = 500;
  in.first_frame = 1000;
  in.labels = {"A"};
  for (int f = 0; f < 70000; ++f) {
    MarkerSample s;
    s.state = f % 7 == 0 ? MarkerSampleState::kMissing : MarkerSampleState::kFilled;
    s.position_m = Eigen::Vector3d(f * 1e-5, 0.5, 1);
    in.frames.push_back({{s}});
  }
  const MarkerRecording out = ParseC3d(EncodeC3d(in), "long.c3d");
  EXPECT_EQ(out.first_frame, 1000);
  ASSERT_EQ(out.frames.size(), 70000u);
  EXPECT_EQ(out.frames[69999].markers[0].state, in.frames[69999].markers[0].state);
  EXPECT_EQ(StoredMm(out.frames[69999].markers[0].position_m.x()), StoredMm(in.frames[69999].markers[0].position_m.x()));
}

TEST(C3d, LabelsItCannotHoldAreInputErrors) {
  MarkerRecording rec = MakeRecording(2, 2, 5);
  rec.labels[1] = std::string(200, 'L');
  EXPECT_THROW(EncodeC3d(rec), InputError);
  rec.labels[1] = "caf\xc3\xa9";
  EXPECT_THROW(EncodeC3d(rec), InputError);
  rec.labels[1] = rec.labels[0];
  EXPECT_THROW(EncodeC3d(rec), InputError);  // duplicate: Validate
}

// Every truncation in the header, the parameters or the first frame is an InputError naming
// the file and a byte offset; reading strictly, so is every one short of the data's end.
// Otherwise a file cut in its data reads its whole frames, with a warning naming the cut.
TEST(C3d, TruncatedAtAnyOffsetIsAnInputErrorOrItsWholeFrames) {
  const MarkerRecording in = MakeRecording(30, 4, 6);
  const std::string bytes = EncodeC3d(in);
  const size_t data_start = (static_cast<uint8_t>(bytes[16]) | static_cast<uint8_t>(bytes[17]) << 8) - 1;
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
      EXPECT_NE(warnings[0].find("read the " + std::to_string(whole) + " whole frames"), std::string::npos) << warnings[0];
      for (size_t f = 0; f < whole; ++f) ASSERT_EQ(out.frames[f].markers.size(), in.labels.size());
    } catch (const InputError& e) {
      ASSERT_EQ(whole, 0u) << "truncated at " << n << ": " << e.what();
      ASSERT_NE(std::string(e.what()).find("cut.c3d: byte "), std::string::npos) << e.what();
    }
  }
  std::vector<std::string> warnings;
  EXPECT_NO_THROW(ParseC3d(std::string_view(bytes).substr(0, data_end), "exact.c3d", {.strict = true}, &warnings));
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
  EXPECT_NE(warnings[0].find("names '" + four.labels[0] + "' again for point 4: read as '" + four.labels[0] + "_2'"),
            std::string::npos) << warnings[0];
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
  set_word(0, std::bit_cast<uint32_t>(32767.0f));   // cameras 0-6 and 255 steps
  set_word(1, std::bit_cast<uint32_t>(65535.0f));   // the 16-bit -1 stored unsigned: a gap
  set_word(2, 0x7f007f00u);                         // two 16-bit words 0x7f00: cameras 0-6
  set_word(3, std::bit_cast<uint32_t>(0.25f));      // a fraction: its first half is 0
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
  for (int m : {0, 2, 3}) EXPECT_LT((s[m].position_m - in.frames[0].markers[m].position_m).norm(), 1e-6);
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_NE(warnings[0].find("65535 is a negative 16-bit word stored unsigned: a gap"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[1].find("is not a 16-bit word as a float"), std::string::npos) << warnings[1];
  EXPECT_NE(warnings[1].find("(and 1 more like it)"), std::string::npos) << warnings[1];
  EXPECT_THROW(ParseC3d(bytes, "w.c3d", {.strict = true}), InputError);
}

// Our own files: read and written again, the same bytes (float and integer storage, every
// processor, the scale chosen from the data or given).
TEST(C3d, OurFilesRoundTripByteForByte) {
  for (uint32_t seed = 0; seed < 12; ++seed) {
    const MarkerRecording rec = MakeRecording(20 + seed, 2 + seed % 5, 100 + seed, 6);
    C3dWriteOptions options;
    options.processor = static_cast<C3dProcessor>(1 + seed % 3);
    options.integer_storage = seed % 2 == 1;
    options.scale_mm = options.integer_storage ? 0.1 : seed % 4 == 0 ? 0.05 : 0;
    const std::string bytes = EncodeC3d(rec, options);
    std::vector<std::string> warnings;
    const MarkerRecording back = ParseC3d(bytes, "ours.c3d", {.strict = true}, &warnings);
    EXPECT_TRUE(warnings.empty());
    const std::string again = EncodeC3d(back, options);
    size_t first_difference = 0;
    while (first_difference < std::min(again.size(), bytes.size()) && again[first_difference] == bytes[first_difference]) {
      ++first_difference;
    }
    EXPECT_EQ(first_difference, bytes.size()) << "seed " << seed << ": the bytes differ from byte " << first_difference
                                              << " (sizes " << again.size() << ", " << bytes.size() << ")";
  }
}

// --- The independent check --------------------------------------------------------------------

int RunSpecCheck(const std::string& c3d, const std::string& json) {
  const char* root = std::getenv("MOCAP_ROOT");
  const std::string script = std::string(root ? root : ".") + "/io/c3d_spec_check.py";
  const std::string command = "python3 " + script + " " + c3d + " " + json + " > " + c3d + ".log 2>&1";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string G9(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// The expected content as JSON, from the recording (not from the file).
std::string ExpectedJson(const MarkerRecording& rec, double scale_mm) {
  std::ostringstream j;
  j << "{\"points\": " << rec.labels.size() << ", \"frames\": " << rec.frames.size() << ", \"first_frame\": "
    << rec.first_frame + 1 << ", \"rate\": " << G9(rec.rate_hz) << ", \"scale\": " << G9(-scale_mm) << ", \"units\": \"mm\", \"labels\": [";
  for (size_t m = 0; m < rec.labels.size(); ++m) j << (m ? ", " : "") << "\"" << rec.labels[m] << "\"";
  j << "], \"samples\": [";
  bool first = true;
  for (size_t f = 0; f < rec.frames.size(); f += 7) {
    for (size_t m = 0; m < rec.labels.size(); ++m) {
      const MarkerSample& s = rec.frames[f].markers[m];
      j << (first ? "" : ", ") << "{\"frame\": " << f << ", \"point\": " << m;
      first = false;
      if (s.state == MarkerSampleState::kMissing) {
        j << ", \"gap\": true}";
        continue;
      }
      int mask = 0;
      for (int c : s.cameras) mask |= c < 7 ? 1 << c : 0;
      const int residual = s.state == MarkerSampleState::kFilled ? 0 : std::clamp(static_cast<int>(std::round(s.residual_mm / scale_mm)), 1, 255);
      j << ", \"gap\": false, \"xyz_mm\": [" << G9(StoredMm(s.position_m.x())) << ", " << G9(StoredMm(s.position_m.y())) << ", "
        << G9(StoredMm(s.position_m.z())) << "], \"cameras\": " << mask << ", \"residual\": " << residual << "}";
    }
  }
  j << "]}";
  return j.str();
}

TEST(C3dSpecCheck, AnIndependentReaderAgreesAndCatchesBrokenFiles) {
  const MarkerRecording rec = MakeRecording(300, 27, 10);
  const double scale = static_cast<float>(0.05);
  C3dWriteOptions options;
  options.scale_mm = 0.05;
  const std::string c3d = Temp("spec.c3d"), json = Temp("spec.json");
  WriteC3d(rec, c3d, options);
  WriteBytes(json, ExpectedJson(rec, scale));
  EXPECT_EQ(RunSpecCheck(c3d, json), 0) << ReadBytes(c3d + ".log");

  // The checker can fail: a coordinate changed, the data cut short, the scale made positive.
  std::string bytes = ReadBytes(c3d);
  const size_t data = (static_cast<uint8_t>(bytes[16]) - 1) * 512;
  size_t point = 0;  // the first point the JSON lists with a position (frame 0)
  while (rec.frames[0].markers[point].state == MarkerSampleState::kMissing) ++point;
  std::string changed = bytes;
  changed[data + 16 * point + 1] ^= 0x40;
  WriteBytes(Temp("changed.c3d"), changed);
  EXPECT_NE(RunSpecCheck(Temp("changed.c3d"), json), 0);
  WriteBytes(Temp("cut.c3d"), bytes.substr(0, data + 1000));
  EXPECT_NE(RunSpecCheck(Temp("cut.c3d"), json), 0);
  std::string positive = bytes;
  positive[15] &= 0x7f;  // header SCALE's sign bit
  WriteBytes(Temp("positive.c3d"), positive);
  EXPECT_NE(RunSpecCheck(Temp("positive.c3d"), json), 0);
}

// --- C3D frame by frame ------------------------------------------------------------------------

// The scale a file holds (header word 7, Intel), and the one the writer chooses from the data.
double StoredScaleMm(const std::string& bytes) {
  float f;
  std::memcpy(&f, bytes.data() + 12, 4);
  return std::abs(f);
}
double ScaleFromTheData(const MarkerRecording& rec) {
  double max_mm = 0;
  for (const MarkerRecordingFrame& f : rec.frames) {
    for (const MarkerSample& s : f.markers) {
      if (s.state != MarkerSampleState::kMissing) max_mm = std::max(max_mm, 1000 * s.position_m.cwiseAbs().maxCoeff());
    }
  }
  return static_cast<float>(std::clamp(max_mm / 32000, 0.01, 0.1));
}

// `rec` through a C3dWriter, its frames appended one at a time (frames_to_write of them; -1: all).
void Stream(const MarkerRecording& rec, const std::string& path, const C3dWriteOptions& options = {},
            int64_t frames_to_write = -1) {
  C3dWriter writer(path, rec.rate_hz, rec.labels, options);
  const size_t n = frames_to_write < 0 ? rec.frames.size() : static_cast<size_t>(frames_to_write);
  for (size_t k = 0; k < n; ++k) writer.Append(rec.FrameId(k), rec.frames[k]);
  EXPECT_EQ(writer.frames(), static_cast<int64_t>(n));
  writer.Close();
}

TEST(C3dWriter, StreamedFileIsByteIdenticalToTheWholeRecordingsFile) {
  const MarkerRecording rec = MakeRecording(700, 27, 20, /*max_camera=*/8);
  C3dWriteOptions integer;
  integer.integer_storage = true;
  integer.scale_mm = 0.08;
  C3dWriteOptions explicit_scale, dec, mips;
  explicit_scale.scale_mm = 0.02;
  dec.processor = C3dProcessor::kDec;
  mips.processor = C3dProcessor::kMips;
  mips.scale_mm = 0.05;
  int k = 0;
  for (const C3dWriteOptions& options : {C3dWriteOptions{}, explicit_scale, integer, dec, mips}) {
    SCOPED_TRACE("options " + std::to_string(k));
    const std::string path = Temp("stream" + std::to_string(k++) + ".c3d");
    Stream(rec, path, options);
    const std::string bytes = ReadBytes(path);
    EXPECT_EQ(bytes.size(), EncodeC3d(rec, options).size());
    EXPECT_TRUE(bytes == EncodeC3d(rec, options));
    EXPECT_FALSE(std::ifstream(path + ".part").good());  // the rewrite's file renamed over it
  }
  // The default scale is the data's (the residual steps written at Close), not a provisional one.
  const std::string streamed = ReadBytes(Temp("stream0.c3d"));
  EXPECT_EQ(StoredScaleMm(streamed), ScaleFromTheData(rec));
  EXPECT_LT(StoredScaleMm(streamed), 0.09);
  ExpectC3dRoundTrip(rec, ReadC3d(Temp("stream0.c3d")), ScaleFromTheData(rec));
}

TEST(C3dWriter, SkippedFrameIdsAreMissingFramesAsInTheRecording) {
  const MarkerRecording source = MakeRecording(50, 5, 21);
  MarkerRecording rec{source.rate_hz, 0, source.labels, {}};
  const std::string path = Temp("skipped.c3d");
  {
    C3dWriter writer(path, source.rate_hz, source.labels);
    for (size_t k = 0; k < source.frames.size(); ++k) {
      const int64_t id = 40 + 3 * static_cast<int64_t>(k);  // two ids skipped between frames
      writer.Append(id, source.frames[k]);
      rec.Append(id, source.frames[k]);
    }
    EXPECT_EQ(writer.frames(), 148);
    EXPECT_THROW(writer.Append(100, source.frames[0]), InputError);  // not after the last
  }
  EXPECT_TRUE(ReadBytes(path) == EncodeC3d(rec));
}

// Past 65535 frames the parameters grow (FRAMES a float, LONG_FRAMES beside it); with labels that
// leave the parameter section just short of a block's end, they take one more and the data moves.
TEST(C3dWriter, MoreThan65535FramesAlsoWhenTheParametersGrowABlock) {
  auto data_start = [](const MarkerRecording& r) { return static_cast<uint8_t>(EncodeC3d(r).substr(0, 512)[16]); };
  MarkerRecording rec{500, 1000, {}, {}};
  MarkerRecording long_rec;
  bool grows = false;
  for (size_t width = 2; width <= 127 && !grows; ++width) {  // four labels of `width` characters
    rec.labels.clear();
    for (char c : {'P', 'Q', 'R', 'S'}) rec.labels.push_back(c + std::string(width - 1, 'a'));
    rec.frames.assign(1, MarkerRecordingFrame{std::vector<MarkerSample>(4)});
    long_rec = rec;
    long_rec.first_frame = 70000;  // frame numbers past 65535 make the long layout too
    grows = data_start(long_rec) > data_start(rec);
  }
  ASSERT_TRUE(grows);
  rec.frames.clear();
  for (int f = 0; f < 66000; ++f) {
    MarkerRecordingFrame frame{std::vector<MarkerSample>(rec.labels.size())};
    MarkerSample& s = frame.markers[f % rec.labels.size()];
    s.state = MarkerSampleState::kMeasured;
    s.position_m = Eigen::Vector3d(f * 1e-5, 0.5, 1);
    s.residual_mm = 0.3;
    s.cameras = {0, 2};
    s.camera_count = 2;
    rec.frames.push_back(std::move(frame));
  }
  const std::string path = Temp("long_stream.c3d");
  Stream(rec, path);
  const std::string bytes = ReadBytes(path);
  EXPECT_GT(static_cast<uint8_t>(bytes[16]), static_cast<uint8_t>(EncodeC3d(MarkerRecording{500, 1000, rec.labels, {}}).substr(0, 512)[16]));
  EXPECT_TRUE(bytes == EncodeC3d(rec));
  const MarkerRecording out = ReadC3d(path);
  ASSERT_EQ(out.frames.size(), 66000u);
  EXPECT_EQ(out.first_frame, 1000);
}

TEST(C3dWriter, ASessionCutShortLeavesAWholeFileOfItsFrames) {
  const MarkerRecording rec = MakeRecording(400, 27, 22);
  const std::string path = Temp("interrupted.c3d");
  try {
    C3dWriter writer(path, rec.rate_hz, rec.labels);
    for (size_t k = 0; k < 250; ++k) writer.Append(rec.FrameId(k), rec.frames[k]);
    throw std::runtime_error("stopped");  // as an error unwinds mocap run: no Close()
  } catch (const std::runtime_error&) {
  }
  MarkerRecording done = rec;
  done.frames.resize(250);
  EXPECT_TRUE(ReadBytes(path) == EncodeC3d(done));
  ExpectC3dRoundTrip(done, ReadC3d(path), ScaleFromTheData(done));
}

TEST(C3dWriter, NoFramesNoFileAndWhatItCannotStoreIsAnInputError) {
  const std::string path = Temp("never.c3d");
  std::remove(path.c_str());
  { C3dWriter writer(path, 262, {"A", "B"}); }
  EXPECT_FALSE(std::ifstream(path).good());
  EXPECT_THROW(C3dWriter(path, 262, {"A", "A"}), InputError);
  EXPECT_THROW(C3dWriter(path, 0, {"A"}), InputError);
  C3dWriteOptions integer;
  integer.integer_storage = true;  // no scale: its coordinates would need the data first
  EXPECT_THROW(C3dWriter(path, 262, {"A"}, integer), InputError);
  C3dWriter writer(path, 262, {"A"});
  EXPECT_THROW(writer.Append(0, MarkerRecordingFrame{std::vector<MarkerSample>(2)}), InputError);  // two samples
}

TEST(C3dSpecCheck, TheIndependentReaderReadsAStreamedFile) {
  const MarkerRecording rec = MakeRecording(300, 27, 23);
  C3dWriteOptions options;
  options.scale_mm = 0.05;
  const std::string c3d = Temp("spec_stream.c3d"), json = Temp("spec_stream.json");
  Stream(rec, c3d, options);
  WriteBytes(json, ExpectedJson(rec, static_cast<float>(0.05)));
  EXPECT_EQ(RunSpecCheck(c3d, json), 0) << ReadBytes(c3d + ".log");
}

// --- TRC -------------------------------------------------------------------------------------

double Printed(double mm, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, mm);
  return std::strtod(buf, nullptr);
}

TEST(Trc, RoundTripKeepsThePrintedDigitsInBothAxisConventions) {
  const MarkerRecording in = MakeRecording(1100, 27, 11);
  for (TrcAxes axes : {TrcAxes::kYUp, TrcAxes::kZUp}) {
    TrcOptions options;
    options.axes = axes;
    const std::string path = Temp("round.trc");
    WriteTrc(in, path, options);
    const MarkerRecording out = ReadTrc(path, options);
    ASSERT_EQ(out.labels, in.labels);
    EXPECT_EQ(out.rate_hz, in.rate_hz);
    EXPECT_EQ(out.first_frame, in.first_frame);
    ASSERT_EQ(out.frames.size(), in.frames.size());
    for (size_t f = 0; f < in.frames.size(); ++f) {
      for (size_t m = 0; m < in.labels.size(); ++m) {
        const MarkerSample& a = in.frames[f].markers[m];
        const MarkerSample& b = out.frames[f].markers[m];
        if (a.state == MarkerSampleState::kMissing) {
          ASSERT_EQ(b.state, MarkerSampleState::kMissing);
          continue;
        }
        ASSERT_EQ(b.state, MarkerSampleState::kMeasured);  // TRC has no state
        const Eigen::Vector3d p = a.position_m;
        Eigen::Vector3d expected;
        if (axes == TrcAxes::kYUp) {  // file (x, z, -y), read back
          expected = Eigen::Vector3d(Printed(1000 * p.x(), 5) * 0.001, -(Printed(-1000 * p.y(), 5) * 0.001),
                                     Printed(1000 * p.z(), 5) * 0.001);
        } else {
          expected = Eigen::Vector3d(Printed(1000 * p.x(), 5), Printed(1000 * p.y(), 5), Printed(1000 * p.z(), 5)) * 0.001;
        }
        ASSERT_EQ(b.position_m, expected) << "frame " << f << " marker " << m;
      }
    }
  }
}

TEST(TrcWriter, StreamedFileIsByteIdenticalToTheWholeRecordingsFile) {
  const MarkerRecording source = MakeRecording(300, 27, 24);
  MarkerRecording rec{source.rate_hz, 0, source.labels, {}};
  TrcOptions z_up;
  z_up.axes = TrcAxes::kZUp;
  z_up.decimals = 3;
  int k = 0;
  for (const TrcOptions& options : {TrcOptions{}, z_up}) {
    const std::string streamed = Temp("stream" + std::to_string(k) + ".trc"), whole = Temp("whole" + std::to_string(k++) + ".trc");
    rec.frames.clear();
    {
      TrcWriter writer(streamed, source.rate_hz, source.labels, options);
      for (size_t f = 0; f < source.frames.size(); ++f) {
        const int64_t id = 5 + static_cast<int64_t>(f) + (f >= 100 ? 4 : 0);  // four ids skipped at frame 100
        writer.Append(id, source.frames[f]);
        rec.Append(id, source.frames[f]);
        if (f == 150) break;  // cut short: the destructor writes the file of the frames so far
      }
      EXPECT_EQ(writer.frames(), 155);
    }
    WriteTrc(rec, whole, options);
    const auto after_first_line = [](const std::string& text) { return text.substr(text.find('\n')); };  // it names the file
    EXPECT_EQ(after_first_line(ReadBytes(streamed)), after_first_line(ReadBytes(whole)));
    EXPECT_EQ(ReadTrc(streamed, options).frames.size(), 155u);
  }
  std::remove(Temp("never.trc").c_str());
  { TrcWriter writer(Temp("never.trc"), 262, {"A"}); }
  EXPECT_FALSE(std::ifstream(Temp("never.trc")).good());
  EXPECT_THROW(TrcWriter(Temp("bad.trc"), 262, {"A\tB"}), InputError);
}

TEST(Trc, YUpPutsTheWorldsZOnTheFilesY) {
  MarkerRecording rec;
  rec.rate_hz = 100;
  rec.labels = {"A"};
  MarkerSample s;
  s.state = MarkerSampleState::kMeasured;
  s.position_m = Eigen::Vector3d(1, 2, 3);
  rec.frames.push_back({{s}});
  const std::string text = FormatTrc(rec, "a.trc");
  EXPECT_NE(text.find("1\t0.000000\t1000.00000\t3000.00000\t-2000.00000\n"), std::string::npos) << text;
  EXPECT_NE(text.find("PathFileType\t4\t(X/Y/Z)\ta.trc\n"), std::string::npos);
  EXPECT_NE(text.find("\n100\t100\t1\t1\tmm\t100\t1\t1\n"), std::string::npos) << text;
}

TEST(Trc, TruncatedIsAnInputErrorUnlessOnlyTheLastNumberIsCut) {
  const MarkerRecording in = MakeRecording(12, 3, 12);
  const std::string text = FormatTrc(in, "t.trc");
  const size_t last_field = text.find_last_of('\t');
  for (size_t n = 0; n + 1 < text.size(); ++n) {
    try {
      ParseTrc(std::string_view(text).substr(0, n), "t.trc");
      EXPECT_GT(n, last_field) << "truncated at " << n << ": no error";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("t.trc:", 0), 0u) << e.what();
    }
  }
}

TEST(Trc, BadInputNamesFileAndLine) {
  const std::string good = FormatTrc(MakeRecording(3, 2, 13), "b.trc");
  auto expect_error = [](const std::string& text, const std::string& words) {
    try {
      ParseTrc(text, "b.trc");
      ADD_FAILURE() << "no error for " << words;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  expect_error("hello\n", "b.trc:1: not a TRC file");
  std::string bad = good;
  bad.replace(bad.find("\tmm\t"), 4, "\tyd\t");
  expect_error(bad, "b.trc:3: Units");
  bad = good;
  const size_t row = bad.find("\n19\t");  // frame id 18 = Frame# 19
  ASSERT_NE(row, std::string::npos);
  bad.insert(row + 5, "x");
  expect_error(bad, "b.trc:8: ");
  expect_error(good + "21\t0.1\t1\t2\t3\t4\t5\t6\n", "more rows than NumFrames");
}

// --- markers.csv -------------------------------------------------------------------------------

double Printed10(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return std::strtod(buf, nullptr);
}

void ExpectCsvRoundTrip(const MarkerRecording& in, const MarkerRecording& out, bool ids) {
  ASSERT_EQ(out.labels, in.labels);
  EXPECT_EQ(out.first_frame, in.first_frame);
  ASSERT_EQ(out.frames.size(), in.frames.size());
  for (size_t f = 0; f < in.frames.size(); ++f) {
    for (size_t m = 0; m < in.labels.size(); ++m) {
      const MarkerSample& a = in.frames[f].markers[m];
      const MarkerSample& b = out.frames[f].markers[m];
      ASSERT_EQ(b.state, a.state);
      EXPECT_EQ(b.camera_count, a.camera_count);
      EXPECT_EQ(b.cameras, ids ? a.cameras : std::vector<int>{});
      EXPECT_EQ(b.residual_mm, Printed10(a.residual_mm));
      if (a.state != MarkerSampleState::kMissing) {
        for (int k = 0; k < 3; ++k) ASSERT_EQ(b.position_m[k], Printed10(a.position_m[k]));
      }
    }
  }
}

TEST(MarkersCsv, RoundTripWithAndWithoutCameraIds) {
  const MarkerRecording in = MakeRecording(1000, 27, 14, /*max_camera=*/11);
  for (bool ids : {true, false}) {
    const std::string path = Temp("markers.csv");
    WriteMarkersCsv(in, path, ids);
    ExpectCsvRoundTrip(in, ReadMarkersCsv(path, 262), ids);
  }
}

TEST(MarkersCsv, ReadsWhatMocapRunWrites) {
  // The format apps/mocap.cc writes: cameras a count, missing without a position.
  const std::string text =
      "frame,marker,x_m,y_m,z_m,state,residual_mm,cameras\n"
      "0,LASI,0.1,0.2,0.9,measured,0.3125,4\n"
      "0,RASI,,,,missing,0,0\n"
      "1,LASI,0.11,0.2,0.9,filled,0,0\n"
      "1,RASI,-0.1,0.2,0.9,measured,0.5,3\n";
  const MarkerRecording rec = ParseMarkersCsv(text, "run.csv", 262);
  ASSERT_EQ(rec.labels, (std::vector<std::string>{"LASI", "RASI"}));
  ASSERT_EQ(rec.frames.size(), 2u);
  EXPECT_EQ(rec.frames[0].markers[0].camera_count, 4);
  EXPECT_EQ(rec.frames[0].markers[0].residual_mm, 0.3125);
  EXPECT_EQ(rec.frames[0].markers[1].state, MarkerSampleState::kMissing);
  EXPECT_EQ(rec.frames[1].markers[0].state, MarkerSampleState::kFilled);
  EXPECT_EQ(rec.frames[1].markers[1].position_m, Eigen::Vector3d(-0.1, 0.2, 0.9));
  EXPECT_EQ(rec.Validate(), "");
}

TEST(MarkersCsv, BadRowsNameFileAndLine) {
  const std::string head = "frame,marker,x_m,y_m,z_m,state,residual_mm,cameras\n";
  const std::string row0 = "0,A,0.1,0.2,0.3,measured,0.1,2\n0,B,,,,missing,0,0\n";
  auto expect_error = [](const std::string& text, const std::string& words) {
    try {
      ParseMarkersCsv(text, "m.csv", 262);
      ADD_FAILURE() << "no error for " << words;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  expect_error("frame,marker\n", "m.csv:1: not a markers.csv file");
  expect_error(head + row0 + "1,A,0.1,0.2,0.3,seen,0.1,2\n", "m.csv:4: state");
  expect_error(head + row0 + "1,A,0.1,x,0.3,measured,0.1,2\n", "m.csv:4: y_m: not a number");
  expect_error(head + row0 + "1,A,0.1,0.3,measured,0.1,2\n", "m.csv:4: expected 8 columns");
  expect_error(head + row0 + "3,A,0.1,0.2,0.3,measured,0.1,2\n", "m.csv:4: frame 3 follows frame 0");
  expect_error(head + row0 + "1,A,0.1,0.2,0.3,measured,0.1,2\n2,A,0.1,0.2,0.3,measured,0.1,2\n",
               "m.csv:5: frame 1 has no row for marker 'B'");
  expect_error(head + row0 + "1,C,0.1,0.2,0.3,measured,0.1,2\n", "m.csv:4: marker 'C' is not in the first frame");
  expect_error(head + "0,A,0.1,0.2,0.3,measured,0.1,2\n0,A,,,,missing,0,0\n", "m.csv:3: marker 'A' has two rows");
  expect_error(head + "0,A,,,,measured,0.1,2\n", "m.csv:2: x_m");
  expect_error(head + "0,A,1,2,3,measured,-1,2\n", "m.csv:2: residual_mm");
  expect_error(std::string("frame,marker,x_m,y_m,z_m,state,residual_mm,cameras,camera_ids\n") + "0,A,1,2,3,measured,1,2,0;0\n",
               "m.csv:2: camera_ids");
}

// Cut anywhere: an InputError, or the frames before the cut, the last one possibly short.
TEST(MarkersCsv, TruncatedIsAnErrorOrAPrefix) {
  const MarkerRecording in = MakeRecording(6, 4, 15);
  const std::string path = Temp("cut.csv");
  WriteMarkersCsv(in, path);
  const std::string text = ReadBytes(path);
  for (size_t n = 0; n < text.size(); ++n) {
    MarkerRecording out;
    try {
      out = ParseMarkersCsv(std::string_view(text).substr(0, n), "cut.csv", 262);
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("cut.csv:", 0), 0u) << e.what();
      continue;
    }
    ASSERT_LE(out.frames.size(), in.frames.size());
    for (size_t f = 0; f + 1 < out.frames.size(); ++f) {
      EXPECT_EQ(out.frames[f].markers.size(), in.labels.size());
      for (size_t m = 0; m < in.labels.size(); ++m) EXPECT_EQ(out.frames[f].markers[m].state, in.frames[f].markers[m].state);
    }
  }
}

TEST(MarkerRecording, ValidateNamesWhatIsWrong) {
  MarkerRecording rec = MakeRecording(3, 2, 16);
  EXPECT_EQ(rec.Validate(), "");
  rec.frames[1].markers[0].state = MarkerSampleState::kMeasured;
  rec.frames[1].markers[0].cameras = {3, 1};
  rec.frames[1].markers[0].camera_count = 2;
  EXPECT_NE(rec.Validate().find("frame 18: " + rec.labels[0] + ": camera indices"), std::string::npos) << rec.Validate();
  rec = MakeRecording(3, 2, 16);
  rec.frames[2].markers.pop_back();
  EXPECT_NE(rec.Validate().find("frame 19: 1 samples for 2 labels"), std::string::npos);
  rec = MakeRecording(3, 2, 16);
  rec.rate_hz = 0;
  EXPECT_NE(rec.Validate(), "");
}

}  // namespace
}  // namespace mocap::io

namespace mocap::io {
namespace {

TEST(MarkerRecording, AppendKeepsSkippedFrameIdsAsMissingFrames) {
  MarkerRecording rec{262, 0, {"A", "B"}, {}};
  MarkerRecordingFrame f;
  f.markers.resize(2);
  f.markers[0].state = MarkerSampleState::kMeasured;
  rec.Append(100, f);
  rec.Append(103, f);
  ASSERT_EQ(rec.frames.size(), 4u);
  EXPECT_EQ(rec.first_frame, 100);
  EXPECT_EQ(rec.frames[3], f);
  for (int k : {1, 2}) {
    ASSERT_EQ(rec.frames[k].markers.size(), 2u);
    EXPECT_EQ(rec.frames[k].markers[0].state, MarkerSampleState::kMissing);
  }
  EXPECT_TRUE(rec.Validate().empty()) << rec.Validate();
}

}  // namespace
}  // namespace mocap::io
