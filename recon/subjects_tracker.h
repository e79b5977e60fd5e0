#pragma once
// Several subjects in one volume, all wearing the marker set: one MarkerTracker each, run in turn,
// each on the images the ones before it left. Those holding their labels go first (in the
// order given), so that a subject still looking for itself never takes a followed one's
// markers; a subject is labeled from its start pose at its start mark
// (TrackerOptions::start_mark_m), or again in any pose from what was learned of it. One camera
// watch keeps the calibration for all (recon/camera_watch.h). One subject is a MarkerTracker's
// own tracking, unchanged.

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "core/marker_set.h"
#include "recon/marker_tracker.h"
#include "recon/rigid_body_tracker.h"

namespace mocap::recon {

struct SubjectsFrame {
  std::vector<TrackedFrame> subjects;  // each subject's, in the order given
  // Every subject's markers in turn (subject k's k-th block of the marker set's), labeled while
  // any subject is; unlabeled: the points no subject took.
  TrackedFrame all;
};

class SubjectsTracker {
 public:
  // One subject per options (their fps the same); `tpose_template` as MarkerTracker's.
  SubjectsTracker(const Rig& rig, const MarkerSet& markers,
                  const std::vector<Eigen::Vector3d>& tpose_template,
                  const std::vector<TrackerOptions>& subjects);
  SubjectsFrame Track(const ObservationFrame& frame);
  // Subject k followed from known labeled positions (MarkerTracker::StartFrom).
  void StartFrom(int k, const std::vector<Eigen::Vector3d>& positions) {
    trackers_[k].StartFrom(positions);
    labeled_[k] = true;
  }
  int num_subjects() const { return static_cast<int>(trackers_.size()); }
  const MarkerTracker& subject(int k) const { return trackers_[k]; }
  // The calibration in use (the watch's re-aimed cameras).
  const Rig& rig() const { return trackers_[0].rig(); }
  // Each camera's standing (MarkerTracker::camera_states; with several subjects one watch,
  // fed every subject's measured markers, keeps the rig for all).
  const std::vector<CameraWatchState>& camera_states() const;
  // Several subjects: the last frame's images with every subject's marked used (what
  // TrackBodiesBeside looks among); null for one subject.
  const PreparedFrame* left_images() const { return left_ ? &*left_ : nullptr; }

 private:
  // Several subjects' markers well measured this frame, for the watch.
  void WatchCameras(const ObservationFrame& frame, const SubjectsFrame& tracked);
  std::vector<MarkerTracker> trackers_;
  std::optional<CameraWatch> watch_;   // several subjects: the one watch of the rig
  std::optional<PreparedFrame> left_;  // several subjects: the images they left
  std::vector<bool> labeled_;          // each subject held its labels after the last frame
  double gate_px_ = 4;                 // a measured marker's images: within this of its projection
  CorrespondenceOptions correspondence_;  // the points no subject took
};

// Every subject's markers in turn and the points none took, as SubjectsFrame::all.
TrackedFrame AllSubjects(const std::vector<TrackedFrame>& subjects,
                         const std::vector<Point3D>& unlabeled);

// The rigid bodies among what the subjects left of `frame` (`tracked`, its SubjectsTracker
// result): recon::TrackBesideSubject, on the images the subjects' tracker already prepared.
std::vector<BodyPose> TrackBodiesBeside(RigidBodyTracker* bodies, const SubjectsTracker& subjects,
                                        const ObservationFrame& frame,
                                        const SubjectsFrame& tracked);

}  // namespace mocap::recon
