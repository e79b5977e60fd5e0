#include "io/marker_recording.h"

#include <cmath>
#include <unordered_set>

namespace mocap::io {

const char* MarkerSampleStateName(MarkerSampleState state) {
  switch (state) {
    case MarkerSampleState::kMeasured:
      return "measured";
    case MarkerSampleState::kFilled:
      return "filled";
    case MarkerSampleState::kMissing:
      break;
  }
  return "missing";
}

bool ParseMarkerSampleState(const std::string& name, MarkerSampleState* state) {
  for (MarkerSampleState s :
       {MarkerSampleState::kMissing, MarkerSampleState::kMeasured, MarkerSampleState::kFilled}) {
    if (name == MarkerSampleStateName(s)) {
      *state = s;
      return true;
    }
  }
  return false;
}

std::string MarkerRecording::Validate() const {
  if (!(rate_hz > 0) || !std::isfinite(rate_hz))
    return "rate_hz must be positive and finite, not " + std::to_string(rate_hz);
  std::unordered_set<std::string> seen;
  for (const std::string& label : labels) {
    if (label.empty()) return "a label is empty";
    if (!seen.insert(label).second) return "label '" + label + "' appears twice";
  }
  for (size_t k = 0; k < frames.size(); ++k) {
    const std::string where = "frame " + std::to_string(FrameId(k)) + ": ";
    if (frames[k].markers.size() != labels.size()) {
      return where + std::to_string(frames[k].markers.size()) + " samples for " +
             std::to_string(labels.size()) + " labels";
    }
    for (size_t m = 0; m < labels.size(); ++m) {
      const MarkerSample& s = frames[k].markers[m];
      const std::string at = where + labels[m] + ": ";
      if (s.state != MarkerSampleState::kMissing && !s.position_m.allFinite())
        return at + "position is not finite";
      if (!(s.residual_mm >= 0) || !std::isfinite(s.residual_mm))
        return at + "residual must be >= 0 and finite";
      if (s.camera_count < static_cast<int>(s.cameras.size()) ||
          (!s.cameras.empty() && s.camera_count != static_cast<int>(s.cameras.size()))) {
        return at + "camera_count " + std::to_string(s.camera_count) + " does not match " +
               std::to_string(s.cameras.size()) + " camera indices";
      }
      for (size_t c = 0; c < s.cameras.size(); ++c) {
        if (s.cameras[c] < 0 || (c > 0 && s.cameras[c] <= s.cameras[c - 1])) {
          return at + "camera indices must be non-negative and ascending";
        }
      }
    }
  }
  return "";
}

void MarkerRecording::Append(int64_t frame_id, MarkerRecordingFrame frame) {
  if (frames.empty()) first_frame = frame_id;
  while (FrameId(frames.size()) < frame_id) {
    MarkerRecordingFrame gap;
    gap.markers.resize(labels.size());
    frames.push_back(std::move(gap));
  }
  frames.push_back(std::move(frame));
}

}  // namespace mocap::io
