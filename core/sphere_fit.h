#pragma once
// A sphere through points, in closed form: |p - c|^2 = r^2 is linear in (c, r^2 - |c|^2). A
// marker's path about a joint centre, seen in the frame of the segment the centre is fixed to,
// lies on one (the tracker's and the offline gap fill's pivots). A swing in one plane leaves
// the centre free along the plane's normal (every such sphere cuts the plane in the same
// circle): a weak pull towards `prior` (ridge_per_point times the number of points) picks one.

#include <Eigen/Core>
#include <optional>
#include <vector>

namespace mocap {

struct FittedSphere {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 0;
  double rms = 0;  // the points' RMS distance from the sphere
};

// nullopt when no real sphere fits (r^2 <= 0, or a centre that is not finite).
std::optional<FittedSphere> FitSphere(const std::vector<Eigen::Vector3d>& points,
                                      const Eigen::Vector3d& prior, double ridge_per_point);

}  // namespace mocap
