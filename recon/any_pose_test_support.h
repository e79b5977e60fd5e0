#pragma once
// Shared by the any-pose labeler's tests: a subject's geometry learned from the twin's walk and
// arm circles by forward kinematics (no rendering).

#include <cstdint>
#include <vector>

#include "recon/any_pose_labeler.h"
#include "sim/humanoid_model.h"
#include "sim/motion.h"
#include "sim/test_support.h"

namespace mocap::recon {

constexpr double kAnyPoseTestFps = 262;

// The subject learned from ~3 s of walking and arm circles, every 4th frame.
inline SubjectShape LearnFromWalkAndArmCircles(const sim::HumanoidModel& model, uint64_t seed) {
  const auto motion = sim::MakeMotionSequence(
      model.model(), {{"walk", 1.5, 1.0, seed}, {"arm_circles", 1.5, 1.0, seed}}, {});
  sim::MarkerKinematics fk(model);
  SubjectShapeLearner learner(model.markers());
  const std::vector<uint8_t> all(model.markers().size(), 1);
  for (double t = sim::kStartPoseHoldS; t <= motion->duration_s(); t += 4 / kAnyPoseTestFps) {
    learner.Add(fk.Markers(*motion, t), all);
  }
  return learner.Result();
}

}  // namespace mocap::recon
