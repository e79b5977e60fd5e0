#include "recon/rigid_body_tracker.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "core/error.h"
#include "core/random_draws.h"
#include "core/rigid3.h"
#include "recon/test_rigid_bodies.h"

namespace mocap::recon {
namespace {

constexpr double kFps = 262;

// A body's path: each axis a sine of random phase, turning about a wandering axis (a prop swung
// by hand: about 1.5 m/s and 3 rad/s).
class RandomPath {
 public:
  RandomPath(std::mt19937& rng, const Eigen::Vector3d& centre) : centre_(centre) {
    std::uniform_real_distribution<double> u(0, 1);
    for (int a = 0; a < 3; ++a) {
      amplitude_[a] = 0.2 + 0.3 * u(rng);
      rate_[a] = 2 * M_PI * (0.3 + 0.5 * u(rng));
      phase_[a] = 2 * M_PI * u(rng);
      spin_[a] = 2 * M_PI * (0.1 + 0.3 * u(rng));
    }
  }
  Rigid3d At(double t) const {
    Rigid3d pose;
    for (int a = 0; a < 3; ++a)
      pose.translation[a] = centre_[a] + amplitude_[a] * std::sin(rate_[a] * t + phase_[a]);
    const Eigen::Vector3d axis(std::sin(spin_[0] * t), std::cos(spin_[1] * t), 0.5);
    pose.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(3.0 * t, axis.normalized()));
    return pose;
  }

 private:
  Eigen::Vector3d centre_;
  double amplitude_[3], rate_[3], phase_[3], spin_[3];
};

// A subject's 27 markers about a walking centre: the points the bodies are found among.
void AddClutter(std::mt19937& rng, double t, std::vector<Eigen::Vector3d>* points) {
  std::uniform_real_distribution<double> around(-0.4, 0.4);
  const Eigen::Vector3d centre(std::sin(0.4 * t), std::cos(0.3 * t), 1.0);
  for (int i = 0; i < 27; ++i) points->push_back(centre + Draw3(around, rng));
}

TEST(RigidBodyTracker, FollowsARandomBodyThroughPartialAndFullOcclusion) {
  std::mt19937 rng(21);
  // 0.17 mm RMS in 3D: above the library scenarios' marker error (0.07-0.13 mm).
  std::normal_distribution<double> noise(0, 0.0001);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 3; ++trial) {
    const RigidBodyDefinition body = RandomRigidBody(rng, 5, "prop");
    const RandomPath path(rng, {0, 0, 1.2});
    RigidBodyOptions options;
    options.fps = kFps;
    RigidBodyTracker tracker({body}, options);
    double position_sse = 0, rotation_sse = 0;
    int placed = 0, in_sight = 0, tracked_in_sight = 0, predicted = 0;
    for (int frame = 0; frame < 1500; ++frame) {
      const double t = frame / kFps;
      const Rigid3d truth = path.At(t);
      const bool blacked_out =
          frame % 500 >= 400 && frame % 500 < 430;  // hidden whole for 30 frames
      std::vector<Eigen::Vector3d> points;
      AddClutter(rng, t, &points);
      int seen = 0;
      for (const Eigen::Vector3d& m : body.markers) {
        if (blacked_out || u(rng) < 0.2) continue;  // each marker hidden in a fifth of the frames
        points.push_back(truth * m + Draw3(noise, rng));
        ++seen;
      }
      std::shuffle(points.begin(), points.end(), rng);
      const BodyPose pose = tracker.Track(frame, points)[0];
      if (seen >= 3) {
        ++in_sight;
        tracked_in_sight += pose.state == BodyState::kTracked;
      }
      if (pose.state == BodyState::kPredicted) ++predicted;
      if (pose.state != BodyState::kTracked && pose.state != BodyState::kPredicted) {
        EXPECT_FALSE(pose.reason.empty());
        continue;
      }
      const double position_error = (pose.world_from_body.translation - truth.translation).norm();
      const double rotation_error = AngleBetweenDeg(pose.world_from_body.rotation, truth.rotation);
      // Never a wrong reading: a placed pose lies near the truth (two markers leave the turn
      // about their line to the prediction: 0.2 mm median, 1.3 mm p99 here).
      const double limit = pose.state == BodyState::kTracked ? 0.002 : 0.005;
      ASSERT_LT(position_error, limit)
          << "trial " << trial << " frame " << frame << " " << BodyStateName(pose.state) << " with "
          << pose.markers_seen << " markers";
      if (pose.state == BodyState::kTracked) {
        position_sse += position_error * position_error;
        rotation_sse += rotation_error * rotation_error;
        ++placed;
      }
    }
    ASSERT_GT(placed, 0);
    EXPECT_GT(predicted, 0);  // frames with two markers in sight were carried on
    EXPECT_GE(static_cast<double>(tracked_in_sight) / in_sight, 0.995)
        << tracked_in_sight << " of " << in_sight;
    EXPECT_LT(1000 * std::sqrt(position_sse / placed), 0.5);
    EXPECT_LT(std::sqrt(rotation_sse / placed), 0.2);
  }
}

