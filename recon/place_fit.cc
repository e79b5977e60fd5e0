#include "recon/place_fit.h"

#include <Eigen/Cholesky>

namespace mocap::recon {

Eigen::Vector3d FitSpheresAndLines(const Eigen::Vector3d& start, double pull,
                                   const std::vector<Sphere>& spheres,
                                   const std::vector<Line>& lines) {
  Eigen::Vector3d y = start;
  if (spheres.empty() && lines.empty()) return y;
  for (int iter = 0; iter < 5; ++iter) {
    Eigen::Matrix3d jtj = Eigen::Matrix3d::Identity() * pull;
    Eigen::Vector3d jtr = pull * (y - start);
    for (const Line& l : lines) {
      // Distance to the line: (I - d d^T)(y - o); its Jacobian is the projector itself.
      const Eigen::Matrix3d proj = Eigen::Matrix3d::Identity() - l.dir * l.dir.transpose();
      jtj += l.weight * proj;
      jtr += l.weight * proj * (y - l.origin);
    }
    for (const Sphere& s : spheres) {
      const Eigen::Vector3d d = y - s.centre;
      const double len = d.norm();
      if (len < 1e-9) continue;
      const Eigen::Vector3d j = d / len;
      jtj += s.weight * j * j.transpose();
      jtr += s.weight * j * (len - s.radius);
    }
    const Eigen::Vector3d step = jtj.ldlt().solve(-jtr);
    y += step;
    if (step.norm() < 1e-7) break;
  }
  return y;
}

double LineDistance(const Line& l, const Eigen::Vector3d& x) {
  return ((Eigen::Matrix3d::Identity() - l.dir * l.dir.transpose()) * (x - l.origin)).norm();
}

}  // namespace mocap::recon
