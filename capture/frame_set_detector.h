#pragma once
// Detection of every camera's frame in a set, each camera with thresholds that fit its sensor:
// estimated from its first frame and again every `reestimate_frames` of its frames
// (capture/background.h), unless the settings fix them.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "capture/background.h"
#include "capture/blob_detector.h"
#include "capture/frame_set.h"
#include "recon/observations.h"
#include "recon/rig.h"

namespace mocap::capture {

struct DetectionSettings {
  bool adaptive = true;     // thresholds from each camera's background; false: `options` as given
  DetectorOptions options;  // the gates (area, shape) always; the thresholds when not adaptive
  int reestimate_frames = 262;  // frames of a camera between estimates (the studio's light changes)
};

// What one camera's detector chose, and from what.
struct CameraThresholds {
  bool estimated = false;         // from its frames (else fixed by the settings)
  BackgroundEstimate background;  // the last estimate (estimated only)
  DetectorOptions options;        // in use now
};

class FrameSetDetector {
 public:
  // InputError on invalid settings.
  FrameSetDetector(int num_cameras, const DetectionSettings& settings = {});
  // The points of every camera's frame (points of camera c at index c). InputError naming the
  // camera when a frame's camera index is out of range.
  recon::ObservationFrame Detect(const FrameSet& set);
  // Per camera, once it has delivered a frame.
  const std::vector<std::optional<CameraThresholds>>& cameras() const { return chosen_; }
  int num_cameras() const { return static_cast<int>(chosen_.size()); }

 private:
  DetectionSettings settings_;
  std::vector<std::optional<BlobDetector>> detectors_;
  std::vector<std::optional<CameraThresholds>> chosen_;
  std::vector<int> frames_since_estimate_;
};

// Each camera's detection thresholds and the background they were set from (metrics.json's,
// live_metrics.json's and the calibration report's `detection` block), cameras named from `rig`
// (by index where it has fewer).
nlohmann::json DetectionJson(const std::vector<std::optional<CameraThresholds>>& cameras,
                             const recon::Rig& rig);

}  // namespace mocap::capture
