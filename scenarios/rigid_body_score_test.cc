// The rigid bodies' score on random poses whose errors are known: the pivot's error and the turn
// come out as their RMSE and worst, the frames in sight, placed, predicted, ambiguous and wrong
// are counted, and a body that takes another's place is one swap however long it holds it.

#include "scenarios/rigid_body_score.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "sim/test_support.h"

namespace mocap::scenarios {
namespace {

constexpr double kBodyDeg = 180.0 / M_PI;

class RigidBodyScore : public ::testing::Test {
 protected:
  void SetUp() override {
    bodies_ = {{"box",
                {{0.05, 0.03, 0.02}, {-0.06, 0.04, 0.0}, {0.02, -0.07, 0.05}, {0.0, 0.0, -0.04}},
                {0.01, 0.02, 0.03}},
               {"drone", {{0.1, 0, 0}, {-0.08, 0.09, 0}, {-0.07, -0.1, 0.02}}, {0, 0, 0.05}}};
    sim::ModelOptions options;
    options.models_dir = sim::RepoRoot() + "/models";
    options.markers = MarkerSet::Load(options.models_dir + "/markers.yaml");
    for (const recon::RigidBodyDefinition& b : bodies_)
      options.rigid_bodies.push_back({b.name, b.markers, b.diameter_m});
    model_ = sim::HumanoidModel::Build(options);
  }

  // A frame of the truth: the bodies at random places, each marker seen by `cameras_seeing`
  // of three cameras (per marker of body 0; body 1 always in sight).
  sim::GroundTruthFrame Truth(const std::vector<int>& cameras_seeing, std::mt19937_64* rng) const {
    std::uniform_real_distribution<double> place(-1.5, 1.5);
    std::normal_distribution<double> n(0, 1);
    sim::GroundTruthFrame truth;
    for (size_t b = 0; b < bodies_.size(); ++b) {
      Rigid3d pose;
      pose.rotation = Eigen::Quaterniond{n(*rng), n(*rng), n(*rng), n(*rng)}.normalized();
      pose.translation = Eigen::Vector3d{place(*rng), place(*rng), 1 + 0.5 * place(*rng)};
      truth.rigid_bodies.push_back(pose);
    }
    truth.views.assign(3, std::vector<sim::MarkerView>(model_->num_markers()));
    for (size_t b = 0; b < bodies_.size(); ++b) {
      const int first = model_->rigid_body_first_marker(static_cast<int>(b));
      for (size_t m = 0; m < bodies_[b].markers.size(); ++m) {
        const int seeing = b == 0 ? cameras_seeing[m] : 3;
        for (int c = 0; c < seeing; ++c) truth.views[c][first + m].visible = true;
      }
    }
    return truth;
  }

