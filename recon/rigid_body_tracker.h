#pragma once
// Rigid bodies tracked frame by frame in 6 DOF among a frame's 3D points.
//
// Per frame:
//  1. A tracked body's markers are predicted at their velocity (its last poses placed from three
//     or more markers, over up to four frames) and measured from the frame's images within
//     `gate_px` of their predicted images (two cameras suffice; MeasureFromImages); without the
//     images, they take the frame's points within `gate_m` of their predicted places: one
//     minimum-cost assignment over every tracked body's markers, so that two bodies never share
//     a point.
//  2. The markers with points and, weighed a thousandth as much, the others where the
//     prediction puts them: a proper rigid fit. With two markers seen the turn about the line
//     through them is the prediction's (as it is where three seen lie nearly on a line); with
//     three or more, a marker whose point lies past the match tolerance after the fit is dropped
//     (the worst first) while three remain. Fewer than two: lost.
//  3. A lost body is looked for among the points no body took by its distance signature
//     (recon/rigid_body.h) from `markers_to_acquire` of its markers. A reading of the same
//     points that fits as well with its markers exchanged (a part of the layout that is
//     symmetric) leaves it lost, with the cause. Bodies of one layout are told apart by where
//     each was last seen (within `remember_s`): the pairing of readings and bodies nearest to
//     those places, when it beats every other by `continuity_margin_m`; else they are refused
//     (`kAmbiguous`) until continuity tells them.

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "core/rigid3.h"
#include "recon/correspondence.h"
#include "recon/marker_tracker.h"
#include "recon/rigid_body.h"

namespace mocap::recon {

enum class BodyState {
  kTracked,    // three or more markers fitted
  kPredicted,  // two markers and the prediction
  kLost,       // not placed this frame
  kAmbiguous,  // readings found but not told from another body's, or from its own exchanged
};

const char* BodyStateName(BodyState state);
// Whether a pose in this state places the body (world_from_body holds): tracked or predicted.
inline bool PlacesBody(BodyState state) {
  return state == BodyState::kTracked || state == BodyState::kPredicted;
}

struct BodyPose {
  BodyState state = BodyState::kLost;
  Rigid3d world_from_body;                          // valid unless lost or ambiguous
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();  // the pivot in the world
  double residual_mm = 0;  // RMS of the fitted markers' distance from their points
  int markers_seen = 0;
  std::vector<int> point_of_marker;  // the frame's point each marker took, -1 none
  std::vector<std::optional<Eigen::Vector3d>> marker_points;  // where each fitted marker was seen
  std::string reason;                                         // why a body is lost or ambiguous
};

class RigidBodyTracker {
 public:
  // Validates every definition (throws an InputError naming a body that cannot be tracked).
  RigidBodyTracker(std::vector<RigidBodyDefinition> bodies, RigidBodyOptions options);

  // One frame's points; one pose per body, in definition order. Frame ids skipped pass as time.
  // With `images` (the frame's image points, those other markers took marked used), a tracked
  // body's markers are measured from the images near their predicted places (two cameras
  // suffice); the points serve to find lost bodies. Without, the points serve for both.
  std::vector<BodyPose> Track(int64_t frame_id, const std::vector<Eigen::Vector3d>& points,
                              PreparedFrame* images = nullptr);

  const std::vector<RigidBodyDefinition>& bodies() const { return bodies_; }

 private:
  // The last poses placed from three or more markers, newest last: their velocity carries the
  // body on (a pose placed from two markers and the prediction would feed its own turn back).
  struct Placed {
    int64_t frame = 0;
    Rigid3d pose;
  };
  using History = std::deque<Placed>;

  std::optional<Rigid3d> Predict(int body, int64_t frame_id) const;
  // Step 1 for every tracked body: the point each predicted marker takes.
  std::vector<std::vector<int>> Associate(const std::vector<std::optional<Rigid3d>>& predicted,
                                          const std::vector<Eigen::Vector3d>& points) const;
  // A marker near `predicted` from its images: the nearest unused one within gate_px in each
  // camera, only the whole ones where two or more are, the worst of three or more dropped
  // while off by more than view_outlier_px; its images are marked used.
  std::optional<Point3D> MeasureFromImages(PreparedFrame* images,
                                           const Eigen::Vector3d& predicted) const;
  // The pose that fits the fitted markers' images best (Gauss-Newton on the six DOF, from the
  // fit to their points), with the predicted pose, where there is one, weighed in lightly: a
  // marker seen by two cameras is loose along their bisector as a point, not as images of a
  // body whose other markers are seen too.
  void RefineOnImages(int body, const std::vector<std::vector<RayView>>& views,
                      const PreparedFrame& images, const std::optional<Rigid3d>& predicted,
                      BodyPose* pose) const;
  // Where the points lost bodies are looked for among came from: their images and views.
  struct Found {
    const PreparedFrame* images = nullptr;
    const std::vector<std::vector<RayView>>* views = nullptr;  // per point
  };
  // Step 2: the body placed from where its markers were seen (`point_of_marker`: their points'
  // indices, kept in the pose), or lost.
  BodyPose Fit(int body, const Rigid3d& predicted,
               std::vector<std::optional<Eigen::Vector3d>> seen_at,
               std::vector<int> point_of_marker) const;
  // Which reading each lost body of `group` takes (into `pairing`, -1 none): the one there is,
  // or by where each was last seen; the reason when they cannot be told apart.
  std::string PairByContinuity(const std::vector<int>& group, const std::vector<int>& lost,
                               const std::vector<BodyMatch>& found, int64_t frame_id,
                               std::vector<int>* pairing) const;
  // Step 3 for the lost bodies of one layout.
  void Acquire(const std::vector<int>& group, int64_t frame_id,
               const std::vector<Eigen::Vector3d>& points, std::vector<BodyPose>* poses,
               const Found* found = nullptr);
  void Take(int body, const BodyPose& pose, const std::vector<Eigen::Vector3d>& points);
  void Remember(int body, int64_t frame_id, const BodyPose& pose);

  std::vector<RigidBodyDefinition> bodies_;
  RigidBodyOptions options_;
  std::vector<std::vector<int>> layout_groups_;  // bodies of one layout
  std::vector<History> history_;
  std::vector<bool> taken_;  // this frame's points (or lost bodies' candidates) a body took
};

// The bodies among what a subject's tracker left of a frame: its images less those its
// measured markers took, and its unlabeled points. The twin's pipeline and the live rig's both
// run this after the subject's tracker, with its rig (re-aimed cameras included).
std::vector<BodyPose> TrackBesideSubject(RigidBodyTracker* bodies, const Rig& rig,
                                         const ObservationFrame& blobs,
                                         const TrackedFrame& subject);
// The same among `images`: the frame already prepared, the subjects' images marked used.
std::vector<BodyPose> TrackBesideSubject(RigidBodyTracker* bodies, PreparedFrame images,
                                         const TrackedFrame& subject);

}  // namespace mocap::recon
