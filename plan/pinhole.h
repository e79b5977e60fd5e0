#pragma once
// Private to plan/: a planned camera as a distortion-free pinhole, the form the planner
// evaluates millions of times (a lens file gives no distortion; a real lens's changes the
// bound by far less than the layout does).

#include <Eigen/Core>
#include <optional>

#include "plan/room.h"
#include "sim/studio.h"

namespace mocap::plan {

class Pinhole {
 public:
  Pinhole(const Lens& lens, const Eigen::Vector3d& eye, const Eigen::Vector3d& look_at)
      : lens_(lens), eye_(eye) {
    const Rigid3d pose = sim::LookAt(eye, look_at);
    rotation_ = pose.rotation.toRotationMatrix();
    translation_ = pose.translation;
  }

  const Eigen::Vector3d& eye() const { return eye_; }
  const Lens& lens() const { return lens_; }
  // The point in the camera's frame (x right, y down, z forward).
  Eigen::Vector3d InCamera(const Eigen::Vector3d& p) const { return rotation_ * p + translation_; }
  // Its pixel; nullopt when less than 5 cm in front of the lens.
  std::optional<Eigen::Vector2d> Pixel(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d c = InCamera(p);
    if (c.z() < 0.05) return std::nullopt;
    return Eigen::Vector2d(lens_.focal_px * c.x() / c.z() + (lens_.width - 1) / 2.0,
                           lens_.focal_px * c.y() / c.z() + (lens_.height - 1) / 2.0);
  }
  bool InImage(const Eigen::Vector2d& px, double margin_px) const {
    return px.x() >= margin_px && px.y() >= margin_px && px.x() <= lens_.width - 1 - margin_px &&
           px.y() <= lens_.height - 1 - margin_px;
  }
  // The diameter of a marker's image there (px).
  double MarkerSpanPx(const Eigen::Vector3d& p, double diameter_m) const {
    return lens_.focal_px * diameter_m / (p - eye_).norm();
  }
  // The pixel's derivative by the world point (px per m), the triangulation bound's row pair.
  Eigen::Matrix<double, 2, 3> Jacobian(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d c = InCamera(p);
    Eigen::Matrix<double, 2, 3> d;
    d << 1, 0, -c.x() / c.z(), 0, 1, -c.y() / c.z();
    return (lens_.focal_px / c.z()) * d * rotation_;
  }

 private:
  Lens lens_;
  Eigen::Vector3d eye_;
  Eigen::Matrix3d rotation_;
  Eigen::Vector3d translation_;
};

}  // namespace mocap::plan
