#include "sim/rigid_body_path.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "core/error.h"
#include "recon/rig.h"
#include "sim/studio.h"
#include "sim/test_support.h"
#include "sim/twin.h"

namespace mocap::sim {
namespace {

TEST(RigidBodyPath, AFigureEightIsFlownAtItsSpeedTiltedIntoItsAcceleration) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 5; ++trial) {
    RigidBodyPath path;
    path.type = RigidBodyPathType::kFigureEight;
    path.position_m = Eigen::Vector3d(u(rng) - 0.5, u(rng) - 0.5, 1.5 + u(rng));
    path.size_m = Eigen::Vector2d(1.0 + 2 * u(rng), 0.5 + u(rng));
    path.speed_mps = 0.5 + 2.5 * u(rng);
    // The mean speed over a long stretch (20 s, in chords of 5 ms), and the height kept.
    constexpr double kDt = 5e-3;
    constexpr int kSteps = 4000;
    double travelled = 0;
    for (int i = 0; i < kSteps; ++i) {
      const Rigid3d a = PathPose(path, i * kDt), b = PathPose(path, (i + 1) * kDt);
      travelled += (b.translation - a.translation).norm();
      ASSERT_NEAR(a.translation.z(), path.position_m.z(), 1e-12);
    }
    EXPECT_NEAR(travelled / (kSteps * kDt), path.speed_mps, 0.02 * path.speed_mps);
    // Its z axis along the thrust: the acceleration against gravity.
    const double t = 3 * u(rng), h = 1e-3;
    const Eigen::Vector3d acceleration =
        (PathPose(path, t + h).translation - 2 * PathPose(path, t).translation +
         PathPose(path, t - h).translation) /
        (h * h);
    const Eigen::Vector3d thrust = (acceleration + Eigen::Vector3d(0, 0, 9.81)).normalized();
    EXPECT_GT((PathPose(path, t).rotation * Eigen::Vector3d::UnitZ()).dot(thrust), 1 - 1e-5);
  }
}

TEST(RigidBodyPath, StillAndCarriedBodiesStandWhereTheirPathsPutThem) {
  RigidBodyPath still;
  still.position_m = Eigen::Vector3d(1, 2, 0.5);
  still.rotation_deg = Eigen::Vector3d(0, 0, 90);
  const Rigid3d pose = PathPose(still, 7.0);
  EXPECT_LT((pose.translation - still.position_m).norm(), 1e-12);
  EXPECT_LT((pose.rotation * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-12);
  RigidBodyPath carried;
  carried.type = RigidBodyPathType::kCarried;
  carried.offset_m = Eigen::Vector3d(0, -0.1, -0.1);
  Rigid3d segment;
  segment.translation = Eigen::Vector3d(0.3, -0.5, 1.2);
  segment.rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  EXPECT_LT((CarriedPose(carried, segment).translation - segment * carried.offset_m).norm(), 1e-12);
}

TEST(Twin, FilmsRigidBodiesOnTheirPathsWithTheirMarkersVelocities) {
  ModelOptions options;
  options.models_dir = RepoRoot() + "/models";
  options.markers = MarkerSet::Load(options.models_dir + "/markers.yaml");
  options.rigid_bodies = {
      {"box", {{0.05, 0.03, 0.02}, {-0.06, 0.04, 0.0}, {0.02, -0.07, 0.05}}, 0.02},
      {"drone", {{0.1, 0, 0}, {-0.08, 0.09, 0}, {-0.07, -0.1, 0.02}, {0, 0, 0.06}}, 0.015}};
  const auto model = HumanoidModel::Build(options);
  ASSERT_EQ(model->num_markers(), 27 + 3 + 4);
  EXPECT_NEAR(model->marker_radius(27), 0.01, 1e-12);
  EXPECT_NEAR(model->marker_radius(30), 0.0075, 1e-12);
  TwinOptions twin_options;
  twin_options.mode = SimMode::kKinematic;
  RigidBodyPath carried, flown;
  carried.type = RigidBodyPathType::kCarried;
  carried.segment = "hand_r";
  carried.offset_m = Eigen::Vector3d(0, -0.1, -0.12);
  flown.type = RigidBodyPathType::kFigureEight;
  flown.position_m = Eigen::Vector3d(0, 0, 2.2);
  twin_options.rigid_body_paths = {carried, flown};
  const recon::Rig rig = MakeRingRig({});
  Twin twin(*model, MakeMotionSequence(model->model(), {{"walk", 1.0, 1.0, 1}}, {}), rig,
            twin_options);
  std::vector<Eigen::Vector3d> before;
  for (int frame = 0; frame < 60; ++frame) {
    ASSERT_TRUE(twin.Advance());
    const GroundTruthFrame truth = twin.Truth();
    ASSERT_EQ(truth.rigid_bodies.size(), 2u);
    ASSERT_EQ(truth.marker_world.size(), 34u);
    ASSERT_EQ(truth.views[0].size(), 34u);
    for (int b = 0; b < 2; ++b)
      for (size_t m = 0; m < options.rigid_bodies[b].markers.size(); ++m)
        EXPECT_LT((truth.marker_world[model->rigid_body_first_marker(b) + m] -
                   truth.rigid_bodies[b] * options.rigid_bodies[b].markers[m])
                      .norm(),
                  1e-9);
    // The drone where its path puts it; the box in the right hand.
    EXPECT_LT(
        (truth.rigid_bodies[1].translation - PathPose(flown, truth.time_s).translation).norm(),
        1e-9);
    const int hand = mj_name2id(model->model(), mjOBJ_BODY, "hand_r");
    const Eigen::Vector3d hand_at = Eigen::Map<const Eigen::Vector3d>(twin.data()->xpos + 3 * hand);
    EXPECT_NEAR((truth.rigid_bodies[0].translation - hand_at).norm(), carried.offset_m.norm(),
                1e-9);
    if (!before.empty()) {
      for (size_t k = 27; k < 34; ++k)
        EXPECT_LT((truth.marker_velocity[k] - (truth.marker_world[k] - before[k]) * rig.fps).norm(),
                  1e-9);
    }
    before = truth.marker_world;
  }
  // A segment the figure has not.
  carried.segment = "hand_x";
  twin_options.rigid_body_paths = {carried, flown};
  EXPECT_THROW(Twin(*model, MakeMotionSequence(model->model(), {{"walk", 1.0, 1.0, 1}}, {}), rig,
                    twin_options),
               InputError);
}

}  // namespace
}  // namespace mocap::sim
