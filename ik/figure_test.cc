// The figure against the twin's tree: markers where MuJoCo places them, the DOF conventions.

#include "ik/figure.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/error.h"
#include "ik/figure_solver.h"
#include "ik/subject.h"
#include "ik/test_motion_samples.h"
#include "sim/test_support.h"

namespace mocap::ik {
namespace {

TEST(Figure, IsTheTwinsTreeAndPlacesMarkersWhereMuJoCoDoes) {
  const auto model = sim::StandardModel();
  const mjModel* m = model->model();
  const Figure figure = Figure::Reference(model->markers());
  ASSERT_EQ(figure.segments.size(), 15u);
  EXPECT_EQ(figure.num_dofs(), 34);
  EXPECT_EQ(figure.num_dofs(), m->nv);
  EXPECT_EQ(figure.DofNames().size(), 34u);
  for (size_t s = 1; s < figure.segments.size(); ++s) {
    const Segment& seg = figure.segments[s];
    const int body = mj_name2id(m, mjOBJ_BODY, seg.name.c_str());
    ASSERT_GE(body, 0) << seg.name;
    EXPECT_EQ(m->body_parentid[body],
              mj_name2id(m, mjOBJ_BODY, figure.segments[seg.parent].name.c_str()))
        << seg.name;
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(m->body_pos[3 * body + k], seg.offset[k], 1e-12) << seg.name;
    const int joint = mj_name2id(m, mjOBJ_JOINT, seg.joint.c_str());
    ASSERT_GE(joint, 0) << seg.joint;
    if (seg.kind == JointKind::kHinge || seg.kind == JointKind::kTwoHinges) {
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(m->jnt_axis[3 * joint + k], seg.axis[k], 1e-12) << seg.joint;
      EXPECT_NEAR(m->jnt_range[2 * joint], seg.lower, 1e-9) << seg.joint;
    }
    EXPECT_NEAR(m->jnt_range[2 * joint + 1], seg.upper, 1e-9) << seg.joint;
  }
  const auto samples = SampleMotion(*model, Library(), {}, 0.05, 0.0, 1);
  double worst = 0;
  for (const Sample& s : samples) {
    const PoseInWorld placed = figure.Place(scenarios::TruePose(m, figure, s.qpos.data()));
    for (size_t i = 0; i < placed.marker.size(); ++i)
      worst = std::max(worst, (placed.marker[i] - s.frame.position[i]).norm());
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(Figure, DofsUseIntrinsicXyzAnglesAndHingeTwists) {
  const Eigen::Vector3d angles(0.3, -0.5, 1.1);
  EXPECT_LT((XyzAngles(FromXyzAngles(angles)) - angles).norm(), 1e-12);
  EXPECT_NEAR(TwistAngle(Eigen::Quaterniond(Eigen::AngleAxisd(-2.5, Eigen::Vector3d::UnitY())),
                         Eigen::Vector3d::UnitY()),
              -2.5, 1e-12);
}

// joints.csv holds Dofs; exporters turn them back into poses.
TEST(Figure, PoseFromDofsInvertsDofs) {
  const auto model = sim::StandardModel();
  const Figure figure = Figure::Reference(model->markers());
  const auto samples = SampleMotion(*model, Library(), {}, 0.2, 0.0, 1);
  ASSERT_GT(samples.size(), 20u);
  double worst = 0;
  for (const Sample& s : samples) {
    const Pose truth = scenarios::TruePose(model->model(), figure, s.qpos.data());
    const Pose back = Pose::FromDofs(figure, truth.Dofs(figure));
    const PoseInWorld a = figure.Place(truth), b = figure.Place(back);
    for (size_t i = 0; i < a.marker.size(); ++i)
      worst = std::max(worst, (a.marker[i] - b.marker[i]).norm());
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_THROW(Pose::FromDofs(figure, std::vector<double>(33, 0.0)), InputError);
}

}  // namespace
}  // namespace mocap::ik
