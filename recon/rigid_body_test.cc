#include "recon/rigid_body.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <random>

#include "core/error.h"
#include "core/random_draws.h"
#include "core/rigid3.h"
#include "recon/test_rigid_bodies.h"

namespace mocap::recon {
namespace {

Rigid3d RandomPose(std::mt19937& rng) {
  std::uniform_real_distribution<double> place(-1.5, 1.5);
  Rigid3d pose;
  // A uniform rotation from four normal draws (Eigen's UnitRandom draws from std::rand).
  std::normal_distribution<double> q(0, 1);
  const double w = q(rng), x = q(rng), y = q(rng), z = q(rng);
  pose.rotation = Eigen::Quaterniond(w, x, y, z).normalized();
  pose.translation = Draw3(place, rng);
  return pose;
}

// How far the layout's markers reach out of the plane that fits them best.
double OffItsPlane(const RigidBodyDefinition& body) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& m : body.markers) centre += m;
  centre /= body.markers.size();
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& m : body.markers) scatter += (m - centre) * (m - centre).transpose();
  const Eigen::Vector3d normal =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvectors().col(0);
  double off = 0;
  for (const Eigen::Vector3d& m : body.markers)
    off = std::max(off, std::abs(normal.dot(m - centre)));
  return off;
}

std::string RefusalOf(const RigidBodyDefinition& body) {
  try {
    ValidateRigidBody(body, {});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(FitRigid, RecoversARandomPoseAndIgnoresAPointOfNoWeight) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> coordinate(-0.2, 0.2);
  for (int trial = 0; trial < 20; ++trial) {
    const Rigid3d truth = RandomPose(rng);
    std::vector<Eigen::Vector3d> from, to;
    for (int i = 0; i < 5; ++i) {
      from.push_back(Draw3(coordinate, rng));
      to.push_back(truth * from.back());
    }
    to.back() += Eigen::Vector3d(0.3, -0.2, 0.1);  // a wrong point, weighed 0
    const Rigid3d fit = FitRigid(from, to, {1, 1, 1, 1, 0});
    EXPECT_LT((fit.translation - truth.translation).norm(), 1e-9);
    EXPECT_LT(AngleBetweenDeg(fit.rotation, truth.rotation), 1e-7);
  }
}

TEST(FitRigid, NeverReflects) {
  // Points and their mirror image: the best proper fit is a turn, not the reflection.
  const std::vector<Eigen::Vector3d> from = {{0, 0, 0}, {0.1, 0, 0}, {0, 0.1, 0}, {0, 0, 0.1}};
  std::vector<Eigen::Vector3d> to;
  for (const Eigen::Vector3d& p : from) to.emplace_back(-p.x(), p.y(), p.z());
  const Rigid3d fit = FitRigid(from, to, {1, 1, 1, 1});
  EXPECT_NEAR(fit.rotation.toRotationMatrix().determinant(), 1.0, 1e-12);
}

TEST(ValidateRigidBody, RefusesTooFewMarkersMarkersTooCloseAndALine) {
  RigidBodyDefinition body{"wand", {{0, 0, 0}, {0.1, 0, 0}}};
  EXPECT_NE(RefusalOf(body).find("rigid body 'wand': 2 marker(s)"), std::string::npos)
      << RefusalOf(body);
  body.markers = {{0, 0, 0}, {0.1, 0, 0}, {0.105, 0.004, 0}, {0, 0.12, 0.03}};
  EXPECT_NE(RefusalOf(body).find("M2 and M3 lie 6.4 mm apart"), std::string::npos)
      << RefusalOf(body);
  body.markers = {{0, 0, 0}, {0.05, 0.0005, 0}, {0.13, -0.001, 0.0005}, {0.21, 0, 0}};
  EXPECT_NE(RefusalOf(body).find("on one line"), std::string::npos) << RefusalOf(body);
}

TEST(ValidateRigidBody, RefusesRandomSymmetricLayoutsAndNamesTheExchange) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> coordinate(-0.1, 0.1);
  for (int trial = 0; trial < 10; ++trial) {
    // A layout that a half turn about a random axis maps onto itself: pairs of markers swapped.
    const Eigen::Vector3d axis = Draw3(coordinate, rng).normalized();
    const Eigen::AngleAxisd half_turn(M_PI, axis);
    RigidBodyDefinition body;
    body.name = "prop" + std::to_string(trial);
    while (body.markers.size() < 4) {
      const Eigen::Vector3d p = Draw3(coordinate, rng);
      const bool apart =
          std::all_of(body.markers.begin(), body.markers.end(),
                      [&](const Eigen::Vector3d& m) { return (m - p).norm() > 0.03; });
      if (!apart || (half_turn * p - p).norm() < 0.03)
        continue;  // markers too close are refused first
      body.markers.push_back(p);
      body.markers.push_back(half_turn * p);
    }
    // ... and an isosceles triangle, which is its own mirror.
    const double base = 0.05 + 0.1 * std::uniform_real_distribution<double>(0, 1)(rng);
    const double height = 0.05 + 0.1 * std::uniform_real_distribution<double>(0, 1)(rng);
    RigidBodyDefinition triangle{"tri" + std::to_string(trial),
                                 {{-base / 2, 0, 0}, {base / 2, 0, 0}, {0, height, 0}}};
    for (const RigidBodyDefinition& b : {body, triangle}) {
      const std::string why = RefusalOf(b);
      EXPECT_NE(why.find("rigid body '" + b.name + "': its layout fits itself with M"),
                std::string::npos)
          << why;
      EXPECT_NE(why.find("cannot be told"), std::string::npos) << why;
    }
    // Moving the apex sideways breaks the symmetry, unless it makes another pair of sides equal.
    triangle.markers[2].x() += 0.02;
    const double sides[3] = {(triangle.markers[0] - triangle.markers[1]).norm(),
                             (triangle.markers[1] - triangle.markers[2]).norm(),
                             (triangle.markers[2] - triangle.markers[0]).norm()};
    const bool scalene = std::abs(sides[0] - sides[1]) > 0.01 &&
                         std::abs(sides[1] - sides[2]) > 0.01 &&
                         std::abs(sides[2] - sides[0]) > 0.01;
    if (scalene) {
      EXPECT_EQ(RefusalOf(triangle), "");
    }
  }
}

