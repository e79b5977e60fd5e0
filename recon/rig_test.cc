// A rig camera's projection on random cameras and points: the model's projection of the point in
// the camera frame, the principal point on the optical axis, nothing behind the camera, and the
// camera centre where cam_from_world puts the origin.

#include "recon/rig.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/random_draws.h"

namespace mocap::recon {
namespace {

// A camera somewhere in a studio, turned any way, with either lens model.
RigCamera RigRandomCamera(std::mt19937_64* rng) {
  std::uniform_real_distribution<double> place(-5, 5), unit(-1, 1), focal(400, 1200),
      centre(200, 300), k1(0, 6e-8), small(-0.05, 0.05);
  RigCamera cam;
  cam.name = "cam";
  Eigen::Vector4d q;
  do {
    q = Eigen::Vector4d{unit(*rng), unit(*rng), unit(*rng), unit(*rng)};
  } while (q.norm() < 0.1 || q.norm() > 1);
  cam.cam_from_world.rotation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
  cam.cam_from_world.translation = Draw3(place, *rng);
  const double fx = focal(*rng);
  if (std::bernoulli_distribution(0.5)(*rng)) {
    cam.intrinsics = {
        PixelRadialModel::kId, 512, 512, {fx, fx * 1.001, centre(*rng), centre(*rng), k1(*rng)}};
  } else {
    cam.intrinsics = {BrownConradyModel::kId,
                      512,
                      512,
                      {fx, fx * 0.999, centre(*rng), centre(*rng), small(*rng), small(*rng),
                       0.1 * small(*rng), 0.1 * small(*rng), small(*rng)}};
  }
  return cam;
}

TEST(RigCamera, ProjectsAsTheModelDoesTheCameraFramePoint) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> ray(-0.3, 0.3), depth(0.5, 8);
  for (int i = 0; i < 500; ++i) {
    const RigCamera cam = RigRandomCamera(&rng);
    // A point in front of the camera, drawn in its frame and carried to the world.
    const double z = depth(rng);
    const Eigen::Vector3d in_cam{ray(rng) * z, ray(rng) * z, z};
    const Eigen::Vector3d in_world = cam.cam_from_world.Inverse() * in_cam;
    const auto pixel = cam.Project(in_world);
    ASSERT_TRUE(pixel.has_value());
    EXPECT_LT((*pixel - ImgFromCam(cam.intrinsics, in_cam)).norm(), 1e-7);
    // The pixel's ray is the point's direction.
    EXPECT_LT((CamFromImg(cam.intrinsics, *pixel) - in_cam.head<2>() / z).norm(), 1e-7);
  }
}

TEST(RigCamera, OpticalAxisMeetsTheImageAtThePrincipalPoint) {
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> depth(0.1, 20);
  for (int i = 0; i < 200; ++i) {
    const RigCamera cam = RigRandomCamera(&rng);
    const Eigen::Vector3d centre = cam.CenterInWorld();
    // The centre is where the camera frame's origin is.
    EXPECT_LT((cam.cam_from_world * centre).norm(), 1e-9);
    const Eigen::Vector3d axis = cam.cam_from_world.rotation.conjugate() * Eigen::Vector3d::UnitZ();
    const auto pixel = cam.Project(centre + depth(rng) * axis);
    ASSERT_TRUE(pixel.has_value());
    EXPECT_NEAR(pixel->x(), cam.intrinsics.cx(), 1e-6);
    EXPECT_NEAR(pixel->y(), cam.intrinsics.cy(), 1e-6);
  }
}

TEST(RigCamera, PointsBehindOrAtTheCameraHaveNoImage) {
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> ray(-2, 2), depth(0, 5);
  for (int i = 0; i < 300; ++i) {
    const RigCamera cam = RigRandomCamera(&rng);
    const Rigid3d world_from_cam = cam.cam_from_world.Inverse();
    const Eigen::Vector3d behind{ray(rng), ray(rng), -depth(rng)};
    EXPECT_FALSE(cam.Project(world_from_cam * behind).has_value()) << behind.transpose();
    // In the centre's plane: no depth to divide by.
    EXPECT_FALSE(cam.Project(world_from_cam * Eigen::Vector3d{ray(rng), ray(rng), 0}).has_value());
  }
  // The limit: nearer than kLeastDepthM is behind, beyond it projects.
  RigCamera cam = RigRandomCamera(&rng);
  cam.cam_from_world = Rigid3d();
  EXPECT_FALSE(cam.Project({0, 0, RigCamera::kLeastDepthM / 2}).has_value());
  EXPECT_TRUE(cam.Project({0, 0, RigCamera::kLeastDepthM * 2}).has_value());
}

}  // namespace
}  // namespace mocap::recon
