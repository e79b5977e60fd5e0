// Labeling from the start pose at any place, heading and height.

#include "recon/tpose_labeler.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <numeric>
#include <random>

#include "core/random_draws.h"
#include "recon/test_scene.h"

namespace mocap::recon {
namespace {

// The start pose anywhere in the volume, facing any way, 1.5 to 2.0 m tall.
TEST(TPoseLabeler, LabelsAtAnyPlaceHeadingAndHeight) {
  const Scene& s = TheScene();
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 12; ++trial) {
    const double scale = (1.5 + 0.5 * u(rng)) / 1.70;
    const double heading = 2 * M_PI * u(rng);
    const Eigen::Vector2d draw = Draw2(u, rng);
    const Eigen::Vector3d at(1.2 * draw.x() - 0.6, 1.2 * draw.y() - 0.6, 0);
    const Eigen::Matrix3d r =
        Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    std::vector<Eigen::Vector3d> points;
    for (const auto& t : s.tmpl) points.push_back(scale * (r * t) + at);
    // Shuffled, two markers missing, one stray point.
    std::vector<int> order(points.size());
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<Eigen::Vector3d> seen;
    for (size_t k = 2; k < order.size(); ++k) seen.push_back(points[order[k]]);
    seen.push_back(at + Eigen::Vector3d(0.9, 0.9, 1.0));
    const auto match = LabelFromTPose(seen, s.tmpl);
    ASSERT_TRUE(match) << "trial " << trial;
    EXPECT_NEAR(match->scale, scale, 0.01);
    for (size_t k = 2; k < order.size(); ++k) {
      EXPECT_EQ(match->point_of_marker[order[k]], static_cast<int>(k - 2))
          << "trial " << trial << " marker " << order[k];
    }
    EXPECT_EQ(match->point_of_marker[order[0]], -1);
  }
  // Not the start pose: arms down is no match.
  std::vector<Eigen::Vector3d> random;
  for (int k = 0; k < 27; ++k)
    random.push_back(Draw3(u, rng).cwiseProduct(Eigen::Vector3d(1, 1, 2)));
  EXPECT_FALSE(LabelFromTPose(random, s.tmpl));
}

}  // namespace
}  // namespace mocap::recon
