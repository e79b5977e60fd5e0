// FitSphere on random draws: points on a sphere (with and without noise) give its centre and
// radius; an arc in one plane leaves the centre to the prior, which picks the sphere through
// the arc nearest it; points that no sphere fits give nothing.

#include "core/sphere_fit.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "core/random_draws.h"

namespace mocap {
namespace {

Eigen::Vector3d RandomDirection(std::mt19937* rng) {
  std::normal_distribution<double> n(0, 1);
  return Draw3(n, *rng).normalized();
}

TEST(FitSphere, PointsAllOverASphereGiveItsCentreAndRadius) {
  std::mt19937 rng(1223);
  std::uniform_real_distribution<double> u(-1, 1), radius(0.05, 0.6);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d centre = Draw3(u, rng);
    const double r = radius(rng);
    std::vector<Eigen::Vector3d> points;
    for (int k = 0; k < 40; ++k) points.push_back(centre + r * RandomDirection(&rng));
    const std::optional<FittedSphere> s = FitSphere(points, Eigen::Vector3d::Zero(), 1e-9);
    ASSERT_TRUE(s) << "trial " << trial;
    EXPECT_LT((s->centre - centre).norm(), 1e-6) << "trial " << trial;
    EXPECT_NEAR(s->radius, r, 1e-6) << "trial " << trial;
    EXPECT_LT(s->rms, 1e-6) << "trial " << trial;
  }
}

// Noise of sigma on every point: the radius within a few sigma / sqrt(n), the rms about sigma.
TEST(FitSphere, NoisyPointsGiveTheSphereAndTheirSpread) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 0.001);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d centre = 0.5 * RandomDirection(&rng);
    const double r = 0.3;
    std::vector<Eigen::Vector3d> points;
    for (int k = 0; k < 400; ++k) {
      points.push_back(centre + r * RandomDirection(&rng) + Draw3(noise, rng));
    }
    const std::optional<FittedSphere> s = FitSphere(points, Eigen::Vector3d::Zero(), 1e-9);
    ASSERT_TRUE(s);
    EXPECT_LT((s->centre - centre).norm(), 0.0005) << "trial " << trial;
    EXPECT_NEAR(s->radius, r, 0.0005) << "trial " << trial;
    EXPECT_NEAR(s->rms, 0.001, 0.0003) << "trial " << trial;
  }
}

// An arc in one plane (a hinge-like swing): every sphere through the arc's circle fits, centred on
// the circle's axis; the prior on that axis picks the one centred there.
TEST(FitSphere, AnArcInOnePlaneTakesItsCentreFromThePrior) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d axis = RandomDirection(&rng);
    const Eigen::Vector3d e1 = axis.unitOrthogonal(), e2 = axis.cross(e1);
    const Eigen::Vector3d circle_centre = 0.3 * RandomDirection(&rng);
    const double rho = 0.25;
    std::vector<Eigen::Vector3d> points;
    for (int k = 0; k < 60; ++k) {
      const double a = 1.2 * k / 59;  // 70 degrees of arc
      points.push_back(circle_centre + rho * (std::cos(a) * e1 + std::sin(a) * e2));
    }
    const double lift = std::uniform_real_distribution<double>(-0.2, 0.2)(rng);
    const Eigen::Vector3d prior = circle_centre + lift * axis;
    const std::optional<FittedSphere> s = FitSphere(points, prior, 1e-6);
    ASSERT_TRUE(s);
    EXPECT_LT((s->centre - prior).norm(), 1e-3) << "trial " << trial;
    EXPECT_NEAR(s->radius, std::hypot(rho, lift), 1e-3) << "trial " << trial;
    EXPECT_LT(s->rms, 1e-4) << "trial " << trial;
  }
}

// Nothing to fit: no sphere, not one of radius zero at the origin.
TEST(FitSphere, NoPointsGiveNothing) { EXPECT_FALSE(FitSphere({}, Eigen::Vector3d::Zero(), 0)); }

}  // namespace
}  // namespace mocap
