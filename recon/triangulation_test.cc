// The triangulation's Cramer-Rao bound against the triangulation itself on random rigs.

#include "recon/triangulation.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "core/random_draws.h"
#include "recon/correspondence.h"
#include "sim/studio.h"

namespace mocap::recon {
namespace {

// The triangulation bound against the triangulation itself: on random rigs (2 to 8 cameras of
// random lens, distance and aim, the paper's distortion) and random points, the mean squared error
// of TriangulateViews under Gaussian pixel noise comes within a few percent of the bound, and
// never below it by more than the sampling error (no unbiased estimate can beat it).
TEST(TriangulationCrlb, IsWhatTheTriangulationReaches) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0, 1);
  std::normal_distribution<double> gauss(0, 1);
  constexpr double kSigmaPx = 0.3;
  constexpr int kTrials = 1500;
  for (int rig_draw = 0; rig_draw < 12; ++rig_draw) {
    sim::RingRigOptions o;
    o.cameras = 2 + rig_draw % 7;
    o.radius_m = 2.5 + 3 * unit(rng);
    o.height_m = 1 + 2.5 * unit(rng);
    o.focal_px = 500 + 700 * unit(rng);
    o.aim_spread_m = 0.3;
    o.seed = rig_draw + 1;
    const Rig rig = sim::MakeRingRig(o);
    const Eigen::Vector3d draw = Draw3(unit, rng);
    const Eigen::Vector3d p(draw.x() - 0.5, draw.y() - 0.5, 0.2 + 1.6 * draw.z());
    std::vector<const RigCamera*> cameras;
    for (const RigCamera& c : rig.cameras) cameras.push_back(&c);
    const std::optional<double> bound = TriangulationCrlbTrace(cameras, p);
    ASSERT_TRUE(bound) << "rig " << rig_draw;
    double sum_sq = 0;
    int solved = 0;
    for (int t = 0; t < kTrials; ++t) {
      ObservationFrame frame;
      std::vector<RayView> views;
      for (size_t c = 0; c < rig.cameras.size(); ++c) {
        const Eigen::Vector2d pixel = *rig.cameras[c].Project(p) + kSigmaPx * Draw2(gauss, rng);
        frame.cameras.push_back({ImagePoint{pixel}});
        views.push_back({static_cast<int>(c), 0});
      }
      const PreparedFrame prepared(rig, frame);
      const std::optional<Point3D> q = TriangulateViews(prepared, views);
      if (!q) continue;
      sum_sq += (q->position - p).squaredNorm();
      ++solved;
    }
    ASSERT_EQ(solved, kTrials);
    const double ratio = sum_sq / solved / (*bound * kSigmaPx * kSigmaPx);
    std::printf("rig %d (%d cameras): mean squared error %.3f x the bound\n", rig_draw, o.cameras,
                ratio);
    // The sampling error of a mean of squares over 1500 trials is about 3%.
    EXPECT_GT(ratio, 0.9) << "rig " << rig_draw << ": " << o.cameras << " cameras";
    EXPECT_LT(ratio, 1.1) << "rig " << rig_draw << ": " << o.cameras << " cameras";
  }
}

// Fewer than two views, or two along one line, bound nothing.
TEST(TriangulationCrlb, NeedsTwoViewsThatPinThePointDown) {
  const Rig rig = sim::MakeRingRig({});
  const Eigen::Vector3d p(0.1, 0.2, 1.0);
  EXPECT_FALSE(TriangulationCrlbTrace({&rig.cameras[0]}, p));
  EXPECT_FALSE(TriangulationCrlbTrace({&rig.cameras[0], &rig.cameras[0]}, p));
  EXPECT_TRUE(TriangulationCrlbTrace({&rig.cameras[0], &rig.cameras[1]}, p));
}

}  // namespace
}  // namespace mocap::recon
