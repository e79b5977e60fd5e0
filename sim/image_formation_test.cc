// Image formation without a GL pass (an empty scene's view): a marker's light and centroid
// where the camera model puts the sphere, an exposure's sweep centred on its middle, the
// sensor's black level and noise as set, frames repeatable by their seed, bad options named.

#include "sim/image_formation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/error.h"
#include "core/random_draws.h"
#include "sim/renderer.h"
#include "sim/studio.h"

namespace mocap::sim {
namespace {

// A 640 x 480 camera 4 m from the origin, looking at it, with the paper's radial distortion.
recon::RigCamera FormingCamera() {
  PlacedCamera placed;
  placed.name = "cam0";
  placed.position_m = Eigen::Vector3d(4, 0, 1.5);
  placed.look_at_m = Eigen::Vector3d(0, 0, 1);
  placed.width = 640;
  placed.height = 480;
  placed.focal_px = 800;
  placed.distortion = {0.39e-7};
  return MakePlacedRig({placed}, RingRigOptions()).cameras[0];
}

// The GL view of an empty studio: nothing in front of the markers, no shade.
GlView EmptyView(const recon::RigCamera& camera, double scale) {
  GlView view = GlViewFor(camera, scale);
  view.depth_m.assign(static_cast<size_t>(view.width) * view.height, GlView::kFarM);
  view.shade.assign(static_cast<size_t>(view.width) * view.height, 0);
  return view;
}

struct Light {
  double sum = 0;  // DN over black
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  double spread_along = 0, spread_across = 0;  // second moments along and across `axis`, px^2
};

Light LightOf(const Image& image, double black,
              const Eigen::Vector2d& axis = Eigen::Vector2d::UnitX()) {
  Light l;
  for (int v = 0; v < image.height; ++v) {
    for (int u = 0; u < image.width; ++u) {
      const double w = image.at(u, v) - black;
      if (w <= 0) continue;
      l.sum += w;
      l.centroid += w * Eigen::Vector2d(u, v);
    }
  }
  l.centroid /= l.sum;
  const Eigen::Vector2d across(-axis.y(), axis.x());
  for (int v = 0; v < image.height; ++v) {
    for (int u = 0; u < image.width; ++u) {
      const double w = image.at(u, v) - black;
      if (w <= 0) continue;
      const Eigen::Vector2d d = Eigen::Vector2d(u, v) - l.centroid;
      l.spread_along += w * d.dot(axis) * d.dot(axis);
      l.spread_across += w * d.dot(across) * d.dot(across);
    }
  }
  l.spread_along /= l.sum;
  l.spread_across /= l.sum;
  return l;
}

ImageFormationOptions NoiseFree() {
  ImageFormationOptions o;
  o.noise = false;
  o.marker_level_dn = 200;
  return o;
}

// The camera, a noise-free sensor and the empty studio's view, for the tests of the light alone.
class NoiseFreeImageFormation : public testing::Test {
 protected:
  const recon::RigCamera camera = FormingCamera();
  const ImageFormationOptions options = NoiseFree();
  const ImageFormer former{camera, options};
  const GlView view = EmptyView(camera, options.gl_scale);
};

// Random marker places in view: the light is the marker level times the sphere's image area
// (its solid angle through the lens's magnification there, within 3%), its centroid the
// projected centre (within 0.05 px), whatever the place and depth.
TEST_F(NoiseFreeImageFormation, AStillMarkersLightAndCentroidAreWhereTheLensPutsIt) {
  std::mt19937_64 rng(61);
  std::uniform_real_distribution<double> u(-1, 1);
  int formed = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const Eigen::Vector3d draw = Draw3(u, rng);  // one at a time: the same case in every build
    const Eigen::Vector3d centre(1.5 * draw.x(), 1.2 * draw.y(), 1 + 0.8 * draw.z());
    const double r = 0.0125;
    const std::optional<Eigen::Vector2d> pixel = camera.Project(centre);
    ASSERT_TRUE(pixel.has_value());
    if (pixel->x() < 20 || pixel->y() < 20 || pixel->x() > 620 || pixel->y() > 460) continue;
    Image image;
    former.Form(view, {{centre, centre, r}}, 1, &image);
    ASSERT_EQ(image.width, 640);
    ASSERT_EQ(image.height, 480);
    const Light light = LightOf(image, options.black_level_dn);
    const double depth = (camera.cam_from_world * centre).z();
    // The lens's magnification at that pixel, from the projections of two small offsets.
    const Eigen::Vector3d p = camera.cam_from_world * centre;
    const double h = 1e-4;
    const Eigen::Vector2d dx =
        *camera.Project(camera.cam_from_world.Inverse() * (p + Eigen::Vector3d(h, 0, 0))) - *pixel;
    const Eigen::Vector2d dy =
        *camera.Project(camera.cam_from_world.Inverse() * (p + Eigen::Vector3d(0, h, 0))) - *pixel;
    // A sphere subtends pi (r / d)^2; a steradian at angle theta off the axis covers the
    // normalized plane's 1 / cos^3 theta, which brings in d / z beside the offsets' Jacobian.
    const double area =
        M_PI * r * r * std::abs(dx.x() * dy.y() - dx.y() * dy.x()) / (h * h) * p.norm() / p.z();
    SCOPED_TRACE("trial " + std::to_string(trial) + " at depth " + std::to_string(depth));
    EXPECT_NEAR(light.sum, options.marker_level_dn * area, 0.03 * options.marker_level_dn * area);
    EXPECT_LT((light.centroid - *pixel).norm(), 0.05);
    ++formed;
  }
  EXPECT_GE(formed, 8);  // most draws land inside the image
}

// A marker moving during the exposure: its image is centred on the middle of its path and
// drawn out along it.
TEST_F(NoiseFreeImageFormation, AMovingMarkerIsSweptAlongItsPathAboutItsMiddle) {
  std::mt19937_64 rng(62);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 8; ++trial) {
    const Eigen::Vector3d draw = Draw3(u, rng);
    const Eigen::Vector3d middle(0.8 * draw.x(), 0.8 * draw.y(), 1 + 0.5 * draw.z());
    const Eigen::Vector2d across = Draw2(u, rng);  // up to 8 px across the view
    const Eigen::Vector3d half(0, 0.02 * across.x(), 0.02 * across.y());
    Image image;
    former.Form(view, {{middle - half, middle + half, 0.0125}}, 1, &image);
    const Eigen::Vector2d from = *camera.Project(middle - half),
                          to = *camera.Project(middle + half);
    const Eigen::Vector2d axis = (to - from).normalized();
    const Light light = LightOf(image, options.black_level_dn, axis);
    const Light still = [&] {
      Image still_image;
      former.Form(view, {{middle, middle, 0.0125}}, 1, &still_image);
      return LightOf(still_image, options.black_level_dn, axis);
    }();
    SCOPED_TRACE("trial " + std::to_string(trial));
    EXPECT_LT((light.centroid - *camera.Project(middle)).norm(), 0.1);
    // The exposure is sampled at N evenly spaced instants, ends included (one per 0.2 px of
    // sweep, at most 24): a sweep of length L adds their spread, L^2 (N + 1) / (12 (N - 1))
    // (L^2 / 12 as N grows), along it and nothing across.
    const double length = (to - from).norm();
    const int instants = std::clamp(static_cast<int>(std::ceil(length / 0.2)) + 1, 2, 24);
    const double spread = length * length * (instants + 1) / (12.0 * (instants - 1));
    EXPECT_NEAR(light.spread_along - still.spread_along, spread, 0.1 * spread + 0.05);
    EXPECT_NEAR(light.spread_across, still.spread_across, 0.05 * still.spread_across + 0.02);
  }
}

