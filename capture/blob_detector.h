#pragma once
// Marker blobs in a Mono8 frame: threshold, 8-connected components grown by hysteresis, and an
// intensity-weighted sub-pixel centroid above the black level. (A baseline detector: the
// detection issue adds gates, ROI and speed work.)

#include <Eigen/Core>
#include <vector>

#include "core/image.h"

namespace mocap::capture {

// One detected blob.
struct Blob {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();  // pixels, (0, 0) = centre of top-left
  int area_px = 0;           // pixels in the component
  double intensity = 0;      // sum of (value - black level) over the component
  int peak = 0;              // brightest value
};

struct DetectorOptions {
  int seed_threshold = 40;   // a component starts at a pixel at least this bright
  int grow_threshold = 14;   // and takes in 8-connected neighbours at least this bright
  double black_level = 6;    // subtracted before weighting
  int min_area_px = 2;
  int max_area_px = 4000;
};

// Blobs of `image`, in raster order of their first pixel.
std::vector<Blob> DetectBlobs(const Image& image, const DetectorOptions& options = {});

}  // namespace mocap::capture
