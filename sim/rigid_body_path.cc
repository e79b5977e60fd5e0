#include "sim/rigid_body_path.h"

#include <Eigen/Geometry>
#include <cmath>

#include "core/error.h"

namespace mocap::sim {
namespace {

constexpr double kGravity = 9.81;

// Gerono's lemniscate at phase s: (a sin s, b sin s cos s), a and b the half length and width.
Eigen::Vector2d Lemniscate(const Eigen::Vector2d& size, double s) {
  return {0.5 * size.x() * std::sin(s), 0.5 * size.y() * std::sin(s) * std::cos(s)};
}

// One loop's length, summed over chords: 256 of them miss it by 3e-5 (the error falls with the
// square of their number).
double LoopLength(const Eigen::Vector2d& size) {
  constexpr int kSteps = 256;
  double length = 0;
  for (int i = 0; i < kSteps; ++i)
    length +=
        (Lemniscate(size, 2 * M_PI * (i + 1) / kSteps) - Lemniscate(size, 2 * M_PI * i / kSteps))
            .norm();
  return length;
}

}  // namespace

Eigen::Quaterniond FixedAxesRotation(const Eigen::Vector3d& rotation_deg) {
  const Eigen::Vector3d r = rotation_deg * M_PI / 180;
  return Eigen::Quaterniond(Eigen::AngleAxisd(r.z(), Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(r.y(), Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(r.x(), Eigen::Vector3d::UnitX()));
}

Rigid3d PathPose(const RigidBodyPath& path, double t) {
  Rigid3d pose;
  if (path.type == RigidBodyPathType::kStill) {
    pose.rotation = FixedAxesRotation(path.rotation_deg);
    pose.translation = path.position_m;
    return pose;
  }
  MOCAP_CHECK(path.type == RigidBodyPathType::kFigureEight);
  const double rate = 2 * M_PI * path.speed_mps / LoopLength(path.size_m);  // phase per second
  const double s = rate * t, h = 1e-3;
  const Eigen::Vector2d p = Lemniscate(path.size_m, s);
  const Eigen::Vector2d velocity =
      (Lemniscate(path.size_m, s + rate * h) - Lemniscate(path.size_m, s - rate * h)) / (2 * h);
  const Eigen::Vector2d acceleration =
      (Lemniscate(path.size_m, s + rate * h) - 2 * p + Lemniscate(path.size_m, s - rate * h)) /
      (h * h);
  const Eigen::Vector3d up =
      Eigen::Vector3d(acceleration.x(), acceleration.y(), kGravity).normalized();
  const Eigen::Vector3d ahead_flat(velocity.x(), velocity.y(), 0);
  const Eigen::Vector3d forward = (ahead_flat - ahead_flat.dot(up) * up).normalized();
  Eigen::Matrix3d axes;
  axes.col(0) = forward;
  axes.col(1) = up.cross(forward);
  axes.col(2) = up;
  pose.rotation = Eigen::Quaterniond(axes).normalized();
  pose.translation = path.position_m + Eigen::Vector3d(p.x(), p.y(), 0);
  return pose;
}

Rigid3d CarriedPose(const RigidBodyPath& path, const Rigid3d& world_from_segment) {
  Rigid3d segment_from_body;
  segment_from_body.rotation = FixedAxesRotation(path.rotation_deg);
  segment_from_body.translation = path.offset_m;
  return world_from_segment * segment_from_body;
}

}  // namespace mocap::sim
