// markers.csv written and read back, with and without camera ids; bad and cut files.

#include "io/markers_csv.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "core/error.h"
#include "io/marker_recording.h"
#include "io/test_recordings.h"

namespace mocap::io {
namespace {

std::string CsvTemp(const std::string& name) { return TestPath("markers_csv_", name); }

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
    const std::string path = CsvTemp("markers.csv");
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
  expect_error(head + row0 + "3,A,0.1,0.2,0.3,measured,0.1,2\n",
               "m.csv:4: frame 3 follows frame 0");
  expect_error(head + row0 + "1,A,0.1,0.2,0.3,measured,0.1,2\n2,A,0.1,0.2,0.3,measured,0.1,2\n",
               "m.csv:5: frame 1 has no row for marker 'B'");
  expect_error(head + row0 + "1,C,0.1,0.2,0.3,measured,0.1,2\n",
               "m.csv:4: marker 'C' is not in the first frame");
  expect_error(head + "0,A,0.1,0.2,0.3,measured,0.1,2\n0,A,,,,missing,0,0\n",
               "m.csv:3: marker 'A' has two rows");
  expect_error(head + "0,A,,,,measured,0.1,2\n", "m.csv:2: x_m");
  expect_error(head + "0,A,1,2,3,measured,-1,2\n", "m.csv:2: residual_mm");
  expect_error(
      "frame,marker,x_m,y_m,z_m,state,residual_mm,cameras,camera_ids\n"
      "0,A,1,2,3,measured,1,2,0;0\n",
      "m.csv:2: camera_ids");
}

// Cut anywhere: an InputError, or the frames before the cut, the last one possibly short.
TEST(MarkersCsv, TruncatedIsAnErrorOrAPrefix) {
  const MarkerRecording in = MakeRecording(6, 4, 15);
  const std::string path = CsvTemp("cut.csv");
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
      for (size_t m = 0; m < in.labels.size(); ++m)
        EXPECT_EQ(out.frames[f].markers[m].state, in.frames[f].markers[m].state);
    }
  }
}

}  // namespace
}  // namespace mocap::io
