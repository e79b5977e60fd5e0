#pragma once
// The marker tracker's rules: the small view helpers its stage files share (the numbers they
// apply are TrackerOptions' and its TrackerTuning's, recon/tracker_tuning.h). Internal to the
// tracker: only recon/marker_tracker.cc and the recon/tracker_*.cc stage files include it.
//
// The stages (all members of MarkerTracker, recon/marker_tracker.h, one file each):
//  - marker_tracker.cc: construction, the frame (Track, Label, Follow), history, completion;
//  - tracker_views.cc: association of images to predicted markers and measurement from views;
//  - tracker_loose_pairs.cc: markers seen as a loose pair, pinned by their steady partners;
//  - tracker_reacquisition.cc: lost markers found again among points and two-view pairs;
//  - tracker_gap_filling.cc: hidden markers filled from donors, pivots and rays;
//  - tracker_swaps.cc: labels swapped within a cluster or across segments, undone.

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <vector>

#include "recon/assignment.h"
#include "recon/marker_tracker.h"
#include "recon/place_fit.h"

namespace mocap::recon {

// The assignment cost of a pairing that must not be made.
inline constexpr double kForbidden = 1e30;
// The marker is measured as `point`: its place, residuals and the cameras of its views.
inline void MeasureAs(const Point3D& point, TrackedMarker* tm) {
  tm->position = point.position;
  tm->state = MarkerState::kMeasured;
  tm->residual_mm = point.residual_mm;
  tm->residual_px = point.residual_px;
  tm->cameras.clear();
  for (const RayView& v : point.views) tm->cameras.push_back(v.camera);
  tm->views = point.views;
}
// An image is whole (not partly hidden, not touching another marker's) when it is this round
// and not known too dim or too bright for a whole marker's (MarkerTracker::JudgeLight).
inline bool IsWhole(const PreparedFrame& frame, const RayView& view, double min_roundness) {
  return frame.roundness(view.camera, view.point) >= min_roundness &&
         !frame.not_whole_by_light(view.camera, view.point);
}
// How far (ideal px) a view's image lies from x's projection.
inline double ViewErrorPx(const PreparedFrame& frame, const RayView& view,
                          const Eigen::Vector3d& x) {
  return (*frame.ProjectIdeal(view.camera, x) - frame.ideal(view.camera, view.point)).norm();
}
inline bool AllWhole(const PreparedFrame& frame, const std::vector<RayView>& views,
                     double min_roundness) {
  return std::all_of(views.begin(), views.end(),
                     [&](const RayView& v) { return IsWhole(frame, v, min_roundness); });
}

// A camera's ray through one of its image points. A whole image's ray is good to half a
// millimetre at the volume's far side; a partly hidden one's centre is off by up to a pixel
// (5 mm there), and pulls that much less.
inline Line RayLine(const PreparedFrame& frame, const RayView& rv, const TrackerOptions& options) {
  const RigCamera& rc = frame.rig().cameras[rv.camera];
  const Camera& k = rc.intrinsics;
  const Eigen::Vector2d& q = frame.ideal(rv.camera, rv.point);
  const Eigen::Vector3d d_cam = NormalizedFromIdeal(k, q).homogeneous();
  const double sigma = IsWhole(frame, rv, options.min_roundness)
                           ? options.tuning.whole_ray_sigma_m
                           : options.tuning.partial_ray_sigma_m;
  const Eigen::Matrix3d world_from_cam = frame.cam_from_world(rv.camera).leftCols<3>().transpose();
  return {rc.CenterInWorld(), (world_from_cam * d_cam).normalized(), 1.0 / (sigma * sigma)};
}
// How many of `partners` are measured otherwise than as a loose pair.
inline int Anchors(const std::vector<SteadyPartners::Partner>& partners,
                   const std::vector<std::vector<RayView>>& loose_pair) {
  return static_cast<int>(std::count_if(
      partners.begin(), partners.end(),
      [&](const SteadyPartners::Partner& pa) { return loose_pair[pa.marker].empty(); }));
}

// Assigns `pts` (sorted) to `group` by `cost` (group x pts): each marker at most one point,
// each point at most one marker, whichever side is smaller decides. -1: none.
inline std::vector<int> AssignGroup(const Eigen::MatrixXd& cost) {
  if (cost.rows() <= cost.cols()) return SolveAssignment(cost, kForbidden);
  std::vector<int> assigned(cost.rows(), -1);
  const std::vector<int> by_point = SolveAssignment(cost.transpose(), kForbidden);
  for (size_t col = 0; col < by_point.size(); ++col) {
    if (by_point[col] >= 0) assigned[by_point[col]] = static_cast<int>(col);
  }
  return assigned;
}

}  // namespace mocap::recon
