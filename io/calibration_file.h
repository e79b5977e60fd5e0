#pragma once
// Calibration files (YAML, human-readable, versioned): per camera the model name, image size,
// intrinsics + distortion in the model's parameter order, and cam_from_world.
//
//   format: mocap-calibration
//   version: 1
//   fps: 262
//   cameras:
//     - name: cam0
//       model: PIXEL_RADIAL            # recon/camera_models.h lists the models
//       width: 512
//       height: 512
//       params: [750, 750, 255.5, 255.5, 3.9e-08]   # fx, fy, cx, cy, k1
//       cam_from_world:
//         rotation_wxyz: [w, x, y, z]  # unit quaternion, world -> OpenCV camera frame
//         translation_m: [tx, ty, tz]

#include <string>

#include "recon/rig.h"

namespace mocap::io {

// Writes `rig` to `path`; RuntimeFailure naming the path when it cannot.
void WriteCalibration(const recon::Rig& rig, const std::string& path);
// Reads a calibration file; InputError naming file, line and key on bad content (unknown model,
// wrong parameter count, non-unit rotation, duplicate camera names...).
recon::Rig ReadCalibration(const std::string& path);

}  // namespace mocap::io
