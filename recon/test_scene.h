#pragma once
// The reconstruction tests' shared scene: the paper's ring rig, the marker set and its start-pose
// template; a frame of points seen by that rig with noise and ghosts, and their light.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <utility>
#include <vector>

#include "core/marker_set.h"
#include "recon/correspondence.h"
#include "recon/marker_tracker.h"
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

// A marker seen by two cameras alone: the scene's start-pose markers moving `step_m` a frame
// from frame 100 on, tracked for `frames` frames; from `from_frame` on, marker `lone` is seen by
// cameras 0 and 1 only, through the image point `image` makes of its exact pixel there (called
// for camera 0, then 1), the rest with `noise_px` (Observe, seeded `seed` + frame).
struct TwoViewFrame {
  TrackedFrame tracked;
  Eigen::Vector3d truth = Eigen::Vector3d::Zero();  // marker `lone`'s place
  std::optional<Point3D> triangulated;              // its two images alone (from `from_frame`)
};
std::vector<TwoViewFrame> TrackTwoViewMarker(
    MarkerTracker* tracker, int lone, const Eigen::Vector3d& step_m, int frames, int from_frame,
    double noise_px, uint64_t seed,
    const std::function<ImagePoint(int camera, const Eigen::Vector2d& pixel)>& image);

}  // namespace mocap::recon
