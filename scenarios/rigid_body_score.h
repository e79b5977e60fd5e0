#pragma once
// The rigid bodies' poses scored against the twin's truth: per body the pivot's position error,
// the turn between the tracked and the true orientation, the share of the frames it could be
// tracked in that it was, and how often it took another body's place.

#include <limits>
#include <string>
#include <vector>

#include "recon/rigid_body_tracker.h"
#include "sim/twin.h"

namespace mocap::scenarios {

struct RigidBodyMetrics {
  std::string name;
  int64_t frames_in_sight = 0;  // three or more of its markers visible to two or more cameras
  int64_t frames_placed = 0;    // tracked or predicted (any frame)
  int64_t frames_placed_in_sight = 0;
  int64_t frames_predicted = 0;  // placed from two markers and the prediction
  int64_t frames_ambiguous = 0;
  int64_t wrong_frames = 0;  // placed past kWrongM from the truth
  int swaps = 0;             // times it took the place of another body
  // Over the placed frames (NaN with none):
  double position_rmse_mm = std::numeric_limits<double>::quiet_NaN();
  double position_max_mm = std::numeric_limits<double>::quiet_NaN();
  double rotation_rmse_deg = std::numeric_limits<double>::quiet_NaN();
  double residual_rms_mm = std::numeric_limits<double>::quiet_NaN();  // the fits' own
  double tracked_share = std::numeric_limits<double>::quiet_NaN();    // placed_in_sight / in_sight
  std::string first_refusal;  // why it was first left ambiguous, when it was
};

class RigidBodyScorer {
 public:
  // A pose this far from its body's truth is a wrong one (another body's, or a misreading).
  static constexpr double kWrongM = 0.01;

  RigidBodyScorer(const sim::HumanoidModel& model,
                  const std::vector<recon::RigidBodyDefinition>& bodies);
  void Add(const sim::GroundTruthFrame& truth, const std::vector<recon::BodyPose>& poses);
  std::vector<RigidBodyMetrics> Metrics() const;

 private:
  struct Sums {
    double position_sq = 0, rotation_sq = 0, residual_sq = 0, position_max = 0;
    int last_taken = -1;  // the other body whose place it held last frame, -1 none
  };
  const sim::HumanoidModel& model_;
  std::vector<recon::RigidBodyDefinition> bodies_;
  std::vector<RigidBodyMetrics> metrics_;
  std::vector<Sums> sums_;
};

}  // namespace mocap::scenarios
