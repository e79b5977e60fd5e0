#include "sim/studio.h"

#include <cmath>

#include "core/error.h"

namespace mocap::sim {

std::string RingRigOptions::Validate() const {
  if (cameras < 1 || cameras > 64) return "cameras must be 1 .. 64";
  if (!(radius_m > 0.5 && radius_m < 50)) return "radius_m must be in (0.5, 50)";
  if (!(height_m > 0.2 && height_m < 20)) return "height_m must be in (0.2, 20)";
  if (width < 16 || height < 16 || width > 8192 || height > 8192) return "width/height must be 16 .. 8192";
  if (!(focal_px > 10 && focal_px < 1e5)) return "focal_px must be in (10, 1e5)";
  if (!(std::abs(k1_per_px2) < 1e-5)) return "k1_per_px2 must be below 1e-5 in magnitude";
  if (!(fps > 0 && fps <= 10000)) return "fps must be in (0, 10000]";
  return "";
}

Rigid3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-9) x = Eigen::Vector3d::UnitX();  // looking straight down
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d cam_from_world_rot;
  cam_from_world_rot.row(0) = x;
  cam_from_world_rot.row(1) = y;
  cam_from_world_rot.row(2) = z;
  Rigid3d t;
  t.rotation = Eigen::Quaterniond(cam_from_world_rot).normalized();
  t.translation = -(t.rotation * eye);
  return t;
}

recon::Rig MakeRingRig(const RingRigOptions& o) {
  const std::string problem = o.Validate();
  if (!problem.empty()) throw InputError("rig: " + problem);
  recon::Rig rig;
  rig.fps = o.fps;
  for (int i = 0; i < o.cameras; ++i) {
    const double az = (o.first_azimuth_deg + 360.0 * i / o.cameras) * M_PI / 180.0;
    const Eigen::Vector3d eye(o.radius_m * std::cos(az), o.radius_m * std::sin(az), o.height_m);
    recon::RigCamera cam;
    cam.name = "cam" + std::to_string(i);
    cam.intrinsics = {recon::PixelRadialModel::kId, o.width, o.height,
                      {o.focal_px, o.focal_px, (o.width - 1) / 2.0, (o.height - 1) / 2.0, o.k1_per_px2}};
    cam.cam_from_world = LookAt(eye, o.aim);
    rig.cameras.push_back(cam);
  }
  return rig;
}

}  // namespace mocap::sim