  std::vector<recon::RigidBodyDefinition> bodies_;
  std::unique_ptr<sim::HumanoidModel> model_;
};

Eigen::Vector3d BodyDirection(std::mt19937_64* rng) {
  std::normal_distribution<double> n(0, 1);
  return Eigen::Vector3d{n(*rng), n(*rng), n(*rng)}.normalized();
}

TEST_F(RigidBodyScore, KnownPivotErrorsAndTurnsComeOutAsTheirRmseAndWorst) {
  std::mt19937_64 rng(121);
  std::uniform_real_distribution<double> error(0, 0.015), turn(0, 0.05), residual(0, 0.5), u(0, 1);
  RigidBodyScorer scorer(*model_, bodies_);
  double error_sq = 0, worst = 0, turn_sq = 0, residual_sq = 0;
  int64_t placed = 0, predicted = 0, wrong = 0, in_sight = 0, placed_in_sight = 0, ambiguous = 0;
  for (int k = 0; k < 200; ++k) {
    // Body 0 in sight with three or more markers seen by two cameras.
    std::vector<int> seeing(4);
    for (int& s : seeing) s = std::uniform_int_distribution<int>(0, 3)(rng);
    int good = 0;
    for (int s : seeing) good += s >= 2;
    const sim::GroundTruthFrame truth = Truth(seeing, &rng);
    std::vector<recon::BodyPose> poses(2);
    const double draw = u(rng);
    recon::BodyPose& p = poses[0];
    p.state = draw < 0.6    ? recon::BodyState::kTracked
              : draw < 0.75 ? recon::BodyState::kPredicted
              : draw < 0.9  ? recon::BodyState::kLost
                            : recon::BodyState::kAmbiguous;
    if (p.state == recon::BodyState::kAmbiguous) p.reason = "frame " + std::to_string(k);
    const double e = error(rng), a = turn(rng);
    p.world_from_body.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(a, BodyDirection(&rng))) *
                                 truth.rigid_bodies[0].rotation;
    p.world_from_body.translation = truth.rigid_bodies[0].translation;
    p.pivot = truth.rigid_bodies[0] * bodies_[0].pivot + e * BodyDirection(&rng);
    p.residual_mm = residual(rng);
    poses[1].state = recon::BodyState::kLost;
    in_sight += good >= 3;
    ambiguous += p.state == recon::BodyState::kAmbiguous;
    if (recon::PlacesBody(p.state)) {
      ++placed;
      placed_in_sight += good >= 3;
      predicted += p.state == recon::BodyState::kPredicted;
      wrong += e > RigidBodyScorer::kWrongM;
      error_sq += e * e;
      worst = std::max(worst, e);
      turn_sq += a * a;
      residual_sq += p.residual_mm * p.residual_mm;
    }
    scorer.Add(truth, poses);
  }
  const std::vector<RigidBodyMetrics> metrics = scorer.Metrics();
  ASSERT_EQ(metrics.size(), 2u);
  const RigidBodyMetrics& m = metrics[0];
  EXPECT_EQ(m.name, "box");
  EXPECT_EQ(m.frames_in_sight, in_sight);
  EXPECT_EQ(m.frames_placed, placed);
  EXPECT_EQ(m.frames_placed_in_sight, placed_in_sight);
  EXPECT_EQ(m.frames_predicted, predicted);
  EXPECT_EQ(m.frames_ambiguous, ambiguous);
  EXPECT_EQ(m.wrong_frames, wrong);
  ASSERT_GT(ambiguous, 0);
  EXPECT_EQ(m.first_refusal.rfind("frame ", 0), 0u);
  const double n = static_cast<double>(placed);
  EXPECT_NEAR(m.position_rmse_mm, 1000 * std::sqrt(error_sq / n), 1e-9);
  EXPECT_NEAR(m.position_max_mm, 1000 * worst, 1e-9);
  EXPECT_NEAR(m.rotation_rmse_deg, std::sqrt(turn_sq / n) * kBodyDeg, 1e-6);
  EXPECT_NEAR(m.residual_rms_mm, std::sqrt(residual_sq / n), 1e-12);
  EXPECT_NEAR(m.tracked_share, static_cast<double>(placed_in_sight) / in_sight, 1e-12);
  // The drone was in sight every frame and never placed.
  const RigidBodyMetrics& d = metrics[1];
  EXPECT_EQ(d.name, "drone");
  EXPECT_EQ(d.frames_in_sight, 200);
  EXPECT_EQ(d.frames_placed, 0);
  EXPECT_EQ(d.tracked_share, 0.0);
  EXPECT_TRUE(std::isnan(d.position_rmse_mm));
  EXPECT_TRUE(std::isnan(d.rotation_rmse_deg));
}

TEST_F(RigidBodyScore, TakingAnotherBodysPlaceIsOneSwapWhileItLasts) {
  std::mt19937_64 rng(122);
  RigidBodyScorer scorer(*model_, bodies_);
  // Frames 10-14 and 30-31: the box placed where the drone is; both placed correctly otherwise.
  for (int k = 0; k < 40; ++k) {
    const sim::GroundTruthFrame truth = Truth({3, 3, 3, 3}, &rng);
    std::vector<recon::BodyPose> poses(2);
    for (int b = 0; b < 2; ++b) {
      poses[b].state = recon::BodyState::kTracked;
      poses[b].world_from_body = truth.rigid_bodies[b];
      poses[b].pivot = truth.rigid_bodies[b] * bodies_[b].pivot;
    }
    if ((k >= 10 && k < 15) || (k >= 30 && k < 32)) {
      poses[0].world_from_body = truth.rigid_bodies[1];
      poses[0].pivot = truth.rigid_bodies[1] * bodies_[0].pivot;
    }
    scorer.Add(truth, poses);
  }
  const std::vector<RigidBodyMetrics> m = scorer.Metrics();
  EXPECT_EQ(m[0].swaps, 2);
  EXPECT_EQ(m[0].wrong_frames, 7);
  EXPECT_EQ(m[1].swaps, 0);
  EXPECT_EQ(m[1].wrong_frames, 0);
  EXPECT_NEAR(m[1].position_rmse_mm, 0, 1e-9);
  EXPECT_NEAR(m[1].rotation_rmse_deg, 0, 1e-4);
  EXPECT_EQ(m[0].tracked_share, 1.0);
}

TEST_F(RigidBodyScore, NoFrameIsNaNNotZero) {
  const std::vector<RigidBodyMetrics> m = RigidBodyScorer(*model_, bodies_).Metrics();
  ASSERT_EQ(m.size(), 2u);
  for (const RigidBodyMetrics& b : m) {
    EXPECT_EQ(b.frames_placed, 0);
    EXPECT_TRUE(std::isnan(b.position_rmse_mm));
    EXPECT_TRUE(std::isnan(b.tracked_share));
    EXPECT_TRUE(b.first_refusal.empty());
  }
}

}  // namespace
}  // namespace mocap::scenarios