TEST(FindBody, FindsARandomBodyAmongAnotherSubjectsMarkersWithAMarkerHidden) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> cloud(-0.8, 0.8);
  std::normal_distribution<double> noise(0, 0.0002);
  for (int trial = 0; trial < 20; ++trial) {
    const RigidBodyDefinition body = RandomRigidBody(rng, 5, "b");
    const Rigid3d truth = RandomPose(rng);
    std::vector<Eigen::Vector3d> points;
    for (int i = 0; i < 27; ++i) points.push_back(truth.translation + Draw3(cloud, rng));
    std::vector<int> where(body.markers.size(), -1);
    const int hidden = trial % 5;
    for (size_t m = 0; m < body.markers.size(); ++m) {
      if (static_cast<int>(m) == hidden) continue;
      where[m] = static_cast<int>(points.size());
      points.push_back(truth * body.markers[m] + Draw3(noise, rng));
    }
    const std::vector<BodyMatch> found = FindBody(body, points, {}, 4, {});
    ASSERT_FALSE(found.empty());
    EXPECT_EQ(found[0].point_of_marker, where);
    EXPECT_EQ(found[0].seen, 4);
    EXPECT_LT((found[0].world_from_body.translation - truth.translation).norm(), 0.001);
    EXPECT_LT(AngleBetweenDeg(found[0].world_from_body.rotation, truth.rotation), 0.5);
    // Taken points are not looked at.
    std::vector<bool> taken(points.size(), false);
    for (int p : where)
      if (p >= 0) taken[p] = true;
    for (const BodyMatch& m : FindBody(body, points, taken, 4, {}))
      for (int p : m.point_of_marker) EXPECT_TRUE(p < 0 || !taken[p]);
  }
}

