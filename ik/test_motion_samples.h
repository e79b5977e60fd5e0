#pragma once
// The IK tests' samples: frames of library motions, markers from MuJoCo's kinematics (the
// twin's own, no rendering) with noise, beside the qpos that made them.

#include <cmath>
#include <cstdint>
#include <vector>

#include "core/marker_set.h"
#include "ik/figure.h"
#include "ik/figure_solver.h"
#include "scenarios/joint_score.h"
#include "sim/humanoid_model.h"
#include "sim/motion.h"

namespace mocap::ik {

inline constexpr double kRad = M_PI / 180.0;

struct Sample {
  std::vector<double> qpos;
  MarkerFrame frame;
};

// Frames of a motion sequence every `step_s`, markers from MuJoCo's kinematics plus noise.
std::vector<Sample> SampleMotion(const sim::HumanoidModel& model,
                                 const std::vector<sim::ClipSpec>& clips,
                                 const sim::StartPlacement& start, double step_s, double noise_m,
                                 uint64_t seed, double from_s = 0);

// Every library motion, 2 s each.
std::vector<sim::ClipSpec> Library();

// The solver's joints on `samples` against their qpos.
scenarios::JointMetrics Score(const sim::HumanoidModel& model, const Figure& figure,
                              const std::vector<Sample>& samples, const IkOptions& options);

// The repository's marker set (models/markers.yaml).
MarkerSet StandardMarkers();

}  // namespace mocap::ik
