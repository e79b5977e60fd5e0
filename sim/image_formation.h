#pragma once
// Image formation after the GL pass: what the sensor records.
//
//  - Markers are integrated over each pixel's area: S x S sub-samples per pixel, each a ray
//    through the (distorted) sensor position, undistorted by the camera model and intersected
//    with the marker sphere; a sub-sample counts when the GL depth there does not hide it.
//    Sampling only the pixels near each marker keeps this cheap.
//  - Exposure blur: the sphere is swept from its exposure-start to its exposure-end position
//    (T time samples, more for faster markers).
//  - Lens point-spread function: a Gaussian on the marker light.
//  - Body and studio: the GL shade, faint, resampled through the distortion.
//  - Sensor: black level, read noise plus shot noise (variance proportional to signal), 8-bit
//    quantization; noise is a hash of (frame seed, pixel), the frame seed one of (scenario
//    seed, frame, camera), so frames are byte-identical whatever the threading.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/option_table.h"
#include "recon/rig.h"
#include "sim/renderer.h"

namespace mocap::sim {

// Sensor and optics settings. Defaults are the "default noise" of the scenarios.
struct ImageFormationOptions {
  int supersampling = 4;         // sub-samples per pixel side for marker coverage (1 .. 16)
  double gl_scale = 0.4;         // GL pass resolution per sensor pixel (0.25 .. 1); occluding
                                 // edges inside markers are re-cast exactly at any scale
  double psf_sigma_px = 0.6;     // lens PSF, Gaussian sigma in pixels (0: none)
  double marker_level_dn = 220;  // DN of a pixel fully covered by a marker, before the PSF
  double body_gain = 0.06;     // DN per GL shade level (skin and floor faintly lit by the IR ring)
  double black_level_dn = 6;   // sensor offset, keeps noise from clipping at 0
  double read_noise_dn = 1.0;  // Gaussian read noise sigma
  double shot_noise_dn2_per_dn = 0.02;  // shot-noise variance per DN of signal
  bool noise = true;                    // false: a noise-free, deterministic image

  // Empty when valid, else a message naming the bad field (the two tables' ranges).
  std::string Validate() const;
};

// The keys of a scenario's `render` block that set the image formation (scenarios/README.md),
// and of its `noise` block (the sensor's; `enabled` sets `noise`).
const OptionTable<ImageFormationOptions>& RenderOptionKeys();
const OptionTable<ImageFormationOptions>& SensorNoiseOptionKeys();

// A marker during one exposure, in world coordinates.
struct MarkerExposure {
  Eigen::Vector3d start;  // centre when the shutter opens
  Eigen::Vector3d end;    // centre when it closes
  double radius_m = 0.0125;
};

// Exact line-of-sight queries against the scene (the twin answers them with mj_ray). Used where
// the GL depth has an occluding edge inside a marker's footprint: pixel-resolution depth would
// otherwise misplace that edge by up to half a pixel.
class OcclusionOracle {
 public:
  virtual ~OcclusionOracle() = default;
  // The rays that follow end at this sphere (world; an oracle may cull its scene for them).
  virtual void Focus(const Eigen::Vector3d& eye, const Eigen::Vector3d& centre, double radius) = 0;
  // Distance to the first surface along the unit ray from `origin`, or a negative number.
  virtual double FirstHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& unit_dir) = 0;
};

// Forms images for one camera; holds its distortion resampling table.
class ImageFormer {
 public:
  ImageFormer(const recon::RigCamera& camera, const ImageFormationOptions& options);
  // Writes the Mono8 image of one exposure. `gl` is this camera's GL view at mid-exposure.
  // `oracle` (optional) refines occluding edges inside markers with exact rays.
  void Form(const GlView& gl, const std::vector<MarkerExposure>& markers, uint64_t noise_seed,
            Image* out, OcclusionOracle* oracle = nullptr) const;

 private:
  void AddMarker(const GlView& gl, const MarkerExposure& m, OcclusionOracle* oracle,
                 std::vector<float>* signal) const;
  recon::RigCamera camera_;
  ImageFormationOptions options_;
  GlView geometry_;
  std::vector<int32_t> background_index_;  // (H x W) GL pixel behind each sensor pixel, -1 none
  std::vector<float> psf_;                 // 1-D Gaussian taps, centred
  mutable std::vector<float> signal_;      // (H x W) work space: one former per thread
  mutable std::vector<float> scratch_cover_, scratch_tmp_;  // one marker's patch
  mutable std::vector<Eigen::Vector3d> scratch_centres_;    // its time samples
};

// A 64-bit seed for one frame of one camera.
uint64_t FrameNoiseSeed(uint64_t scenario_seed, int64_t frame_id, int camera_index);

}  // namespace mocap::sim
