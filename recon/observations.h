#pragma once
// What reconstruction and calibration consume from detection: per frame set, per camera, the
// 2D marker points found in that camera's image (distorted pixels, unlabeled).

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace mocap::recon {

// One detected marker image.
struct ImagePoint {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // distorted, pixel (0, 0) = centre of top-left
  bool merged = false;                              // likely two markers in one blob
  float roundness = 1;  // sqrt(minor / major) of the blob's second moments: a marker partly
                        // hidden or touching another is less round, and its centre is off
  // A merged blob's two markers, taken as two equal disks side by side, are centred at
  // pixel +- split_px (along the moments' major axis, sqrt(major - minor) long: each disk's
  // own spread is the minor one). Zero where not merged, or not known (an older recording).
  Eigen::Vector2f split_px = Eigen::Vector2f::Zero();
  // The blob's light: its pixels' values above the black level, summed (DN). A marker partly
  // hidden gives less light than a whole one at its distance; on images of a few pixels that is
  // the one sign of it (their shape stays round). 0: not known (an older recording).
  float intensity = 0;
};

// All cameras' points of one instant; `cameras[c]` is empty when camera c saw nothing.
struct ObservationFrame {
  int64_t frame_id = 0;
  std::vector<std::vector<ImagePoint>> cameras;
};

}  // namespace mocap::recon
