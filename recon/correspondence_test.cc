// Correspondence on the ring rig: every marker found and no ghost, exact triangulation without
// noise, a merged blob's halves, and the triangulation normal as the cost's curvature.

#include "recon/correspondence.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <random>

#include "core/random_draws.h"
#include "recon/test_scene.h"
#include "recon/triangulation.h"

namespace mocap::recon {
namespace {

TEST(Correspondence, FindsEveryMarkerAndNoGhostFromRandomSpots) {
  const Scene& s = TheScene();
  const ObservationFrame f = Observe(s.rig, s.tmpl, /*ghosts=*/3, 1);
  PreparedFrame prepared(s.rig, f);
  const std::vector<Point3D> points = FindPoints(&prepared, {});
  int matched = 0, ghosts = 0;
  for (const Point3D& p : points) {
    double best = 1e9;
    for (const Eigen::Vector3d& t : s.tmpl) best = std::min(best, (p.position - t).norm());
    if (best < 0.002) {
      ++matched;
      EXPECT_GE(p.views.size(), 3u);
      EXPECT_LT(p.residual_px, 0.1);
    } else {
      ++ghosts;
    }
  }
  EXPECT_EQ(matched, 27);
  EXPECT_EQ(ghosts, 0);
}

TEST(Correspondence, TriangulationIsExactWithoutNoise) {
  const Scene& s = TheScene();
  ObservationFrame f;
  f.cameras.resize(s.rig.cameras.size());
  const Eigen::Vector3d x(0.2, -0.3, 1.1);
  std::vector<RayView> views;
  for (size_t c = 0; c < s.rig.cameras.size(); ++c) {
    f.cameras[c].push_back({*s.rig.cameras[c].Project(x), false, 1.0f});
    views.push_back({static_cast<int>(c), 0});
  }
  PreparedFrame prepared(s.rig, f);
  const auto p = TriangulateViews(prepared, views);
  ASSERT_TRUE(p);
  EXPECT_LT((p->position - x).norm(), 1e-9);
  EXPECT_LT(p->residual_px, 1e-6);
  // The epipolar line of camera 0's image passes through camera 1's.
  const Eigen::Vector3d l = EpipolarLine(s.rig, 0, 1, prepared.ideal(0, 0));
  EXPECT_LT(std::abs(l.dot(prepared.ideal(1, 0).homogeneous())), 1e-6);
}

// A view weighed less pulls the point less: camera 0's image 1 px off moves the plain
// triangulation, and a hundredth of the weight moves it a good deal less; the residual stays the
// views' plain RMS.
TEST(Correspondence, AViewWeighedLessPullsThePointLess) {
  const Scene& s = TheScene();
  ObservationFrame f;
  f.cameras.resize(s.rig.cameras.size());
  const Eigen::Vector3d x(-0.1, 0.25, 0.9);
  std::vector<RayView> views;
  for (size_t c = 0; c < s.rig.cameras.size(); ++c) {
    const auto px = s.rig.cameras[c].Project(x);
    ASSERT_TRUE(px);
    f.cameras[c].push_back(
        {*px + (c == 0 ? Eigen::Vector2d(1.0, 0) : Eigen::Vector2d::Zero()), false, 1.0f});
    views.push_back({static_cast<int>(c), 0});
  }
  PreparedFrame prepared(s.rig, f);
  std::vector<double> weights(views.size(), 1.0);
  const auto plain = TriangulateViews(prepared, views, &weights);
  const auto unweighted = TriangulateViews(prepared, views);
  ASSERT_TRUE(plain && unweighted);
  EXPECT_LT((plain->position - unweighted->position).norm(), 1e-12);
  weights[0] = 0.01;
  const auto weighted = TriangulateViews(prepared, views, &weights);
  ASSERT_TRUE(weighted);
  const double off_plain = (plain->position - x).norm(),
               off_weighted = (weighted->position - x).norm();
  EXPECT_GT(off_plain, 1e-4);
  EXPECT_LT(off_weighted, off_plain / 20);
  // The residual is the plain RMS of the reprojection errors there: camera 0's near its 1 px.
  EXPECT_NEAR(weighted->residual_px, 1.0 / std::sqrt(static_cast<double>(views.size())), 0.05);
  weights.pop_back();
  EXPECT_FALSE(TriangulateViews(prepared, views, &weights)) << "weights must match the views";
}

// A merged blob (two markers' images in one) gives two more points, its halves, after the
// frame's own: flagged as halves, each on its marker's image, and triangulating with the
// other cameras' images to its marker.
TEST(Correspondence, AMergedBlobsHalvesAreItsTwoMarkersImages) {
  const Scene& s = TheScene();
  const Eigen::Vector3d a(0.2, -0.3, 1.1), b(0.2, -0.28, 1.1);
  ObservationFrame f;
  f.cameras.resize(s.rig.cameras.size());
  for (int c : {0, 1, 2}) {
    const Eigen::Vector2d pa = *s.rig.cameras[c].Project(a), pb = *s.rig.cameras[c].Project(b);
    if (c == 0) {
      ImagePoint merged{0.5 * (pa + pb), true, 0.4f};
      merged.split_px = (0.5 * (pa - pb)).cast<float>();
      f.cameras[c].push_back(merged);
    } else {
      f.cameras[c].push_back({pa, false, 1.0f});
      f.cameras[c].push_back({pb, false, 1.0f});
    }
  }
  PreparedFrame prepared(s.rig, f);
  ASSERT_EQ(prepared.num_points(0), 3);
  EXPECT_TRUE(prepared.merged(0, 0));
  EXPECT_FALSE(prepared.split_half(0, 0));
  for (int half : {1, 2}) {
    EXPECT_FALSE(prepared.merged(0, half));
    EXPECT_TRUE(prepared.split_half(0, half));
    EXPECT_LT(prepared.roundness(0, half), 0.9f);  // never taken for a whole image
  }
  EXPECT_FALSE(prepared.split_half(1, 0));
  // Half 1 is a's image (pixel + split), half 2 b's.
  EXPECT_LT((prepared.ideal(0, 1) - *prepared.ProjectIdeal(0, a)).norm(), 0.01);
  EXPECT_LT((prepared.ideal(0, 2) - *prepared.ProjectIdeal(0, b)).norm(), 0.01);
  const auto pa = TriangulateViews(prepared, {{0, 1}, {1, 0}, {2, 0}});
  const auto pb = TriangulateViews(prepared, {{0, 2}, {1, 1}, {2, 1}});
  ASSERT_TRUE(pa && pb);
  EXPECT_LT((pa->position - a).norm(), 1e-4);
  EXPECT_LT((pb->position - b).norm(), 1e-4);
  // Both markers are found from the halves and the other cameras' images.
  const std::vector<Point3D> points = FindPoints(&prepared, {});
  int found = 0;
  for (const Point3D& p : points)
    found += (p.position - a).norm() < 1e-3 || (p.position - b).norm() < 1e-3;
  EXPECT_EQ(found, 2);
}

// The tracker weighs a point against its prediction through `normal` (J^T J): it must be the
// reprojection cost's curvature, weakest along two rays' bisector.
TEST(Correspondence, TriangulationNormalIsTheReprojectionCostsCurvature) {
  const Scene& s = TheScene();
  ObservationFrame f;
  f.cameras.resize(s.rig.cameras.size());
  const Eigen::Vector3d x(0.2, -0.3, 1.1);
  for (int c : {0, 1}) f.cameras[c].push_back({*s.rig.cameras[c].Project(x), false, 1.0f});
  PreparedFrame prepared(s.rig, f);
  const std::vector<RayView> views = {{0, 0}, {1, 0}};
  const auto p = TriangulateViews(prepared, views);
  ASSERT_TRUE(p);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d d = 0.001 * Draw3(n, rng).normalized();
    double cost = 0;
    for (const RayView& v : views)
      cost += (*prepared.ProjectIdeal(v.camera, x + d) - prepared.ideal(v.camera, v.point))
                  .squaredNorm();
    EXPECT_NEAR(cost, d.dot(p->normal * d), 0.02 * cost) << trial;
  }
  const Eigen::Vector3d bisector = ((x - s.rig.cameras[0].CenterInWorld()).normalized() +
                                    (x - s.rig.cameras[1].CenterInWorld()).normalized())
                                       .normalized();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(p->normal);
  EXPECT_GT(std::abs(eig.eigenvectors().col(0).dot(bisector)), 0.95);
}

}  // namespace
}  // namespace mocap::recon
