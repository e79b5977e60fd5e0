// The tracker's re-acquisition: lost markers found again among the frame's unlabeled points and
// among two-view pairs that keep every learned steady distance.

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "core/error.h"
#include "core/rigid3.h"
#include "core/sphere_fit.h"
#include "recon/assignment.h"
#include "recon/marker_tracker.h"
#include "recon/place_fit.h"
#include "recon/tracker_rules.h"

namespace mocap::recon {

namespace {

// Every unused image of `frame` whose ray passes further than `radius` from `centre` (or
// points away from it), marked used and returned.
std::vector<RayView> HideImagesAwayFrom(PreparedFrame* frame, const Eigen::Vector3d& centre,
                                        double radius) {
  std::vector<RayView> hidden;
  for (int c = 0; c < frame->num_cameras(); ++c) {
    const Eigen::Matrix<double, 3, 4>& rt = frame->cam_from_world(c);
    const Eigen::Vector3d p = rt.leftCols<3>() * centre + rt.col(3);  // in the camera's frame
    if (p.norm() <= radius) continue;  // the camera is inside the region: every ray may reach it
    const Camera& k = frame->rig().cameras[c].intrinsics;
    for (int i = 0; i < frame->num_points(c); ++i) {
      if (frame->used(c, i)) continue;
      const Eigen::Vector2d& u = frame->ideal(c, i);
      const Eigen::Vector3d d =
          Eigen::Vector3d((u.x() - k.cx()) / k.fx(), (u.y() - k.cy()) / k.fy(), 1).normalized();
      const double along = p.dot(d);
      if (along > 0 && (p - along * d).norm() <= radius) continue;
      frame->set_used(c, i);
      hidden.push_back({c, i});
    }
  }
  return hidden;
}

}  // namespace

void MarkerTracker::ReacquireFromPoints(PreparedFrame* frame, FollowState* s, TrackedFrame* out) {
  // Points from what is left; lost markers take the nearest within a gate of their guess.
  // Beside other subjects, only near this one: their images are theirs to use, and matching
  // them all costs each subject the whole volume's correspondence search.
  std::vector<RayView> hidden;
  if (options_.new_points_within_m > 0) {
    // Beside others the points no one takes are found once, from what all left: with none of
    // its markers lost, there is nothing to look for here.
    if (std::all_of(s->measured.begin(), s->measured.end(), [](bool m) { return m; })) return;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& p : s->predicted)
      centre += p / static_cast<double>(s->predicted.size());
    double radius = 0;
    for (const Eigen::Vector3d& p : s->predicted) radius = std::max(radius, (p - centre).norm());
    hidden = HideImagesAwayFrom(frame, centre, radius + options_.new_points_within_m);
  }
  const std::vector<Point3D> points = FindPoints(frame, options_.correspondence);
  for (const RayView& v : hidden) frame->set_used(v.camera, v.point, false);
  std::vector<int> lost;
  std::vector<Eigen::Vector3d> guess;
  for (int m = 0; m < num_markers(); ++m) {
    if (s->measured[m]) continue;
    PrepareGap(m);
    lost.push_back(m);
    std::optional<Eigen::Vector3d> place;
    if (const std::optional<FillPlace> filled = KeptFill(m, *frame, s, out->markers))
      place = filled->position;
    if (!place) place = CarriedFromStartPose(m, s->measured, out->markers);
    guess.push_back(place.value_or(last_[m].position));
  }
  std::vector<bool> taken(points.size(), false);
  if (!lost.empty() && !points.empty()) {
    Eigen::MatrixXd cost(lost.size(), points.size());
    for (size_t r = 0; r < lost.size(); ++r) {
      // The longer a marker has been out of sight, the less sure its fill: the gate widens.
      const double age_s =
          last_measured_[lost[r]] < 0 ? 0 : (frames_ - last_measured_[lost[r]]) / options_.fps;
      const double gate =
          std::min(options_.reacquire_gate_m + options_.tuning.reacquire_growth_mps * age_s,
                   options_.tuning.reacquire_gate_max_m);
      for (size_t i = 0; i < points.size(); ++i) {
        const double d2 = (points[i].position - guess[r]).squaredNorm();
        // Where its fill has drifted, the nearest point can be another marker's: a point that
        // breaks a learned steady distance to a marker measured now is not this one.
        const bool fits = d2 <= gate * gate && SteadyDistancesKept(lost[r], points[i].position,
                                                                   s->measured, out->markers) >= 0;
        cost(r, i) = fits ? d2 : kForbidden;
      }
    }
    const std::vector<int> assigned = AssignGroup(cost);
    for (size_t r = 0; r < lost.size(); ++r) {
      if (assigned[r] < 0) continue;
      const Point3D p = ByWholeViews(*frame, points[assigned[r]]);
      MeasureAs(p, &out->markers[lost[r]]);
      s->measured[lost[r]] = true;
      ++s->fill_inputs;  // a marker measured: the fills so far are computed again
      taken[assigned[r]] = true;
      good_now_[lost[r]] = AllWhole(*frame, p.views, options_.min_roundness);
    }
  }
  for (size_t i = 0; i < points.size(); ++i) {
    if (!taken[i]) out->unlabeled.push_back(points[i]);
  }
}

