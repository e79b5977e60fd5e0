#include "sim/motion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/error.h"
#include "sim/studio.h"
#include "sim/test_support.h"
#include "sim/twin.h"

namespace mocap::sim {
namespace {

class LibraryMotion : public ::testing::TestWithParam<std::string> {};

// Every library motion, at two speeds and seeds, keeps every joint inside its range, starts in
// the spread-arms pose, and keeps the feet on (not in) the floor and the body in the volume
// (but the straight walk, which is there to leave it).
TEST_P(LibraryMotion, StaysInsideJointLimitsAndTheVolume) {
  const bool leaves_the_volume = GetParam() == "walk_line";
  const auto model = StandardModel();
  const mjModel* m = model->model();
  mjData* d = mj_makeData(m);
  for (double speed : {0.7, 1.5}) {
    for (uint64_t seed : {1u, 7u}) {
      const auto motion = MakeMotionSequence(m, {{GetParam(), 6.0, speed, seed}}, {});
      std::vector<double> q(m->nq);
      for (double t = 0; t <= motion->duration_s(); t += 0.01) {
        motion->Sample(t, q.data());
        ASSERT_LE(JointLimitViolation(m, q.data()), 1e-9) << "t=" << t;
        std::copy(q.begin(), q.end(), d->qpos);
        mj_kinematics(m, d);
        double lowest = 1e9;
        for (int s = 0; s < m->nsite; ++s) lowest = std::min(lowest, d->site_xpos[3 * s + 2]);
        ASSERT_GE(lowest, -1e-6) << "t=" << t;
        if (!leaves_the_volume) {
          ASSERT_LE(std::hypot(q[0], q[1]), kVolumeRadiusM) << "t=" << t;
        }
      }
      motion->Sample(0.5, q.data());
      for (int i = 7; i < m->nq; ++i) EXPECT_NEAR(q[i], m->qpos0[i], 1e-12);  // start pose
    }
  }
  mj_deleteData(d);
}

INSTANTIATE_TEST_SUITE_P(All, LibraryMotion, ::testing::ValuesIn(ProceduralClipTypes()));

TEST(Motion, SameSeedSameMotionOtherSeedOtherMotion) {
  const auto model = StandardModel();
  const mjModel* m = model->model();
  const auto a = MakeMotionSequence(m, {{"walk", 3.0, 1.0, 5}}, {});
  const auto b = MakeMotionSequence(m, {{"walk", 3.0, 1.0, 5}}, {});
  const auto c = MakeMotionSequence(m, {{"walk", 3.0, 1.0, 6}}, {});
  std::vector<double> qa(m->nq), qb(m->nq), qc(m->nq);
  a->Sample(2.5, qa.data());
  b->Sample(2.5, qb.data());
  c->Sample(2.5, qc.data());
  EXPECT_EQ(qa, qb);
  EXPECT_NE(qa, qc);
}

TEST(Motion, PhysicsFollowsTheMotionAndStaysInLimits) {
  const auto model = StandardModel();
  recon::Rig rig = MakeRingRig({});
  auto motion =
      MakeMotionSequence(model->model(), {{"squat", 2.0, 1.0, 1}, {"walk", 2.0, 1.0, 1}}, {});
  const Motion* target = motion.get();
  Twin twin(*model, std::move(motion), rig, {SimMode::kPhysics, 262.0});
  const mjModel* m = model->model();
  std::vector<double> q(m->nq), diff(m->nv);
  double worst = 0, worst_limit = 0;
  while (twin.Advance()) {
    target->Sample(twin.time_s(), q.data());
    mj_differentiatePos(m, diff.data(), 1.0, q.data(), twin.data()->qpos);
    for (int i = 6; i < m->nv; ++i) worst = std::max(worst, std::abs(diff[i]));
    worst_limit = std::max(worst_limit, JointLimitViolation(m, twin.data()->qpos));
  }
  EXPECT_LT(worst * 180 / M_PI, 8.0);        // servo lag, degrees
  EXPECT_LT(worst_limit * 180 / M_PI, 1.0);  // joint limits hold in physics too
}

// Clips join smoothly: each places the body its own way (a walk by its root, a planted clip by
// the middle of its feet), and the seam must not make the root jump (it jumped up to 13 cm in a
// frame between a turn and a walk).
TEST(Motion, TheRootDoesNotJumpWhereClipsJoin) {
  const auto model = StandardModel();
  const mjModel* m = model->model();
  const auto motion = MakeMotionSequence(m,
                                         {{"walk", 1.5, 1.0, 100},
                                          {"turn", 2.0, 1.0, 200},
                                          {"walk", 1.5, 1.0, 101},
                                          {"reach_across", 2.0, 1.0, 1},
                                          {"crouch", 3.0, 1.0, 2},
                                          {"walk", 1.0, 1.0, 3},
                                          {"jumping_jacks", 2.0, 1.0, 4},
                                          {"turn", 1.0, 1.0, 5}},
                                         {});
  std::vector<double> q(m->nq), before(m->nq);
  const double dt = 1.0 / 262;
  motion->Sample(0, before.data());
  double worst = 0, worst_t = 0;
  for (double t = dt; t <= motion->duration_s(); t += dt) {
    motion->Sample(t, q.data());
    const double step = std::hypot(q[0] - before[0], q[1] - before[1]);
    if (step > worst) worst = step, worst_t = t;
    before = q;
  }
  // A brisk walk moves the root 5 mm a frame at 262 fps.
  EXPECT_LT(worst, 0.008) << "at t = " << worst_t << " s";
}

// A straight walk goes along the start heading at its speed, facing where it goes: far enough,
// it leaves the volume (the leave-and-return scenario).
TEST(Motion, AStraightWalkGoesAlongItsHeadingAtItsSpeed) {
  const auto model = StandardModel();
  const mjModel* m = model->model();
  const double heading = 60 * M_PI / 180;
  const auto motion = MakeMotionSequence(m, {{"walk_line", 4.0, 1.5, 7}}, {{0.5, -0.5}, heading});
  std::vector<double> a(m->nq), b(m->nq);
  motion->Sample(1.0, a.data());
  motion->Sample(3.0, b.data());
  const Eigen::Vector2d moved(b[0] - a[0], b[1] - a[1]);
  EXPECT_NEAR(moved.norm(), 3.0, 0.05);
  EXPECT_NEAR(std::atan2(moved.y(), moved.x()), heading, 0.02);
  // The root's yaw (qpos[3..6]: w, x, y, z) faces the same way.
  const double yaw = 2 * std::atan2(b[6], b[3]);
  EXPECT_NEAR(std::remainder(yaw - heading, 2 * M_PI), 0.0, 0.1);
}

TEST(Motion, UnknownTypeAndBadParametersAreInputErrors) {
  const auto model = StandardModel();
  EXPECT_THROW(MakeMotionSequence(model->model(), {{"moonwalk", 1.0}}, {}), InputError);
  EXPECT_THROW(MakeMotionSequence(model->model(), {{"walk", -1.0}}, {}), InputError);
  EXPECT_THROW(MakeMotionSequence(model->model(), {{"walk", 1.0, 0.0}}, {}), InputError);
  ClipSpec bvh{"bvh", 0.0};
  bvh.file = "/nonexistent/clip.bvh";
  try {
    MakeMotionSequence(model->model(), {bvh}, {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/clip.bvh"), std::string::npos);
  }
}

TEST(Motion, PlaysABvhFile) {
  const auto model = StandardModel();
  const std::string path = RepoRoot() + "/models/motions/wave.bvh";
  ClipSpec spec{"bvh", 0.0};
  spec.file = path;
  const auto motion = MakeMotionSequence(model->model(), {spec}, {});
  EXPECT_GT(motion->duration_s(), kStartPoseHoldS + 1.0);
  const mjModel* m = model->model();
  std::vector<double> q(m->nq);
  motion->Sample(motion->duration_s() - 0.1, q.data());
  // The clip raises the left forearm: the elbow flexes.
  const int elbow = m->jnt_qposadr[mj_name2id(m, mjOBJ_JOINT, "elbow_l")];
  EXPECT_GT(q[elbow], 0.3);
  EXPECT_LE(JointLimitViolation(m, q.data()), 1e-9);
}

}  // namespace
}  // namespace mocap::sim
