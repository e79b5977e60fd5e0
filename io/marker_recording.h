#pragma once
// Labeled marker trajectories: what the tracker hands on and what every marker file (markers.csv,
// C3D, TRC) writes and reads, so that converting between them is read one, write the other.
//
// Conventions (DESIGN.md): positions in metres, world frame, Z up. Frames are dense and
// consecutive: frame k of `frames` has the rig's frame id first_frame + k (a frame nobody saw a
// marker in is still there, every marker missing), so a file's frame range and its time axis
// (time = frame id / rate_hz) follow from the two numbers.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace mocap::io {

// How a marker's position in a frame came about (the tracker's MarkerState, by name).
enum class MarkerSampleState : uint8_t {
  kMissing = 0,   // no position; `position_m` is meaningless
  kMeasured = 1,  // triangulated from cameras: residual and cameras are set
  kFilled = 2,    // estimated from other markers (a gap fill): no residual, no cameras
};
// "missing", "measured", "filled" (the names markers.csv writes).
const char* MarkerSampleStateName(MarkerSampleState state);
// The inverse; false for any other text.
bool ParseMarkerSampleState(const std::string& name, MarkerSampleState* state);

// One marker in one frame.
struct MarkerSample {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // world, Z up; not when missing
  MarkerSampleState state = MarkerSampleState::kMissing;
  double residual_mm = 0;  // measured only: RMS distance of the point from its rays
  // Indices (in the rig) of the cameras that saw it, ascending; empty when none did or when the
  // source says only how many (markers.csv without camera_ids).
  std::vector<int> cameras;
  // How many cameras saw it: cameras.size() when the indices are known, else the count the
  // source gave.
  int camera_count = 0;

  bool operator==(const MarkerSample&) const = default;
};

// One frame: a sample per label, in the recording's label order.
struct MarkerRecordingFrame {
  std::vector<MarkerSample> markers;  // (labels.size())

  bool operator==(const MarkerRecordingFrame&) const = default;
};

struct MarkerRecording {
  double rate_hz = 0;                        // frames per second
  int64_t first_frame = 0;                   // the rig's frame id of frames[0]
  std::vector<std::string> labels;           // unique, non-empty marker names
  std::vector<MarkerRecordingFrame> frames;  // consecutive frames

  // Frame id of frames[k].
  int64_t FrameId(size_t k) const { return first_frame + static_cast<int64_t>(k); }
  // Appends frame `frame_id` (the first one sets first_frame); ids skipped since the last one
  // (sets the cameras lost) stay in the recording as frames of missing samples.
  void Append(int64_t frame_id, MarkerRecordingFrame frame);
  // Empty when consistent, else what is wrong (names the frame and label): rate positive and
  // finite, labels unique and non-empty, every frame a sample per label, finite positions,
  // residuals >= 0, camera indices ascending, non-negative and as many as camera_count.
  std::string Validate() const;

  bool operator==(const MarkerRecording&) const = default;
};

}  // namespace mocap::io