TEST(RigidBodyTracker, TellsTwoIdenticalBodiesApartByWhereTheyStartedAndWereLastSeen) {
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0, 0.0002);
  const RigidBodyDefinition layout = RandomRigidBody(rng, 4, "layout");
  const RandomPath path_a(rng, {-0.5, 0, 1.0}), path_b(rng, {0.5, 0, 1.0});
  RigidBodyDefinition a = layout, b = layout;
  a.name = "left";
  b.name = "right";
  a.start_position = path_a.At(0).translation;
  b.start_position = path_b.At(0).translation;
  RigidBodyOptions options;
  options.fps = kFps;
  RigidBodyTracker tracker({a, b}, options);
  int placed = 0;
  for (int frame = 0; frame < 1000; ++frame) {
    const double t = frame / kFps;
    const Rigid3d truth[2] = {path_a.At(t), path_b.At(t)};
    std::vector<Eigen::Vector3d> points;
    const bool blacked_out = frame >= 500 && frame < 520;  // both hidden at once
    if (!blacked_out)
      for (const Rigid3d& pose : truth)
        for (const Eigen::Vector3d& m : layout.markers)
          points.push_back(pose * m + Draw3(noise, rng));
    std::shuffle(points.begin(), points.end(), rng);
    const std::vector<BodyPose> poses = tracker.Track(frame, points);
    for (int i = 0; i < 2; ++i) {
      if (poses[i].state != BodyState::kTracked) continue;
      ++placed;
      ASSERT_LT((poses[i].world_from_body.translation - truth[i].translation).norm(), 0.002)
          << "frame " << frame << ": '" << (i ? "right" : "left") << "' swapped";
    }
  }
  EXPECT_GE(placed, 2 * 975);
}

TEST(RigidBodyTracker, RefusesIdenticalBodiesNoStartTellsApartAndSaysWhy) {
  std::mt19937 rng(6);
  const RigidBodyDefinition layout = RandomRigidBody(rng, 4, "layout");
  RigidBodyDefinition a = layout, b = layout;
  a.name = "left";
  b.name = "right";
  RigidBodyTracker tracker({a, b}, {});
  std::vector<Eigen::Vector3d> points;
  for (const double x : {-0.5, 0.5})
    for (const Eigen::Vector3d& m : layout.markers) points.push_back(m + Eigen::Vector3d(x, 0, 1));
  for (int frame = 0; frame < 10; ++frame)
    for (const BodyPose& pose : tracker.Track(frame, points)) {
      EXPECT_EQ(pose.state, BodyState::kAmbiguous);
      EXPECT_NE(pose.reason.find("bodies 'left', 'right' share one layout"), std::string::npos)
          << pose.reason;
    }
}

TEST(RigidBodyTracker, RefusesTwoBodiesOfOneName) {
  std::mt19937 rng(2);
  const RigidBodyDefinition a = RandomRigidBody(rng, 4, "drone"),
                            b = RandomRigidBody(rng, 4, "drone");
  EXPECT_THROW(RigidBodyTracker({a, b}, {}), InputError);
}

}  // namespace
}  // namespace mocap::recon
