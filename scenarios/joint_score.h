#pragma once
// Scores the figure's pose against the twin's joints (DESIGN.md's metrics contract): for each
// of the 14 joints and the root's orientation, the RMSE over frames of the angle of
// R_true^T R_estimated (a hinge's: the angle difference); rmse_deg_mean is the mean of those
// 15 figures and rmse_deg_max the worst. The root position's RMSE is in mm; per DOF (Pose::Dofs
// order and convention) the RMSE of each angle, for people to read.

#include <mujoco/mujoco.h>

#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "ik/figure.h"
#include "ik/figure_solver.h"

namespace mocap::scenarios {

// The twin's configuration `qpos` (MuJoCo's layout) as a pose of `figure` (whose segments are
// the model's bodies, whose joints its joints; `prefix`: the subject's in a model of several,
// sim::SubjectParts). InputError naming a body or joint the model lacks.
ik::Pose TruePose(const mjModel* model, const ik::Figure& figure, const double* qpos,
                  const std::string& prefix = "");

// With no frame solved the figures are NaN (nothing was measured), never 0.
struct JointMetrics {
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
  int64_t frames = 0;
  double rmse_deg_mean = kNone, rmse_deg_max = kNone, root_position_rmse_mm = kNone;
  std::string worst_joint;
  std::vector<std::pair<std::string, double>> per_joint_deg;  // root orientation, then joints
  std::vector<std::pair<std::string, double>> per_dof;        // deg (root position: mm)
  double marker_rms_mm = kNone,
         marker_max_mm = kNone;     // IK residual over frames (measured markers)
  int64_t marker_samples = 0;       // (frame, marker) pairs of that residual
  int worst_marker = -1;            // where the largest was (marker-set index)
  int64_t worst_marker_frame = -1;  // ... and when (frame index)
  int64_t held_joints = 0;          // joint-frames held at the previous angle
};

class JointScorer {
 public:
  // Keeps a pointer to `model`; `prefix`: the subject's (TruePose).
  JointScorer(const mjModel* model, const ik::Figure& figure, std::string prefix = "");
  void Add(const double* true_qpos, const ik::IkResult& result, const ik::MarkerFrame& frame);
  JointMetrics Metrics() const;
  // Several subjects' metrics as one: each joint's RMSE over all their frames, the mean and the
  // worst of those; the IK residual's RMS over all, its worst the worst's.
  static JointMetrics Combine(const std::vector<JointMetrics>& subjects);

 private:
  const mjModel* model_;
  ik::Figure figure_;
  std::string prefix_;
  int64_t frames_ = 0;
  std::vector<double> joint_sq_;  // (segments) squared angle errors summed
  std::vector<double> dof_sq_;    // (34)
  double root_sq_ = 0, marker_sq_ = 0, marker_max_ = 0;
  int worst_marker_ = -1;
  int64_t worst_frame_ = -1;
  int64_t marker_count_ = 0, held_ = 0;
};

}  // namespace mocap::scenarios
