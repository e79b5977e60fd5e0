#include "recon/image_light.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mocap::recon {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

double ImageMagnification(const RigCamera& camera, const Eigen::Vector3d& world) {
  const Eigen::Vector3d p = camera.cam_from_world * world;
  if (!(p.z() > RigCamera::kLeastDepthM)) return kNaN;
  // A small patch across the line of sight at distance d covers d / z^3 of the image plane
  // z = 1 per unit of its area (its solid angle A / d^2 over the plane's cos^3 of the angle off
  // the axis, cos = z / d); the lens then scales that area by its Jacobian's determinant.
  const double distance = p.norm();
  const Eigen::Matrix2d j = PixelJacobian(camera.intrinsics, p.head<2>() / p.z());
  return std::abs(j(0, 0) * j(1, 1) - j(0, 1) * j(1, 0)) * distance / (p.z() * p.z() * p.z());
}

ImageLight::ImageLight(int num_cameras) : cameras_(num_cameras, CameraLight{{}, 0, 0, kNaN}) {}

double ImageLight::Share(const RigCamera& camera, int index, const Eigen::Vector3d& world,
                         float intensity) const {
  const double light = cameras_[index].median;
  if (!(intensity > 0) || !std::isfinite(light)) return kNaN;
  return intensity / ImageMagnification(camera, world) / light;
}

void ImageLight::Learn(const RigCamera& camera, int index, const Eigen::Vector3d& world,
                       float intensity) {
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
