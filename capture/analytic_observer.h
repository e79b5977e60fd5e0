#pragma once
// AnalyticObserver: what the detector would report for a frame set, computed from the twin's
// state without rendering (about 10x cheaper than SimSource + DetectFrameSet per frame set;
// long or many-camera scenarios need it).
//
// Per camera, each marker's disk (the sphere's silhouette) is covered by equal-area sight lines
// (a sunflower pattern), cast by the twin's SightCone (mj_ray geometry, everything but marker
// spheres) at time samples over the exposure when the marker moves. A marker known whole from a
// ring of lines just inside its rim (as the twin's visibility truth decides) takes its image
// moments in closed form; a partly hidden one, or one cut by the sensor's edge, takes them from
// the image points of its clear sight lines through the camera's distortion. So:
//  - the point lies at the centroid of the VISIBLE part of the disk (a partly hidden marker's
//    shifts, as its blob's does);
//  - its roundness is the detector's, sqrt(minor / major) of the image's second moments, with
//    the spread the lens PSF and the pixels add (a half-hidden marker is not round);
//  - markers whose images' light (spread by the PSF) joins over the detector's grow threshold on
//    the pixel grid make ONE point at the area-weighted mean (the detector's blob of two touching
//    images), flagged `merged` by the detector's own shape rule;
//  - a marker is found when at least `min_visible_share` of its disk is in clear sight on the
//    sensor, and its image passes the detector's area and shape gates;
//  - Gaussian centroid noise of `centroid_noise_px` per axis, seeded per (seed, frame, camera).
// The defaults are measured against rendered, detected frames of the twin at the scenarios'
// default sensor (capture/analytic_observer_test.cc).

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "capture/blob_detector.h"
#include "recon/observations.h"
#include "recon/rig.h"
#include "sim/humanoid_model.h"
#include "sim/twin.h"

namespace mocap::capture {

struct AnalyticObserverOptions {
  double exposure_s = 0.001;  // shutter time centred on the frame (motion blur)
  double centroid_noise_px =
      0.0072;                       // Gaussian sigma per axis of the detector's centroid at the
                                    // default sensor noise (measured: rendered noisy vs noise-free)
  double min_visible_share = 0.03;  // share of the disk in clear sight and on the sensor below
                                    // which the detector finds nothing (measured: it finds 18% at
                                    // 0.02-0.03, 75% at 0.03-0.05, all from 0.07)
  double merge_gap_px = 4.5;        // images whose disks come closer than this may join in one
                                    // blob (tested on the pixel grid); beyond it they never do
  double marker_level_dn = 220;     // the sensor's signal of a wholly covered pixel, and its
  double black_level_dn = 6;        // black level: with the grow threshold, where tails join
  double join_noise_dn = 1.5;       // sensor noise lets tails join this much below the threshold
                                    // (measured: the share of pairs joined by their gap)
  double psf_sigma_px = 0.6;        // the lens PSF of the rendered path: widens the moments
  double grow_px = 1.0;      // how far past the disk's edge the blob's pixels reach (area gate)
  int sight_lines = 400;     // equal-area lines over a partly hidden marker's disk, shared
                             // out over its time samples
  int max_time_samples = 6;  // over the exposure, one per half pixel of sweep
  uint64_t seed = 1;         // centroid noise
  DetectorOptions detector;  // its gates: min_area_px, min_roundness, merged_min_area_px,
                             // streak_roundness

  // Empty when valid, else a message naming the bad field.
  std::string Validate() const;
};

// The keys of a scenario's `observation` block that set the analytic path's noise and sight.
const OptionTable<AnalyticObserverOptions>& AnalyticObservationKeys();

// What the observer found of one marker in one camera (diagnostics and tests).
struct AnalyticView {
  float visible_share = 0;  // share of its disk in clear sight and on the sensor, over the exposure
  int point = -1;           // index of its image point in the frame's camera list; -1: not found
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();  // of its visible image alone, noise-free
  double roundness = 1;                                // of its visible image alone
};

class AnalyticObserver {
 public:
  // Keeps references to `model` and `rig`; both must outlive it. InputError on invalid options.
  AnalyticObserver(const sim::HumanoidModel& model, const recon::Rig& rig,
                   const AnalyticObserverOptions& options = {});

  // The frame the detector would return for a frame set of this instant. `data` holds the
  // scene's kinematics (geom poses); `markers` (one per marker of the model) are the centres at
  // mid-exposure, `velocities` (empty: no blur) in metres per second. `views` (optional) gets
  // (cameras x markers) diagnostics. Thread-safe (no state changes).
  recon::ObservationFrame Observe(const mjData* data, int64_t frame_id,
                                  const std::vector<Eigen::Vector3d>& markers,
                                  const std::vector<Eigen::Vector3d>& velocities = {},
                                  std::vector<std::vector<AnalyticView>>* views = nullptr) const;
  // The same from a twin's truth of that instant (its centres, velocities and frame id).
  recon::ObservationFrame Observe(const mjData* data, const sim::GroundTruthFrame& truth,
                                  std::vector<std::vector<AnalyticView>>* views = nullptr) const {
    return Observe(data, truth.frame_id, truth.marker_world, truth.marker_velocity, views);
  }

  const AnalyticObserverOptions& options() const { return options_; }

 private:
  struct Image;
  bool Joined(const Image& a, const Image& b) const;
  struct Sweep;
  void ObserveCamera(const mjData* data, int camera, const std::vector<Eigen::Vector3d>& markers,
                     const std::vector<Eigen::Vector3d>& velocities,
                     std::vector<Image>* images) const;
  // A marker's sweep over the exposure in camera `cam` (its centre `eye` and rotation, computed
  // once per camera; radius_m: the marker's; half_sweep: half the marker's travel, world), or
  // nullopt where it is behind the lens or wholly off the sensor.
  std::optional<Sweep> SweepIn(const recon::RigCamera& cam, const Eigen::Vector3d& eye,
                               const Eigen::Matrix3d& world_from_cam, const Eigen::Vector3d& marker,
                               double radius_m, const Eigen::Vector3d& half_sweep) const;
  // Its image: whole, partly hidden (the points of its clear sight lines), or nullopt: hidden.
  std::optional<Image> ImageOf(const mjData* data, const recon::RigCamera& cam,
                               const Sweep& sweep) const;
  const sim::HumanoidModel& model_;
  const recon::Rig& rig_;
  AnalyticObserverOptions options_;
  // Sight-line patterns on the unit disk (marker radii along the disk's axes): the whole-or-
  // hidden check's inner lines and rim ring, and the fine lines per time sample when a sweep
  // has 1 .. max_time_samples of them (sight_lines shared out).
  std::vector<Eigen::Vector2d> coarse_, rim_, splat_;
  std::vector<std::vector<Eigen::Vector2d>> fine_;
};

}  // namespace mocap::capture
