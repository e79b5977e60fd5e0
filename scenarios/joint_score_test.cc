// The joint score against the twin's model on random configurations: the true pose keeps the
// model's root place and hinge angles, known turns of each joint come out as its RMSE (and the
// mean, the worst), the IK residual over measured markers only, and several subjects combined
// as one subject of all their frames.

#include "scenarios/joint_score.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"
#include "sim/test_support.h"

namespace mocap::scenarios {
namespace {

constexpr double kJointDeg = 180.0 / M_PI;

// A configuration of the model: the root anywhere, balls turned any way, hinges within range.
std::vector<double> JointRandomQpos(const mjModel* m, std::mt19937_64* rng) {
  std::vector<double> q(m->nq, 0.0);
  std::uniform_real_distribution<double> u(0, 1), place(-2, 2);
  std::normal_distribution<double> n(0, 1);
  for (int j = 0; j < m->njnt; ++j) {
    double* a = q.data() + m->jnt_qposadr[j];
    if (m->jnt_type[j] == mjJNT_FREE || m->jnt_type[j] == mjJNT_BALL) {
      if (m->jnt_type[j] == mjJNT_FREE) {
        for (int k = 0; k < 3; ++k) a[k] = place(*rng);
        a += 3;
      }
      const Eigen::Vector4d v{n(*rng), n(*rng), n(*rng), n(*rng)};
      for (int k = 0; k < 4; ++k) a[k] = v[k] / v.norm();
    } else if (m->jnt_type[j] == mjJNT_HINGE) {
      const double lo = m->jnt_range[2 * j], hi = m->jnt_range[2 * j + 1];
      a[0] = lo + u(*rng) * (hi - lo);
    }
  }
  return q;
}

Eigen::Vector3d JointRandomDirection(std::mt19937_64* rng) {
  std::normal_distribution<double> n(0, 1);
  const double z = n(*rng), y = n(*rng), x = n(*rng);
  return Eigen::Vector3d(x, y, z).normalized();
}

// The truth with known errors: segment s turned by turn[s] (about a hinge's own axis), the root
// moved by `shift`.
ik::IkResult JointWithErrors(const ik::Figure& figure, const ik::Pose& truth,
                             const std::vector<double>& turn, const Eigen::Vector3d& shift,
                             std::mt19937_64* rng) {
  std::normal_distribution<double> n(0, 1);
  ik::IkResult r;
  r.pose = truth;
  r.pose.root_position += shift;
  for (size_t s = 0; s < figure.segments.size(); ++s) {
    const ik::Segment& seg = figure.segments[s];
    const Eigen::Vector3d axis = seg.kind == ik::JointKind::kHinge
                                     ? seg.axis.normalized()
                                     : Eigen::Vector3d{n(*rng), n(*rng), n(*rng)}.normalized();
    r.pose.rotation[s] = truth.rotation[s] * Eigen::Quaterniond(Eigen::AngleAxisd(turn[s], axis));
  }
  r.placed = figure.Place(r.pose);
  return r;
}

class JointScore : public ::testing::Test {
 protected:
  std::unique_ptr<sim::HumanoidModel> model_ = sim::StandardModel();
  const mjModel* m_ = model_->model();
  ik::Figure figure_ = ik::Figure::Reference(model_->markers());
};

TEST_F(JointScore, TruePoseKeepsTheModelsRootPlaceAndHingeAngles) {
  std::mt19937_64 rng(101);
  const std::vector<std::string> names = figure_.DofNames();
  int hinges = 0;
  for (int t = 0; t < 50; ++t) {
    const std::vector<double> q = JointRandomQpos(m_, &rng);
    const ik::Pose pose = TruePose(m_, figure_, q.data());
    ASSERT_EQ(pose.rotation.size(), figure_.segments.size());
    EXPECT_EQ(pose.root_position, Eigen::Vector3d(q[0], q[1], q[2]));
    const std::vector<double> dofs = pose.Dofs(figure_);
    for (size_t k = 0; k < names.size(); ++k) {
      const int j = mj_name2id(m_, mjOBJ_JOINT, names[k].c_str());
      if (j < 0 || m_->jnt_type[j] != mjJNT_HINGE) continue;  // a hinge's DOF is named as its joint
      EXPECT_NEAR(dofs[k], q[m_->jnt_qposadr[j]], 1e-9) << names[k];
      ++hinges;
    }
    // A ball's rotation is its quaternion (the figure's axes are the model's).
    const int lumbar = mj_name2id(m_, mjOBJ_JOINT, figure_.segments[1].joint.c_str());
    ASSERT_EQ(m_->jnt_type[lumbar], mjJNT_BALL) << figure_.segments[1].joint;
    {
      const double* b = q.data() + m_->jnt_qposadr[lumbar];
      EXPECT_LT(pose.rotation[1].angularDistance(Eigen::Quaterniond(b[0], b[1], b[2], b[3])), 1e-9);
    }
  }
  EXPECT_GE(hinges, 50 * 6);  // elbows, wrists, knees at least, every draw
}

TEST_F(JointScore, ModelWithoutTheFiguresBodiesIsNamed) {
  const std::vector<double> q(m_->nq, 0.0);
  try {
    TruePose(m_, figure_, q.data(), "S7_");
    FAIL() << "found S7_ bodies";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "twin model has no body 'S7_" + figure_.segments[0].name + "' of the figure");
  }
  ik::Figure renamed = figure_;
  renamed.segments[3].joint = "no_such_joint";
  try {
    TruePose(m_, renamed, q.data());
    FAIL() << "found no_such_joint";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "twin model has no joint 'no_such_joint' of the figure");
  }
}

