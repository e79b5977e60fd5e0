#include "recon/image_light.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mocap::recon {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

double ImageMagnification(const RigCamera& camera, const Eigen::Vector3d& world) {
  const Eigen::Vector3d centre = camera.CenterInWorld();
  const Eigen::Vector3d sight = world - centre;
  const double distance = sight.norm();
  if (!(distance > 0)) return kNaN;
  // Two directions across the line of sight, a thousandth of the distance long: small enough
  // that the lens is linear over them, large enough to stay clear of rounding.
  const Eigen::Vector3d along = sight / distance;
  const Eigen::Vector3d helper = std::abs(along.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d u = along.cross(helper).normalized();
  const Eigen::Vector3d v = along.cross(u);
  const double h = 1e-3 * distance;
  const auto p0 = camera.Project(world);
  const auto pu = camera.Project(world + h * u);
  const auto pv = camera.Project(world + h * v);
  if (!p0 || !pu || !pv) return kNaN;
  const Eigen::Vector2d du = *pu - *p0, dv = *pv - *p0;
  return std::abs(du.x() * dv.y() - du.y() * dv.x()) / (h * h);
}

ImageLight::ImageLight(int num_cameras) : cameras_(num_cameras, CameraLight{{}, 0, 0, kNaN}) {}

double ImageLight::Share(const RigCamera& camera, int index, const Eigen::Vector3d& world, float intensity) const {
  const double light = cameras_[index].median;
  if (!(intensity > 0) || !std::isfinite(light)) return kNaN;
  return intensity / ImageMagnification(camera, world) / light;
}

void ImageLight::Learn(const RigCamera& camera, int index, const Eigen::Vector3d& world, float intensity) {
  if (!(intensity > 0)) return;
  const double per_magnification = intensity / ImageMagnification(camera, world);
  if (!std::isfinite(per_magnification)) return;
  CameraLight& c = cameras_[index];
  if (static_cast<int>(c.window.size()) < kWindow) {
    c.window.push_back(static_cast<float>(per_magnification));
  } else {
    c.window[c.next] = static_cast<float>(per_magnification);
    c.next = (c.next + 1) % kWindow;
  }
  const int n = static_cast<int>(c.window.size());
  if (n < kMinImages || (++c.since_refresh < kRefreshEvery && std::isfinite(c.median))) return;
  c.since_refresh = 0;
  std::vector<float> sorted = c.window;
  std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
  c.median = sorted[n / 2];
}

}  // namespace mocap::recon
