#pragma once
// Random vectors drawn in one order whatever the compiler. The arguments of one call are
// evaluated in an unspecified order (GCC right to left, Clang left to right), so
// `Vector2d(noise(rng), noise(rng))` gives different vectors from the same seed in the two
// builds: a seeded scenario or test then is not the same case. These draw the last component
// first, as the GCC builds always did, so that every seed keeps the cases it had.

#include <Eigen/Core>

namespace mocap {

// (a(rng), b(rng)), b drawn first.
template <class DistA, class DistB, class Rng>
Eigen::Vector2d Draw2(DistA& a, DistB& b, Rng& rng) {
  const double y = b(rng);
  const double x = a(rng);
  return {x, y};
}
template <class Dist, class Rng>
Eigen::Vector2d Draw2(Dist& d, Rng& rng) {
  return Draw2(d, d, rng);
}

// (a(rng), b(rng), c(rng)), c drawn first, then b.
template <class DistA, class DistB, class DistC, class Rng>
Eigen::Vector3d Draw3(DistA& a, DistB& b, DistC& c, Rng& rng) {
  const double z = c(rng);
  const double y = b(rng);
  const double x = a(rng);
  return {x, y, z};
}
template <class Dist, class Rng>
Eigen::Vector3d Draw3(Dist& d, Rng& rng) {
  return Draw3(d, d, d, rng);
}

}  // namespace mocap
