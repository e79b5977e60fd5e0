#pragma once
// The studio's camera rig: cameras on a ring round the ceiling, aimed into the capture volume,
// or cameras placed one by one (on walls, trusses and in corners, each with its own lens).

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/option_table.h"
#include "recon/rig.h"

namespace mocap::sim {

// A ring of identical cameras. The defaults are the paper's six 262 fps cameras at 512 x 512
// over a capture volume that is a cylinder 3 m across and 2 m high centred on the origin: every
// point of it is seen by at least 4 cameras, and a 25 mm marker spans at least 3 px in each
// camera that sees it (see studio_test.cc).
struct RingRigOptions {
  int cameras = 6;
  double radius_m = 4.0;                             // horizontal distance from the volume's axis
  double height_m = 3.0;                             // above the floor
  double first_azimuth_deg = 30;                     // of camera 0, from +X towards +Y
  Eigen::Vector3d aim = Eigen::Vector3d(0, 0, 1.0);  // every camera looks at this point
  int width = 512;
  int height = 512;
  double focal_px = 750;
  double k1_per_px2 = 0.39e-7;  // the paper's radial coefficient
  double fps = 262;
  // Real cameras differ from their nominal lens and from where they were meant to point; these
  // draw each camera's deviations (1 sigma, seeded), so that calibration has something to find.
  double focal_spread = 0;         // relative, of the focal length (fx/fy differ by a tenth of it)
  double principal_spread_px = 0;  // of cx and cy, each
  double k1_spread = 0;            // relative
  double aim_spread_m = 0;         // of the aim point, each axis
  uint64_t seed = 1;

  std::string Validate() const;  // empty when valid: RingRigKeys' ranges
};

// The numbers of a scenario's `rig` block (scenarios/README.md), the members they set and their
// ranges (`aim`, `camera_list` and `calibration_file` are read by hand).
const OptionTable<RingRigOptions>& RingRigKeys();

// Builds the rig (PIXEL_RADIAL cameras, principal point at the image centre, unless spread).
recon::Rig MakeRingRig(const RingRigOptions& options);

// A camera placed by hand, with its own lens.
struct PlacedCamera {
  std::string name;                                      // unique in the rig
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // its centre, world
  Eigen::Vector3d look_at_m = Eigen::Vector3d(0, 0, 1);  // the point its optical axis meets
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();         // the image's up is towards this
  int width = 512, height = 512;
  double focal_px = 750;
  std::optional<Eigen::Vector2d> principal_px;  // default: the image centre
  std::string model = "pixel_radial";           // pixel_radial or brown_conrady
  // pixel_radial: [k1 per px^2] (default 0); brown_conrady: [k1, k2, p1, p2, k3] or [k1]
  // (default zeros; OpenCV's coefficients on normalized coordinates).
  std::vector<double> distortion;

  // Empty when valid: the fields' ranges, and a lens that maps its image one to one
  // (recon::LensProblem).
  std::string Validate() const;
  // As given, no spread; its radial terms (k1, k2, k3) scaled by `radial_scale`.
  recon::Camera NominalLens(double radial_scale = 1) const;
};

// Builds the placed cameras, each deviating from its nominal lens and aim by `spread`'s
// focal_spread, principal_spread_px, k1_spread (every radial coefficient) and aim_spread_m,
// drawn from spread.seed; the rig's rate is spread.fps (the ring's own keys are not used).
recon::Rig MakePlacedRig(const std::vector<PlacedCamera>& cameras, const RingRigOptions& spread);

// cam_from_world of a camera at `eye` looking at `target`, image "up" towards `up`.
Rigid3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
               const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());

// Capture volume (for coverage checks and scenario placement).
inline constexpr double kVolumeRadiusM = 1.5;
inline constexpr double kVolumeHeightM = 2.0;

}  // namespace mocap::sim
