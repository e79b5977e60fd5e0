#include "core/sphere_fit.h"

#include <Eigen/Cholesky>
#include <cmath>

namespace mocap {

std::optional<FittedSphere> FitSphere(const std::vector<Eigen::Vector3d>& points,
                                      const Eigen::Vector3d& prior, double ridge_per_point) {
  Eigen::Matrix4d ata = Eigen::Matrix4d::Zero();
  Eigen::Vector4d atb = Eigen::Vector4d::Zero();
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector4d row(2 * p.x(), 2 * p.y(), 2 * p.z(), 1.0);
    ata += row * row.transpose();
    atb += row * p.squaredNorm();
  }
  const double ridge = ridge_per_point * static_cast<double>(points.size());
  ata.topLeftCorner<3, 3>() += ridge * Eigen::Matrix3d::Identity();
  atb.head<3>() += ridge * prior;
  const Eigen::Vector4d sol = ata.ldlt().solve(atb);
  FittedSphere s;
  s.centre = sol.head<3>();
  const double r2 = sol.w() + s.centre.squaredNorm();
  if (!(r2 > 0) || !s.centre.allFinite()) return std::nullopt;
  s.radius = std::sqrt(r2);
  double sum = 0;
  for (const Eigen::Vector3d& p : points) sum += std::pow((p - s.centre).norm() - s.radius, 2);
  s.rms = std::sqrt(sum / static_cast<double>(points.size()));
  return s;
}

}  // namespace mocap
