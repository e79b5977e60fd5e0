#pragma once
// Shared by the tests and benchmarks: the repository root (tests run from it under ctest), the
// standard model, and its markers' places in a motion by forward kinematics (no rendering).

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/marker_set.h"
#include "sim/humanoid_model.h"
#include "sim/motion.h"

namespace mocap::sim {

// The repository root: $MOCAP_ROOT, else the working directory.
inline std::string RepoRoot() {
  const char* root = std::getenv("MOCAP_ROOT");
  return root != nullptr ? root : ".";
}

// The standard humanoid with the standard marker set at `height_m`.
inline std::unique_ptr<HumanoidModel> StandardModel(double height_m = 1.70) {
  ModelOptions options;
  options.models_dir = RepoRoot() + "/models";
  options.height_m = height_m;
  options.markers = MarkerSet::Load(options.models_dir + "/markers.yaml");
  return HumanoidModel::Build(options);
}

// Marker positions (marker-set order) of a motion at time t, by forward kinematics.
class MarkerKinematics {
 public:
  explicit MarkerKinematics(const HumanoidModel& model)
      : model_(model), data_(mj_makeData(model.model())) {}
  ~MarkerKinematics() { mj_deleteData(data_); }
  MarkerKinematics(const MarkerKinematics&) = delete;
  MarkerKinematics& operator=(const MarkerKinematics&) = delete;
  std::vector<Eigen::Vector3d> Markers(const Motion& motion, double t) {
    motion.Sample(t, data_->qpos);
    mj_kinematics(model_.model(), data_);
    std::vector<Eigen::Vector3d> out;
    for (int i = 0; i < model_.markers().size(); ++i) {
      out.push_back(
          Eigen::Map<const Eigen::Vector3d>(data_->geom_xpos + 3 * model_.marker_geom(i)));
    }
    return out;
  }

 private:
  const HumanoidModel& model_;
  mjData* data_;
};

}  // namespace mocap::sim
