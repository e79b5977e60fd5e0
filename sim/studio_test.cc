#include "sim/studio.h"

#include <gtest/gtest.h>

namespace mocap::sim {
namespace {

// The default rig covers the capture volume: every point seen by >= 4 cameras, and a 25 mm
// marker >= 3 px across in every camera that sees it.
TEST(Studio, DefaultRingCoversTheVolumeWithThreePixelMarkers) {
  const recon::Rig rig = MakeRingRig({});
  ASSERT_EQ(rig.cameras.size(), 6u);
  int min_seen = 99;
  double min_diameter = 1e9;
  for (double x = -kVolumeRadiusM; x <= kVolumeRadiusM; x += 0.25) {
    for (double y = -kVolumeRadiusM; y <= kVolumeRadiusM; y += 0.25) {
      if (std::hypot(x, y) > kVolumeRadiusM + 1e-9) continue;
      for (double z = 0.05; z <= kVolumeHeightM; z += 0.25) {
        int seen = 0;
        for (const recon::RigCamera& cam : rig.cameras) {
          const Eigen::Vector3d p = cam.cam_from_world * Eigen::Vector3d(x, y, z);
          const auto px = cam.Project({x, y, z});
          if (!px || px->x() < 0 || px->y() < 0 || px->x() > 511 || px->y() > 511) continue;
          ++seen;
          min_diameter = std::min(min_diameter, cam.intrinsics.fx() * 0.025 / p.z());
        }
        min_seen = std::min(min_seen, seen);
      }
    }
  }
  EXPECT_GE(min_seen, 4);
  EXPECT_GE(min_diameter, 3.0);
}

TEST(Studio, LookAtPointsTheOpticalAxisAtTheTarget) {
  const Rigid3d t = LookAt({4, 0, 3}, {0, 0, 1});
  const Eigen::Vector3d p = t * Eigen::Vector3d(0, 0, 1);
  EXPECT_NEAR(p.x(), 0, 1e-12);
  EXPECT_NEAR(p.y(), 0, 1e-12);
  EXPECT_GT(p.z(), 0);
  // World up is image up (negative y).
  EXPECT_LT((t * Eigen::Vector3d(0, 0, 2)).y(), 0);
}

}  // namespace
}  // namespace mocap::sim
