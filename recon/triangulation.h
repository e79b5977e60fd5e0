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

// The linear (DLT) least squares, one ray at a time and without allocation: the normal
// equations of x (P3 X) - P1 X = 0 and y (P3 X) - P2 X = 0 per ray, rows weighted by the
// focal length so that residuals are in pixels to first order. Every triangulation shares it.
class DltAccumulator {
 public:
  // A ray of `camera` through normalized image coordinates (x/z, y/z), distortion removed.
  void Add(const RigCamera& camera, const Eigen::Vector2d& normalized);
  // ... with the camera's [R | t] already a matrix; `weight` scales the ray's squared rows (a
  // view trusted less pulls less).
  void Add(const Eigen::Matrix<double, 3, 4>& cam_from_world, const Camera& intrinsics,
           const Eigen::Vector2d& normalized, double weight = 1.0);
  // nullopt with fewer than two rays, or when they are (nearly) parallel.
  std::optional<Eigen::Vector3d> Solve() const;

 private:
  Eigen::Matrix4d ata_ = Eigen::Matrix4d::Zero();
  int rays_ = 0;
};

// Linear (DLT) least squares on undistorted normalized coordinates, each view weighted by its
// focal length so that residuals are in pixels to first order. nullopt with fewer than two
// views, or when the rays are (nearly) parallel, or the point lands behind a camera.
std::optional<Eigen::Vector3d> TriangulateDlt(const std::vector<PointView>& views);

// The Cramer-Rao bound of one triangulation: the expected squared error (m^2) of any unbiased
// estimate of a point at `p_in_world` seen by `cameras`, each pixel carrying independent
// Gaussian noise of 1 px per axis (multiply by sigma^2 for another noise): the trace of the
// inverse Fisher information sum_c J_c^T J_c, J_c the 2x3 Jacobian of camera c's distorted
// projection there. nullopt with fewer than two cameras in front of the point, or when their
// rays do not pin it down.
std::optional<double> TriangulationCrlbTrace(const std::vector<const RigCamera*>& cameras,
                                             const Eigen::Vector3d& p_in_world);

// Distance (metres) from a world point to the ray a camera casts through a pixel.
double RayDistance(const RigCamera& camera, const Eigen::Vector2d& pixel,
                   const Eigen::Vector3d& point);
// ... through normalized image coordinates (distortion already removed).
double RayDistanceNormalized(const RigCamera& camera, const Eigen::Vector2d& normalized,
                             const Eigen::Vector3d& point);

}  // namespace mocap::recon
