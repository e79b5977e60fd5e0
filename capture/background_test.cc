// The background of a camera's image (black level, noise, glow, marker peak) measured on random
// synthetic sensors, and the detection thresholds that follow from it (capture/background.h).

#include "capture/background.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace mocap::capture {
namespace {

struct SyntheticSensor {
  double black = 0, noise = 0, glow = 0, marker = 0;  // DN; marker: the markers' level
  Image image;
};

// A 640 x 480 frame: black level (3 sigmas or more: the noise is not clipped at 0) and Gaussian
// read noise everywhere, a 96 x 96 patch of glow (a body's skin), 30 flat marker disks of
// radius 3 px; rounded and clipped as a sensor does.
SyntheticSensor DrawSensor(std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(0, 1);
  SyntheticSensor s;
  s.noise = 0.7 + 3.3 * u(*rng);
  s.black = 3 * s.noise + 15 * u(*rng);  // a sensor's offset keeps its noise off zero
  s.glow = 5 + 25 * u(*rng);
  s.marker = s.black + 60 + 140 * u(*rng);
  const int w = 640, h = 480;
  std::vector<double> level(static_cast<size_t>(w) * h, s.black);
  const int gx = static_cast<int>(u(*rng) * (w - 96)), gy = static_cast<int>(u(*rng) * (h - 96));
  for (int y = gy; y < gy + 96; ++y) {
    for (int x = gx; x < gx + 96; ++x) level[static_cast<size_t>(y) * w + x] += s.glow;
  }
  for (int m = 0; m < 30; ++m) {
    const int cx = 5 + static_cast<int>(u(*rng) * (w - 10)),
              cy = 5 + static_cast<int>(u(*rng) * (h - 10));
    for (int y = cy - 3; y <= cy + 3; ++y) {
      for (int x = cx - 3; x <= cx + 3; ++x) {
        if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= 9)
          level[static_cast<size_t>(y) * w + x] = s.marker;
      }
    }
  }
  std::normal_distribution<double> read(0, s.noise);
  s.image = Image(w, h);
  for (size_t i = 0; i < level.size(); ++i) {
    s.image.pixels[i] =
        static_cast<uint8_t>(std::clamp(std::round(level[i] + read(*rng)), 0.0, 255.0));
  }
  return s;
}

TEST(Background, EstimateMeasuresBlackNoiseGlowAndMarkersOfRandomSensors) {
  std::mt19937_64 rng(91);
  for (int trial = 0; trial < 12; ++trial) {
    const SyntheticSensor s = DrawSensor(&rng);
    const BackgroundEstimate b = EstimateBackground(s.image);
    const double noise = std::sqrt(s.noise * s.noise + 1.0 / 12.0);  // rounding adds its own
    SCOPED_TRACE("trial " + std::to_string(trial) + ": black " + std::to_string(s.black) +
                 ", noise " + std::to_string(s.noise) + ", glow " + std::to_string(s.glow));
    EXPECT_NEAR(b.black_dn, s.black, 1.0);
    EXPECT_NEAR(b.noise_dn, noise, 0.15 * noise);
    // The patch covers at least four whole 32 px tiles: one of them has the glow as its median.
    EXPECT_NEAR(b.background_dn, s.black + s.glow, 1.0 + 0.2 * s.noise);
    EXPECT_GE(b.marker_peak_dn, s.marker - 1);
    EXPECT_LE(b.marker_peak_dn, s.marker + 5 * s.noise + 1);
  }
}

TEST(Background, AnEmptyImageEstimatesNothing) {
  const BackgroundEstimate b = EstimateBackground(Image());
  EXPECT_EQ(b.black_dn, 0);
  EXPECT_EQ(b.noise_dn, 0);
  EXPECT_EQ(b.background_dn, 0);
  EXPECT_EQ(b.marker_peak_dn, 0);
}

// The paper's sensor (black 6 DN, read noise about 1 DN, bright markers) keeps the detector's
// default thresholds: what was tuned for it is what the rule gives it.
TEST(Background, TheDefaultSensorGetsTheDefaultThresholds) {
  for (const double read_noise : {0.5, 1.0, 1.5}) {
    const DetectorOptions o = ThresholdsFor(SensorBackground(6, read_noise, 200));
    const DetectorOptions defaults;
    EXPECT_EQ(o.seed_threshold, defaults.seed_threshold) << "read noise " << read_noise;
    EXPECT_EQ(o.grow_threshold, defaults.grow_threshold) << "read noise " << read_noise;
    EXPECT_EQ(o.min_peak, defaults.min_peak) << "read noise " << read_noise;
    EXPECT_DOUBLE_EQ(o.black_level, defaults.black_level) << "read noise " << read_noise;
  }
}

// On random backgrounds: the grow threshold is the least whole DN 4 sigmas over the glow (and
// 8 DN over black), the seed the least 6 sigmas over it (and the dimmer of 34 DN and 40% of the
// markers' height over black), a marker well above the noise is seeded, the weights start
// between black and the grow threshold, and the area and shape gates are the caller's.
TEST(Background, ThresholdsSitSigmasOverTheBackgroundOnRandomEstimates) {
  std::mt19937_64 rng(92);
  std::uniform_real_distribution<double> u(0, 1);
  DetectorOptions base;
  base.min_area_px = 5;
  base.max_area_px = 900;
  base.min_roundness = 0.6;
  for (int trial = 0; trial < 200; ++trial) {
    BackgroundEstimate b;
    b.black_dn = 30 * u(rng);
    b.noise_dn = 0.3 + 5 * u(rng);
    b.background_dn = b.black_dn + 30 * u(rng);
    b.marker_peak_dn = std::min(255.0, b.background_dn + 15 * b.noise_dn + 150 * u(rng));
    const DetectorOptions o = ThresholdsFor(b, base);
    SCOPED_TRACE("trial " + std::to_string(trial));
    const double grow = std::max(b.background_dn + 4 * b.noise_dn, b.black_dn + 8);
    EXPECT_GE(o.grow_threshold, grow);
    EXPECT_LT(o.grow_threshold - 1, grow);
    const double height = b.marker_peak_dn - b.black_dn;
    const double seed =
        std::max(b.background_dn + 6 * b.noise_dn, b.black_dn + std::min(34.0, 0.4 * height));
    EXPECT_GE(o.seed_threshold, std::max<double>(seed, o.grow_threshold));
    EXPECT_LT(o.seed_threshold - 1, std::max<double>(seed, o.grow_threshold));
    EXPECT_EQ(o.min_peak, o.seed_threshold);
    EXPECT_LE(o.seed_threshold, b.marker_peak_dn);  // the markers are found
    EXPECT_GE(o.black_level, b.black_dn);
    EXPECT_LT(o.black_level, o.grow_threshold);
    EXPECT_GE(o.black_level, o.grow_threshold - 8.0 - 1e-12);
    EXPECT_EQ(o.min_area_px, base.min_area_px);
    EXPECT_EQ(o.max_area_px, base.max_area_px);
    EXPECT_EQ(o.min_roundness, base.min_roundness);
    EXPECT_TRUE(o.Validate().empty()) << o.Validate();
  }
}

}  // namespace
}  // namespace mocap::capture
