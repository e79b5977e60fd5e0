#pragma once
// Motions: what the figure is asked to do, as a target configuration (qpos) over time.
// Every capture begins in the paper's start pose (standing, arms spread) and then plays a
// sequence of clips, blended at the seams. Procedural clips take a speed, a duration and a
// seed; a BVH clip plays a user's file.

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace mocap::sim {

// One clip of a motion sequence.
struct ClipSpec {
  std::string type;         // tpose, walk, arm_circles, squat, turn, reach_across, crouch,
                            // jumping_jacks, range_of_motion (hip and arm circles), bvh
  double duration_s = 2.0;  // clip length; a bvh clip's 0 means "the whole file"
  double speed = 1.0;       // tempo multiplier (walk: metres per second)
  uint64_t seed = 1;        // varies amplitudes and phases
  std::string file;         // bvh only: path of the BVH file
  double bvh_scale = 0.0;   // bvh only: metres per file unit; 0 = infer from the hip height
};

// The names of the procedural clip types, for messages and docs.
std::vector<std::string> ProceduralClipTypes();

// Where the subject stands at the start (world, on the floor) and which way it faces.
struct StartPlacement {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // x, y in metres
  double heading_rad = 0.0;                            // 0 faces +X
};

// A motion: target qpos of the humanoid at any time in [0, duration].
class Motion {
 public:
  virtual ~Motion() = default;
  // Total length in seconds.
  virtual double duration_s() const = 0;
  // Target configuration at time t (clamped to [0, duration]); qpos has model->nq entries.
  virtual void Sample(double t, double* qpos) const = 0;
};

// How long every sequence holds the start pose before its first clip.
inline constexpr double kStartPoseHoldS = 1.0;
// How long a clip takes to blend in from the pose the last one ended in.
inline constexpr double kClipBlendS = 0.6;

// Builds the sequence: the start pose held kStartPoseHoldS, then each clip in order. The model
// must have the joints of models/humanoid.xml (InputError naming the missing joint otherwise);
// bad clip parameters are InputErrors naming the clip.
// `name_prefix`: the subject's, in a model of several (sim/humanoid_model.h's SubjectParts);
// the rest of qpos is the model's qpos0.
std::unique_ptr<Motion> MakeMotionSequence(const mjModel* model, const std::vector<ClipSpec>& clips,
                                           const StartPlacement& start,
                                           const std::string& name_prefix = "");

// A span of qpos: one subject's configuration.
struct QposSpan {
  int first = 0, count = 0;
};
// Several subjects' motions played together (on one model of `nq` entries): subject k's span
// of qpos from motions[k], the rest from the first. The capture lasts as long as the longest;
// a subject whose motion has ended holds its last pose.
std::unique_ptr<Motion> PlayTogether(int nq, std::vector<std::unique_ptr<Motion>> motions,
                                     std::vector<QposSpan> spans);

// Clamps every joint of qpos into its range (ball joints: their cone); returns the largest
// violation found in radians before clamping.
double ClampToJointLimits(const mjModel* model, double* qpos);
// Largest joint-limit violation of qpos in radians (0 when inside every range).
double JointLimitViolation(const mjModel* model, const double* qpos);

}  // namespace mocap::sim
