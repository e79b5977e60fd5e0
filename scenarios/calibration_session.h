#pragma once
// Filming a scenario and detecting its frames (rendered and detected, or observed analytically),
// and the scenario's own wand session: the same rig and props filmed with the calibration tools
// instead of the subject, then calibrated (recon/calibration.h). `mocap run` calibrates this way
// by default; `mocap calibrate` films a calibration scenario the same way.

#include <atomic>
#include <functional>
#include <vector>

#include "capture/frame_set_detector.h"
#include "recon/calibration.h"
#include "scenarios/scenario.h"

namespace mocap::scenarios {

struct FilmedSession {
  std::vector<recon::ObservationFrame> frames;
  double detector_rms_px = 0;  // the blobs' error against the true pixels of whole, unmerged
                               // marker images well inside the frame
  std::vector<std::optional<capture::CameraThresholds>> detection;  // each camera's (rendered)
};

// Films `scenario` (its model and true rig) and detects every frame, up to max_frames (0: all),
// stopping early when *stop is set; `progress(done, total)` after each frame.
FilmedSession FilmAndDetect(const Scenario& scenario, const sim::HumanoidModel& model,
                            const recon::Rig& rig, int64_t max_frames = 0,
                            const std::atomic<bool>* stop = nullptr,
                            const std::function<void(int64_t, int64_t)>& progress = {});

// The scenario's wand session: its rig, props, sensor, observation path and seed, with the
// calibration tools (models_dir/calibration_tools.yaml) following an L-frame and wand session of
// calibration.lframe_s and calibration.wand_s.
Scenario WandSession(const Scenario& scenario);

struct RigCalibration {
  recon::Rig rig;  // every camera, calibrated
  recon::CalibrationResult result;
  std::vector<recon::CameraError> errors;  // against the true rig
  int64_t frames = 0;
  double detector_rms_px = 0;
  std::vector<std::optional<capture::CameraThresholds>> detection;
  bool interrupted = false;  // *stop was set while filming: nothing calibrated
};

// Films the wand session and calibrates the rig from it, starting from the nominal lens. A
// camera that cannot be calibrated is a RuntimeFailure naming it and why (the run needs every
// camera: a scenario can give `calibration: {source: truth}` or a file instead). A world that
// fails its check (result.world_problem) is returned as it is: the run goes on and says so. When
// *stop is set while filming, returns at once with `interrupted`.
RigCalibration CalibrateFromWandSession(const Scenario& scenario,
                                        const std::atomic<bool>* stop = nullptr,
                                        const std::function<void(int64_t, int64_t)>& progress = {});

}  // namespace mocap::scenarios
