#pragma once
// The real-time pipeline after capture: one frame set's blobs in, the labeled markers (of one
// subject or several: recon::SubjectsTracker), the rigid bodies' poses (recon::TrackBodiesBeside,
// as the twin's) and each figure's joints out, at once (nothing waits for later frames). The
// live rig, its MPI server rank, replays of recordings and the twin's RunPipeline all run this
// one chain; only their sources differ.
//
// The subject is measured from the start pose (and a range-of-motion trial, when asked) by
// ik::SubjectMeasurer: the first `tpose_s` of labeled frames (unless a subject file is given);
// until then frames carry markers but no figure, or (solve_waiting_frames: an offline run) their
// joints come once it is measured.

#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "core/marker_set.h"
#include "ik/figure_solver.h"
#include "ik/subject.h"
#include "ik/subject_measurer.h"
#include "io/marker_recording.h"
#include "io/subjects_file.h"
#include "recon/marker_tracker.h"
#include "recon/rig.h"
#include "recon/rigid_body_tracker.h"
#include "recon/subjects_tracker.h"

namespace mocap::live {

struct LivePipelineOptions {
  recon::TrackerOptions tracker;
  ik::IkOptions ik;
  double tpose_s = 0.75;         // start pose measured over this much
  double range_of_motion_s = 0;  // ... then a range-of-motion trial this long
  std::optional<ik::SubjectCalibration>
      subject;  // known (first) subject: solved from the first frame
  // Several subjects: each one's name and start mark (io/subjects_file.h; labeled from the start
  // pose there, TrackerOptions::start_mark_m); empty: one subject, anywhere.
  std::vector<io::SubjectMark> subjects;
  std::vector<recon::RigidBodyDefinition> rigid_bodies;  // tracked beside the subject (none)
  recon::RigidBodyOptions rigid_body;                    // their tracking (fps: the rig's)
  // Frames labeled while a subject is being measured are kept and solved once it is (in
  // LiveResult::solved, oldest first): an offline run (the twin's) wants every labeled frame's
  // joints. Live they are not: nothing waits for later frames.
  bool solve_waiting_frames = false;
};

// One labeled frame's joints for one subject, and the time its solve took.
struct SolvedFrame {
  int64_t frame_id = 0;
  ik::IkResult figure;
  double ik_ms = 0;
  ik::MarkerFrame frame;  // what it was solved from: the markers, weighted (ToMarkerFrame)
};

struct LiveResult {
  recon::TrackedFrame tracked;         // every subject's markers in turn (SubjectsFrame::all)
  std::optional<ik::IkResult> figure;  // the first subject's, once measured, on labeled frames
  std::vector<std::optional<ik::IkResult>> figures;  // each subject's (the first's is `figure`)
  double recon_ms = 0;                               // correspondence, triangulation, labeling
  double ik_ms = 0;                                  // subject measurement (once) and the joints
  std::vector<recon::BodyPose> bodies;               // one per rigid body, in the options' order
  double bodies_ms = 0;                              // the rigid bodies
  std::vector<recon::TrackedFrame> subjects;         // each subject's markers (SubjectsFrame)
  // Each subject's frames solved at this frame set, oldest first: this one's (as in `figures`)
  // and, with solve_waiting_frames, those that waited for the subject's measurement.
  std::vector<std::vector<SolvedFrame>> solved;
  // With solve_waiting_frames: each subject's waiting frames given up on at this frame set (a
  // failed measurement's window moves on), by frame id; they will not be solved.
  std::vector<std::vector<int64_t>> given_up;
};

class LivePipeline {
 public:
  // `calibrated`: the rig's calibration (its fps is the frame rate); `start_pose`: the marker
  // set's positions in the start pose (sim::StartPoseMarkerTemplate).
  LivePipeline(const recon::Rig& calibrated, const MarkerSet& markers,
               std::vector<Eigen::Vector3d> start_pose, const LivePipelineOptions& options);
  LiveResult Process(const recon::ObservationFrame& blobs);
  int num_subjects() const { return static_cast<int>(figures_.size()); }
  const std::optional<ik::SubjectCalibration>& subject(int k = 0) const {
    return figures_[k].subject;
  }
  // Why subject k could not be measured so far (no figure is solved until it is: it is tried
  // again a quarter of the start-pose window later); empty once measured.
  const std::string& subject_error(int k = 0) const { return figures_[k].error; }
  // Subject k's measurement: its attempts and the first failure's reason.
  const ik::SubjectMeasurer& measurer(int k = 0) const { return figures_[k].measurer; }
  // The figure's DOF layout (the same tree for every subject).
  const ik::Figure& reference() const { return reference_; }
  // Each camera's standing with the tracker's camera watch (in calibration, out, re-aimed).
  const std::vector<recon::CameraWatchState>& camera_states() const {
    return tracker_.camera_states();
  }

 private:
  // One subject's figure: measured as the twin's pipeline measures it, then solved.
  struct SubjectFigure {
    ik::SubjectMeasurer measurer;
    std::optional<ik::SubjectCalibration> subject;
    std::optional<ik::FigureSolver> solver;
    std::string error;
    std::deque<std::pair<int64_t, ik::MarkerFrame>> waiting;  // solve_waiting_frames: by id
  };
  // Subject k's joints for its labeled frame, once it is measured (and, solving waiting frames,
  // theirs before it), into `solved`; given-up frames' ids into `given_up`.
  void Solve(int k, const recon::TrackedFrame& tracked, std::vector<SolvedFrame>* solved,
             std::vector<int64_t>* given_up);
  SolvedFrame SolveOne(SubjectFigure* s, int64_t frame_id, ik::MarkerFrame frame) const;
  LivePipelineOptions options_;
  ik::Figure reference_;
  recon::SubjectsTracker tracker_;
  std::optional<recon::RigidBodyTracker> bodies_;
  std::vector<SubjectFigure> figures_;
};

// The figure's input from the tracker's output: measured markers weigh 1, filled ones
// ik.filled_weight, missing ones 0.
ik::MarkerFrame ToMarkerFrame(const recon::TrackedFrame& tracked, const ik::IkOptions& options);
// A tracked frame as the marker files record it (state, position, residual, sorted cameras).
io::MarkerRecordingFrame ToRecordingFrame(const recon::TrackedFrame& tracked);

}  // namespace mocap::live
