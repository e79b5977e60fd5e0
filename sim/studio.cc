#include "sim/studio.h"

#include <cmath>
#include <random>

#include "core/error.h"

namespace mocap::sim {

const OptionTable<RingRigOptions>& RingRigKeys() {
  using R = RingRigOptions;
  static const OptionTable<R> kKeys = {
      {"cameras", &R::cameras, Closed(1, 64)},
      {"radius_m", &R::radius_m, Between(0.5, 50), "m"},
      {"height_m", &R::height_m, Between(0.2, 20), "m"},
      {"first_azimuth_deg", &R::first_azimuth_deg, {}, "deg"},
      {"width", &R::width, Closed(16, 8192), "px"},
      {"height", &R::height, Closed(16, 8192), "px"},
      {"focal_px", &R::focal_px, Between(10, 1e5), "px"},
      {"k1_per_px2", &R::k1_per_px2, Between(-1e-5, 1e-5), "per px^2"},
      {"fps", &R::fps, AboveUpTo(0, 10000)},
      {"focal_spread", &R::focal_spread, Closed(0, 0.1)},
      {"principal_spread_px", &R::principal_spread_px, Closed(0, 50), "px"},
      {"k1_spread", &R::k1_spread, Closed(0, 1)},
      {"aim_spread_m", &R::aim_spread_m, Closed(0, 1), "m"},
  };
  return kKeys;
}

std::string RingRigOptions::Validate() const { return CheckRanges(RingRigKeys(), *this); }

Rigid3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
               const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(up);
  if (x.norm() < 1e-9) x = Eigen::Vector3d::UnitX();  // looking along `up` (straight down)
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
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> unit(0, 1);
  for (int i = 0; i < o.cameras; ++i) {
    const double az = (o.first_azimuth_deg + 360.0 * i / o.cameras) * M_PI / 180.0;
    const Eigen::Vector3d eye(o.radius_m * std::cos(az), o.radius_m * std::sin(az), o.height_m);
    recon::RigCamera cam;
    cam.name = "cam" + std::to_string(i);
    // Drawn in a fixed order whether or not a spread is zero, so one camera's draw does not
    // depend on another's settings.
    double d[7];
    for (double& v : d) v = unit(rng);
    const double f = o.focal_px * (1 + o.focal_spread * d[0]);
    cam.intrinsics = {recon::PixelRadialModel::kId,
                      o.width,
                      o.height,
                      {f * (1 + 0.1 * o.focal_spread * d[1]), f,
                       (o.width - 1) / 2.0 + o.principal_spread_px * d[2],
                       (o.height - 1) / 2.0 + o.principal_spread_px * d[3],
                       o.k1_per_px2 * (1 + o.k1_spread * d[4])}};
    const Eigen::Vector3d aim_offset =
        o.aim_spread_m * Eigen::Vector3d(d[5], d[6], 0.5 * (d[5] - d[6]));
    cam.cam_from_world = LookAt(eye, o.aim + aim_offset);
    if (const std::string lens = recon::LensProblem(cam.intrinsics); !lens.empty())
      throw InputError("rig: camera " + cam.name +
                       (o.k1_spread > 0 ? " (k1 with its spread): " : ": ") + lens);
    rig.cameras.push_back(cam);
  }
  return rig;
}

namespace {

// A placed camera's lens with these focal lengths and principal point, its radial distortion
// scaled by `radial_scale`.
recon::Camera PlacedLens(const PlacedCamera& p, double fx, double fy, const Eigen::Vector2d& centre,
                         double radial_scale) {
  std::vector<double> params = {fx, fy, centre.x(), centre.y()};
  if (p.model == "pixel_radial") {
    params.push_back((p.distortion.empty() ? 0.0 : p.distortion[0]) * radial_scale);
    return {recon::PixelRadialModel::kId, p.width, p.height, params};
  }
  std::vector<double> k = p.distortion;
  k.resize(5, 0.0);
  for (int i : {0, 1, 4}) k[i] *= radial_scale;
  params.insert(params.end(), k.begin(), k.end());
  return {recon::BrownConradyModel::kId, p.width, p.height, params};
}

}  // namespace

