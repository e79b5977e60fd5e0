#pragma once
// Triangulation of one point from two or more calibrated views.

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "recon/rig.h"

namespace mocap::recon {

// One view of a point: the camera and the pixel it was seen at.
struct PointView {
  const RigCamera* camera = nullptr;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
};

// Linear (DLT) least squares on undistorted normalized coordinates, each view weighted by its
// focal length so that residuals are in pixels to first order. nullopt with fewer than two
// views, or when the rays are (nearly) parallel, or the point lands behind a camera.
std::optional<Eigen::Vector3d> TriangulateDlt(const std::vector<PointView>& views);

// Distance (metres) from a world point to the ray a camera casts through a pixel.
double RayDistance(const RigCamera& camera, const Eigen::Vector2d& pixel, const Eigen::Vector3d& point);

}  // namespace mocap::recon
