// MarkerRecording: validation, and frame ids skipped while appending.

#include "io/marker_recording.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "io/test_recordings.h"

namespace mocap::io {
namespace {

TEST(MarkerRecording, ValidateNamesWhatIsWrong) {
  MarkerRecording rec = MakeRecording(3, 2, 16);
  EXPECT_EQ(rec.Validate(), "");
  rec.frames[1].markers[0].state = MarkerSampleState::kMeasured;
  rec.frames[1].markers[0].cameras = {3, 1};
  rec.frames[1].markers[0].camera_count = 2;
  EXPECT_NE(rec.Validate().find("frame 18: " + rec.labels[0] + ": camera indices"),
            std::string::npos)
      << rec.Validate();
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
