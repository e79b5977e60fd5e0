#pragma once
// The real-time pipeline after capture: one frame set's blobs in, the labeled markers, the
// rigid bodies' poses (recon::TrackBesideSubject, as the twin's) and the figure's joints out, at once (nothing waits for later frames). The live rig, its MPI server
// rank and replays of recordings all run this; the twin's RunPipeline shares its pieces.
//
// The subject is measured from the start pose (and a range-of-motion trial, when asked) by
// ik::SubjectMeasurer, as the twin's pipeline measures it: the first `tpose_s` of labeled frames
// (unless a subject file is given); until then frames carry markers but no figure.

#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "core/marker_set.h"
#include "io/marker_recording.h"
#include "ik/figure_solver.h"
#include "ik/subject.h"
#include "ik/subject_measurer.h"
#include "recon/marker_tracker.h"
#include "recon/rigid_body_tracker.h"
#include "recon/rig.h"

namespace mocap::live {

struct LivePipelineOptions {
  recon::TrackerOptions tracker;
  ik::IkOptions ik;
  double tpose_s = 0.75;                        // start pose measured over this much
  double range_of_motion_s = 0;                 // ... then a range-of-motion trial this long
  std::optional<ik::SubjectCalibration> subject;  // known subject: solved from the first frame
  std::vector<recon::RigidBodyDefinition> rigid_bodies;  // tracked beside the subject (none)
  recon::RigidBodyOptions rigid_body;                 // their tracking (fps: the rig's)
};

struct LiveResult {
  recon::TrackedFrame tracked;
  std::optional<ik::IkResult> figure;  // once the subject is measured, on labeled frames
  double recon_ms = 0;                 // correspondence, triangulation, labeling
  double ik_ms = 0;                    // subject measurement (once) and the joints
  std::vector<recon::BodyPose> bodies; // one per rigid body, in the options' order
  double bodies_ms = 0;                // the rigid bodies
};

class LivePipeline {
 public:
  // `calibrated`: the rig's calibration (its fps is the frame rate); `start_pose`: the marker
  // set's positions in the start pose (sim::StartPoseMarkerTemplate).
  LivePipeline(const recon::Rig& calibrated, const MarkerSet& markers, std::vector<Eigen::Vector3d> start_pose,
               const LivePipelineOptions& options);
  LiveResult Process(const recon::ObservationFrame& blobs);
  const std::optional<ik::SubjectCalibration>& subject() const { return subject_; }
  // Why the subject could not be measured so far (no figure is solved until it is: it is tried
  // again a quarter of the start-pose window later); empty once measured.
  const std::string& subject_error() const { return subject_error_; }
  // The figure's DOF layout (the same tree for every subject).
  const ik::Figure& reference() const { return reference_; }
  // Each camera's standing with the tracker's camera watch (in calibration, out, re-aimed).
  const std::vector<recon::CameraWatchState>& camera_states() const { return tracker_.camera_states(); }

 private:
  LivePipelineOptions options_;
  ik::Figure reference_;
  recon::MarkerTracker tracker_;
  std::optional<recon::RigidBodyTracker> bodies_;
  ik::SubjectMeasurer measurer_;  // as the twin's pipeline measures the subject
  std::optional<ik::SubjectCalibration> subject_;
  std::optional<ik::FigureSolver> solver_;
  std::string subject_error_;
};

// The figure's input from the tracker's output: measured markers weigh 1, filled ones
// ik.filled_weight, missing ones 0.
ik::MarkerFrame ToMarkerFrame(const recon::TrackedFrame& tracked, const ik::IkOptions& options);
// A tracked frame as the marker files record it (state, position, residual, sorted cameras).
io::MarkerRecordingFrame ToRecordingFrame(const recon::TrackedFrame& tracked);

}  // namespace mocap::live
