#include "recon/subjects_tracker.h"

#include "core/error.h"

namespace mocap::recon {
namespace {

// How far from a subject its tracker looks for new points (a lost marker's fill and gate lie
// well within it).
constexpr double kNewPointsWithinM = 0.5;

}  // namespace

SubjectsTracker::SubjectsTracker(const Rig& rig, const MarkerSet& markers,
                                 const std::vector<Eigen::Vector3d>& tpose_template,
                                 const std::vector<TrackerOptions>& subjects)
    : labeled_(subjects.size(), false) {
  if (subjects.empty()) throw InputError("tracker: no subject to track");
  gate_px_ = subjects[0].gate_px;
  trackers_.reserve(subjects.size());
  correspondence_ = subjects[0].correspondence;
  const bool several = subjects.size() > 1;
  if (several && subjects[0].watch_cameras) watch_.emplace(rig, subjects[0].camera_watch);
  for (TrackerOptions o : subjects) {
    if (several) {
      // Beside others, a subject builds new points from the images about itself only; the
      // points no subject took are found once, from what all left.
      if (o.new_points_within_m <= 0) o.new_points_within_m = kNewPointsWithinM;
      o.watch_cameras = false;  // the one watch is the rig's
    }
    trackers_.emplace_back(rig, markers, tpose_template, o);
  }
}

SubjectsFrame SubjectsTracker::Track(const ObservationFrame& frame) {
  const int n = num_subjects();
  SubjectsFrame out;
  out.subjects.resize(n);
  if (n == 1) {
    out.subjects[0] = trackers_[0].Track(frame);
    out.all = out.subjects[0];
    return out;
  }
  // Followed subjects first, then those looking for themselves, each in the given order.
  std::vector<int> order;
  for (int pass = 0; pass < 2; ++pass) {
    for (int k = 0; k < n; ++k) {
      if (labeled_[k] == (pass == 0)) order.push_back(k);
    }
  }
  // A subject's images: those it measured its markers from, and every other image within the
  // gate of where a measured marker projects (a view it dropped as partly hidden or off is
  // still its marker's image, not a point for the next subject to triangulate).
  // A camera out of calibration would put its points where no marker is: none is used.
  const bool drop = watch_ && !watch_->all_trusted();
  const ObservationFrame trusted = drop ? watch_->TrustedPoints(frame) : ObservationFrame{};
  const ObservationFrame& used = drop ? trusted : frame;
  const PreparedFrame prepared(trackers_[0].rig(), used);  // undistorted once for every subject
  PreparedFrame images = prepared;
  std::vector<RayView> taken;
  std::vector<int> near;
  for (int k : order) {
    out.subjects[k] = trackers_[k].Track(used, taken, &prepared);
    labeled_[k] = out.subjects[k].labeled;
    for (const TrackedMarker& m : out.subjects[k].markers) {
      if (m.state != MarkerState::kMeasured) continue;
      for (const RayView& v : m.views) {
        taken.push_back(v);
        images.set_used(v.camera, v.point);
      }
      for (int c = 0; c < images.num_cameras(); ++c) {
        const auto ideal = images.ProjectIdeal(c, m.position);
        if (!ideal) continue;
        near.clear();
        images.Near(c, *ideal, gate_px_, &near);
        for (int p : near) {
          taken.push_back({c, p});
          images.set_used(c, p);
        }
      }
    }
  }
  left_.emplace(images);  // before the points are found: the bodies are measured from their images
  out.all = AllSubjects(out.subjects, FindPoints(&images, correspondence_));
  if (watch_) WatchCameras(frame, out);
  return out;
}

void SubjectsTracker::WatchCameras(const ObservationFrame& frame, const SubjectsFrame& tracked) {
  std::vector<WatchedMarker> well;
  for (const TrackedMarker& tm : tracked.all.markers) {
    if (tm.state == MarkerState::kMeasured)
      well.push_back({tm.position, tm.cameras, tm.residual_px});
  }
  if (!watch_->Observe(frame, well)) return;
  for (MarkerTracker& t : trackers_) t.UseCalibration(watch_->rig());
}

std::vector<BodyPose> TrackBodiesBeside(RigidBodyTracker* bodies, const SubjectsTracker& subjects,
                                        const ObservationFrame& frame,
                                        const SubjectsFrame& tracked) {
  const PreparedFrame* left = subjects.left_images();
  // One subject: its tracker's own images, without those of a camera out of calibration (the
  // frame copied only then).
  if (!left) {
    const MarkerTracker& one = subjects.subject(0);
    if (one.trusts_every_camera())
      return TrackBesideSubject(bodies, subjects.rig(), frame, tracked.all);
    return TrackBesideSubject(bodies, subjects.rig(), one.TrustedPoints(frame), tracked.all);
  }
  return TrackBesideSubject(bodies, *left, tracked.all);
}

const std::vector<CameraWatchState>& SubjectsTracker::camera_states() const {
  return watch_ ? watch_->states() : trackers_[0].camera_states();
}

TrackedFrame AllSubjects(const std::vector<TrackedFrame>& subjects,
                         const std::vector<Point3D>& unlabeled) {
  TrackedFrame all;
  if (subjects.empty()) return all;
  all.frame_id = subjects[0].frame_id;
  for (const TrackedFrame& s : subjects) {
    all.labeled = all.labeled || s.labeled;
    all.markers.insert(all.markers.end(), s.markers.begin(), s.markers.end());
  }
  all.unlabeled = unlabeled;
  return all;
}

}  // namespace mocap::recon
