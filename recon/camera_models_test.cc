#include "recon/camera_models.h"

#include <gtest/gtest.h>

#include <random>

#include "core/random_draws.h"

namespace mocap::recon {
namespace {

Camera PaperCamera() { return {PixelRadialModel::kId, 512, 512, {750, 752, 255.5, 254.0, 0.39e-7}}; }
Camera OpenCvCamera() {
  return {BrownConradyModel::kId, 512, 512, {740, 745, 250, 260, -0.12, 0.05, 0.001, -0.0007, 0.01}};
}

// Every model: unproject(project(p)) gives back p's ray, over the whole image.
class RoundTrip : public ::testing::TestWithParam<Camera> {};

TEST_P(RoundTrip, ProjectThenUnproject) {
  const Camera cam = GetParam();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> xy(-0.35, 0.35), z(0.5, 8.0);
  for (int i = 0; i < 2000; ++i) {
    const double depth = z(rng);
    const Eigen::Vector2d draw = Draw2(xy, rng);
    const Eigen::Vector3d p(draw.x() * depth, draw.y() * depth, depth);
    const Eigen::Vector2d uv = ImgFromCam(cam, p);
    const Eigen::Vector2d ray = CamFromImg(cam, uv);
    EXPECT_NEAR(ray.x(), p.x() / p.z(), 1e-9);
    EXPECT_NEAR(ray.y(), p.y() / p.z(), 1e-9);
  }
}

TEST_P(RoundTrip, UnprojectThenProject) {
  const Camera cam = GetParam();
  for (double u = 0; u < 512; u += 37.3) {
    for (double v = 0; v < 512; v += 41.1) {
      const Eigen::Vector2d ray = CamFromImg(cam, {u, v});
      const Eigen::Vector2d uv = ImgFromCam(cam, Eigen::Vector3d(ray.x(), ray.y(), 1.0));
      EXPECT_NEAR(uv.x(), u, 1e-7);
      EXPECT_NEAR(uv.y(), v, 1e-7);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllModels, RoundTrip, ::testing::Values(PaperCamera(), OpenCvCamera()));

TEST(PixelRadial, MatchesThePapersFormula) {
  // The paper: x' = (0.39e-7 |x|^2) x + x maps a distorted offset x to the corrected one x'.
  const Camera cam{PixelRadialModel::kId, 512, 512, {750, 750, 255.5, 255.5, 0.39e-7}};
  const Eigen::Vector2d distorted_offset(200.0, -150.0);
  const double scale = 1.0 + 0.39e-7 * distorted_offset.squaredNorm();
  const Eigen::Vector2d corrected = distorted_offset * scale;
  const Eigen::Vector2d uv =
      ImgFromCam(cam, Eigen::Vector3d(corrected.x() / 750.0, corrected.y() / 750.0, 1.0));
  EXPECT_NEAR(uv.x(), 255.5 + 200.0, 1e-9);
  EXPECT_NEAR(uv.y(), 255.5 - 150.0, 1e-9);
}

TEST(Registry, NamesRoundTrip) {
  EXPECT_EQ(CameraModelIdFromName("PIXEL_RADIAL"), PixelRadialModel::kId);
  EXPECT_EQ(CameraModelIdFromName("BROWN_CONRADY"), BrownConradyModel::kId);
  EXPECT_EQ(CameraModelIdFromName("FISHEYE_9000"), std::nullopt);
  EXPECT_EQ(CameraModelName(BrownConradyModel::kId), "BROWN_CONRADY");
  EXPECT_EQ(CameraModelNumParams(PixelRadialModel::kId), 5);
  EXPECT_EQ(CameraModelNumParams(42), -1);
}

}  // namespace
}  // namespace mocap::recon
