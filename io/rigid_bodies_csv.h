#pragma once
// rigid_bodies.csv: the rigid bodies' poses, a row per frame and body, as `mocap run` and
// `mocap live --bodies` write them (docs/formats.md):
//   frame,time_s,body,state,x_m,y_m,z_m,qw,qx,qy,qz,residual_mm,markers_seen
// state: tracked, predicted, lost, ambiguous; the pose (the pivot's place and world_from_body's
// rotation) and the residual are empty unless tracked or predicted.

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "recon/rigid_body_tracker.h"

namespace mocap::io {

class RigidBodiesCsvWriter {
 public:
  // Opens `path` (RuntimeFailure naming it when it cannot) and writes the header.
  RigidBodiesCsvWriter(const std::string& path, std::vector<std::string> bodies);
  // One frame's poses, in the bodies' order; whole rows only, written together.
  void Append(int64_t frame_id, double time_s, const std::vector<recon::BodyPose>& poses);
  void Close();

 private:
  std::string path_;
  std::vector<std::string> bodies_;
  std::ofstream out_;
};

}  // namespace mocap::io
