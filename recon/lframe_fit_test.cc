// The L-frame fit on random rigs: cameras that see the frame's long arm the other way round
// are mended, a camera whose image disagrees is left out and named, and a frame that does not
// have the known shape is refused with its residual.

#include "recon/lframe_fit.h"

#include <gtest/gtest.h>

#include <random>

#include "core/random_draws.h"
#include "sim/studio.h"

namespace mocap::recon {
namespace {

const std::array<Eigen::Vector3d, 4> kKnown = {
    Eigen::Vector3d(0, 0, 0.03), Eigen::Vector3d(0.35, 0, 0.03), Eigen::Vector3d(0.8, 0, 0.03),
    Eigen::Vector3d(0, 0.5, 0.03)};

// A random ring (3-12 cameras, 2-6 m out, 1.5-4 m up) and the frame laid at a random place and
// heading on the floor; the cameras' world is the solve's (the rig's own frame).
struct Draw {
  Rig rig;
  Rigid3d world_from_rig;                 // the true alignment
  std::array<Eigen::Vector3d, 4> in_rig;  // the frame's markers in the rig's frame
};

Draw RandomDraw(std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(0, 1);
  sim::RingRigOptions o;
  o.cameras = 3 + static_cast<int>(u(*rng) * 10);
  o.radius_m = 2 + 4 * u(*rng);
  o.height_m = 1.5 + 2.5 * u(*rng);
  o.width = 640;
  o.height = 480;
  o.focal_px = 600 + 600 * u(*rng);
  o.aim = Eigen::Vector3d(0, 0, 0.5);
  o.seed = (*rng)();
  Draw d;
  d.rig = sim::MakeRingRig(o);
  // The frame somewhere near the centre, turned; the rig's frame is the world moved by a
  // random rigid motion (as a wand solve leaves it).
  const double heading = 2 * M_PI * u(*rng);
  Rigid3d world_from_frame;
  world_from_frame.rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector2d at = Draw2(u, *rng);
  world_from_frame.translation = Eigen::Vector3d(at.x() - 0.5, at.y() - 0.5, 0);
  const Eigen::Vector2d axis = Draw2(u, *rng);
  const double angle = u(*rng) * M_PI;
  d.world_from_rig.rotation = Eigen::Quaterniond(
      Eigen::AngleAxisd(angle, Eigen::Vector3d(axis.x(), axis.y(), 1).normalized()));
  d.world_from_rig.translation = Draw3(u, *rng);
  const Rigid3d rig_from_world = d.world_from_rig.Inverse();
  for (RigCamera& c : d.rig.cameras) c.cam_from_world = c.cam_from_world * d.world_from_rig;
  for (int k = 0; k < 4; ++k) d.in_rig[k] = rig_from_world * (world_from_frame * kKnown[k]);
  // The frame's known shape is its own frame: the fit's world is the frame's.
  d.world_from_rig = world_from_frame.Inverse() * d.world_from_rig;
  return d;
}

std::vector<std::optional<LFrameImage>> Images(const Draw& d, double noise_px,
                                               std::mt19937_64* rng) {
  std::normal_distribution<double> g(0, noise_px);
  std::vector<std::optional<LFrameImage>> images(d.rig.cameras.size());
  for (size_t c = 0; c < d.rig.cameras.size(); ++c) {
    LFrameImage im;
    bool seen = true;
    for (int k = 0; k < 4 && seen; ++k) {
      const auto p = d.rig.cameras[c].Project(d.in_rig[k]);
      seen = p.has_value();
      if (seen) im[k] = *p + Draw2(g, *rng);
    }
    if (seen) images[c] = im;
  }
  return images;
}

TEST(LFrameFit, MendsCamerasThatSeeTheArmTheOtherWayRound) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(0, 1);
  int mended = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Draw d = RandomDraw(&rng);
    std::vector<std::optional<LFrameImage>> images = Images(d, 0.05, &rng);
    std::vector<int> swapped;
    for (size_t c = 0; c < images.size(); ++c) {
      // Up to all cameras but one the wrong way round (the others must outvote none of them).
      if (images[c] && u(rng) < 0.5 && swapped.size() + 1 < images.size()) {
        std::swap((*images[c])[0], (*images[c])[2]);
        swapped.push_back(static_cast<int>(c));
      }
    }
    const LFrameFit fit = FitLFrame(d.rig.cameras, images, kKnown);
    SCOPED_TRACE("trial " + std::to_string(trial) + ", " + std::to_string(d.rig.cameras.size()) +
                 " cameras");
    ASSERT_TRUE(fit.fitted);
    EXPECT_EQ(fit.problem, "");
    EXPECT_EQ(fit.relabeled, swapped);
    EXPECT_TRUE(fit.left_out.empty());
    EXPECT_LT(fit.residual_mm, 1.0);
    const Rigid3d error = fit.world_from_solve * d.world_from_rig.Inverse();
    EXPECT_LT(error.translation.norm(), 0.002);
    EXPECT_LT(Eigen::AngleAxisd(error.rotation).angle() * 180 / M_PI, 0.2);
    mended += static_cast<int>(swapped.size());
  }
  EXPECT_GT(mended, 60);  // the draw did swap cameras
}

// One camera's image of another thing (its points moved 30 px): left out, named, the rest fit.
TEST(LFrameFit, LeavesOutACameraThatDisagrees) {
  std::mt19937_64 rng(8);
  for (int trial = 0; trial < 20; ++trial) {
    Draw d = RandomDraw(&rng);
    std::vector<std::optional<LFrameImage>> images = Images(d, 0.05, &rng);
    std::vector<int> seeing;
    for (size_t c = 0; c < images.size(); ++c) {
      if (images[c]) seeing.push_back(static_cast<int>(c));
    }
    if (seeing.size() < 4) continue;
    const int odd = seeing[trial % seeing.size()];
    (*images[odd])[1] += Eigen::Vector2d(30, -20);
    const LFrameFit fit = FitLFrame(d.rig.cameras, images, kKnown);
    SCOPED_TRACE("trial " + std::to_string(trial));
    ASSERT_TRUE(fit.fitted);
    EXPECT_EQ(fit.left_out, std::vector<int>{odd});
    EXPECT_EQ(fit.problem, "");
    EXPECT_LT(fit.residual_mm, 1.0);
  }
}

// A frame that is not the known one (its long arm 5 cm longer): the fit is refused, by its
// residual.
TEST(LFrameFit, RefusesAFrameOfAnotherShape) {
  std::mt19937_64 rng(12);
  const Draw d = RandomDraw(&rng);
  std::array<Eigen::Vector3d, 4> wrong = kKnown;
  wrong[2].x() += 0.05;
  const LFrameFit fit = FitLFrame(d.rig.cameras, Images(d, 0.05, &rng), wrong);
  ASSERT_TRUE(fit.fitted);
  EXPECT_GT(fit.residual_mm, 2.0);
  EXPECT_NE(fit.problem.find("L-frame residual"), std::string::npos) << fit.problem;
}

}  // namespace
}  // namespace mocap::recon
