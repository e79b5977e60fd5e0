#pragma once
// The marker tracker's rules: the constants its stages apply, each with why it has its value,
// and the small view helpers the stage files share. Internal to the tracker: only
// recon/marker_tracker.cc and the recon/tracker_*.cc stage files include it.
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
// Two cluster labels are exchanged back when their distances misfit by more than this (RSS).
inline constexpr double kSwapMisfitM = 0.01;
// A marker whose steady distances misfit by this many spreads (root of the summed squares) may
// have swapped labels with another across segments.
inline constexpr double kSwapSigmas = 6.0;
// A lost marker's re-acquisition gate grows this fast with the gap, up to the maximum.
inline constexpr double kReacquireGrowthMps = 0.5;
inline constexpr double kReacquireGateMaxM = 0.15;
// A marker with no fill (lost before anything was learned of it) is looked for where the three
// markers measured now that stood nearest it in the start pose, within this, carry its place
// then; not where those three stood nearly in a line (twice their triangle's area below this).
inline constexpr double kStartCarryReachM = 0.35;
inline constexpr double kStartCarryMinArea2M2 = 0.002;
// Missing markers are sought among the unlabeled points in any pose this often.
inline constexpr double kCompletionIntervalS = 0.02;
// Measurements are weighed against the prediction once the noise has been learned from this
// many 3+-view measurements (each learned with weight kNoiseLearnRate, an exponential average).
inline constexpr int kMinNoiseSamples = 200;
inline constexpr double kNoiseLearnRate = 0.01;
// Once the image noise is learned, a marker's worst whole view among 3+ is dropped while it is
// off by more than this many sigmas of it (a disk 5-20 % hidden keeps its roundness and most of
// its light, yet its centre is off by 0.05-0.3 px: 10-40 sigma of the twin's detector).
inline constexpr double kViewOutlierSigmas = 5.0;
// The fill's relative velocity: measured over this many frames before a gap, followed this long.
inline constexpr int kRelativeVelocityFrames = 4;
inline constexpr double kRelativeMotionHorizonS = 0.1;
// A gap's reference is the last measurement from whole images if it is this recent.
inline constexpr int64_t kMaxGoodLagFrames = 4;
// A donor whose distance to the hidden marker varied less than this (1 sigma) moves with it
// (carries it rigidly); up to kLooseSpreadM it still says, by its weight, how far away it is.
inline constexpr double kSteadySpreadM = 0.0015;
inline constexpr double kLooseSpreadM = 0.010;
// Ranking donors: a metre of distance counts as this much spread.
inline constexpr double kNearnessPerM = 0.005;
// Loose donors join a fill as its gap begins, fully kLooseRampS later.
inline constexpr double kLooseRampS = 0.2;
// A camera's ray joins a fill only when it passes this near what the donors say.
inline constexpr double kRayGateM = 0.015;
// How far off a whole image's ray may pass, and a partly hidden one's (its centre off by up to
// a pixel): at the volume's far side.
inline constexpr double kWholeRaySigmaM = 0.0005;
inline constexpr double kPartialRaySigmaM = 0.005;
// So a partly hidden view weighs this much beside a whole one where both place a marker.
inline constexpr double kPartialViewWeight =
    (kWholeRaySigmaM / kPartialRaySigmaM) * (kWholeRaySigmaM / kPartialRaySigmaM);
// How far off a marker measured from a partly hidden image is taken to be, as a fill's donor.
inline constexpr double kPartialDonorSigmaM = 0.001;
// A marker lost this long may have a fill drifted off its images: it is sought among
// two-view points as one not seen since the labels came back is, and a loose pair away from
// its prediction is judged by its partners alone.
inline constexpr double kTwoViewSearchAfterS = 0.05;
// A marker measured from two views, one not whole, is pulled towards where they and the
// prediction put it with this weight (1 / (30 mm)^2) beside its steady partners' distances.
inline constexpr double kLoosePairPull = 1e3;
// Loose markers that are each other's partners are placed in turn this many times.
inline constexpr int kPinSweeps = 4;
// Pivot fits: every this many frames of the window; ridge pull towards the cluster, per frame.
inline constexpr int kPivotStride = 3;
inline constexpr double kPivotRidge = 1e-4;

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
// and not known too dim for a whole marker's (MarkerTracker::JudgeLight).
inline bool IsWhole(const PreparedFrame& frame, const RayView& view, double min_roundness) {
  return frame.roundness(view.camera, view.point) >= min_roundness &&
         !frame.partly_hidden(view.camera, view.point);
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
inline Line RayLine(const PreparedFrame& frame, const RayView& rv, double min_roundness) {
  const RigCamera& rc = frame.rig().cameras[rv.camera];
  const Camera& k = rc.intrinsics;
  const Eigen::Vector2d& q = frame.ideal(rv.camera, rv.point);
  const Eigen::Vector3d d_cam = NormalizedFromIdeal(k, q).homogeneous();
  const double sigma = IsWhole(frame, rv, min_roundness) ? kWholeRaySigmaM : kPartialRaySigmaM;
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
