#pragma once
// A calibrated rig: the cameras' intrinsics and poses. This is what a calibration file holds and
// what every stage after detection consumes.

#include <string>
#include <vector>

#include "core/rigid3.h"
#include "recon/camera_models.h"

namespace mocap::recon {

// One camera of a rig.
struct RigCamera {
  std::string name;        // e.g. "cam0"; unique within a rig
  Camera intrinsics;       // model, image size, parameters
  Rigid3d cam_from_world;  // world (Z up, metres) to OpenCV camera frame

  // Camera centre in world coordinates.
  Eigen::Vector3d CenterInWorld() const { return cam_from_world.Inverse().translation; }
  // Distorted pixel of a world point; nullopt when behind the camera (closer in depth than
  // kLeastDepthM).
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& p_in_world) const;
  static constexpr double kLeastDepthM = 1e-6;
};

// All cameras of a rig plus its frame rate.
struct Rig {
  std::vector<RigCamera> cameras;
  double fps = 262.0;  // frames per second, every camera
};

}  // namespace mocap::recon
