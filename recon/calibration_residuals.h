#pragma once
// The residuals of the wand bundle adjustment, templated on the camera model so that Ceres
// differentiates them automatically. Exposed for the gradient checks.
//
// Parameter blocks:
//   intrinsics  the model's parameter vector (recon/camera_models.h)
//   rotation    cam_from_world, unit quaternion (w, x, y, z)    ceres::QuaternionManifold
//   translation cam_from_world, metres
//   wand        one wand pose: W0's position (3) and the unit    ProductManifold of Euclidean<3>
//               direction from W0 to W2 (3)                      and SphereManifold<3>
// Each marker is W0 + offset * direction, so the wand's length is exact in every frame: the
// constraint is in the parametrization, not a penalty.

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Core>

#include "recon/camera_models.h"

namespace mocap::recon {

// Pixel residual of one wand marker seen by one camera.
template <typename CameraModel>
struct WandReprojectionCost {
  WandReprojectionCost(const Eigen::Vector2d& observed, double offset_m)
      : observed_(observed), offset_m_(offset_m) {}

  template <typename T>
  bool operator()(const T* intrinsics, const T* rotation, const T* translation, const T* wand,
                  T* residual) const {
    const T marker[3] = {wand[0] + offset_m_ * wand[3], wand[1] + offset_m_ * wand[4],
                         wand[2] + offset_m_ * wand[5]};
    return Project(intrinsics, rotation, translation, marker, observed_, residual);
  }

  // Shared with KnownPointReprojectionCost: world point -> pixel -> residual.
  template <typename T>
  static bool Project(const T* intrinsics, const T* rotation, const T* translation, const T* world,
                      const Eigen::Vector2d& observed, T* residual) {
    T p[3];
    ceres::UnitQuaternionRotatePoint(rotation, world, p);
    p[0] += translation[0];
    p[1] += translation[1];
    p[2] += translation[2];
    // A point behind the camera has no image; Ceres treats the step as infeasible.
    if (p[2] < T(1e-6)) return false;
    T u, v;
    CameraModel::ImgFromCam(intrinsics, p[0], p[1], p[2], &u, &v);
    residual[0] = u - observed.x();
    residual[1] = v - observed.y();
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& observed, double offset_m) {
    return new ceres::AutoDiffCostFunction<WandReprojectionCost, 2, CameraModel::kNumParams, 4, 3,
                                           6>(new WandReprojectionCost(observed, offset_m));
  }

 private:
  Eigen::Vector2d observed_;
  double offset_m_;
};

// Pixel residual of a marker at a known world position (the L-frame's).
template <typename CameraModel>
struct KnownPointReprojectionCost {
  KnownPointReprojectionCost(const Eigen::Vector2d& observed, const Eigen::Vector3d& world)
      : observed_(observed), world_(world) {}

  template <typename T>
  bool operator()(const T* intrinsics, const T* rotation, const T* translation, T* residual) const {
    const T world[3] = {T(world_.x()), T(world_.y()), T(world_.z())};
    return WandReprojectionCost<CameraModel>::Project(intrinsics, rotation, translation, world,
                                                      observed_, residual);
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& observed,
                                     const Eigen::Vector3d& world) {
    return new ceres::AutoDiffCostFunction<KnownPointReprojectionCost, 2, CameraModel::kNumParams,
                                           4, 3>(new KnownPointReprojectionCost(observed, world));
  }

 private:
  Eigen::Vector2d observed_;
  Eigen::Vector3d world_;
};

// The cost functions for a camera model id (nullptr for an unknown id).
ceres::CostFunction* MakeWandReprojectionCost(int model_id, const Eigen::Vector2d& observed,
                                              double offset_m);
ceres::CostFunction* MakeKnownPointReprojectionCost(int model_id, const Eigen::Vector2d& observed,
                                                    const Eigen::Vector3d& world);

}  // namespace mocap::recon
