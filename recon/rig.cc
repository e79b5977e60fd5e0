#include "recon/rig.h"

namespace mocap::recon {

std::optional<Eigen::Vector2d> RigCamera::Project(const Eigen::Vector3d& p_in_world) const {
  const Eigen::Vector3d p = cam_from_world * p_in_world;
  if (p.z() <= kLeastDepthM) return std::nullopt;
  return ImgFromCam(intrinsics, p);
}

}  // namespace mocap::recon
