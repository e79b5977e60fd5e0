// Issue 28's acceptance on the library rooms (a few seconds each; ctest label plan, not run
// under the sanitizers, whose build makes each search a minute long): the studio's 8 wall
// cameras cover its volume from 3, past a pillar the plan keeps 3 views where the ring cannot,
// and rooms drawn at random are planned on their mounts.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "plan/planner.h"

namespace mocap::plan {
namespace {

Room LibraryRoom(const std::string& name) {
  const char* root = std::getenv("MOCAP_ROOT");
  return LoadRoom(std::string(root ? root : ".") + "/scenarios/rooms/" + name);
}

// Every planned camera hangs where the room's mounts allow.
void ExpectOnMounts(const Room& room, const std::vector<PlannedCamera>& cameras) {
  for (const PlannedCamera& c : cameras) {
    EXPECT_TRUE(CameraPlaceAllowed(room, c.position)) << c.name << " at " << c.position.transpose();
    EXPECT_GE(c.position.z(), 1.0 - 1e-9) << c.name;
    EXPECT_LE(c.position.z(), 2.9 + 1e-9) << c.name;
    // On a wall: 5 cm in from it (a little less from the next one, near a corner).
    const double to_wall = std::min(3 - std::abs(c.position.x()), 2.5 - std::abs(c.position.y()));
    EXPECT_LE(to_wall, 0.05 + 1e-6) << c.name;
    EXPECT_GE(to_wall, 0.025 - 1e-6) << c.name;
    EXPECT_TRUE(room.volume.Contains(c.look_at, 1e-6)) << c.name << " aims outside the volume";
  }
}

// Issue 28's studio: 8 wall cameras see every volume point from 3 or more.
TEST(Planner, EightWallCamerasSeeEveryPointOfTheStudiosVolumeFromThree) {
  const Room room = LibraryRoom("studio_6x5.yaml");
  PlanOptions o;
  o.cameras = 8;
  o.seed = 1;
  const StudioPlan plan = PlanStudio(room, o);
  ASSERT_EQ(plan.cameras.size(), 8u);
  ExpectOnMounts(room, plan.cameras);
  EXPECT_EQ(plan.predicted.uncovered, 0);
  EXPECT_DOUBLE_EQ(plan.predicted.coverage_share, 1.0);
  EXPECT_TRUE(std::isfinite(plan.predicted.worst_rmse_mm));
  // The plan ranks at least as well as the ring in the same room: it could have been the ring.
  EXPECT_FALSE(plan.ring_predicted.Better(plan.predicted));
  ASSERT_EQ(plan.ring.size(), 8u);
}

// A pillar on the volume's edge: the plan keeps 3 views in its shadow; the ring cannot.
TEST(Planner, ThePlanSeesPastAPillarWhereTheRingDoesNot) {
  const Room room = LibraryRoom("pillar_6x5.yaml");
  PlanOptions o;
  o.cameras = 6;
  const StudioPlan plan = PlanStudio(room, o);
  EXPECT_EQ(plan.predicted.uncovered, 0);
  EXPECT_GT(plan.ring_predicted.uncovered, 0);
  // The ring's shortfall is the pillar's doing: without it, those points have their 3 views.
  Room open = room;
  open.obstacles.clear();
  const Samples samples = SampleRoom(room);
  const Prediction ring_open = Predict(open, samples, plan.ring, true);
  int shadowed = 0;
  for (size_t i = 0; i < samples.volume.size(); ++i) {
    if (plan.ring_predicted.volume_views[i] < room.min_views &&
        ring_open.volume_views[i] >= room.min_views)
      ++shadowed;
  }
  EXPECT_GT(shadowed, 0);
  EXPECT_EQ(ring_open.uncovered, 0) << "the ring falls short only in the pillar's shadow";
  EXPECT_EQ(shadowed, plan.ring_predicted.uncovered);
  std::printf("ring: %d of %d volume points under %d views, all in the pillar's shadow\n", shadowed,
              plan.ring_predicted.volume_points, room.min_views);
}

// Rooms drawn at random (size, height, volume, wall heights, lenses, camera count): the plan
// hangs every camera where the mounts allow, aims into the volume, and ranks no worse than the
// ring in the same room.
TEST(Planner, RandomRoomsArePlannedOnTheirMountsAndNoWorseThanTheRing) {
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 6; ++trial) {
    Room room;
    room.file = "random room " + std::to_string(trial);
    const double hx = 2.5 + 2 * u(rng), hy = 2 + 2 * u(rng), height = 2.6 + 1.4 * u(rng);
    room.floor = {{-hx, -hy}, {hx, -hy}, {hx, hy}, {-hx, hy}};
    room.height_m = height;
    room.mounts = {Mount{Mount::Kind::kWalls, 1.0, height - 0.1, {}, Eigen::Vector4d::Zero()}};
    const double vh = std::min(2.0, height - 0.4) / 2;
    room.volume.centre = Eigen::Vector3d(0, 0, vh);
    room.volume.half_size =
        Eigen::Vector3d((hx - 0.9) * (0.5 + 0.5 * u(rng)), (hy - 0.9) * (0.5 + 0.5 * u(rng)), vh);
    room.lenses = {Lens{"wide", 1280, 1024, 600 + 300 * u(rng), 4.8, 0.0072},
                   Lens{"normal", 1280, 1024, 900 + 400 * u(rng), 4.8, 0.0072}};
    room.grid_step_m = 0.3;
    CheckRoom(room);
    PlanOptions o;
    o.cameras = 6 + static_cast<int>(u(rng) * 5);
    o.starts = 2;
    o.seed = trial + 1;
    const StudioPlan plan = PlanStudio(room, o);
    ASSERT_EQ(static_cast<int>(plan.cameras.size()), o.cameras);
    for (const PlannedCamera& c : plan.cameras) {
      EXPECT_TRUE(CameraPlaceAllowed(room, c.position)) << room.file << " " << c.name;
      EXPECT_NEAR(DistanceToWalls(room, c.position.head<2>()), 0.05, 0.025 + 1e-9)
          << room.file << " " << c.name;
      EXPECT_TRUE(room.volume.Contains(c.look_at, 1e-6)) << room.file << " " << c.name;
    }
    EXPECT_FALSE(plan.ring_predicted.Better(plan.predicted)) << room.file;
    std::printf("%s: %d cameras, coverage %.3f (ring %.3f), bound RMS %.3f mm (ring %.3f)\n",
                room.file.c_str(), o.cameras, plan.predicted.coverage_share,
                plan.ring_predicted.coverage_share, plan.predicted.mean_rmse_mm,
                plan.ring_predicted.mean_rmse_mm);
  }
}

}  // namespace
}  // namespace mocap::plan
