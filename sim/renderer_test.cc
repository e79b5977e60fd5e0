// The GL view's geometry (sim/renderer.h) on random cameras and scales: square pixels whose
// edges line up with the sensor's, the whole image inside the view with its margin; pixel and
// depth look-ups inside and outside the view; a bad scale named before any GL is made.

#include "sim/renderer.h"

#include <gtest/gtest.h>

#include <random>

#include "core/error.h"
#include "recon/camera_models.h"
#include "sim/gl_context.h"
#include "sim/test_support.h"

namespace mocap::sim {
namespace {

recon::RigCamera RandomSensor(std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(0, 1);
  recon::RigCamera camera;
  camera.intrinsics.width = 320 + static_cast<int>((*rng)() % 1600);
  camera.intrinsics.height = 240 + static_cast<int>((*rng)() % 1000);
  const double fy = 300 + 2000 * u(*rng), fx = fy * (0.95 + 0.1 * u(*rng));
  camera.intrinsics.params = {fx, fy, camera.intrinsics.width * (0.4 + 0.2 * u(*rng)),
                              camera.intrinsics.height * (0.4 + 0.2 * u(*rng)), 0};
  return camera;
}

TEST(GlView, ThePinholeViewCoversTheSensorEdgeToEdgeWithItsMargin) {
  std::mt19937_64 rng(101);
  std::uniform_real_distribution<double> scale(0.25, 1.0);
  for (int trial = 0; trial < 500; ++trial) {
    const recon::RigCamera camera = RandomSensor(&rng);
    const recon::Camera& k = camera.intrinsics;
    const GlView view = GlViewFor(camera, scale(rng));
    const double m = GlView::kMarginPx;
    // The ideal pinhole's ray through each image edge (pixel centres at integers, so the
    // image spans -0.5 .. size - 0.5), in GL pixels.
    const double left = view.focal * (-0.5 - k.cx()) / k.fx() + view.cx;
    const double right = view.focal * (k.width - 0.5 - k.cx()) / k.fx() + view.cx;
    const double top = view.focal * (-0.5 - k.cy()) / k.fy() + view.cy;
    const double bottom = view.focal * (k.height - 0.5 - k.cy()) / k.fy() + view.cy;
    SCOPED_TRACE("trial " + std::to_string(trial));
    EXPECT_NEAR(left, m - 0.5, 1e-9);  // the left and top edges on the margin's
    EXPECT_NEAR(top, m - 0.5, 1e-9);
    EXPECT_NEAR(bottom - top, view.scale * k.height, 1e-9);  // `scale` GL pixels per row
    EXPECT_LE(right, view.width - m - 0.5 + 1e-9);           // the rest inside the margin
    EXPECT_GT(right, view.width - m - 1.5);                  // ... by less than a pixel
    EXPECT_LE(bottom, view.height - m - 0.5 + 1e-9);
    EXPECT_GT(bottom, view.height - m - 1.5);
  }
}

// A lens that bends the image's edge outwards sees beyond the pinhole's edge: the view grows on
// that side so that every sensor pixel's ray has a depth (else nothing there hides a marker).
TEST(GlView, EverySensorPixelsRayThroughABarrelLensLiesInsideTheView) {
  std::mt19937_64 rng(104);
  std::uniform_real_distribution<double> u(0, 1);
  int lenses = 0, grown = 0;
  for (int trial = 0; trial < 300; ++trial) {
    recon::RigCamera camera;
    recon::Camera& k = camera.intrinsics;
    // The sweep's sensors and lenses (scenarios/sweep.cc): 4:3 or 16:9, half the shorter side
    // at 0.4-1 of the focal length (22-45 deg), barrel distortion up to k1 = -0.25; those that
    // fold their image (no real lens does) are left out.
    k.width = 480 + 16 * static_cast<int>(u(rng) * 50);
    k.height = u(rng) < 0.5 ? k.width * 3 / 4 : k.width * 9 / 16;
    const double fy = 0.5 * k.height / (0.4 + 0.6 * u(rng));
    k.model_id = recon::BrownConradyModel::kId;
    k.params = {fy,
                fy,
                k.width * (0.45 + 0.1 * u(rng)),
                k.height * (0.45 + 0.1 * u(rng)),
                -0.25 + 0.3 * u(rng),
                -0.02 + 0.12 * u(rng),
                0.002 * (u(rng) - 0.5),
                0.002 * (u(rng) - 0.5),
                0.04 * (u(rng) - 0.5)};
    if (!recon::LensProblem(k).empty()) continue;
    ++lenses;
    const double scale = 0.25 + 0.75 * u(rng);
    const GlView view = GlViewFor(camera, scale);
    grown += view.height > static_cast<int>(std::ceil(scale * k.height)) + 2 * GlView::kMarginPx;
    SCOPED_TRACE("trial " + std::to_string(trial));
    int outside = 0;
    for (double v = -0.5; v <= k.height - 0.5; v += std::min(7.0, k.height - 0.5 - v + 1e-9)) {
      for (double w = -0.5; w <= k.width - 0.5; w += std::min(7.0, k.width - 0.5 - w + 1e-9)) {
        const Eigen::Vector2d ray = recon::CamFromImg(k, Eigen::Vector2d(w, v));
        int i, j;
        outside += !view.PixelOf(ray.x(), ray.y(), &i, &j);
      }
    }
    EXPECT_EQ(outside, 0);
  }
  EXPECT_GT(lenses, 150);
  EXPECT_GT(grown, lenses / 3);  // many of these lenses see beyond the pinhole's margin
}

TEST(GlView, PixelAndDepthLookUpsAnswerInsideAndFarOutside) {
  std::mt19937_64 rng(102);
  const recon::RigCamera camera = RandomSensor(&rng);
  GlView view = GlViewFor(camera, 0.5);
  view.depth_m.assign(static_cast<size_t>(view.width) * view.height, GlView::kFarM);
  view.depth_m[static_cast<size_t>(7) * view.width + 9] = 2.5f;
  // The ray to GL pixel (9, 7), and rays beyond each side of the view.
  const double xn = (9 - view.cx) / view.focal, yn = (7 - view.cy) / view.focal;
  int i = -1, j = -1;
  ASSERT_TRUE(view.PixelOf(xn, yn, &i, &j));
  EXPECT_EQ(i, 9);
  EXPECT_EQ(j, 7);
  EXPECT_EQ(view.DepthAt(xn, yn), 2.5f);
  const double beyond_x = (view.width + 1 - view.cx) / view.focal;
  const double beyond_y = (view.height + 1 - view.cy) / view.focal;
  EXPECT_FALSE(view.PixelOf(beyond_x, yn, &i, &j));
  EXPECT_FALSE(view.PixelOf(xn, beyond_y, &i, &j));
  EXPECT_FALSE(view.PixelOf((-1 - view.cx) / view.focal, yn, &i, &j));
  EXPECT_EQ(view.DepthAt(beyond_x, yn), GlView::kFarM);
}

TEST(SceneRenderer, AScaleOutsideItsRangeIsNamedBeforeAnyGl) {
  const auto model = StandardModel();
  std::mt19937_64 rng(103);
  recon::Rig rig;
  rig.cameras.push_back(RandomSensor(&rng));
  for (const double bad : {0.1, 1.5}) {
    try {
      SceneRenderer renderer(model->model(), GlBackend::kAuto, rig, bad);
      ADD_FAILURE() << "scale " << bad << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("gl_scale"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace mocap::sim
