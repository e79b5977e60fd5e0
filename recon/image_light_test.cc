#include "recon/image_light.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace mocap::recon {
namespace {

// A camera of either lens model, aimed anywhere, with a real lens's distortion.
RigCamera RandomCamera(std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(0, 1);
  RigCamera cam;
  cam.name = "cam";
  cam.intrinsics.width = 640 + static_cast<int>(u(*rng) * 640);
  cam.intrinsics.height = cam.intrinsics.width * 3 / 4;
  const double f = cam.intrinsics.width * (0.6 + 0.8 * u(*rng));
  const double cx = cam.intrinsics.width / 2.0 + 5 * (u(*rng) - 0.5),
               cy = cam.intrinsics.height / 2.0;
  if (u(*rng) < 0.5) {
    cam.intrinsics.model_id = PixelRadialModel::kId;
    cam.intrinsics.params = {f, f, cx, cy, -0.2 / (f * f) * u(*rng)};
  } else {
    cam.intrinsics.model_id = BrownConradyModel::kId;
    cam.intrinsics.params = {f,
                             f,
                             cx,
                             cy,
                             -0.2 * u(*rng),
                             0.05 * u(*rng),
                             0.001 * (u(*rng) - 0.5),
                             0.001 * (u(*rng) - 0.5),
                             0};
  }
  const Eigen::Vector4d q(u(*rng) - 0.5, u(*rng) - 0.5, u(*rng) - 0.5, u(*rng) - 0.5);
  cam.cam_from_world.rotation = Eigen::Quaterniond(q.normalized());
  cam.cam_from_world.translation =
      Eigen::Vector3d(u(*rng), u(*rng), u(*rng)) * 4 - Eigen::Vector3d(2, 2, 2);
  return cam;
}

// A point in the camera's view, 1.5-6 m away, anywhere in the image but its outer tenth.
Eigen::Vector3d PointInView(const RigCamera& cam, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(0, 1);
  const double f = cam.intrinsics.fx();
  const double z = 1.5 + 4.5 * u(*rng);
  const double x = (u(*rng) - 0.5) * 0.8 * cam.intrinsics.width / f * z;
  const double y = (u(*rng) - 0.5) * 0.8 * cam.intrinsics.height / f * z;
  return cam.cam_from_world.Inverse() * Eigen::Vector3d(x, y, z);
}

// The image area of a marker-sized disk facing the camera at p, per square metre of the disk:
// its rim projected, the polygon's area.
double DiskImageAreaPerM2(const RigCamera& cam, const Eigen::Vector3d& p) {
  constexpr double kRadius = 0.0125;
  constexpr int kRim = 256;
  const Eigen::Vector3d along = (p - cam.CenterInWorld()).normalized();
  const Eigen::Vector3d a = along.cross(Eigen::Vector3d::UnitZ()).normalized(), b = along.cross(a);
  std::vector<Eigen::Vector2d> rim;
  for (int k = 0; k < kRim; ++k) {
    const double t = 2 * M_PI * k / kRim;
    rim.push_back(*cam.Project(p + kRadius * (std::cos(t) * a + std::sin(t) * b)));
  }
  double twice_area = 0;
  for (int k = 0; k < kRim; ++k) {
    const Eigen::Vector2d &p0 = rim[k], &p1 = rim[(k + 1) % kRim];
    twice_area += p0.x() * p1.y() - p1.x() * p0.y();
  }
  return std::abs(twice_area) / 2 / (M_PI * kRadius * kRadius);
}

TEST(ImageMagnification, IsTheImageAreaOfADiskFacingTheCameraAnywhereInViewThroughEitherLens) {
  std::mt19937_64 rng(20261223);
  for (int trial = 0; trial < 200; ++trial) {
    const RigCamera cam = RandomCamera(&rng);
    const Eigen::Vector3d p = PointInView(cam, &rng);
    const double expected = DiskImageAreaPerM2(cam, p);
    EXPECT_NEAR(ImageMagnification(cam, p) / expected, 1.0, 0.01) << "trial " << trial;
  }
  // Behind the camera: not known.
  std::mt19937_64 again(1);
  const RigCamera cam = RandomCamera(&again);
  const Eigen::Vector3d behind = cam.cam_from_world.Inverse() * Eigen::Vector3d(0, 0, -2);
  EXPECT_TRUE(std::isnan(ImageMagnification(cam, behind)));
}

// Markers anywhere in view, a fifth of them partly hidden (any share of their light), their
// light noisy by 5 %: the learned light tells each image's share within the noise, and the
// partly hidden ones from the whole.
TEST(ImageLight, LearnsAWholeMarkersLightAndTellsEachImagesShare) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, 0.05);
  constexpr int kCameras = 3;
  std::vector<RigCamera> cams;
  for (int c = 0; c < kCameras; ++c) cams.push_back(RandomCamera(&rng));
  // Each camera's own gain: its sensor, its exposure.
  std::vector<double> gain(kCameras);
  for (double& g : gain) g = 1e-4 * (0.5 + u(rng));
  ImageLight light(kCameras);
  auto image_of = [&](int c, const Eigen::Vector3d& p, double share) {
    return static_cast<float>(gain[c] * ImageMagnification(cams[c], p) * share * (1 + noise(rng)));
  };
  for (int k = 0; k < ImageLight::kMinImages - 1; ++k) {
    const Eigen::Vector3d p = PointInView(cams[0], &rng);
    light.Learn(cams[0], 0, p, image_of(0, p, 1));
  }
  const Eigen::Vector3d first = PointInView(cams[0], &rng);
  EXPECT_TRUE(std::isnan(light.Share(cams[0], 0, first, image_of(0, first, 1))))
      << "known before kMinImages";
  for (int k = 0; k < 2000; ++k) {
    const int c = k % kCameras;
    const Eigen::Vector3d p = PointInView(cams[c], &rng);
    const double share = u(rng) < 0.2 ? u(rng) : 1.0;
    light.Learn(cams[c], c, p, image_of(c, p, share));
  }
  int judged = 0;
  for (int k = 0; k < 600; ++k) {
    const int c = k % kCameras;
    const Eigen::Vector3d p = PointInView(cams[c], &rng);
    const double share = k % 2 == 0 ? 1.0 : 0.05 + 0.6 * u(rng);
    const double told = light.Share(cams[c], c, p, image_of(c, p, share));
    ASSERT_TRUE(std::isfinite(told));
    // The noise (5 %, 3 sigma) and the median's shift by the partly hidden fifth learned.
    EXPECT_NEAR(told / share, 1.0, 0.2) << "camera " << c << ", share " << share;
    judged += share == 1.0 ? told >= 0.8 : told < 0.8;
  }
  EXPECT_GE(judged, 597) << "images told whole or not by the 0.8 rule";
  EXPECT_TRUE(std::isnan(light.Share(cams[0], 0, first, 0))) << "an image of unknown intensity";
}

}  // namespace
}  // namespace mocap::recon