TEST_F(JointScore, KnownTurnsComeOutAsEachJointsRmse) {
  std::mt19937_64 rng(102);
  std::uniform_real_distribution<double> angle(0, 0.3), shift(-0.01, 0.01), miss(0, 0.004);
  const size_t segments = figure_.segments.size(), markers = figure_.markers.size();
  JointScorer scorer(m_, figure_);
  std::vector<double> turn_sq(segments, 0.0), hinge_sq(segments, 0.0);
  Eigen::Vector3d shift_sq = Eigen::Vector3d::Zero();
  double marker_sq = 0, worst = 0;
  int64_t samples = 0, worst_frame = -1, held = 0;
  int worst_marker = -1;
  const int frames = 20;
  for (int f = 0; f < frames; ++f) {
    const std::vector<double> q = JointRandomQpos(m_, &rng);
    const ik::Pose truth = TruePose(m_, figure_, q.data());
    std::vector<double> turn(segments);
    for (double& a : turn) a = angle(rng);
    const Eigen::Vector3d d{shift(rng), shift(rng), shift(rng)};
    ik::IkResult r = JointWithErrors(figure_, truth, turn, d, &rng);
    r.held_joints = f % 3;
    held += r.held_joints;
    ik::MarkerFrame frame;
    for (size_t i = 0; i < markers; ++i) {
      const double w =
          std::array<double, 3>{0.0, 0.3, 1.0}[std::uniform_int_distribution<int>(0, 2)(rng)];
      const Eigen::Vector3d off = JointRandomDirection(&rng) * miss(rng);
      frame.position.push_back(r.placed.marker[i] + off);
      frame.weight.push_back(w);
      if (w < 1) continue;  // only measured markers count
      marker_sq += off.squaredNorm();
      ++samples;
      if (off.norm() > worst) {
        worst = off.norm();
        worst_marker = static_cast<int>(i);
        worst_frame = f;
      }
    }
    scorer.Add(q.data(), r, frame);
    for (size_t s = 0; s < segments; ++s) turn_sq[s] += turn[s] * turn[s];
    shift_sq += d.cwiseAbs2();
  }
  const JointMetrics m = scorer.Metrics();
  EXPECT_EQ(m.frames, frames);
  ASSERT_EQ(m.per_joint_deg.size(), segments);
  EXPECT_EQ(m.per_joint_deg[0].first, "root_orientation");
  double sum = 0, max = 0;
  std::string max_name;
  for (size_t s = 0; s < segments; ++s) {
    const double expected = std::sqrt(turn_sq[s] / frames) * kJointDeg;
    EXPECT_NEAR(m.per_joint_deg[s].second, expected, 1e-6) << m.per_joint_deg[s].first;
    sum += expected;
    if (expected > max) {
      max = expected;
      max_name = m.per_joint_deg[s].first;
    }
  }
  EXPECT_NEAR(m.rmse_deg_mean, sum / segments, 1e-6);
  EXPECT_NEAR(m.rmse_deg_max, max, 1e-6);
  EXPECT_EQ(m.worst_joint, max_name);
  EXPECT_NEAR(m.root_position_rmse_mm, 1000 * std::sqrt(shift_sq.sum() / frames), 1e-6);
  // Per DOF: the root's place per axis in mm, a hinge's angle (turned about its axis) in degrees.
  const std::vector<std::string> names = figure_.DofNames();
  ASSERT_EQ(m.per_dof.size(), names.size());
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(m.per_dof[k].first, names[k]);
    EXPECT_NEAR(m.per_dof[k].second, 1000 * std::sqrt(shift_sq[k] / frames), 1e-6) << names[k];
  }
  for (size_t s = 1; s < segments; ++s) {
    if (figure_.segments[s].kind != ik::JointKind::kHinge) continue;
    const auto it = std::find(names.begin(), names.end(), figure_.segments[s].joint);
    ASSERT_NE(it, names.end()) << figure_.segments[s].joint;
    EXPECT_NEAR(m.per_dof[it - names.begin()].second, std::sqrt(turn_sq[s] / frames) * kJointDeg,
                1e-6)
        << *it;
  }
  EXPECT_EQ(m.marker_samples, samples);
  EXPECT_NEAR(m.marker_rms_mm, 1000 * std::sqrt(marker_sq / samples), 1e-9);
  EXPECT_NEAR(m.marker_max_mm, 1000 * worst, 1e-9);
  EXPECT_EQ(m.worst_marker, worst_marker);
  EXPECT_EQ(m.worst_marker_frame, worst_frame);
  EXPECT_EQ(m.held_joints, held);
}

