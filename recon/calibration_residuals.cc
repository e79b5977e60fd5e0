#include "recon/calibration_residuals.h"

namespace mocap::recon {

ceres::CostFunction* MakeWandReprojectionCost(int model_id, const Eigen::Vector2d& observed,
                                              double offset_m) {
#define MOCAP_CAMERA_MODEL_CASE(Model) \
  if (model_id == Model::kId) return WandReprojectionCost<Model>::Create(observed, offset_m);
  MOCAP_CAMERA_MODELS
#undef MOCAP_CAMERA_MODEL_CASE
  return nullptr;
}

ceres::CostFunction* MakeKnownPointReprojectionCost(int model_id, const Eigen::Vector2d& observed,
                                                    const Eigen::Vector3d& world) {
#define MOCAP_CAMERA_MODEL_CASE(Model) \
  if (model_id == Model::kId) return KnownPointReprojectionCost<Model>::Create(observed, world);
  MOCAP_CAMERA_MODELS
#undef MOCAP_CAMERA_MODEL_CASE
  return nullptr;
}

}  // namespace mocap::recon
