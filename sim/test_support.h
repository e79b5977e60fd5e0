#pragma once
// Shared by the sim and capture tests: the repository root (tests run from it under ctest) and
// the standard model.

#include <cstdlib>
#include <string>

#include "core/marker_set.h"
#include "sim/humanoid_model.h"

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

}  // namespace mocap::sim
