// FitSpheresAndLines on random draws: a point placed by distances to known points and by rays
// through it comes back where it is; with two spheres only (a circle), the pull picks the
// circle's point nearest the start.

#include "recon/place_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/random_draws.h"

namespace mocap::recon {
namespace {

Eigen::Vector3d RandomPoint(std::mt19937* rng, double half_size) {
  std::uniform_real_distribution<double> u(-half_size, half_size);
  return {u(*rng), u(*rng), u(*rng)};
}

Eigen::Vector3d RandomDirection(std::mt19937* rng) {
  std::normal_distribution<double> n(0, 1);
  return Draw3(n, *rng).normalized();
}

constexpr double kWeight = 1e6;  // 1 / (1 mm)^2, as the tracker's donors
constexpr double kPull = 1e3;    // the tracker's: weak beside them

// Three or more exact distances from points around it and a start a few centimetres off: the
// point itself, to a micrometre.
TEST(FitSpheresAndLines, ThreeOrMoreDistancesPlaceThePoint) {
  std::mt19937 rng(20261223);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d truth = RandomPoint(&rng, 1.0);
    std::vector<Sphere> spheres;
    const int n = 3 + static_cast<int>(rng() % 4);
    for (int k = 0; k < n; ++k) {
      const double distance = std::uniform_real_distribution<double>(0.1, 0.5)(rng);
      const Eigen::Vector3d c = truth + RandomDirection(&rng) * distance;
      spheres.push_back({c, (truth - c).norm(), kWeight});
    }
    const Eigen::Vector3d start = truth + RandomDirection(&rng) * 0.02;
    const Eigen::Vector3d x = FitSpheresAndLines(start, kPull, spheres, {});
    // Three spheres meet in two points, mirrored in their centres' plane: the start, 2 cm off,
    // is on the true side unless the point lies almost in that plane.
    if (n == 3) {
      const Eigen::Vector3d normal = (spheres[1].centre - spheres[0].centre)
                                         .cross(spheres[2].centre - spheres[0].centre)
                                         .normalized();
      if (std::abs(normal.dot(truth - spheres[0].centre)) < 0.05) continue;
    }
    EXPECT_LT((x - truth).norm(), 1e-3) << "trial " << trial << ", " << n << " spheres";
  }
}

// Two rays through the point (two cameras seeing it): the point, but for the pull towards the
// start. The fit is linear in lines alone, so its answer is the pull-weighted mean of the start
// and the point: off the point by at most pull / (pull + w (1 - |cos|)) of the start's offset
// (1 - |cos|: the least eigenvalue of the two rays' projectors).
TEST(FitSpheresAndLines, TwoRaysMeetAtThePoint) {
  std::mt19937 rng(7);
  const double w = 1.0 / (0.0005 * 0.0005);  // a whole image's ray
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d truth = RandomPoint(&rng, 1.0);
    std::vector<Line> lines;
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector3d dir = RandomDirection(&rng);
      lines.push_back({truth - 3.0 * dir, dir, w});
    }
    const double cos = std::abs(lines[0].dir.dot(lines[1].dir));
    const Eigen::Vector3d start = truth + RandomDirection(&rng) * 0.05;
    const Eigen::Vector3d x = FitSpheresAndLines(start, kPull, {}, lines);
    const double bound = kPull / (kPull + w * (1 - cos)) * (start - truth).norm();
    EXPECT_LE((x - truth).norm(), bound * 1.000001 + 1e-12) << "trial " << trial << ", cos " << cos;
    // Rays 30 degrees apart or more: within 0.1 mm of the point.
    if (cos < std::cos(M_PI / 6)) {
      EXPECT_LT((x - truth).norm(), 1e-4) << "trial " << trial;
    }
  }
}

// Two spheres leave a circle: the fit lands on it (both distances kept), at the point nearest
// the start, since only the pull decides along it.
TEST(FitSpheresAndLines, TwoSpheresLandOnTheCircleNearestTheStart) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d a = RandomPoint(&rng, 0.5), b = a + RandomDirection(&rng) * 0.3;
    const double ra = 0.25, rb = 0.2;
    const std::vector<Sphere> spheres = {{a, ra, kWeight}, {b, rb, kWeight}};
    // The circle: centred on the axis at distance t from a, of radius rho.
    const double d = (b - a).norm();
    const double t = (d * d + ra * ra - rb * rb) / (2 * d);
    const double rho = std::sqrt(ra * ra - t * t);
    const Eigen::Vector3d axis = (b - a) / d, centre = a + t * axis;
    // A start just off a point of the circle, the nearest point to it on the circle.
    Eigen::Vector3d radial = RandomDirection(&rng);
    radial = (radial - radial.dot(axis) * axis).normalized();
    const Eigen::Vector3d on_circle = centre + rho * radial;
    const Eigen::Vector3d start = on_circle + 0.01 * RandomDirection(&rng);
    const Eigen::Vector3d x = FitSpheresAndLines(start, kPull, spheres, {});
    EXPECT_NEAR((x - a).norm(), ra, 1e-4) << "trial " << trial;
    EXPECT_NEAR((x - b).norm(), rb, 1e-4) << "trial " << trial;
    Eigen::Vector3d nearest = start - centre;
    nearest = centre + rho * (nearest - nearest.dot(axis) * axis).normalized();
    EXPECT_LT((x - nearest).norm(), 2e-3) << "trial " << trial;
  }
}

TEST(FitSpheresAndLines, NothingToFitLeavesTheStart) {
  const Eigen::Vector3d start(0.1, -0.2, 1.3);
  EXPECT_EQ(FitSpheresAndLines(start, kPull, {}, {}), start);
}

// A sphere centred on the start gives no direction (its gradient is undefined there): it is
// passed over, not turned into NaN.
TEST(FitSpheresAndLines, ASphereCentredOnThePointIsPassedOver) {
  const Eigen::Vector3d start(0.5, 0.5, 0.5);
  const Eigen::Vector3d x = FitSpheresAndLines(start, kPull, {{start, 0.1, kWeight}}, {});
  EXPECT_TRUE(x.allFinite());
}

}  // namespace
}  // namespace mocap::recon
