#include "scenarios/rigid_body_score.h"

#include <Eigen/Geometry>
#include <cmath>

#include "core/error.h"

namespace mocap::scenarios {
namespace {

// Three or more of body b's markers visible to two or more cameras.
bool InSight(const sim::GroundTruthFrame& truth, int first_marker, int markers) {
  int seen = 0;
  for (int m = first_marker; m < first_marker + markers; ++m) {
    int cameras = 0;
    for (const std::vector<sim::MarkerView>& camera : truth.views) cameras += camera[m].visible;
    seen += cameras >= 2;
  }
  return seen >= 3;
}

}  // namespace

RigidBodyScorer::RigidBodyScorer(const sim::HumanoidModel& model,
                                 const std::vector<recon::RigidBodyDefinition>& bodies)
    : model_(model), bodies_(bodies), metrics_(bodies.size()), sums_(bodies.size()) {
  MOCAP_CHECK(model.rigid_bodies().size() == bodies.size());
  for (size_t b = 0; b < bodies.size(); ++b) metrics_[b].name = bodies[b].name;
}

void RigidBodyScorer::Add(const sim::GroundTruthFrame& truth,
                          const std::vector<recon::BodyPose>& poses) {
  MOCAP_CHECK(poses.size() == bodies_.size() && truth.rigid_bodies.size() == bodies_.size());
  for (size_t b = 0; b < bodies_.size(); ++b) {
    RigidBodyMetrics& m = metrics_[b];
    Sums& s = sums_[b];
    const recon::BodyPose& pose = poses[b];
    const bool in_sight =
        !truth.views.empty() && InSight(truth, model_.rigid_body_first_marker(static_cast<int>(b)),
                                        static_cast<int>(bodies_[b].markers.size()));
    m.frames_in_sight += in_sight;
    if (pose.state == recon::BodyState::kAmbiguous) {
      ++m.frames_ambiguous;
      if (m.first_refusal.empty()) m.first_refusal = pose.reason;
    }
    const bool placed = recon::PlacesBody(pose.state);
    if (!placed) {
      s.last_taken = -1;
      continue;
    }
    ++m.frames_placed;
    m.frames_placed_in_sight += in_sight;
    m.frames_predicted += pose.state == recon::BodyState::kPredicted;
    const Eigen::Vector3d true_pivot = truth.rigid_bodies[b] * bodies_[b].pivot;
    const double error = (pose.pivot - true_pivot).norm();
    const double turn = Eigen::AngleAxisd(pose.world_from_body.rotation *
                                          truth.rigid_bodies[b].rotation.conjugate())
                            .angle();
    s.position_sq += error * error;
    s.position_max = std::max(s.position_max, error);
    s.rotation_sq += turn * turn;
    s.residual_sq += pose.residual_mm * pose.residual_mm;
    if (error > kWrongM) ++m.wrong_frames;
    // Another body's place: its origin within kWrongM of that body's true origin.
    int taken = -1;
    for (size_t o = 0; o < bodies_.size(); ++o)
      if (o != b &&
          (pose.world_from_body.translation - truth.rigid_bodies[o].translation).norm() < kWrongM)
        taken = static_cast<int>(o);
    if (taken >= 0 && taken != s.last_taken) ++m.swaps;
    s.last_taken = taken;
  }
}

std::vector<RigidBodyMetrics> RigidBodyScorer::Metrics() const {
  std::vector<RigidBodyMetrics> out = metrics_;
  for (size_t b = 0; b < out.size(); ++b) {
    RigidBodyMetrics& m = out[b];
    const Sums& s = sums_[b];
    if (m.frames_placed > 0) {
      const double n = static_cast<double>(m.frames_placed);
      m.position_rmse_mm = 1000 * std::sqrt(s.position_sq / n);
      m.position_max_mm = 1000 * s.position_max;
      m.rotation_rmse_deg = std::sqrt(s.rotation_sq / n) * 180 / M_PI;
      m.residual_rms_mm = std::sqrt(s.residual_sq / n);
    }
    if (m.frames_in_sight > 0)
      m.tracked_share = static_cast<double>(m.frames_placed_in_sight) / m.frames_in_sight;
  }
  return out;
}

}  // namespace mocap::scenarios
