#pragma once
// What a camera's image holds besides the markers, and the detection thresholds that follow
// from it: every sensor has its own black level and noise, and skin, clothes and the floor glow
// faintly under the ring light. Fixed thresholds that suit one sensor flood another's noise (a
// blob grows into it and its centroid wanders) or miss its dimmer markers altogether.
//
//  - black level: the median pixel (most of an image is the dark studio);
//  - noise: from neighbouring pixels' differences (the glow is smooth, so differences see only
//    the noise), with the markers' edges clipped away;
//  - background: the brightest 32 x 32 tile's median (the glow of a body filling tiles; a
//    marker covers too little of a tile to move its median);
//  - marker peak: the 20th brightest pixel (markers are the brightest things in view).
// The thresholds sit a number of noise sigmas above the background, and the seed no higher
// than the default's offset or 40% of the markers' height above black (dim markers are found).
// The weights of a blob's pixels start at most 8 DN below its grow threshold (the default's
// margin): a pixel at the threshold that noise lets in or out moves the centroid no more than at
// the default sensor.

#include "capture/blob_detector.h"
#include "core/image.h"

namespace mocap::capture {

struct BackgroundEstimate {
  double black_dn = 0;        // the sensor's offset
  double noise_dn = 0;        // sigma of a pixel about its mean, quantization included
  double background_dn = 0;   // the brightest glow that fills an area (>= black)
  double marker_peak_dn = 0;  // how bright the brightest things in view are
};

BackgroundEstimate EstimateBackground(const Image& image);

// The background a sensor model gives (no glow): for detections computed without images.
BackgroundEstimate SensorBackground(double black_dn, double read_noise_dn, double marker_level_dn);

// `base` (its area and shape gates) with thresholds for `background`: grow 4 sigmas over the
// background (at least the default's 8 DN over black), seed and minimum peak 6 sigmas over it
// (at least min(the default's 34 DN, 40% of the marker peak) over black), weights from black or
// 8 DN under the grow threshold, whichever is higher.
DetectorOptions ThresholdsFor(const BackgroundEstimate& background,
                              const DetectorOptions& base = {});

}  // namespace mocap::capture
