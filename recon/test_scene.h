#pragma once
// The reconstruction tests' shared scene: the paper's ring rig, the marker set and its start-pose
// template; a frame of points seen by that rig with noise and ghosts, and their light.

#include <Eigen/Core>
#include <cstdint>
#include <utility>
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
ObservationFrame Observe(const Rig& rig, const std::vector<Eigen::Vector3d>& points, int ghosts,
                         uint64_t seed, double noise_px = 0.02);

// Each image point's light: a whole marker's at its distance (ImageMagnification), times `share`
// for the images of `dim` (set where a marker's images are dimmer: partly hidden).
void GiveLight(const Rig& rig, const std::vector<Eigen::Vector3d>& markers, ObservationFrame* obs,
               const std::vector<std::pair<int, int>>& dim = {}, double share = 1);

}  // namespace mocap::recon
