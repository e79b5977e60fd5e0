#pragma once
// Rig calibration as commercial systems do it: the wand waved through the volume gives every
// camera's intrinsics, distortion and pose (up to a rigid motion: the wand's length sets the
// scale); the L-frame laid on the floor then sets the world's origin and axes.
//
//  1. Every camera image is labeled: the wand (3 collinear points) or the L-frame (4 points).
//  2. First poses: relative poses of camera pairs from the essential matrix of their shared
//     wand points (OpenCV, RANSAC), scaled by the wand's length and chained along a spanning
//     tree of the pairs that share the most frames; or the poses of a given first guess.
//  3. One bundle adjustment (Ceres, Huber loss) over every camera's intrinsics and pose and
//     every wand pose, the wand's length built into its parametrization; then the outliers are
//     dropped and it is solved again with the loss scaled to the noise it found.
//  4. The L-frame's markers, triangulated by the calibrated cameras, are fitted to their known
//     positions (rotation + translation) and the rig is moved into that world; the fit is
//     checked and a camera that sees the frame's ends the other way round mended
//     (recon/lframe_fit.h).
// A camera that sees the wand too rarely, shares too few frames with the others, or does not
// converge is left out and named with the reason; the others are calibrated.

#include <optional>
#include <string>
#include <vector>

#include "recon/calibration_tools.h"
#include "recon/observations.h"
#include "recon/rig.h"

namespace mocap::recon {

struct CalibrationOptions {
  int min_wand_frames = 200;             // frames with the wand labeled in 2+ cameras, all told
  int min_camera_wand_frames = 50;       // frames a camera must see the wand in
  int min_shared_frames = 30;            // frames a camera pair must share to give a first pose
  double max_reprojection_rms_px = 1.0;  // a camera above this after adjustment has diverged
  int max_iterations = 200;              // per bundle adjustment
  int threads = 2;
  WandLabelOptions wand_labels;

  std::string Validate() const;  // empty when valid
};

struct CalibrationInput {
  // Names, models, image sizes and first intrinsics of every camera (a nominal lens, or a
  // previous calibration). Their poses are only used when `use_initial_poses`.
  Rig initial;
  bool use_initial_poses = false;
  CalibrationTools tools;
  std::vector<ObservationFrame> frames;  // cameras[c] indexes initial.cameras
};

struct CameraCalibrationReport {
  std::string name;
  bool calibrated = false;
  std::string problem;             // why not, when not calibrated
  int wand_frames = 0;             // frames in which this camera saw (and labeled) the wand
  int observations_used = 0;       // wand marker images kept in the final adjustment
  double reprojection_rms_px = 0;  // of those
  double world_residual_mm = 0;    // RMS distance of the adjusted wand markers from its rays
  bool saw_lframe = false;
  double lframe_reprojection_px = -1;  // worst L-frame marker against the fitted frame (-1: unseen)
};

struct CalibrationResult {
  Rig rig;                                       // the calibrated cameras only
  std::vector<CameraCalibrationReport> cameras;  // every camera of the input, in its order
  std::string initialization;                    // "wand pairs" or "initial poses"
  int wand_frames_found = 0;                     // labeled in 2+ cameras
  int wand_frames_used = 0;                      // in the final adjustment
  double reprojection_rms_px = 0;                // all cameras' observations together
  double wand_length_mean_mm = 0;  // W0-W2, each marker triangulated on its own by the result
  double wand_length_std_mm = 0;
  int wand_length_frames = 0;
  std::string world_frame;            // "lframe", or "camera NAME" when no L-frame was seen
  int lframe_frames = 0;              // frames in which the L-frame was seen by 2+ cameras
  double lframe_residual_mm = 0;      // RMS of the L-frame markers from their known positions
  double lframe_angle_error_deg = 0;  // the corner's measured angle against the known one
  std::vector<std::string> lframe_relabeled;  // cameras whose L-frame image had its arm's ends
                                              // the wrong way round (mended: recon/lframe_fit.h)
  std::vector<std::string> lframe_left_out;   // cameras that disagree with the fit, not in it
  // Why the world cannot be trusted (the L-frame fit failed its checks); empty when it holds.
  // The rig is still moved into the fitted frame, and its cameras are consistent among
  // themselves; only their place in the world is in doubt.
  std::string world_problem;
  int iterations = 0;  // bundle adjustment iterations, all rounds
  double solve_s = 0;  // bundle adjustment wall time
};

// InputError when no camera can be calibrated from the input (too few wand frames, bad
// options, cameras of unknown models...); otherwise the result names every camera's fate.
CalibrationResult CalibrateRig(const CalibrationInput& input,
                               const CalibrationOptions& options = {});

// How far a calibrated camera is from the truth (cameras matched by name).
struct CameraError {
  std::string name;
  double center_error_mm = 0;
  double rotation_error_deg = 0;    // angle of R_true^T R_estimated
  double focal_error_pct = 0;       // worst of fx, fy
  double principal_error_px = 0;    // |(cx, cy) - truth|
  double distortion_error_pct = 0;  // worst relative error of the nonzero true coefficients
};
std::vector<CameraError> CompareWithTruth(const Rig& estimated, const Rig& truth);

// The calibrated rig's place in the world apart from its own shape: the similarity that best
// maps its camera centres onto the true ones (least squares), how far it turns and moves them,
// and how far each centre is from the truth after it. Only the L-frame gives the place; the
// shape is the wand's. A rig right in shape but turned has a small shape error and a large
// rotation; nullopt with fewer than 3 cameras matched by name (a turn about their line is free).
struct WorldPlacementError {
  double rotation_deg = 0;        // of the similarity
  double translation_mm = 0;      // of the similarity, at the world's origin
  double scale_error_pct = 0;     // |scale - 1|
  double shape_error_mm_max = 0;  // worst centre after the similarity
};
std::optional<WorldPlacementError> CompareWorldPlacement(const Rig& estimated, const Rig& truth);

}  // namespace mocap::recon
