#pragma once
// Rigid bodies tracked frame by frame in 6 DOF among a frame's 3D points.
//
// Per frame:
//  1. A tracked body's markers are predicted at their velocity (the body's last two poses, a
//     constant turn and shift per frame) and take the frame's points within `gate_m` of their
//     predicted places: one minimum-cost assignment over every tracked body's markers, so that
//     two bodies never share a point.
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
#include "recon/rigid_body.h"

namespace mocap::recon {

enum class BodyState {
  kTracked,    // three or more markers fitted
  kPredicted,  // two markers and the prediction
  kLost,       // not placed this frame
  kAmbiguous,  // readings found but not told from another body's, or from its own exchanged
};

const char* BodyStateName(BodyState state);

struct BodyPose {
  BodyState state = BodyState::kLost;
  Rigid3d world_from_body;     // valid unless lost or ambiguous
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();  // the pivot in the world
  double residual_mm = 0;      // RMS of the fitted markers' distance from their points
  int markers_seen = 0;
  std::vector<int> point_of_marker;  // the frame's point each marker took, -1 none
  std::string reason;          // why a body is lost or ambiguous
};

class RigidBodyTracker {
 public:
  // Validates every definition (throws an InputError naming a body that cannot be tracked).
  RigidBodyTracker(std::vector<RigidBodyDefinition> bodies, RigidBodyOptions options);

  // One frame's points; one pose per body, in definition order. Frame ids skipped pass as time.
  std::vector<BodyPose> Track(int64_t frame_id, const std::vector<Eigen::Vector3d>& points);

  const std::vector<RigidBodyDefinition>& bodies() const { return bodies_; }
  // The points the last frame's bodies took, per point.
  const std::vector<bool>& taken() const { return taken_; }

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
  // Step 2: the body placed from its associated points, or lost.
  BodyPose Fit(int body, const Rigid3d& predicted, std::vector<int> point_of_marker,
               const std::vector<Eigen::Vector3d>& points) const;
  // Step 3 for the lost bodies of one layout.
  void Acquire(const std::vector<int>& group, int64_t frame_id, const std::vector<Eigen::Vector3d>& points,
               std::vector<BodyPose>* poses);
  void Take(const BodyPose& pose);
  void Remember(int body, int64_t frame_id, const BodyPose& pose);

  std::vector<RigidBodyDefinition> bodies_;
  RigidBodyOptions options_;
  std::vector<std::vector<int>> layout_groups_;  // bodies of one layout
  std::vector<History> history_;
  std::vector<bool> taken_;
};

}  // namespace mocap::recon