TEST_F(JointScore, NoFrameIsNaNNotZero) {
  const JointMetrics m = JointScorer(m_, figure_).Metrics();
  EXPECT_EQ(m.frames, 0);
  EXPECT_TRUE(std::isnan(m.rmse_deg_mean));
  EXPECT_TRUE(std::isnan(m.rmse_deg_max));
  EXPECT_TRUE(std::isnan(m.root_position_rmse_mm));
  EXPECT_TRUE(std::isnan(m.marker_rms_mm));
  const JointMetrics none = JointScorer::Combine({});
  EXPECT_EQ(none.frames, 0);
  EXPECT_TRUE(std::isnan(none.rmse_deg_mean));
}

TEST_F(JointScore, SubjectsCombinedScoreAsOneSubjectOfAllTheirFrames) {
  std::mt19937_64 rng(103);
  std::uniform_real_distribution<double> angle(0, 0.3), shift(-0.01, 0.01), miss(0, 0.004);
  JointScorer a(m_, figure_), b(m_, figure_), all(m_, figure_), idle(m_, figure_);
  for (int f = 0; f < 25; ++f) {
    const std::vector<double> q = JointRandomQpos(m_, &rng);
    const ik::Pose truth = TruePose(m_, figure_, q.data());
    std::vector<double> turn(figure_.segments.size());
    // The second subject is tracked worse, so that pooling by frames matters.
    for (double& t : turn) t = angle(rng) * (f < 8 ? 1 : 2);
    ik::IkResult r = JointWithErrors(figure_, truth, turn,
                                     Eigen::Vector3d{shift(rng), shift(rng), shift(rng)}, &rng);
    r.held_joints = f % 2;
    ik::MarkerFrame frame;
    for (const Eigen::Vector3d& p : r.placed.marker) {
      frame.position.push_back(p + JointRandomDirection(&rng) * miss(rng));
      frame.weight.push_back(1);
    }
    (f < 8 ? a : b).Add(q.data(), r, frame);
    all.Add(q.data(), r, frame);
  }
  const JointMetrics c = JointScorer::Combine({a.Metrics(), idle.Metrics(), b.Metrics()});
  const JointMetrics one = all.Metrics();
  EXPECT_EQ(c.frames, one.frames);
  EXPECT_EQ(c.held_joints, one.held_joints);
  EXPECT_EQ(c.marker_samples, one.marker_samples);
  ASSERT_EQ(c.per_joint_deg.size(), one.per_joint_deg.size());
  for (size_t s = 0; s < one.per_joint_deg.size(); ++s) {
    EXPECT_EQ(c.per_joint_deg[s].first, one.per_joint_deg[s].first);
    EXPECT_NEAR(c.per_joint_deg[s].second, one.per_joint_deg[s].second, 1e-9)
        << one.per_joint_deg[s].first;
  }
  ASSERT_EQ(c.per_dof.size(), one.per_dof.size());
  for (size_t k = 0; k < one.per_dof.size(); ++k)
    EXPECT_NEAR(c.per_dof[k].second, one.per_dof[k].second, 1e-9) << one.per_dof[k].first;
  EXPECT_NEAR(c.rmse_deg_mean, one.rmse_deg_mean, 1e-9);
  EXPECT_NEAR(c.rmse_deg_max, one.rmse_deg_max, 1e-9);
  EXPECT_EQ(c.worst_joint, one.worst_joint);
  EXPECT_NEAR(c.root_position_rmse_mm, one.root_position_rmse_mm, 1e-9);
  EXPECT_NEAR(c.marker_rms_mm, one.marker_rms_mm, 1e-9);
  EXPECT_NEAR(c.marker_max_mm, one.marker_max_mm, 1e-12);
  EXPECT_EQ(c.worst_marker, one.worst_marker);
}

}  // namespace
}  // namespace mocap::scenarios
