#include "plan/planner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "core/error.h"

namespace mocap::plan {
namespace {

Room LibraryRoom(const std::string& name) {
  const char* root = std::getenv("MOCAP_ROOT");
  return LoadRoom(std::string(root ? root : ".") + "/scenarios/rooms/" + name);
}

// Seeded: the same seed plans the same studio; other seeds plan others that also cover it.
TEST(Planner, TheSameSeedPlansTheSameStudio) {
  const Room room = LibraryRoom("studio_6x5.yaml");
  PlanOptions o;
  o.cameras = 4;
  o.starts = 1;
  o.seed = 5;
  const StudioPlan a = PlanStudio(room, o), b = PlanStudio(room, o);
  ASSERT_EQ(a.cameras.size(), b.cameras.size());
  for (size_t i = 0; i < a.cameras.size(); ++i) {
    EXPECT_EQ(a.cameras[i].position, b.cameras[i].position);
    EXPECT_EQ(a.cameras[i].look_at, b.cameras[i].look_at);
    EXPECT_EQ(a.cameras[i].lens, b.cameras[i].lens);
  }
  o.seed = 6;
  const StudioPlan c = PlanStudio(room, o);
  bool differs = false;
  for (size_t i = 0; i < a.cameras.size(); ++i) differs |= a.cameras[i].position != c.cameras[i].position;
  EXPECT_TRUE(differs);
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
    room.volume.half_size = Eigen::Vector3d((hx - 0.9) * (0.5 + 0.5 * u(rng)), (hy - 0.9) * (0.5 + 0.5 * u(rng)), vh);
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
      EXPECT_NEAR(DistanceToWalls(room, c.position.head<2>()), 0.05, 0.025 + 1e-9) << room.file << " " << c.name;
      EXPECT_TRUE(room.volume.Contains(c.look_at, 1e-6)) << room.file << " " << c.name;
    }
    EXPECT_FALSE(plan.ring_predicted.Better(plan.predicted)) << room.file;
    std::printf("%s: %d cameras, coverage %.3f (ring %.3f), bound RMS %.3f mm (ring %.3f)\n", room.file.c_str(),
                o.cameras, plan.predicted.coverage_share, plan.ring_predicted.coverage_share, plan.predicted.mean_rmse_mm,
                plan.ring_predicted.mean_rmse_mm);
  }
}

TEST(Planner, OptionsOutOfRangeAreRefused) {
  const Room room = LibraryRoom("studio_6x5.yaml");
  PlanOptions o;
  o.cameras = 1;
  EXPECT_THROW(PlanStudio(room, o), InputError);
  o.cameras = 8;
  o.starts = 0;
  EXPECT_THROW(PlanStudio(room, o), InputError);
}

}  // namespace
}  // namespace mocap::plan
