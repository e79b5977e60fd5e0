#include "recon/triangulation.h"

#include <Eigen/Dense>

namespace mocap::recon {

std::optional<Eigen::Vector3d> TriangulateDlt(const std::vector<PointView>& views) {
  if (views.size() < 2) return std::nullopt;
  // Each view gives two rows of A X = 0 with X homogeneous: x (P3 X) - P1 X = 0 and the same
  // for y. Normal equations of the 4x4 system, smallest eigenvector.
  Eigen::Matrix4d ata = Eigen::Matrix4d::Zero();
  for (const PointView& v : views) {
    const Eigen::Vector2d xn = CamFromImg(v.camera->intrinsics, v.pixel);
    const Eigen::Matrix<double, 3, 4> p = v.camera->cam_from_world.ToMatrix();
    const double w = v.camera->intrinsics.fx();
    Eigen::Matrix<double, 2, 4> rows;
    rows.row(0) = w * (xn.x() * p.row(2) - p.row(0));
    rows.row(1) = w * (xn.y() * p.row(2) - p.row(1));
    ata += rows.transpose() * rows;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(ata);
  const Eigen::Vector4d x = eig.eigenvectors().col(0);
  // A second tiny eigenvalue means the rays do not pin the point down.
  if (std::abs(x.w()) < 1e-12 || eig.eigenvalues()(1) < 1e-9 * eig.eigenvalues()(3)) return std::nullopt;
  const Eigen::Vector3d point = x.head<3>() / x.w();
  for (const PointView& v : views) {
    if ((v.camera->cam_from_world * point).z() <= 0) return std::nullopt;
  }
  return point;
}

double RayDistance(const RigCamera& camera, const Eigen::Vector2d& pixel, const Eigen::Vector3d& point) {
  const Eigen::Vector2d xn = CamFromImg(camera.intrinsics, pixel);
  const Eigen::Vector3d dir = Eigen::Vector3d(xn.x(), xn.y(), 1.0).normalized();
  const Eigen::Vector3d p = camera.cam_from_world * point;
  return (p - p.dot(dir) * dir).norm();
}

}  // namespace mocap::recon