TEST(FindBody, ABodyIsNotFoundInItsMirrorImage) {
  // The mirror keeps every distance: only the proper fit tells it.
  std::mt19937 rng(8);
  for (int trial = 0; trial < 10; ++trial) {
    RigidBodyDefinition body = RandomRigidBody(rng, 4, "b");
    if (OffItsPlane(body) < 0.01) continue;  // a flat layout's mirror is a half turn of it
    std::vector<Eigen::Vector3d> mirrored;
    for (const Eigen::Vector3d& m : body.markers) mirrored.emplace_back(-m.x(), m.y(), m.z());
    EXPECT_TRUE(FindBody(body, mirrored, {}, 4, {}).empty());
    RigidBodyDefinition mirror = body;
    mirror.markers = mirrored;
    EXPECT_FALSE(SameLayout(body, mirror, {}));
    EXPECT_TRUE(SameLayout(body, body, {}));
  }
}

TEST(MeasureRigidBody, RecoversARandomLayoutFromANoisyMovingCapture) {
  std::mt19937 rng(14);
  std::normal_distribution<double> noise(0, 0.0002);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 5; ++trial) {
    const RigidBodyDefinition truth = RandomRigidBody(rng, 5, "tool");
    const Eigen::Vector3d pivot_in_body(0.02, -0.01, 0.15);  // a tool's tip, off its markers
    std::vector<std::vector<std::optional<Eigen::Vector3d>>> frames;
    std::vector<Rigid3d> poses;
    for (int f = 0; f < 400; ++f) {
      poses.push_back(RandomPose(rng));
      frames.emplace_back();
      for (const Eigen::Vector3d& m : truth.markers) {
        const bool hidden = f == 0 || (f > 1 && u(rng) < 0.1);  // frame 0 shows none, frame 1 all
        frames.back().push_back(
            hidden ? std::nullopt
                   : std::optional<Eigen::Vector3d>(poses.back() * m + Draw3(noise, rng)));
      }
    }
    const MeasuredBody measured = MeasureRigidBody("tool", frames, std::nullopt, 0.012);
    EXPECT_GT(measured.frames, 200);
    // The capture's noise and nothing more: a fit of n markers' 3n coordinates takes 6 of them.
    const double n = static_cast<double>(truth.markers.size());
    EXPECT_NEAR(measured.spread_mm, 0.2 * std::sqrt((3 * n - 6) / n), 0.02);
    ASSERT_EQ(measured.body.markers.size(), truth.markers.size());
    for (size_t i = 0; i < truth.markers.size(); ++i)
      for (size_t j = i + 1; j < truth.markers.size(); ++j)
        EXPECT_NEAR((measured.body.markers[i] - measured.body.markers[j]).norm(),
                    (truth.markers[i] - truth.markers[j]).norm(), 0.0001);
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& m : measured.body.markers) centroid += m;
    EXPECT_LT(centroid.norm(), 1e-9);  // the origin at the markers' centroid
    EXPECT_EQ(measured.body.pivot, Eigen::Vector3d::Zero());
    // A pivot given where it was in the first whole frame keeps its place on the body: placed
    // with the measured layout in any later frame, it lands where the tool's tip is.
    const MeasuredBody tipped = MeasureRigidBody("tool", frames, poses[1] * pivot_in_body, 0.012);
    const int later = 300;
    std::vector<Eigen::Vector3d> seen;
    for (const Eigen::Vector3d& m : truth.markers) seen.push_back(poses[later] * m);
    const Rigid3d placed =
        FitRigid(tipped.body.markers, seen, std::vector<double>(seen.size(), 1.0));
    // (to the first frame's pose error at the tip, 15 cm off the markers: about 0.5 mm)
    EXPECT_LT((placed * tipped.body.pivot - poses[later] * pivot_in_body).norm(), 0.001);
  }
  EXPECT_THROW(
      MeasureRigidBody("tool", {{std::nullopt, Eigen::Vector3d::Zero()}}, std::nullopt, 0.012),
      InputError);
}

}  // namespace
}  // namespace mocap::recon
