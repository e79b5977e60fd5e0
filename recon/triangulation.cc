#include "recon/triangulation.h"

#include <Eigen/Dense>

namespace mocap::recon {

void DltAccumulator::Add(const RigCamera& camera, const Eigen::Vector2d& xn) {
  const Eigen::Matrix<double, 3, 4> p = camera.cam_from_world.ToMatrix();
  Eigen::Matrix<double, 2, 4> rows;
  rows.row(0) = camera.intrinsics.fx() * (xn.x() * p.row(2) - p.row(0));
  rows.row(1) = camera.intrinsics.fy() * (xn.y() * p.row(2) - p.row(1));
  ata_.noalias() += rows.transpose() * rows;
  ++rays_;
}

std::optional<Eigen::Vector3d> DltAccumulator::Solve() const {
  if (rays_ < 2) return std::nullopt;
  // The smallest eigenvector; a second tiny eigenvalue means the rays do not pin the point down.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(ata_);
  const Eigen::Vector4d x = eig.eigenvectors().col(0);
  if (std::abs(x.w()) < 1e-12 || eig.eigenvalues()(1) < 1e-10 * eig.eigenvalues()(3)) return std::nullopt;
  return Eigen::Vector3d(x.head<3>() / x.w());
}

std::optional<Eigen::Vector3d> TriangulateDlt(const std::vector<PointView>& views) {
  DltAccumulator dlt;
  for (const PointView& v : views) dlt.Add(*v.camera, CamFromImg(v.camera->intrinsics, v.pixel));
  const auto point = dlt.Solve();
  if (!point) return std::nullopt;
  for (const PointView& v : views) {
    if ((v.camera->cam_from_world * *point).z() <= 0) return std::nullopt;
  }
  return point;
}

double RayDistance(const RigCamera& camera, const Eigen::Vector2d& pixel, const Eigen::Vector3d& point) {
  return RayDistanceNormalized(camera, CamFromImg(camera.intrinsics, pixel), point);
}

double RayDistanceNormalized(const RigCamera& camera, const Eigen::Vector2d& xn, const Eigen::Vector3d& point) {
  const Eigen::Vector3d dir = Eigen::Vector3d(xn.x(), xn.y(), 1.0).normalized();
  const Eigen::Vector3d p = camera.cam_from_world * point;
  return (p - p.dot(dir) * dir).norm();
}

}  // namespace mocap::recon
