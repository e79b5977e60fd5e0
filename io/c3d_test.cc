// C3D written and read back, streamed files, and the files checked by an independent reader
// of the specification (io/c3d_spec_check.py). Broken and bent files: c3d_reader_test.cc.

#include "io/c3d.h"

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
#include "io/marker_recording.h"
#include "io/test_recordings.h"

namespace mocap::io {
namespace {

std::string C3dTemp(const std::string& name) { return TestPath("c3d_", name); }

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
  const std::string path = C3dTemp("round.c3d");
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
          EXPECT_LE((b.position_m - a.position_m).cwiseAbs().maxCoeff(),
                    0.05e-3 + 1e-9);  // half a 0.1 mm step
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
  EXPECT_EQ(StoredMm(out.frames[69999].markers[0].position_m.x()),
            StoredMm(in.frames[69999].markers[0].position_m.x()));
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
    while (first_difference < std::min(again.size(), bytes.size()) &&
           again[first_difference] == bytes[first_difference]) {
      ++first_difference;
    }
    EXPECT_EQ(first_difference, bytes.size())
        << "seed " << seed << ": the bytes differ from byte " << first_difference << " (sizes "
        << again.size() << ", " << bytes.size() << ")";
  }
}

// --- The independent check --------------------------------------------------------------------

int RunSpecCheck(const std::string& c3d, const std::string& json) {
  const char* root = std::getenv("MOCAP_ROOT");
  const std::string script = std::string(root ? root : ".") + "/io/c3d_spec_check.py";
  const std::string command =
      "python3 " + script + " " + c3d + " " + json + " > " + c3d + ".log 2>&1";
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
  j << "{\"points\": " << rec.labels.size() << ", \"frames\": " << rec.frames.size()
    << ", \"first_frame\": " << rec.first_frame + 1 << ", \"rate\": " << G9(rec.rate_hz)
    << ", \"scale\": " << G9(-scale_mm) << ", \"units\": \"mm\", \"labels\": [";
  for (size_t m = 0; m < rec.labels.size(); ++m)
    j << (m ? ", " : "") << "\"" << rec.labels[m] << "\"";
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
      const int residual =
          s.state == MarkerSampleState::kFilled
              ? 0
              : std::clamp(static_cast<int>(std::round(s.residual_mm / scale_mm)), 1, 255);
      j << ", \"gap\": false, \"xyz_mm\": [" << G9(StoredMm(s.position_m.x())) << ", "
        << G9(StoredMm(s.position_m.y())) << ", " << G9(StoredMm(s.position_m.z()))
        << "], \"cameras\": " << mask << ", \"residual\": " << residual << "}";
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
  const std::string c3d = C3dTemp("spec.c3d"), json = C3dTemp("spec.json");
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
  WriteBytes(C3dTemp("changed.c3d"), changed);
  EXPECT_NE(RunSpecCheck(C3dTemp("changed.c3d"), json), 0);
  WriteBytes(C3dTemp("cut.c3d"), bytes.substr(0, data + 1000));
  EXPECT_NE(RunSpecCheck(C3dTemp("cut.c3d"), json), 0);
  std::string positive = bytes;
  positive[15] &= 0x7f;  // header SCALE's sign bit
  WriteBytes(C3dTemp("positive.c3d"), positive);
  EXPECT_NE(RunSpecCheck(C3dTemp("positive.c3d"), json), 0);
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
      if (s.state != MarkerSampleState::kMissing)
        max_mm = std::max(max_mm, 1000 * s.position_m.cwiseAbs().maxCoeff());
    }
  }
  return static_cast<float>(std::clamp(max_mm / 32000, 0.01, 0.1));
}

// `rec` through a C3dWriter, its frames appended one at a time (frames_to_write of them; -1: all).
void Stream(const MarkerRecording& rec, const std::string& path,
            const C3dWriteOptions& options = {}, int64_t frames_to_write = -1) {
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
    const std::string path = C3dTemp("stream" + std::to_string(k++) + ".c3d");
    Stream(rec, path, options);
    const std::string bytes = ReadBytes(path);
    EXPECT_EQ(bytes.size(), EncodeC3d(rec, options).size());
    EXPECT_TRUE(bytes == EncodeC3d(rec, options));
    EXPECT_FALSE(std::ifstream(path + ".part").good());  // the rewrite's file renamed over it
  }
  // The default scale is the data's (the residual steps written at Close), not a provisional one.
  const std::string streamed = ReadBytes(C3dTemp("stream0.c3d"));
  EXPECT_EQ(StoredScaleMm(streamed), ScaleFromTheData(rec));
  EXPECT_LT(StoredScaleMm(streamed), 0.09);
  ExpectC3dRoundTrip(rec, ReadC3d(C3dTemp("stream0.c3d")), ScaleFromTheData(rec));
}

TEST(C3dWriter, SkippedFrameIdsAreMissingFramesAsInTheRecording) {
  const MarkerRecording source = MakeRecording(50, 5, 21);
  MarkerRecording rec{source.rate_hz, 0, source.labels, {}};
  const std::string path = C3dTemp("skipped.c3d");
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
  auto data_start = [](const MarkerRecording& r) {
    return static_cast<uint8_t>(EncodeC3d(r).substr(0, 512)[16]);
  };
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
  const std::string path = C3dTemp("long_stream.c3d");
  Stream(rec, path);
  const std::string bytes = ReadBytes(path);
  EXPECT_GT(static_cast<uint8_t>(bytes[16]),
            static_cast<uint8_t>(
                EncodeC3d(MarkerRecording{500, 1000, rec.labels, {}}).substr(0, 512)[16]));
  EXPECT_TRUE(bytes == EncodeC3d(rec));
  const MarkerRecording out = ReadC3d(path);
  ASSERT_EQ(out.frames.size(), 66000u);
  EXPECT_EQ(out.first_frame, 1000);
}

TEST(C3dWriter, ASessionCutShortLeavesAWholeFileOfItsFrames) {
  const MarkerRecording rec = MakeRecording(400, 27, 22);
  const std::string path = C3dTemp("interrupted.c3d");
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
  const std::string path = C3dTemp("never.c3d");
  std::remove(path.c_str());
  { C3dWriter writer(path, 262, {"A", "B"}); }
  EXPECT_FALSE(std::ifstream(path).good());
  EXPECT_THROW(C3dWriter(path, 262, {"A", "A"}), InputError);
  EXPECT_THROW(C3dWriter(path, 0, {"A"}), InputError);
  C3dWriteOptions integer;
  integer.integer_storage = true;  // no scale: its coordinates would need the data first
  EXPECT_THROW(C3dWriter(path, 262, {"A"}, integer), InputError);
  C3dWriter writer(path, 262, {"A"});
  EXPECT_THROW(writer.Append(0, MarkerRecordingFrame{std::vector<MarkerSample>(2)}),
               InputError);  // two samples
}

TEST(C3dSpecCheck, TheIndependentReaderReadsAStreamedFile) {
  const MarkerRecording rec = MakeRecording(300, 27, 23);
  C3dWriteOptions options;
  options.scale_mm = 0.05;
  const std::string c3d = C3dTemp("spec_stream.c3d"), json = C3dTemp("spec_stream.json");
  Stream(rec, c3d, options);
  WriteBytes(json, ExpectedJson(rec, static_cast<float>(0.05)));
  EXPECT_EQ(RunSpecCheck(c3d, json), 0) << ReadBytes(c3d + ".log");
}

}  // namespace
}  // namespace mocap::io
