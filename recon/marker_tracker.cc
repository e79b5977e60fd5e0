#include "recon/marker_tracker.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "core/error.h"
#include "core/rigid3.h"
#include "core/sphere_fit.h"
#include "recon/assignment.h"
#include "recon/place_fit.h"
#include "recon/tracker_rules.h"

namespace mocap::recon {

namespace {

// Whether two calibrations place every camera alike (a re-aimed camera's differs).
bool SamePoses(const Rig& a, const Rig& b) {
  if (a.cameras.size() != b.cameras.size()) return false;
  for (size_t c = 0; c < a.cameras.size(); ++c) {
    const Rigid3d& pa = a.cameras[c].cam_from_world;
    const Rigid3d& pb = b.cameras[c].cam_from_world;
    if (pa.translation != pb.translation || pa.rotation.coeffs() != pb.rotation.coeffs())
      return false;
  }
  return true;
}

}  // namespace

MarkerTracker::MarkerTracker(const Rig& rig, const MarkerSet& markers,
                             std::vector<Eigen::Vector3d> tpose_template,
                             const TrackerOptions& options)
    : rig_(rig),
      light_(static_cast<int>(rig.cameras.size())),
      markers_(markers),
      template_(std::move(tpose_template)),
      options_(options),
      learner_(markers),
      pair_distances_(markers.size()) {
  const std::string problem = options.Validate();
  if (!problem.empty()) throw InputError("tracker: " + problem);
  if (static_cast<int>(template_.size()) != markers_.size()) {
    throw InputError("tracker: the start-pose template has " + std::to_string(template_.size()) +
                     " markers, the marker set " + std::to_string(markers_.size()));
  }
  last_.resize(template_.size());
  velocity_.assign(template_.size(), Eigen::Vector3d::Zero());
  std::map<std::string, std::vector<int>> by_body;
  for (int m = 0; m < markers_.size(); ++m) by_body[markers_.markers[m].body].push_back(m);
  cluster_of_.assign(template_.size(), -1);
  for (const auto& [body, members] : by_body) {
    if (members.size() < 3) continue;
    for (int m : members) cluster_of_[m] = static_cast<int>(clusters_.size());
    clusters_.push_back(members);
  }
  last_measured_.assign(template_.size(), -1);
  last_good_.assign(template_.size(), -1);
  good_now_.assign(template_.size(), 0);
  gaps_.resize(template_.size());
  if (options_.watch_cameras) watch_.emplace(rig_, options_.camera_watch);
}

const std::vector<CameraWatchState>& MarkerTracker::camera_states() const {
  static const std::vector<CameraWatchState> kNone;
  return watch_ ? watch_->states() : kNone;
}

ObservationFrame MarkerTracker::TrustedPoints(const ObservationFrame& frame) const {
  return trusts_every_camera() ? frame : watch_->TrustedPoints(frame);
}

bool MarkerTracker::trusts_every_camera() const { return !watch_ || watch_->all_trusted(); }

void MarkerTracker::UseCalibration(const Rig& rig) {
  MOCAP_CHECK(rig.cameras.size() == rig_.cameras.size());
  rig_ = rig;
}

void MarkerTracker::WatchCameras(const ObservationFrame& frame, const TrackedFrame& out) {
  std::vector<WatchedMarker> well;
  for (const TrackedMarker& tm : out.markers) {
    if (tm.state == MarkerState::kMeasured)
      well.push_back({tm.position, tm.cameras, tm.residual_px});
  }
  if (watch_->Observe(frame, well)) rig_ = watch_->rig();
}

TrackedFrame MarkerTracker::Track(const ObservationFrame& frame, const std::vector<RayView>& taken,
                                  const PreparedFrame* shared) {
  // Frame ids the source skipped (sets lost on the way) pass as time, so that predictions,
  // velocities and gaps keep the rig's clock; a pause longer than a blackout drops the labels.
  if (last_frame_id_ >= 0 && frame.frame_id > last_frame_id_ + 1 && labeled_) {
    const int64_t skipped = frame.frame_id - last_frame_id_ - 1;
    if (skipped / options_.fps >= options_.relabel_after_s) {
      labeled_ = false;
    } else {
      PassSkippedFrames(skipped);
    }
  }
  last_frame_id_ = frame.frame_id;
  // A camera out of calibration would put its points where no marker is: none of them is used.
  const bool drop = !trusts_every_camera();
  ObservationFrame trusted;
  if (drop) trusted = watch_->TrustedPoints(frame);
  PreparedFrame prepared = shared && !drop && SamePoses(shared->rig(), rig_)
                               ? *shared
                               : PreparedFrame(rig_, drop ? trusted : frame);
  for (const RayView& v : taken) {
    if (v.camera < prepared.num_cameras() && v.point < prepared.num_points(v.camera))
      prepared.set_used(v.camera, v.point);
  }
  off_segment_.clear();
  TrackedFrame out;
  out.frame_id = frame.frame_id;
  out.markers.resize(template_.size());
  if (!labeled_) {
    Label(&prepared, &out);
    if (labeled_) LearnClusterDistances(out.markers);
  } else {
    Follow(&prepared, &out);
    UndoClusterSwaps(clusters_, cluster_distance_, options_.tuning.swap_misfit_m, &out.markers);
    steady_swaps_ += UndoSteadySwaps(steady_partners_, options_.any_pose.noise_floor_m,
                                     options_.tuning.swap_sigmas, &out.markers);
  }
  if (labeled_) Complete(&out);
  out.labeled = labeled_;
  Remember(out);
  if (watch_) WatchCameras(frame, out);
  ReportOnlyFillsOnTheirSegment(&out);
  return out;
}

void MarkerTracker::ReportOnlyFillsOnTheirSegment(TrackedFrame* out) const {
  // Followed, they are where the tracker looks for their markers next; reported, no body would
  // stand behind them (carried on at its velocity, one ran metres off its donors). Missing, each
  // keeps the fill's place (not its last measured one, as other missing markers): that is where
  // its images are looked for.
  for (int m : off_segment_) {
    if (out->markers[m].state == MarkerState::kFilled)
      out->markers[m].state = MarkerState::kMissing;
  }
}

void MarkerTracker::PassSkippedFrames(int64_t count) {
  const double dt = 1.0 / options_.fps;
  for (int64_t k = 0; k < count; ++k) {
    History h;
    h.measured.assign(num_markers(), 0);  // nothing was seen: the fills' statistics skip it
    for (int m = 0; m < num_markers(); ++m) {
      last_[m].position += velocity_[m] * dt;
      h.position.push_back(last_[m].position);
    }
    history_.push_back(std::move(h));
    ++frames_;
  }
  while (history_.size() > HistoryFrames()) history_.pop_front();
}

size_t MarkerTracker::HistoryFrames() const {
  return static_cast<size_t>((options_.fill_window_s + options_.max_fill_s) * options_.fps) + 2;
}

void MarkerTracker::StartFrom(const std::vector<Eigen::Vector3d>& positions) {
  if (static_cast<int>(positions.size()) != num_markers()) {
    throw InputError("tracker: " + std::to_string(positions.size()) + " start positions for " +
                     std::to_string(num_markers()) + " markers");
  }
  TrackedFrame start;
  start.labeled = true;
  start.markers.resize(positions.size());
  for (size_t m = 0; m < positions.size(); ++m) {
    start.markers[m].position = positions[m];
    start.markers[m].state = MarkerState::kMeasured;
    good_now_[m] = 1;
  }
  labeled_ = true;
  blackout_frames_ = 0;
  LearnClusterDistances(start.markers);
  Remember(start);
}

void MarkerTracker::LearnClusterDistances(const std::vector<TrackedMarker>& markers) {
  cluster_distance_ = Eigen::MatrixXd::Constant(num_markers(), num_markers(), -1.0);
  for (const std::vector<int>& cl : clusters_) {
    for (int i : cl) {
      for (int k : cl) {
        if (i != k && markers[i].state == MarkerState::kMeasured &&
            markers[k].state == MarkerState::kMeasured) {
          cluster_distance_(i, k) = (markers[i].position - markers[k].position).norm();
        }
      }
    }
  }
}

void MarkerTracker::Label(PreparedFrame* frame, TrackedFrame* out) {
  std::vector<Point3D> points = FindPoints(frame, options_.correspondence);
  std::vector<Eigen::Vector3d> xyz;
  for (const Point3D& p : points) xyz.push_back(p.position);
  // A subject tracked before (labels dropped after a blackout) is labeled in any pose from
  // what was learned of it; otherwise it must stand in the start pose.
  if (const SubjectShape* shape = Shape()) {
    const auto any = LabelAnyPose(xyz, *shape, options_.any_pose);
    if (any) {
      labeled_ = true;
      relabeled_at_ = frames_;
      blackout_frames_ = 0;
      std::vector<bool> taken(points.size(), false);
      for (int m = 0; m < num_markers(); ++m) {
        TrackedMarker& tm = out->markers[m];
        const int p = any->point_of_marker[m];
        velocity_[m].setZero();
        if (p < 0) {
          tm.position = last_[m].position;  // missing: Complete labels it when it is found
          continue;
        }
        MeasureAs(ByWholeViews(*frame, points[p]), &tm);
        good_now_[m] = 1;
        taken[p] = true;
      }
      for (size_t i = 0; i < points.size(); ++i) {
        if (!taken[i]) out->unlabeled.push_back(points[i]);
      }
      return;
    }
  }
  // The start pose is looked for at the subject's mark where it has one (several subjects in
  // the volume), else among all points: `candidate[i]` is the point the labeler's i-th is.
  std::vector<int> candidate;
  xyz.clear();
  auto consider = [&](size_t first) {
    for (size_t i = first; i < points.size(); ++i) {
      if (options_.start_mark_m && (points[i].position.head<2>() - *options_.start_mark_m).norm() >
                                       options_.start_mark_radius_m)
        continue;
      candidate.push_back(static_cast<int>(i));
      xyz.push_back(points[i].position);
    }
  };
  consider(0);
  auto match = LabelFromTPose(xyz, template_, options_.tpose);
  const size_t seen_by_three = points.size();
  if (!match && options_.correspondence.min_cameras > 2) {
    // Too few markers in sight of three cameras (four or five cameras: the body hides many from
    // the third): the points two cameras see are added, the template's fit to take them or not.
    // Unlabeled, two-camera points are not reported: most are where two rays merely cross.
    CorrespondenceOptions pairs = options_.correspondence;
    pairs.min_cameras = 2;
    for (Point3D& p : FindPoints(frame, pairs)) points.push_back(std::move(p));
    consider(seen_by_three);
    match = LabelFromTPose(xyz, template_, options_.tpose);
    if (!match) points.resize(seen_by_three);
  }
  if (match) {
    for (int& p : match->point_of_marker) p = p < 0 ? -1 : candidate[p];
  }
  if (!match) {
    out->unlabeled = std::move(points);
    return;
  }
  labeled_ = true;
  blackout_frames_ = 0;
  // Where the unmatched markers should be: the fitted template, for re-acquisition.
  Eigen::Matrix3Xd src(3, match->matched), dst(3, match->matched);
  int k = 0;
  std::vector<bool> taken(points.size(), false);
  for (int m = 0; m < num_markers(); ++m) {
    const int p = match->point_of_marker[m];
    if (p < 0) continue;
    src.col(k) = template_[m];
    dst.col(k) = points[p].position;
    ++k;
    taken[p] = true;
  }
  const Eigen::Matrix4d sim = Eigen::umeyama(src, dst, true);
  start_place_.assign(num_markers(), Eigen::Vector3d::Zero());
  start_labeled_at_ = frames_;
  for (int m = 0; m < num_markers(); ++m) {
    TrackedMarker& tm = out->markers[m];
    const int p = match->point_of_marker[m];
    if (p >= 0) {
      MeasureAs(ByWholeViews(*frame, points[p]), &tm);
      good_now_[m] = 1;
    } else {
      tm.position = sim.topLeftCorner<3, 3>() * template_[m] + sim.topRightCorner<3, 1>();
    }
    velocity_[m].setZero();
    start_place_[m] = tm.position;
  }
  for (size_t i = 0; i < seen_by_three; ++i) {
    if (!taken[i]) out->unlabeled.push_back(points[i]);
  }
}

void MarkerTracker::Follow(PreparedFrame* frame, TrackedFrame* out) {
  const int n = num_markers();
  FollowState s;
  s.predicted.resize(n);
  // A missing marker still has a last place (or, never seen, where the start-pose fit put it):
  // it is looked for there, as a filled one is.
  const double dt = 1.0 / options_.fps;
  for (int m = 0; m < n; ++m) s.predicted[m] = last_[m].position + velocity_[m] * dt;
  s.views.resize(n);
  for (int c = 0; c < frame->num_cameras(); ++c) AssociateViews(*frame, c, &s);
  s.measured.assign(n, false);
  s.loose_pair.resize(n);
  s.slivers.assign(n, std::nullopt);
  s.fill.assign(n, std::nullopt);
  s.fill_at.assign(n, -1);
  MeasureFromViews(frame, &s, out);
  WeighSliversAgainstFills(*frame, &s, out);
  PinLoosePairs(*frame, s.loose_pair, s.measured, &out->markers);
  // Pinned loose pairs may have moved: the fills so far (the slivers') are computed again.
  if (std::any_of(s.loose_pair.begin(), s.loose_pair.end(),
                  [](const std::vector<RayView>& v) { return !v.empty(); }))
    ++s.fill_inputs;
  ReacquireFromPoints(frame, &s, out);
  ReacquireFromTwoViews(frame, &s, out);
  FillLost(*frame, &s, out);
}

void MarkerTracker::Remember(const TrackedFrame& out) {
  const double dt = 1.0 / options_.fps;
  History h;
  h.position.resize(num_markers());
  h.measured.resize(num_markers());
  for (int m = 0; m < num_markers(); ++m) {
    const TrackedMarker& now = out.markers[m];
    const TrackedMarker& before = last_[m];
    if (now.state != MarkerState::kMissing && before.state != MarkerState::kMissing &&
        frames_ > 0) {
      // One bad measurement must not throw the next prediction off: the change of velocity is
      // limited to what a body can do in a frame.
      const Eigen::Vector3d v = (now.position - before.position) / dt;
      Eigen::Vector3d change = v - velocity_[m];
      const double limit = options_.max_acceleration * dt;
      if (change.norm() > limit) change *= limit / change.norm();
      velocity_[m] += change;
    } else {
      velocity_[m].setZero();
    }
    h.position[m] = now.position;
    h.measured[m] = now.state == MarkerState::kMeasured;
    if (h.measured[m]) last_measured_[m] = frames_;
    if (h.measured[m] && good_now_[m]) last_good_[m] = frames_;
    good_now_[m] = 0;
  }
  // Learn the subject's geometry from well-measured frames (for re-acquisition in any pose).
  if (out.labeled && (frames_ - last_learned_) * dt >= options_.learn_every_s) {
    const int measured = static_cast<int>(std::count(h.measured.begin(), h.measured.end(), 1));
    if (measured * 5 >= num_markers() * 4) {
      learner_.Add(h.position, h.measured);
      last_learned_ = frames_;
      LearnPairDistances(h);
    }
  }
  last_ = out.markers;
  history_.push_back(std::move(h));
  while (history_.size() > HistoryFrames()) history_.pop_front();
  ++frames_;
}

void MarkerTracker::LearnPairDistances(const History& h) {
  pair_distances_.Add(h.position, h.measured);
  if (learner_.frames() < options_.min_learned_frames) return;
  // Pairs seen together in fewer than half the frames learned say too little.
  Eigen::MatrixXd mean, spread;
  pair_distances_.MeanAndSpread(0.5 * learner_.frames(), &mean, &spread);
  steady_partners_ = FindSteadyPartners(mean, spread, options_.any_pose.max_steady_spread_m);
}

const SubjectShape* MarkerTracker::Shape() {
  const int frames = learner_.frames();
  if (frames < options_.min_learned_frames) return nullptr;
  if (!shape_ || frames * 4 >= shape_frames_ * 5) {
    shape_ = learner_.Result();
    shape_frames_ = frames;
  }
  return &*shape_;
}

void MarkerTracker::Complete(TrackedFrame* out) {
  // Only where a marker is not measured and points went unlabeled; a few times a second is
  // enough (labeling costs about 0.4 ms). A filled marker counts: after re-acquisition its fill
  // comes from before the blackout.
  const double dt = 1.0 / options_.fps;
  if (out->unlabeled.empty() ||
      (frames_ - last_completion_) * dt < options_.tuning.completion_interval_s)
    return;
  const int n = num_markers();
  bool any_lost = false;
  for (const TrackedMarker& tm : out->markers)
    any_lost = any_lost || tm.state != MarkerState::kMeasured;
  if (!any_lost) return;
  const SubjectShape* shape = Shape();
  if (!shape) return;
  last_completion_ = frames_;
  // The measured markers first (point k is marker own[k]), then the unlabeled points.
  std::vector<Eigen::Vector3d> xyz;
  std::vector<int> own;
  for (int m = 0; m < n; ++m) {
    if (out->markers[m].state != MarkerState::kMeasured) continue;
    xyz.push_back(out->markers[m].position);
    own.push_back(m);
  }
  const int labeled_points = static_cast<int>(xyz.size());
  for (const Point3D& p : out->unlabeled) xyz.push_back(p.position);
  const auto match = LabelAnyPose(xyz, *shape, options_.any_pose);
  // A labeling in any pose counts only where every measured marker it names is named as the
  // tracker has it.
  std::vector<int> point_of_marker(n, -1);  // into out->unlabeled
  bool agrees = match.has_value();
  for (int m = 0; m < n && agrees; ++m) {
    const int p = match->point_of_marker[m];
    if (p < 0) continue;
    const bool tracked = out->markers[m].state == MarkerState::kMeasured;
    agrees = tracked == (p < labeled_points) && (!tracked || own[p] == m);
  }
  std::vector<bool> taken(out->unlabeled.size(), false);
  if (agrees) {
    for (int m = 0; m < n; ++m) {
      const int p = match->point_of_marker[m];
      if (p < labeled_points) continue;
      point_of_marker[m] = p - labeled_points;
      taken[p - labeled_points] = true;
    }
  }
  // What is left (a limb whose pivoted marker is hidden, ...), by elimination.
  std::vector<std::optional<Eigen::Vector3d>> known(n);
  for (int m = 0; m < n; ++m) {
    if (out->markers[m].state == MarkerState::kMeasured) known[m] = out->markers[m].position;
    if (point_of_marker[m] >= 0) known[m] = out->unlabeled[point_of_marker[m]].position;
  }
  std::vector<Eigen::Vector3d> free_points;
  std::vector<int> free_index;
  for (size_t i = 0; i < out->unlabeled.size(); ++i) {
    if (taken[i]) continue;
    free_points.push_back(out->unlabeled[i].position);
    free_index.push_back(static_cast<int>(i));
  }
  if (!free_points.empty()) {
    const std::vector<int> steady =
        LabelBySteadyDistances(known, free_points, *shape, options_.any_pose);
    for (int m = 0; m < n; ++m) {
      if (steady[m] < 0) continue;
      point_of_marker[m] = free_index[steady[m]];
      taken[point_of_marker[m]] = true;
    }
  }
  for (int m = 0; m < n; ++m) {
    if (point_of_marker[m] < 0) continue;
    MeasureAs(out->unlabeled[point_of_marker[m]], &out->markers[m]);
    velocity_[m].setZero();
    good_now_[m] = 1;
  }
  std::vector<Point3D> left;
  for (size_t i = 0; i < out->unlabeled.size(); ++i) {
    if (!taken[i]) left.push_back(std::move(out->unlabeled[i]));
  }
  out->unlabeled = std::move(left);
}

}  // namespace mocap::recon
