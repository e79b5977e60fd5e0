#pragma once
// The studio's camera rig: cameras on a ring round the ceiling, aimed into the capture volume.

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "recon/rig.h"

namespace mocap::sim {

// A ring of identical cameras. The defaults are the paper's six 262 fps cameras at 512 x 512
// over a capture volume that is a cylinder 3 m across and 2 m high centred on the origin: every
// point of it is seen by at least 4 cameras, and a 25 mm marker spans at least 3 px in each
// camera that sees it (see studio_test.cc).
struct RingRigOptions {
  int cameras = 6;
  double radius_m = 4.0;          // horizontal distance from the volume's axis
  double height_m = 3.0;          // above the floor
  double first_azimuth_deg = 30;  // of camera 0, from +X towards +Y
  Eigen::Vector3d aim = Eigen::Vector3d(0, 0, 1.0);  // every camera looks at this point
  int width = 512;
  int height = 512;
  double focal_px = 750;
  double k1_per_px2 = 0.39e-7;    // the paper's radial coefficient
  double fps = 262;
  // Real cameras differ from their nominal lens and from where they were meant to point; these
  // draw each camera's deviations (1 sigma, seeded), so that calibration has something to find.
  double focal_spread = 0;         // relative, of the focal length (fx/fy differ by a tenth of it)
  double principal_spread_px = 0;  // of cx and cy, each
  double k1_spread = 0;            // relative
  double aim_spread_m = 0;         // of the aim point, each axis
  uint64_t seed = 1;

  std::string Validate() const;  // empty when valid
};

// Builds the rig (PIXEL_RADIAL cameras, principal point at the image centre, unless spread).
recon::Rig MakeRingRig(const RingRigOptions& options);

// cam_from_world of a camera at `eye` looking at `target`, image "up" towards +Z.
Rigid3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target);

// Capture volume (for coverage checks and scenario placement).
inline constexpr double kVolumeRadiusM = 1.5;
inline constexpr double kVolumeHeightM = 2.0;

}  // namespace mocap::sim
