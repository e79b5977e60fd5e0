// TRC written and read back in both axis conventions, streamed, truncated and broken files.

#include "io/trc.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "core/error.h"
#include "io/marker_recording.h"
#include "io/test_recordings.h"

namespace mocap::io {
namespace {

std::string TrcTemp(const std::string& name) { return TestPath("trc_", name); }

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
    const std::string path = TrcTemp("round.trc");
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
          expected = Eigen::Vector3d(Printed(1000 * p.x(), 5) * 0.001,
                                     -(Printed(-1000 * p.y(), 5) * 0.001),
                                     Printed(1000 * p.z(), 5) * 0.001);
        } else {
          expected = Eigen::Vector3d(Printed(1000 * p.x(), 5), Printed(1000 * p.y(), 5),
                                     Printed(1000 * p.z(), 5)) *
                     0.001;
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
    const std::string streamed = TrcTemp("stream" + std::to_string(k) + ".trc"),
                      whole = TrcTemp("whole" + std::to_string(k++) + ".trc");
    rec.frames.clear();
    {
      TrcWriter writer(streamed, source.rate_hz, source.labels, options);
      for (size_t f = 0; f < source.frames.size(); ++f) {
        const int64_t id =
            5 + static_cast<int64_t>(f) + (f >= 100 ? 4 : 0);  // four ids skipped at frame 100
        writer.Append(id, source.frames[f]);
        rec.Append(id, source.frames[f]);
        if (f == 150) break;  // cut short: the destructor writes the file of the frames so far
      }
      EXPECT_EQ(writer.frames(), 155);
    }
    WriteTrc(rec, whole, options);
    const auto after_first_line = [](const std::string& text) {
      return text.substr(text.find('\n'));
    };  // it names the file
    EXPECT_EQ(after_first_line(ReadBytes(streamed)), after_first_line(ReadBytes(whole)));
    EXPECT_EQ(ReadTrc(streamed, options).frames.size(), 155u);
  }
  std::remove(TrcTemp("never.trc").c_str());
  { TrcWriter writer(TrcTemp("never.trc"), 262, {"A"}); }
  EXPECT_FALSE(std::ifstream(TrcTemp("never.trc")).good());
  EXPECT_THROW(TrcWriter(TrcTemp("bad.trc"), 262, {"A\tB"}), InputError);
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
  EXPECT_NE(text.find("1\t0.000000\t1000.00000\t3000.00000\t-2000.00000\n"), std::string::npos)
      << text;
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

}  // namespace
}  // namespace mocap::io
