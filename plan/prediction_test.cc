#include "plan/prediction.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "recon/triangulation.h"
#include "sim/studio.h"

namespace mocap::plan {
namespace {

Room TestRoom() {
  Room room;
  room.file = "test";
  room.floor = {{-3, -2.5}, {3, -2.5}, {3, 2.5}, {-3, 2.5}};
  room.height_m = 3;
  room.mounts = {Mount{Mount::Kind::kWalls, 1.0, 2.9, {}, Eigen::Vector4d::Zero()}};
  room.volume.centre = Eigen::Vector3d(0, 0, 1);
  room.volume.half_size = Eigen::Vector3d(1.5, 1.5, 1);
  room.lenses = {Lens{"a", 1280, 1024, 900, 4.8, 0.01}, Lens{"b", 640, 480, 500, 6, 0.03}};
  return room;
}

// Cameras drawn on the walls, each aimed at a point of the volume.
std::vector<PlannedCamera> DrawCameras(const Room& room, int n, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<PlannedCamera> cameras;
  for (int i = 0; i < n; ++i) {
    PlannedCamera c;
    c.name = "c" + std::to_string(i);
    c.lens = i % 2;
    c.position = MountPoint(room, room.mounts[0], Eigen::Vector3d(u(*rng), u(*rng), 0));
    c.look_at = room.volume.centre + room.volume.half_size.cwiseProduct(
                                         Eigen::Vector3d(u(*rng), u(*rng), u(*rng)) * 1.2 -
                                         Eigen::Vector3d::Constant(0.6));
    cameras.push_back(c);
  }
  return cameras;
}

// The plan's bound is the reconstruction's: recon::TriangulationCrlbTrace on the same cameras
// built as a scenario builds them, scaled by each lens's centroid noise (random draws).
TEST(Prediction, TheBoundIsTheTriangulationsCramerRaoBound) {
  const Room room = TestRoom();
  std::mt19937_64 rng(3);
  Samples samples;
  samples.markers.push_back({});
  int compared = 0;
  for (int trial = 0; trial < 40; ++trial) {
    // One lens for all, so that one sigma scales the recon bound.
    std::vector<PlannedCamera> cameras = DrawCameras(room, 4, &rng);
    for (PlannedCamera& c : cameras) c.lens = 0;
    std::vector<sim::PlacedCamera> placed;
    for (const PlannedCamera& c : cameras) {
      sim::PlacedCamera p;
      p.name = c.name;
      p.position_m = c.position;
      p.look_at_m = c.look_at;
      p.width = room.lenses[0].width;
      p.height = room.lenses[0].height;
      p.focal_px = room.lenses[0].focal_px;
      placed.push_back(p);
    }
    const recon::Rig rig = sim::MakePlacedRig(placed, sim::RingRigOptions{});
    std::uniform_real_distribution<double> u(-1, 1);
    const Eigen::Vector3d point =
        room.volume.centre +
        0.8 * room.volume.half_size.cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    // Facing every camera: a marker on nothing.
    samples.markers[0] = {point, Eigen::Vector3d::Zero(), point.head<2>()};
    Room facing = room;
    facing.min_marker_px = 0.1;
    LayoutEvaluator evaluator(facing, samples, 4);
    std::vector<const recon::RigCamera*> seeing;
    for (int i = 0; i < 4; ++i) {
      evaluator.Set(i, cameras[i]);
      seeing.push_back(&rig.cameras[i]);
    }
    const Prediction p = evaluator.Evaluate(true);
    const auto trace = recon::TriangulationCrlbTrace(seeing, point);
    // Only where every camera has the point in its image does the plan count all four.
    bool all_in = true;
    for (const recon::RigCamera& c : rig.cameras) {
      const auto px = c.Project(point);
      all_in &= px && px->x() > 10 && px->y() > 10 && px->x() < c.intrinsics.width - 11 &&
                px->y() < c.intrinsics.height - 11;
    }
    if (!all_in || !trace) continue;
    ASSERT_EQ(p.unseen_markers, 0) << "a marker in every camera's image, facing them all";
    EXPECT_NEAR(p.marker_rmse_mm[0], 1000 * room.lenses[0].centroid_sigma_px * std::sqrt(*trace),
                1e-4 * p.marker_rmse_mm[0]);
    ++compared;
  }
  EXPECT_GE(compared, 10);
}

TEST(Prediction, AnObstacleBetweenACameraAndAPointTakesThatView) {
  Room room = TestRoom();
  Samples samples;
  samples.volume = {Eigen::Vector3d(1.0, 0, 1.0)};
  PlannedCamera east{"east", 0, Eigen::Vector3d(2.9, 0, 1.0), Eigen::Vector3d(0, 0, 1.0)};
  PlannedCamera north{"north", 0, Eigen::Vector3d(0, 2.4, 2.0), Eigen::Vector3d(0, 0, 1.0)};
  EXPECT_EQ(Predict(room, samples, {east, north}, true).volume_views[0], 2);
  sim::Prop pillar;
  pillar.shape = "cylinder";
  pillar.position = Eigen::Vector3d(2.0, 0, 1.5);
  pillar.size = Eigen::Vector3d(0.2, 1.5, 0);
  room.obstacles = {pillar};
  EXPECT_EQ(Predict(room, samples, {east, north}, true).volume_views[0], 1);
}

TEST(Prediction, AMarkerIsSeenOnlyByCamerasItFaces) {
  const Room room = TestRoom();
  Samples samples;
  samples.markers = {{Eigen::Vector3d(0, 0, 1), Eigen::Vector3d::UnitX(), Eigen::Vector2d::Zero()}};
  const PlannedCamera front{"front", 0, Eigen::Vector3d(2.9, 0.3, 1.5), Eigen::Vector3d(0, 0, 1)};
  const PlannedCamera side{"side", 0, Eigen::Vector3d(2.9, 2.4, 2.0), Eigen::Vector3d(0, 0, 1)};
  const PlannedCamera behind{"behind", 0, Eigen::Vector3d(-2.9, 0, 1.5), Eigen::Vector3d(0, 0, 1)};
  EXPECT_EQ(Predict(room, samples, {front, side}).unseen_markers, 0);
  EXPECT_EQ(Predict(room, samples, {front, behind}).unseen_markers, 1);
}

// Moving cameras one at a time (and taking moves back) ends where evaluating afresh does.
TEST(Prediction, TheIncrementalEvaluationIsTheFreshOne) {
  const Room room = TestRoom();
  const Samples samples = SampleRoom(room);
  ASSERT_GT(samples.volume.size(), 500u);
  ASSERT_GT(samples.markers.size(), 1000u);
  std::mt19937_64 rng(11);
  std::vector<PlannedCamera> cameras = DrawCameras(room, 6, &rng);
  LayoutEvaluator evaluator(room, samples, 6);
  for (int i = 0; i < 6; ++i) evaluator.Set(i, cameras[i]);
  for (int move = 0; move < 30; ++move) {
    const int i = static_cast<int>(rng() % 6);
    const PlannedCamera next = DrawCameras(room, 1, &rng)[0];
    evaluator.Set(i, next);
    if (rng() % 2) {
      evaluator.Undo();
    } else {
      cameras[i] = next;
    }
  }
  const Prediction a = evaluator.Evaluate(true), b = Predict(room, samples, cameras, true);
  EXPECT_EQ(a.uncovered, b.uncovered);
  EXPECT_EQ(a.unseen_markers, b.unseen_markers);
  EXPECT_EQ(a.volume_views, b.volume_views);
  ASSERT_TRUE(std::isfinite(b.max_rmse_mm));
  EXPECT_NEAR(a.max_rmse_mm, b.max_rmse_mm, 1e-6 * b.max_rmse_mm);
  EXPECT_NEAR(a.mean_rmse_mm, b.mean_rmse_mm, 1e-6 * b.mean_rmse_mm);
  if (std::isinf(b.worst_rmse_mm)) {
    EXPECT_TRUE(std::isinf(a.worst_rmse_mm));
  } else {
    EXPECT_NEAR(a.worst_rmse_mm, b.worst_rmse_mm, 1e-6 * b.worst_rmse_mm);
  }
}

TEST(Prediction, NoCameraSeeingAnythingIsNoFigureNotZero) {
  const Room room = TestRoom();
  const Samples samples = SampleRoom(room);
  // Both looking at the ceiling.
  const PlannedCamera a{"a", 0, Eigen::Vector3d(2.9, 0, 2.0), Eigen::Vector3d(2.9, 0.1, 3.0)};
  const PlannedCamera b{"b", 0, Eigen::Vector3d(-2.9, 0, 2.0), Eigen::Vector3d(-2.9, 0.1, 3.0)};
  const Prediction p = Predict(room, samples, {a, b});
  EXPECT_EQ(p.coverage_share, 0);
  EXPECT_EQ(p.unseen_markers, p.markers);
  EXPECT_TRUE(std::isnan(p.worst_rmse_mm));
  EXPECT_TRUE(std::isnan(p.mean_rmse_mm));
}

}  // namespace
}  // namespace mocap::plan
