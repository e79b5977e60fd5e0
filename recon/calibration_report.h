#pragma once
// calibration_report.json of `mocap calibrate`: the wand, the L-frame, the solver, each camera,
// and each camera against the truth when it is known. A world without a fitted L-frame has no
// residual (null), never a zero one.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "recon/calibration.h"

namespace mocap::recon {

// What the report says beside the calibration itself.
struct CalibrationReportContext {
  std::string input;            // what was calibrated: a scenario, a frame recording, detections
  double detector_rms_px = -1;  // the detector against the true images (-1: unknown)
  nlohmann::json detection;     // each camera's detection thresholds (empty: none chosen here)
  bool truth_known = false;     // `errors` are against a true rig: the report's `truth` block
};

nlohmann::json CalibrationReportJson(const CalibrationReportContext& context,
                                     const CalibrationInput& input, const CalibrationResult& r,
                                     const std::vector<CameraError>& errors);

}  // namespace mocap::recon
