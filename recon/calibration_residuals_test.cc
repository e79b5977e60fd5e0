// The bundle adjustment's residuals on random cameras and wand poses: each is the rig camera's
// projection of the marker (W0 + offset along the wand) minus the observed pixel, a point behind
// the camera is refused, and the Euclidean blocks' Jacobians match central differences.

#include "recon/calibration_residuals.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "core/random_draws.h"
#include "recon/rig.h"

namespace mocap::recon {
namespace {

// A camera at a random place looking at a random point near the volume's centre, with a random
// lens of either model.
RigCamera ResidualsCamera(std::mt19937_64* rng) {
  std::uniform_real_distribution<double> azimuth(-M_PI, M_PI), radius(2.5, 5), height(1.5, 3.5),
      near(-0.5, 0.5), focal(500, 1000), centre(230, 280), small(-0.05, 0.05);
  const double a = azimuth(*rng), d = radius(*rng);
  const Eigen::Vector3d eye(d * std::cos(a), d * std::sin(a), height(*rng));
  const Eigen::Vector3d target{near(*rng), near(*rng), 1 + near(*rng)};
  // cam_from_world rows: the camera's x (right), y (down) and z (forward) axes in the world.
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.row(0) = x;
  r.row(1) = y;
  r.row(2) = z;
  RigCamera cam;
  cam.cam_from_world.rotation = Eigen::Quaterniond(r);
  cam.cam_from_world.translation = -(r * eye);
  const double f = focal(*rng);
  if (std::bernoulli_distribution(0.5)(*rng)) {
    cam.intrinsics = {PixelRadialModel::kId,
                      512,
                      512,
                      {f, 1.002 * f, centre(*rng), centre(*rng), 4e-8 + 1e-8 * small(*rng)}};
  } else {
    cam.intrinsics = {BrownConradyModel::kId,
                      512,
                      512,
                      {f, 0.998 * f, centre(*rng), centre(*rng), small(*rng), small(*rng),
                       0.01 * small(*rng), 0.01 * small(*rng), small(*rng)}};
  }
  return cam;
}

struct ResidualsWand {
  std::vector<double> params;  // W0 (3), unit direction (3)
  Eigen::Vector3d Marker(double offset) const {
    return Eigen::Vector3d(params[0], params[1], params[2]) +
           offset * Eigen::Vector3d(params[3], params[4], params[5]);
  }
};

ResidualsWand RandomWand(std::mt19937_64* rng) {
  std::uniform_real_distribution<double> place(-0.6, 0.6), unit(-1, 1);
  Eigen::Vector3d dir;
  do {
    dir = Draw3(unit, *rng);
  } while (dir.norm() < 0.1 || dir.norm() > 1);
  dir.normalize();
  const Eigen::Vector3d w0 = Draw3(place, *rng) + Eigen::Vector3d(0, 0, 1);
  return {{w0.x(), w0.y(), w0.z(), dir.x(), dir.y(), dir.z()}};
}

std::vector<double> Quaternion(const RigCamera& cam) {
  const Eigen::Quaterniond& q = cam.cam_from_world.rotation;
  return {q.w(), q.x(), q.y(), q.z()};
}

std::vector<double> Translation(const RigCamera& cam) {
  const Eigen::Vector3d& t = cam.cam_from_world.translation;
  return {t.x(), t.y(), t.z()};
}

// Evaluates a cost at the blocks; false when the cost refuses them.
bool ResidualAt(const ceres::CostFunction& cost, const std::vector<std::vector<double>>& blocks,
                Eigen::Vector2d* residual, std::vector<std::vector<double>>* jacobians = nullptr) {
  std::vector<const double*> params;
  for (const auto& b : blocks) params.push_back(b.data());
  std::vector<double*> jac;
  if (jacobians != nullptr) {
    jacobians->resize(blocks.size());
    for (size_t b = 0; b < blocks.size(); ++b) {
      (*jacobians)[b].assign(2 * blocks[b].size(), 0.0);
      jac.push_back((*jacobians)[b].data());
    }
  }
  return cost.Evaluate(params.data(), residual->data(),
                       jacobians != nullptr ? jac.data() : nullptr);
}

TEST(WandReprojectionCost, IsTheRigCamerasProjectionOfTheMarkerLessTheObservedPixel) {
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> pixel(0, 512), offset(0, 0.6);
  int seen = 0;
  for (int i = 0; i < 500; ++i) {
    const RigCamera cam = ResidualsCamera(&rng);
    const ResidualsWand wand = RandomWand(&rng);
    const double o = offset(rng);
    const Eigen::Vector2d observed{pixel(rng), pixel(rng)};
    std::unique_ptr<ceres::CostFunction> cost(
        MakeWandReprojectionCost(cam.intrinsics.model_id, observed, o));
    ASSERT_NE(cost, nullptr);
    ASSERT_EQ(cost->num_residuals(), 2);
    const std::vector<int32_t> sizes = {static_cast<int32_t>(cam.intrinsics.params.size()), 4, 3,
                                        6};
    ASSERT_EQ(cost->parameter_block_sizes(), sizes);
    const auto projected = cam.Project(wand.Marker(o));
    if (!projected) continue;
    ++seen;
    Eigen::Vector2d r;
    ASSERT_TRUE(ResidualAt(
        *cost, {cam.intrinsics.params, Quaternion(cam), Translation(cam), wand.params}, &r));
    EXPECT_LT((r - (*projected - observed)).norm(), 1e-8);
  }
  EXPECT_GT(seen, 400);  // the wands are in front of the cameras that look at them
}

TEST(KnownPointReprojectionCost, IsTheRigCamerasProjectionOfThePointLessTheObservedPixel) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> pixel(0, 512), floor(-1, 1);
  int seen = 0;
  for (int i = 0; i < 500; ++i) {
    const RigCamera cam = ResidualsCamera(&rng);
    const Eigen::Vector3d world{floor(rng), floor(rng), 0.03};
    const Eigen::Vector2d observed{pixel(rng), pixel(rng)};
    std::unique_ptr<ceres::CostFunction> cost(
        MakeKnownPointReprojectionCost(cam.intrinsics.model_id, observed, world));
    ASSERT_NE(cost, nullptr);
    const std::vector<int32_t> sizes = {static_cast<int32_t>(cam.intrinsics.params.size()), 4, 3};
    ASSERT_EQ(cost->parameter_block_sizes(), sizes);
    const auto projected = cam.Project(world);
    if (!projected) continue;
    ++seen;
    Eigen::Vector2d r;
    ASSERT_TRUE(ResidualAt(*cost, {cam.intrinsics.params, Quaternion(cam), Translation(cam)}, &r));
    EXPECT_LT((r - (*projected - observed)).norm(), 1e-8);
  }
  EXPECT_GT(seen, 400);
}

TEST(WandReprojectionCost, RefusesAMarkerBehindTheCamera) {
  std::mt19937_64 rng(43);
  std::uniform_real_distribution<double> depth(0.01, 3), offset(0, 0.5);
  for (int i = 0; i < 200; ++i) {
    const RigCamera cam = ResidualsCamera(&rng);
    // W0 behind the camera's centre, the wand pointing further back.
    const Eigen::Vector3d back =
        cam.cam_from_world.rotation.conjugate() * Eigen::Vector3d(0, 0, -1);
    const Eigen::Vector3d w0 = cam.CenterInWorld() + depth(rng) * back;
    const ResidualsWand wand{{w0.x(), w0.y(), w0.z(), back.x(), back.y(), back.z()}};
    std::unique_ptr<ceres::CostFunction> cost(
        MakeWandReprojectionCost(cam.intrinsics.model_id, {256, 256}, offset(rng)));
    Eigen::Vector2d r;
    EXPECT_FALSE(ResidualAt(
        *cost, {cam.intrinsics.params, Quaternion(cam), Translation(cam), wand.params}, &r));
    std::unique_ptr<ceres::CostFunction> known(
        MakeKnownPointReprojectionCost(cam.intrinsics.model_id, {256, 256}, w0));
    EXPECT_FALSE(
        ResidualAt(*known, {cam.intrinsics.params, Quaternion(cam), Translation(cam)}, &r));
  }
}

TEST(WandReprojectionCost, TranslationAndWandPositionJacobiansMatchCentralDifferences) {
  std::mt19937_64 rng(44);
  std::uniform_real_distribution<double> offset(0, 0.5);
  const double h = 1e-6;
  for (int i = 0; i < 100; ++i) {
    const RigCamera cam = ResidualsCamera(&rng);
    const ResidualsWand wand = RandomWand(&rng);
    std::unique_ptr<ceres::CostFunction> cost(
        MakeWandReprojectionCost(cam.intrinsics.model_id, {256, 256}, offset(rng)));
    std::vector<std::vector<double>> blocks = {cam.intrinsics.params, Quaternion(cam),
                                               Translation(cam), wand.params};
    Eigen::Vector2d r;
    std::vector<std::vector<double>> jac;
    if (!ResidualAt(*cost, blocks, &r, &jac)) continue;
    // Translation (block 2) and W0 (block 3, its first three): plain Euclidean coordinates.
    for (const auto& [block, count] : std::vector<std::pair<int, int>>{{2, 3}, {3, 3}}) {
      for (int j = 0; j < count; ++j) {
        std::vector<std::vector<double>> plus = blocks, minus = blocks;
        plus[block][j] += h;
        minus[block][j] -= h;
        Eigen::Vector2d rp, rm;
        ASSERT_TRUE(ResidualAt(*cost, plus, &rp));
        ASSERT_TRUE(ResidualAt(*cost, minus, &rm));
        const Eigen::Vector2d numeric = (rp - rm) / (2 * h);
        const int n = static_cast<int>(blocks[block].size());
        const Eigen::Vector2d analytic(jac[block][j], jac[block][n + j]);  // row-major (2 x n)
        EXPECT_LT((numeric - analytic).norm(), 1e-5 * std::max(1.0, analytic.norm()))
            << "block " << block << " " << j;
      }
    }
  }
}

}  // namespace
}  // namespace mocap::recon
