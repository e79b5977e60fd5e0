// Detection of a frame set, each camera with thresholds from its own sensor
// (capture/frame_set_detector.h): per-camera estimates, their renewal, fixed settings, missing
// cameras and bad input.

#include "capture/frame_set_detector.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/error.h"

namespace mocap::capture {
namespace {

// A 320 x 240 Mono8 frame: `black` DN with Gaussian read noise, and flat disks of radius 3 px at
// `black` + 150 DN centred on `centres` (whole pixels, so the centroid is the centre).
Image SensorFrame(double black, double noise, const std::vector<Eigen::Vector2i>& centres,
                  std::mt19937_64* rng) {
  std::normal_distribution<double> read(0, noise);
  Image image(320, 240);
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      double level = black;
      for (const Eigen::Vector2i& c : centres) {
        if ((x - c.x()) * (x - c.x()) + (y - c.y()) * (y - c.y()) <= 9) level = black + 150;
      }
      image.at(x, y) = static_cast<uint8_t>(std::clamp(std::round(level + read(*rng)), 0.0, 255.0));
    }
  }
  return image;
}

std::vector<Eigen::Vector2i> DrawCentres(int n, std::mt19937_64* rng) {
  std::vector<Eigen::Vector2i> out;
  while (static_cast<int>(out.size()) < n) {
    const int x = 10 + static_cast<int>((*rng)() % 300);  // drawn in order in every build
    const Eigen::Vector2i c(x, 10 + static_cast<int>((*rng)() % 220));
    if (std::all_of(out.begin(), out.end(),
                    [&](const Eigen::Vector2i& o) { return (o - c).norm() > 12; })) {
      out.push_back(c);
    }
  }
  return out;
}

Frame CameraFrame(int camera, Image image) {
  Frame f;
  f.camera = camera;
  f.image = std::move(image);
  return f;
}

TEST(FrameSetDetector, EachCameraGetsThresholdsFromItsOwnSensorAndFindsItsMarkers) {
  std::mt19937_64 rng(71);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 4; ++trial) {
    const int cameras = 3;
    FrameSetDetector detector(cameras);
    FrameSet set;
    set.frame_id = 17 + trial;
    std::vector<std::vector<Eigen::Vector2i>> centres(cameras);
    for (int c = 0; c < cameras; ++c) {
      const double noise = 0.5 + 3 * u(rng);
      centres[c] = DrawCentres(5, &rng);
      set.frames.push_back(
          CameraFrame(c, SensorFrame(3 * noise + 20 * u(rng), noise, centres[c], &rng)));
    }
    const recon::ObservationFrame points = detector.Detect(set);
    EXPECT_EQ(points.frame_id, set.frame_id);
    ASSERT_EQ(static_cast<int>(points.cameras.size()), cameras);
    for (int c = 0; c < cameras; ++c) {
      ASSERT_TRUE(detector.cameras()[c].has_value());
      const CameraThresholds& chosen = *detector.cameras()[c];
      EXPECT_TRUE(chosen.estimated);
      const DetectorOptions expected = ThresholdsFor(EstimateBackground(set.frames[c].image));
      EXPECT_EQ(chosen.options.seed_threshold, expected.seed_threshold) << "camera " << c;
      EXPECT_EQ(chosen.options.grow_threshold, expected.grow_threshold) << "camera " << c;
      ASSERT_EQ(points.cameras[c].size(), centres[c].size()) << "camera " << c;
      for (const Eigen::Vector2i& centre : centres[c]) {
        const bool found = std::any_of(points.cameras[c].begin(), points.cameras[c].end(),
                                       [&](const recon::ImagePoint& p) {
                                         return (p.pixel - centre.cast<double>()).norm() < 0.3;
                                       });
        EXPECT_TRUE(found) << "camera " << c << " marker at " << centre.transpose();
      }
    }
  }
}

// The estimate is renewed every `reestimate_frames` frames of a camera, from that frame: a
// camera whose black level drifts gets thresholds for its new level at the next renewal.
TEST(FrameSetDetector, ThresholdsAreRenewedEveryReestimateFramesOfACamera) {
  std::mt19937_64 rng(72);
  DetectionSettings settings;
  settings.reestimate_frames = 3;
  FrameSetDetector detector(2, settings);
  const std::vector<Eigen::Vector2i> centres = DrawCentres(4, &rng);
  double estimated_from = -1;
  for (int k = 0; k < 10; ++k) {
    const double black = 5 + 2 * k;  // drifts by 2 DN a frame
    FrameSet set;
    set.frame_id = k;
    set.frames.push_back(CameraFrame(0, SensorFrame(black, 1.0, centres, &rng)));
    if (k % 2 == 0)
      set.frames.push_back(CameraFrame(1, SensorFrame(30 + 3 * k, 1.0, centres, &rng)));
    detector.Detect(set);
    if (k % 3 == 0) estimated_from = black;  // frames 0, 3, 6, 9
    ASSERT_TRUE(detector.cameras()[0].has_value());
    EXPECT_NEAR(detector.cameras()[0]->background.black_dn, estimated_from, 1.0) << "frame " << k;
  }
  // Camera 1 delivered 5 frames (sets 0, 2, 4, 6, 8): renewed at its own 1st and 4th (set 6),
  // not by the sets it missed.
  ASSERT_TRUE(detector.cameras()[1].has_value());
  EXPECT_TRUE(detector.cameras()[1]->estimated);
  EXPECT_NEAR(detector.cameras()[1]->background.black_dn, 30 + 3 * 6, 1.0);
}

TEST(FrameSetDetector, FixedSettingsAreUsedAsGivenAndAMissingCameraHasNone) {
  std::mt19937_64 rng(73);
  DetectionSettings settings;
  settings.adaptive = false;
  settings.options.seed_threshold = 90;
  settings.options.grow_threshold = 60;
  settings.options.min_peak = 90;
  FrameSetDetector detector(3, settings);
  const std::vector<Eigen::Vector2i> centres = DrawCentres(3, &rng);
  FrameSet set;
  set.frames.push_back(CameraFrame(2, SensorFrame(10, 1.0, centres, &rng)));
  const recon::ObservationFrame points = detector.Detect(set);
  ASSERT_TRUE(detector.cameras()[2].has_value());
  EXPECT_FALSE(detector.cameras()[2]->estimated);
  EXPECT_EQ(detector.cameras()[2]->options.seed_threshold, 90);
  EXPECT_EQ(detector.cameras()[2]->options.grow_threshold, 60);
  EXPECT_EQ(points.cameras[2].size(), centres.size());
  for (int c : {0, 1}) {
    EXPECT_FALSE(detector.cameras()[c].has_value()) << "camera " << c;
    EXPECT_TRUE(points.cameras[c].empty()) << "camera " << c;
  }
}

TEST(FrameSetDetector, BadSettingsAndACameraOutsideTheRigAreNamed) {
  DetectionSettings settings;
  settings.reestimate_frames = 0;
  try {
    FrameSetDetector detector(2, settings);
    FAIL() << "reestimate_frames 0 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("reestimate_frames"), std::string::npos) << e.what();
  }
  settings = DetectionSettings();
  settings.options.min_area_px = -1;
  EXPECT_THROW(FrameSetDetector(2, settings), InputError);
  FrameSetDetector detector(2);
  FrameSet set;
  set.frame_id = 5;
  set.frames.push_back(CameraFrame(2, Image(16, 16)));
  try {
    detector.Detect(set);
    FAIL() << "camera 2 of 2 accepted";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("camera index 2"), std::string::npos) << message;
    EXPECT_NE(message.find("frame set 5"), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace mocap::capture
