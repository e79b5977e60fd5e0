#include "recon/triangulation.h"

#include <Eigen/Dense>

namespace mocap::recon {

void DltAccumulator::Add(const RigCamera& camera, const Eigen::Vector2d& xn) {
  Add(camera.cam_from_world.ToMatrix(), camera.intrinsics, xn);
}

void DltAccumulator::Add(const Eigen::Matrix<double, 3, 4>& p, const Camera& intrinsics,
                         const Eigen::Vector2d& xn, double weight) {
  Eigen::Matrix<double, 2, 4> rows;
  rows.row(0) = intrinsics.fx() * (xn.x() * p.row(2) - p.row(0));
  rows.row(1) = intrinsics.fy() * (xn.y() * p.row(2) - p.row(1));
  ata_.noalias() += weight * rows.transpose() * rows;
  ++rays_;
}

std::optional<Eigen::Vector3d> DltAccumulator::Solve() const {
  if (rays_ < 2) return std::nullopt;
  // The rows' X = (x, 1) is inhomogeneous least squares: A x = -b, from the 3x3 block of the
  // normal equations and its last column. (The homogeneous DLT's smallest eigenvector of the
  // 4x4 matrix cost a seventh of tracking, and Gauss-Newton refines either to the same point.)
  const Eigen::Matrix3d a = ata_.topLeftCorner<3, 3>();
  // Rays that do not pin the point down leave `a` nearly singular along their direction.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(a, Eigen::EigenvaluesOnly);
  if (!(eig.eigenvalues()(0) > 1e-10 * eig.eigenvalues()(2))) return std::nullopt;
  const Eigen::Vector3d x = a.ldlt().solve(-ata_.topRightCorner<3, 1>());
  if (!x.allFinite()) return std::nullopt;
  return x;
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

double RayDistance(const RigCamera& camera, const Eigen::Vector2d& pixel,
                   const Eigen::Vector3d& point) {
  return RayDistanceNormalized(camera, CamFromImg(camera.intrinsics, pixel), point);
}

double RayDistanceNormalized(const RigCamera& camera, const Eigen::Vector2d& xn,
                             const Eigen::Vector3d& point) {
  const Eigen::Vector3d dir = Eigen::Vector3d(xn.x(), xn.y(), 1.0).normalized();
  const Eigen::Vector3d p = camera.cam_from_world * point;
  return (p - p.dot(dir) * dir).norm();
}

std::optional<double> TriangulationCrlbTrace(const std::vector<const RigCamera*>& cameras,
                                             const Eigen::Vector3d& p) {
  // Central differences of the full camera model (distortion included): 0.1 mm moves a pixel
  // by well under one, where the model is linear to many digits.
  constexpr double kStepM = 1e-4;
  Eigen::Matrix3d fisher = Eigen::Matrix3d::Zero();
  int views = 0;
  for (const RigCamera* camera : cameras) {
    Eigen::Matrix<double, 2, 3> jacobian;
    bool ok = true;
    for (int axis = 0; axis < 3 && ok; ++axis) {
      const Eigen::Vector3d step = kStepM * Eigen::Vector3d::Unit(axis);
      const auto plus = camera->Project(p + step), minus = camera->Project(p - step);
      ok = plus && minus;
      if (ok) jacobian.col(axis) = (*plus - *minus) / (2 * kStepM);
    }
    if (!ok) continue;
    fisher.noalias() += jacobian.transpose() * jacobian;
    ++views;
  }
  if (views < 2) return std::nullopt;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(fisher);
  if (!(eig.eigenvalues()(0) > 1e-9 * eig.eigenvalues()(2))) return std::nullopt;
  return (1.0 / eig.eigenvalues().array()).sum();
}

}  // namespace mocap::recon