// An empty frame with noise: its mean is the black level, its spread the read noise with the
// rounding's own; the same seed gives the same frame, another frame's seed another.
TEST(ImageFormation, TheSensorsBlackLevelAndNoiseAreAsSetAndRepeatByTheirSeed) {
  const recon::RigCamera camera = FormingCamera();
  ImageFormationOptions options;
  options.black_level_dn = 12;
  options.read_noise_dn = 2.5;
  const ImageFormer former(camera, options);
  const GlView view = EmptyView(camera, options.gl_scale);
  const uint64_t seed = FrameNoiseSeed(7, 100, 0);
  Image a, b, c;
  former.Form(view, {}, seed, &a);
  former.Form(view, {}, seed, &b);
  former.Form(view, {}, FrameNoiseSeed(7, 101, 0), &c);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  double sum = 0, sum2 = 0;
  for (uint8_t v : a.pixels) {
    sum += v;
    sum2 += static_cast<double>(v) * v;
  }
  const double n = static_cast<double>(a.pixels.size());
  const double mean = sum / n, sigma = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, options.black_level_dn, 0.05);
  EXPECT_NEAR(sigma, std::sqrt(2.5 * 2.5 + 1.0 / 12), 0.05 * 2.5);
  // Each camera and frame its own seed.
  EXPECT_NE(FrameNoiseSeed(7, 100, 0), FrameNoiseSeed(7, 100, 1));
  EXPECT_NE(FrameNoiseSeed(7, 100, 0), FrameNoiseSeed(8, 100, 0));
}

TEST(ImageFormation, BadOptionsAreNamed) {
  const recon::RigCamera camera = FormingCamera();
  const std::vector<std::pair<std::string, std::function<void(ImageFormationOptions*)>>> cases = {
      {"supersampling", [](ImageFormationOptions* o) { o->supersampling = 0; }},
      {"psf_sigma_px", [](ImageFormationOptions* o) { o->psf_sigma_px = -1; }},
      {"gl_scale", [](ImageFormationOptions* o) { o->gl_scale = 2; }},
      {"marker_level_dn", [](ImageFormationOptions* o) { o->marker_level_dn = 0; }},
      {"body_gain", [](ImageFormationOptions* o) { o->body_gain = 3; }},
      {"black_level_dn", [](ImageFormationOptions* o) { o->black_level_dn = 200; }},
      {"read_noise_dn", [](ImageFormationOptions* o) { o->read_noise_dn = std::nan(""); }},
      {"shot_noise_dn2_per_dn", [](ImageFormationOptions* o) { o->shot_noise_dn2_per_dn = -0.1; }},
  };
  for (const auto& [field, spoil] : cases) {
    ImageFormationOptions options;
    spoil(&options);
    EXPECT_NE(options.Validate().find(field), std::string::npos)
        << field << ": " << options.Validate();
    try {
      ImageFormer former(camera, options);
      ADD_FAILURE() << field << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
  EXPECT_TRUE(ImageFormationOptions().Validate().empty());
}

}  // namespace
}  // namespace mocap::sim
