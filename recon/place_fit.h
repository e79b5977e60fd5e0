#pragma once
// A point placed by what is known about where it lies: distances to known points (spheres:
// a hidden marker's donors, its pivots, a loose pair's steady partners) and camera rays
// (lines), weighed in least squares. The tracker's fills and pinned pairs are made of these.

#include <Eigen/Core>
#include <vector>

namespace mocap::recon {

// The point lies `radius` from `centre`, to within 1 / sqrt(weight).
struct Sphere {
  Eigen::Vector3d centre;
  double radius, weight;
};

// The point lies on the line through `origin` along the unit vector `dir`, to within
// 1 / sqrt(weight).
struct Line {
  Eigen::Vector3d origin, dir;
  double weight;
};

// The point that fits the spheres and lines best, by Gauss-Newton from `start` (at most five
// steps), with a pull of weight `pull` towards `start`: what picks the point on the circle that
// two spheres leave. `start` itself when there is nothing to fit.
Eigen::Vector3d FitSpheresAndLines(const Eigen::Vector3d& start, double pull,
                                   const std::vector<Sphere>& spheres,
                                   const std::vector<Line>& lines);

// The distance of x from the line.
double LineDistance(const Line& l, const Eigen::Vector3d& x);

}  // namespace mocap::recon