recon::Camera PlacedCamera::NominalLens(double radial_scale) const {
  return PlacedLens(*this, focal_px, focal_px,
                    principal_px.value_or(Eigen::Vector2d((width - 1) / 2.0, (height - 1) / 2.0)),
                    radial_scale);
}

std::string PlacedCamera::Validate() const {
  if (name.empty()) return "needs a name";
  if (width < 16 || height < 16 || width > 8192 || height > 8192)
    return "width/height must be 16 .. 8192";
  if (!(focal_px > 10 && focal_px < 1e5)) return "focal_px must be in (10, 1e5)";
  if (!((look_at_m - position_m).norm() > 0.1))
    return "look_at_m must be at least 0.1 m from position_m";
  if (!(up.norm() > 0)) return "up must not be zero";
  if ((look_at_m - position_m).normalized().cross(up.normalized()).norm() < 1e-3) {
    return "up must not lie along the optical axis";
  }
  if (model == "pixel_radial") {
    if (distortion.size() > 1) return "pixel_radial takes distortion [k1] (per px^2)";
    if (!distortion.empty() && !(std::abs(distortion[0]) < 1e-5))
      return "pixel_radial k1 must be below 1e-5 per px^2";
  } else if (model == "brown_conrady") {
    if (distortion.size() != 0 && distortion.size() != 1 && distortion.size() != 5) {
      return "brown_conrady takes distortion [k1] or [k1, k2, p1, p2, k3]";
    }
    for (double k : distortion) {
      if (!(std::abs(k) < 10)) return "brown_conrady coefficients must be below 10 in magnitude";
    }
  } else {
    return "model must be pixel_radial or brown_conrady, not '" + model + "'";
  }
  return recon::LensProblem(NominalLens());
}

recon::Rig MakePlacedRig(const std::vector<PlacedCamera>& cameras, const RingRigOptions& o) {
  recon::Rig rig;
  rig.fps = o.fps;
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> unit(0, 1);
  for (const PlacedCamera& p : cameras) {
    if (const std::string problem = p.Validate(); !problem.empty())
      throw InputError("rig: camera " + p.name + ": " + problem);
    double d[7];  // drawn whatever the spreads, as the ring draws them
    for (double& v : d) v = unit(rng);
    const double f = p.focal_px * (1 + o.focal_spread * d[0]);
    const Eigen::Vector2d centre =
        p.principal_px.value_or(Eigen::Vector2d((p.width - 1) / 2.0, (p.height - 1) / 2.0)) +
        o.principal_spread_px * Eigen::Vector2d(d[2], d[3]);
    recon::RigCamera cam;
    cam.name = p.name;
    cam.intrinsics =
        PlacedLens(p, f * (1 + 0.1 * o.focal_spread * d[1]), f, centre, 1 + o.k1_spread * d[4]);
    const Eigen::Vector3d aim_offset =
        o.aim_spread_m * Eigen::Vector3d(d[5], d[6], 0.5 * (d[5] - d[6]));
    cam.cam_from_world = LookAt(p.position_m, p.look_at_m + aim_offset, p.up);
    if (const std::string problem = recon::LensProblem(cam.intrinsics); !problem.empty()) {
      throw InputError("rig: camera " + p.name +
                       (o.k1_spread > 0 ? " (distortion with its spread): " : ": ") + problem);
    }
    rig.cameras.push_back(cam);
  }
  for (size_t a = 0; a < rig.cameras.size(); ++a) {
    for (size_t b = a + 1; b < rig.cameras.size(); ++b) {
      if (rig.cameras[a].name == rig.cameras[b].name)
        throw InputError("rig: two cameras are named " + rig.cameras[a].name);
    }
  }
  return rig;
}

}  // namespace mocap::sim
