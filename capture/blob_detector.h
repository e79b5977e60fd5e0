#pragma once
// Marker blobs in a Mono8 frame, fast enough for every camera at 262 fps on one core.
//
//  1. Seeds: pixels at least `seed_threshold` bright, found 16 at a time (SSE2).
//  2. Components: 8-connected flood fill from each seed over pixels at least `grow_threshold`
//     (hysteresis: the dim rim of a blob belongs to it, noise elsewhere does not start one).
//  3. Centroid: intensity-weighted mean of (value - black level), sub-pixel; pixel (0, 0) is
//     the centre of the top-left pixel.
//  4. Gates: area within [min, max]; shape from the weighted second moments: roundness =
//     sqrt(minor / major eigenvalue). Round blobs pass; elongated large ones are flagged
//     `merged` (two markers touching); small elongated ones (glints) and very thin ones
//     (streaks, edges of specular props) are rejected; too-dim peaks are rejected.
//  5. Optional regions of interest: only seeds within them start blobs (the live rig predicts
//     where markers will be).
// Visited pixels are reset after each frame from the list of pixels touched, so a frame costs
// in proportion to its bright pixels, not its size, beyond the seed scan.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "capture/frame_set.h"
#include "core/image.h"
#include "core/option_table.h"
#include "recon/observations.h"

namespace mocap::capture {

// One detected blob.
struct Blob {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();  // pixels
  int area_px = 0;                                     // pixels in the component
  double intensity = 0;  // sum of (value - black level) over the component
  int peak = 0;          // brightest value
  double roundness = 1;  // sqrt(minor / major) of the weighted second moments, 0 .. 1
  bool merged = false;   // likely two or more markers
  Eigen::Vector2d split = Eigen::Vector2d::Zero();  // merged: the two markers at centroid +- split
  bool saturated = false;  // some pixel at 255: the centroid is less reliable
};

struct DetectorOptions {
  int seed_threshold = 40;         // a component starts at a pixel at least this bright
  int grow_threshold = 14;         // and takes in 8-connected neighbours at least this bright
  double black_level = 6;          // subtracted before weighting
  int min_area_px = 3;             // smaller components are noise or glints
  int max_area_px = 4000;          // larger ones are not markers
  double min_roundness = 0.55;     // below: merged when large, rejected when small
  int merged_min_area_px = 12;     // elongated components at least this large are kept as merged
  double streak_roundness = 0.25;  // ... unless thinner than this: a streak, rejected
  int min_peak = 40;               // brightest pixel at least this (== seed_threshold by default)

  std::string Validate() const;  // empty when valid
};

// The keys of a scenario's `detection` block (the thresholds it fixes for every camera).
const OptionTable<DetectorOptions>& DetectorThresholdKeys();

// A disc of the image in which markers are expected.
struct RegionOfInterest {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double radius_px = 10;
};

// The shape of a blob from its (weighted, central) second moments, px^2, with their
// eigenvalues major >= minor: its roundness, sqrt(minor / major), and, for a merged blob, the
// half-separation of two equal disks that would give them, sqrt(major - minor) along the major
// axis (each disk's spread is the minor one; the pair adds (d / 2)^2 along the line through
// their centres). Shared by the detector and the analytic observer, so that both describe a
// blob alike.
struct BlobMoments {
  double cxx = 0, cxy = 0, cyy = 0;
  double Roundness() const;
  Eigen::Vector2d Split() const;
};

// Reusable detector: keeps its work buffers between frames of one size.
class BlobDetector {
 public:
  // InputError on invalid options.
  explicit BlobDetector(const DetectorOptions& options = {});
  // Blobs of `image` in raster order of their first pixel; with `rois`, only blobs seeded
  // inside one of them, region by region. The reference stays valid until the next call.
  const std::vector<Blob>& Detect(const Image& image,
                                  const std::vector<RegionOfInterest>& rois = {});
  const DetectorOptions& options() const { return options_; }

 private:
  void Grow(const Image& image, int seed);
  DetectorOptions options_;
  std::vector<uint8_t> visited_;  // (H x W)
  std::vector<int> touched_;      // pixels marked visited this frame
  std::vector<int> stack_;
  std::vector<Blob> blobs_;
};

// One-shot convenience.
std::vector<Blob> DetectBlobs(const Image& image, const DetectorOptions& options = {});

}  // namespace mocap::capture