std::optional<Eigen::Vector3d> MarkerTracker::CarriedFromStartPose(
    int m, const std::vector<bool>& measured, const std::vector<TrackedMarker>& markers) const {
  // Only for a marker lost before the fill could learn what carries it: soon after the start
  // pose, the labels not taken again since (the start pose's places are stale by then).
  if (start_place_.empty() || relabeled_at_ > start_labeled_at_ ||
      last_measured_[m] > start_labeled_at_ + options_.fill_window_s * options_.fps) {
    return std::nullopt;
  }
  // The markers measured now that stood nearest it then, within a segment's reach.
  std::vector<std::pair<double, int>> near;
  for (int q = 0; q < num_markers(); ++q) {
    const double d = (start_place_[q] - start_place_[m]).norm();
    if (q != m && measured[q] && d <= options_.tuning.start_carry_reach_m) near.push_back({d, q});
  }
  if (near.size() < 3) return std::nullopt;
  std::partial_sort(near.begin(), near.begin() + 3, near.end());
  Eigen::Matrix3Xd then(3, 3), now(3, 3);
  for (int k = 0; k < 3; ++k) {
    then.col(k) = start_place_[near[k].second];
    now.col(k) = markers[near[k].second].position;
  }
  // Three in a line leave it free to turn about them.
  const Eigen::Vector3d a = then.col(1) - then.col(0), b = then.col(2) - then.col(0);
  if (a.cross(b).norm() < options_.tuning.start_carry_min_area2_m2) return std::nullopt;
  const Eigen::Matrix4d moved = RigidFit(then, now);
  return moved.topLeftCorner<3, 3>() * start_place_[m] + moved.topRightCorner<3, 1>();
}

bool MarkerTracker::FillMayHaveDrifted(int m) const {
  return frames_ - last_measured_[m] > options_.tuning.two_view_search_after_s * options_.fps;
}

void MarkerTracker::ReacquireFromTwoViews(PreparedFrame* frame, FollowState* s, TrackedFrame* out) {
  const int n = num_markers();
  if (!shape_ || steady_partners_.num_markers() != n) return;
  std::vector<int> sought;
  for (int m = 0; m < n; ++m) {
    if (!s->measured[m] && (last_measured_[m] < relabeled_at_ || FillMayHaveDrifted(m)))
      sought.push_back(m);
  }
  if (sought.empty()) return;
  CorrespondenceOptions pair_options = options_.correspondence;
  pair_options.min_cameras = 2;
  const std::vector<Point3D> points = FindPoints(frame, pair_options);
  if (points.empty()) return;
  // The clusters measured whole now, fitted: their pivots' centres.
  const SubjectShape& shape = *shape_;
  std::vector<std::optional<Eigen::Matrix4d>> cluster_pose(shape.clusters.size());
  for (size_t c = 0; c < shape.clusters.size(); ++c) {
    const SubjectShape::Cluster& cl = shape.clusters[c];
    bool all = true;
    for (int k : cl.markers) all = all && s->measured[k];
    if (!all) continue;
    Eigen::Matrix3Xd from(3, cl.markers.size()), to(3, cl.markers.size());
    for (size_t k = 0; k < cl.markers.size(); ++k) {
      from.col(k) = cl.shape[k];
      to.col(k) = out->markers[cl.markers[k]].position;
    }
    cluster_pose[c] = RigidFit(from, to);
  }
  auto pivot_centre = [&](const SubjectShape::Pivot& pv) -> std::optional<Eigen::Vector3d> {
    if (!cluster_pose[pv.cluster]) return std::nullopt;
    const Eigen::Matrix4d& t = *cluster_pose[pv.cluster];
    return Eigen::Vector3d(t.topLeftCorner<3, 3>() * pv.centre + t.topRightCorner<3, 1>());
  };
  // How many learned distances point x keeps as marker m (steady partners measured now, pivots
  // of clusters measured whole); -1 where one is broken.
  auto held = [&](int m, const Eigen::Vector3d& x) {
    int count = SteadyDistancesKept(m, x, s->measured, out->markers);
    if (count < 0) return -1;
    for (const SubjectShape::Pivot& pv : shape.pivots) {
      if (pv.marker != m) continue;
      const std::optional<Eigen::Vector3d> centre = pivot_centre(pv);
      if (!centre) continue;
      if (!DistanceHolds((*centre - x).norm(), pv.radius, pv.rms)) return -1;
      ++count;
    }
    return count;
  };
  // A marker held by two distances or more at exactly one point, which no other marker not
  // measured would take (twins: the two wrist markers are as far from the elbow's).
  // Points on a measured marker are its images met by chance.
  std::vector<bool> free(points.size(), true);
  for (size_t i = 0; i < points.size(); ++i) {
    for (int k = 0; k < n && free[i]; ++k) {
      free[i] = !s->measured[k] ||
                (out->markers[k].position - points[i].position).norm() >= options_.min_separation_m;
    }
  }
  std::vector<int> only(n, -1), fits(n, 0), takers(points.size(), 0);
  for (int m = 0; m < n; ++m) {
    if (s->measured[m]) continue;
    for (size_t i = 0; i < points.size(); ++i) {
      if (!free[i] || held(m, points[i].position) < 2) continue;
      only[m] = static_cast<int>(i);
      ++fits[m];
      ++takers[i];
    }
  }
  for (int m : sought) {
    if (fits[m] != 1 || takers[only[m]] != 1) continue;
    MeasureAs(points[only[m]], &out->markers[m]);
    s->measured[m] = true;
    ++s->fill_inputs;  // as in ReacquireFromPoints
    velocity_[m].setZero();
  }
}

}  // namespace mocap::recon
