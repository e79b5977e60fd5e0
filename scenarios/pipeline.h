#pragma once
// The main job on the twin, stage by stage: film (SimSource), detect (BlobDetector), apply the
// scenario's detection stressors, reconstruct and label (MarkerTracker), find and follow the
// rigid bodies among the points no label took (RigidBodyTracker), measure the subject
// from the start pose (or read a subject file), solve the figure's joints (FigureSolver), and
// score every frame against the truth. The command line and the acceptance tests both run it.
//
// The subject is measured once the start pose has been followed for `ik.tpose_s` (and the
// range-of-motion trial for `ik.range_of_motion_s` after it); the frames until then wait, and
// are solved then (the figure's joints lag the markers by that much once, at the start). When
// the subject cannot be measured there (not in the start pose, markers missing), it is tried
// again a quarter of that window later, and so on through the capture: the frames before the
// window that measures it have no joints.

#include <atomic>
#include <functional>
#include <optional>
#include <string>

#include "capture/frame_set.h"
#include "capture/frame_set_detector.h"
#include "ik/subject.h"
#include "scenarios/calibration_session.h"
#include "scenarios/centroid_score.h"
#include "scenarios/joint_score.h"
#include "scenarios/reconstruction_score.h"
#include "scenarios/rigid_body_score.h"
#include "scenarios/scenario.h"

namespace mocap::scenarios {

struct PipelineOptions {
  int64_t max_frames = 0;                   // 0: the whole scenario
  const std::atomic<bool>* stop = nullptr;  // set from outside (Ctrl-C): stop after this frame
  std::function<void(int64_t done, int64_t total)> progress;              // called after each frame
  std::function<void(int64_t done, int64_t total)> calibration_progress;  // each wand session frame
  // Called after each frame with its truth and the tracker's output (writers of per-frame files).
  std::function<void(const sim::GroundTruthFrame&, const recon::TrackedFrame&)> on_frame;
  // Called after detection with each frame set's images and their detections (pictures).
  std::function<void(const capture::FrameSet&, const recon::ObservationFrame&)> on_images;
  // Called with each tracked frame set's detections (rendered or analytic, after the stressors)
  // and its time (the blob recording).
  std::function<void(const recon::ObservationFrame&, double timestamp_s)> on_blobs;
  // Called after each frame with its truth and the rigid bodies' poses (scenarios with bodies).
  std::function<void(const sim::GroundTruthFrame&, const std::vector<recon::BodyPose>&)> on_bodies;
  // Called with each frame's solved figure (subject index, frame id, result), in frame order
  // for each subject.
  std::function<void(int, int64_t, const ik::IkResult&)> on_pose;
  // Where the images come from instead of the twin's own SimSource: cameras that film this
  // scenario (AravisSource on the twin's fake cameras). The twin is then stepped for the truth
  // only, to each set's frame id; frame ids the source skipped are stepped over, unscored.
  capture::FrameSource* frames = nullptr;
};

// One subject's side of a run (every subject's, in the scenario's order).
struct SubjectOutcome {
  std::string name;
  ReconstructionMetrics recon;                    // its markers; the ghosts: points no subject took
  JointMetrics joints;                            // frames its figure was solved for
  std::optional<ik::SubjectCalibration> subject;  // measured (or read)
  std::string subject_error;          // why it could not be measured, when it never was (no joints)
  int subject_attempts = 0;           // measurements tried (the last one succeeded when `subject`)
  std::string subject_first_failure;  // why the first attempt failed, when one did
  int64_t subject_measured_frame = -1;  // frame index of the window's end that measured it
  int64_t first_labeled_frame = -1;     // index of the first frame its tracker held labels
};

struct PipelineResult {
  std::string calibration_source;             // "wand" (its own wand session), "file" or "truth"
  std::optional<RigCalibration> calibration;  // the wand session's, when calibrated so
  recon::Rig tracker_rig;                     // the calibration the tracker used
  int64_t frames = 0;                         // frame sets tracked and scored
  int cameras = 0, markers = 0;
  bool interrupted = false;
  std::string gl;
  double render_fps = 0;  // camera frames per second of filming
  // Stage times: NaN where a stage never ran.
  double detect_ms_median = 0;        // all cameras of a frame set
  double recon_ms_median = 0;         // correspondence + triangulation + labeling of a frame set
  double rigid_bodies_ms_median = 0;  // the rigid bodies among its unlabeled points (NaN: none)
  std::vector<RigidBodyMetrics> rigid_bodies;
  int64_t first_labeled_frame = -1;  // index of the first frame the tracker held labels
  int64_t skipped_frames = 0;  // frame ids an external source (PipelineOptions::frames) skipped
  int64_t dropped_frames =
      0;                    // frame sets the dropped_frames stressor lost (not tracked, not scored)
  double ik_ms_median = 0;  // the figure's joints for one frame
  // Detection to joints (detection, reconstruction and labeling, the figure), per frame set.
  double pipeline_ms_median = 0, pipeline_ms_p99 = 0;
  std::vector<recon::CameraWatchState> camera_states;  // the tracker's watch, at the end
  // Each camera's detection thresholds at the end, and the background they were set from
  // (computed detections: the sensor model's; a camera that delivered nothing: none).
  std::vector<std::optional<capture::CameraThresholds>> detection;
  CentroidMetrics centroid;     // the image points the tracker got, against the true projections
  ReconstructionMetrics recon;  // every subject's markers
  // Swaps between subjects: a label's measured point becoming another subject's marker.
  int cross_subject_swaps = 0;
  // The first subject's joints and measurement (several subjects: the joints over all of them,
  // JointScorer::Combine; each subject's in `subjects`).
  JointMetrics joints;
  std::optional<ik::SubjectCalibration> subject;
  std::string subject_error;  // why the first subject could not be measured (no joints then);
                              // several: which ones could not, and why
  int subject_attempts = 0;
  std::string subject_first_failure;
  int64_t subject_measured_frame = -1;
  std::vector<SubjectOutcome> subjects;
};

// The tracker's calibration is the scenario's `calibration`: by default its own wand session,
// filmed and calibrated first (RigCalibration in the result); the scorer uses the truth.
// InputError for a scenario the pipeline cannot run (e.g. the calibration tools).
PipelineResult RunPipeline(const Scenario& scenario, const PipelineOptions& options = {});

}  // namespace mocap::scenarios
