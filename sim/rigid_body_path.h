#pragma once
// Where the twin's rigid bodies go: a body standing still, a drone flying a figure eight, a
// prop carried in a subject's hand. Each gives the body's pose (world_from_body) at a time.

#include <Eigen/Core>
#include <string>

#include "core/rigid3.h"

namespace mocap::sim {

enum class RigidBodyPathType { kStill, kFigureEight, kCarried };

struct RigidBodyPath {
  RigidBodyPathType type = RigidBodyPathType::kStill;
  // still: where the body stands; figure_eight: the figure's centre (its z the flight height).
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  // still and carried: the body's turn, about x, then y, then z (fixed axes), degrees; carried:
  // against the segment's frame.
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();
  // figure_eight: the figure's length along x and width along y (m), and the speed along it.
  Eigen::Vector2d size_m = Eigen::Vector2d(2.0, 1.0);
  double speed_mps = 1.5;
  // carried: the segment (a body of the humanoid: hand_r, ...) and the body's origin in its frame.
  std::string segment;
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();
};

// The rotation of `rotation_deg` (x, then y, then z, fixed axes).
Eigen::Quaterniond FixedAxesRotation(const Eigen::Vector3d& rotation_deg);

// The pose at time t of a still or figure-eight path. A figure eight (Gerono's lemniscate, run
// at the given mean speed) is flown as a drone flies: heading along its way, its z axis along
// the thrust that gives its acceleration against gravity.
Rigid3d PathPose(const RigidBodyPath& path, double t);
// The pose of a carried body, its segment at `world_from_segment`.
Rigid3d CarriedPose(const RigidBodyPath& path, const Rigid3d& world_from_segment);

}  // namespace mocap::sim
