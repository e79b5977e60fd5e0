#pragma once
// The reconstruction tests' shared scene: the paper's ring rig, the marker set and its start-pose
// template; and a frame of points seen by that rig with noise and ghosts.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/marker_set.h"
#include "recon/observations.h"
#include "recon/rig.h"

namespace mocap::recon {

struct Scene {
  Rig rig;
  MarkerSet set;
  std::vector<Eigen::Vector3d> tmpl;  // the start-pose template, marker-set order
};

// Built once per test binary.
const Scene& TheScene();

// Every point projected into every camera that frames it, with noise; `ghosts` random spots
// per camera.
ObservationFrame Observe(const Rig& rig, const std::vector<Eigen::Vector3d>& points, int ghosts, uint64_t seed,
                         double noise_px = 0.02);

}  // namespace mocap::recon
