#pragma once
// Detected marker points as CSV, one row per point, so that a recording can be calibrated or
// reconstructed again without detecting again, and read by any CSV reader:
//
//   frame,camera,u_px,v_px,merged
//   131,cam0,255.1234,310.9876,0
//
// `camera` is the camera's name in the rig; pixels are distorted, (0, 0) the centre of the
// top-left pixel; `merged` is 1 for a blob that likely holds two markers. Rows of one frame are
// contiguous and frames ascend.

#include <string>
#include <vector>

#include "recon/observations.h"
#include "recon/rig.h"

namespace mocap::io {

// Writes the frames; camera c is named rig.cameras[c].name. RuntimeFailure naming the path.
void WriteDetections(const std::vector<recon::ObservationFrame>& frames, const recon::Rig& rig,
                     const std::string& path);
// Reads them back, cameras indexed as in `rig`; InputError naming file and line on a bad row
// (unknown camera, bad number, frames out of order...).
std::vector<recon::ObservationFrame> ReadDetections(const std::string& path, const recon::Rig& rig);

}  // namespace mocap::io
