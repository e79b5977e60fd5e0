// The GL view's geometry (sim/renderer.h) on random cameras and scales: square pixels whose
// edges line up with the sensor's, the whole image inside the view with its margin; pixel and
// depth look-ups inside and outside the view; a bad scale named before any GL is made.

#include "sim/renderer.h"

#include <gtest/gtest.h>

#include <random>

#include "core/error.h"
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
