#include "recon/camera_models.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "core/random_draws.h"

namespace mocap::recon {
namespace {

Camera PaperCamera() {
  return {PixelRadialModel::kId, 512, 512, {750, 752, 255.5, 254.0, 0.39e-7}};
}
Camera OpenCvCamera() {
  return {
      BrownConradyModel::kId, 512, 512, {740, 745, 250, 260, -0.12, 0.05, 0.001, -0.0007, 0.01}};
}

// Every model: unproject(project(p)) gives back p's ray, over the whole image.
class RoundTrip : public ::testing::TestWithParam<Camera> {};

TEST_P(RoundTrip, ProjectThenUnproject) {
  const Camera cam = GetParam();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> xy(-0.35, 0.35), z(0.5, 8.0);
  for (int i = 0; i < 2000; ++i) {
    const double depth = z(rng);
    const Eigen::Vector2d draw = Draw2(xy, rng);
    const Eigen::Vector3d p(draw.x() * depth, draw.y() * depth, depth);
    const Eigen::Vector2d uv = ImgFromCam(cam, p);
    const Eigen::Vector2d ray = CamFromImg(cam, uv);
    EXPECT_NEAR(ray.x(), p.x() / p.z(), 1e-9);
    EXPECT_NEAR(ray.y(), p.y() / p.z(), 1e-9);
  }
}

TEST_P(RoundTrip, UnprojectThenProject) {
  const Camera cam = GetParam();
  for (double u = 0; u < 512; u += 37.3) {
    for (double v = 0; v < 512; v += 41.1) {
      const Eigen::Vector2d ray = CamFromImg(cam, {u, v});
      const Eigen::Vector2d uv = ImgFromCam(cam, Eigen::Vector3d(ray.x(), ray.y(), 1.0));
      EXPECT_NEAR(uv.x(), u, 1e-7);
      EXPECT_NEAR(uv.y(), v, 1e-7);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllModels, RoundTrip, ::testing::Values(PaperCamera(), OpenCvCamera()));

TEST(PixelRadial, MatchesThePapersFormula) {
  // The paper: x' = (0.39e-7 |x|^2) x + x maps a distorted offset x to the corrected one x'.
  const Camera cam{PixelRadialModel::kId, 512, 512, {750, 750, 255.5, 255.5, 0.39e-7}};
  const Eigen::Vector2d distorted_offset(200.0, -150.0);
  const double scale = 1.0 + 0.39e-7 * distorted_offset.squaredNorm();
  const Eigen::Vector2d corrected = distorted_offset * scale;
  const Eigen::Vector2d uv =
      ImgFromCam(cam, Eigen::Vector3d(corrected.x() / 750.0, corrected.y() / 750.0, 1.0));
  EXPECT_NEAR(uv.x(), 255.5 + 200.0, 1e-9);
  EXPECT_NEAR(uv.y(), 255.5 - 150.0, 1e-9);
}

// A wide lens without distortion (53 deg off the axis in the corners).
Camera WidePinholeCamera() { return {PixelRadialModel::kId, 640, 480, {300, 300, 320, 240, 0}}; }
// A wide lens with strong barrel distortion (a 608 x 342 sensor at 432 px).
Camera WideBarrelCamera() {
  return {
      BrownConradyModel::kId, 608, 342, {432, 432, 304, 171, -0.23, 0.043, -0.001, 0.0007, -0.006}};
}

// The image of a whole sphere (the pixels whose rays lie within its angular radius of its
// centre's direction, on a fine grid of sub-pixels): its second moments' roundness.
float SphereImageRoundness(const Camera& cam, const Eigen::Vector3d& centre, double alpha,
                           Eigen::Vector2d* xn) {
  const Eigen::Vector2d c = ImgFromCam(cam, centre);
  // Up to 2.8 times longer than near the axis in the corners of the widest lens.
  const double across_px = 2 * alpha * cam.fx(), half = 1.6 * across_px, step = across_px / 60;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  Eigen::Matrix2d outer = Eigen::Matrix2d::Zero();
  double n = 0;
  for (double u = -half; u <= half; u += step) {
    for (double v = -half; v <= half; v += step) {
      const Eigen::Vector2d px = c + Eigen::Vector2d(u, v);
      if (CamFromImg(cam, px).homogeneous().normalized().dot(centre) < std::cos(alpha)) continue;
      sum += px;
      outer += px * px.transpose();
      n += 1;
    }
  }
  const Eigen::Vector2d mean = sum / n;
  *xn = CamFromImg(cam, mean);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(outer / n - mean * mean.transpose());
  return static_cast<float>(std::sqrt(eig.eigenvalues()(0) / eig.eigenvalues()(1)));
}

// A whole sphere anywhere in the image of each lens reads round against a whole marker's image
// there, though off the axis of a wide pinhole lens it reads down to 0.6; a disk cut by a third
// does not.
class WholeRoundness : public ::testing::TestWithParam<Camera> {};

TEST_P(WholeRoundness, AWholeSphereReadsRoundAnywhereInTheImage) {
  const Camera cam = GetParam();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(20, cam.width - 20.0), v(20, cam.height - 20.0),
      size_px(3, 8);
  float least_raw = 1;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d centre =
        CamFromImg(cam, Eigen::Vector2d(u(rng), v(rng))).homogeneous().normalized();
    const double alpha = 0.5 * size_px(rng) / cam.fx();  // the image 3-8 px across near the axis
    Eigen::Vector2d xn;
    const float raw = SphereImageRoundness(cam, centre, alpha, &xn);
    least_raw = std::min(least_raw, raw);
    EXPECT_NEAR(WholeMarkerRoundness(cam, xn), raw, 0.01) << xn.transpose();
    EXPECT_GT(RoundnessAgainstWhole(cam, raw, xn), 0.99f) << xn.transpose();
    EXPECT_LT(RoundnessAgainstWhole(cam, 0.6f * raw, xn), 0.9f) << xn.transpose();
  }
  std::printf("least roundness of a whole sphere's image: %.3f\n", least_raw);
}

INSTANTIATE_TEST_SUITE_P(Lenses, WholeRoundness,
                         ::testing::Values(PaperCamera(), OpenCvCamera(), WidePinholeCamera(),
                                           WideBarrelCamera()));

// The normalized ray of a pixel drawn anywhere in the camera's image.
Eigen::Vector2d RandomRayInImage(const Camera& cam, std::mt19937* rng) {
  std::uniform_real_distribution<double> u(0, cam.width - 1.0), v(0, cam.height - 1.0);
  const double x = u(*rng);
  return CamFromImg(cam, Eigen::Vector2d(x, v(*rng)));
}

// Each model's Jacobian is the derivative of its projection: central differences of ImgFromCam
// anywhere in the image of every lens agree to a millionth.
TEST_P(WholeRoundness, ThePixelJacobianIsTheProjectionsDerivative) {
  const Camera cam = GetParam();
  std::mt19937 rng(29);
  constexpr double kStep = 1e-6;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d xn = RandomRayInImage(cam, &rng);
    Eigen::Matrix2d numeric;
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector2d d = kStep * Eigen::Vector2d::Unit(k);
      numeric.col(k) =
          (ImgFromCam(cam, (xn + d).homogeneous()) - ImgFromCam(cam, (xn - d).homogeneous())) /
          (2 * kStep);
    }
    const Eigen::Matrix2d analytic = PixelJacobian(cam, xn);
    EXPECT_LT((analytic - numeric).cwiseAbs().maxCoeff(), 1e-6 * cam.fx())
        << "at " << xn.transpose() << "\n"
        << analytic << "\n"
        << numeric;
  }
}

// The shortcut never changes the answer: for random blobs anywhere in each lens's image and any
// threshold in [0, 1], RoundAsWhole is RoundnessAgainstWhole's reading against it.
TEST_P(WholeRoundness, RoundAsWholeReadsAsTheRoundnessAgainstAWholeImage) {
  const Camera cam = GetParam();
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> unit(0, 1);
  int differ_from_raw = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector2d xn = RandomRayInImage(cam, &rng);
    const float roundness = static_cast<float>(unit(rng));
    const double least = unit(rng);
    EXPECT_EQ(RoundAsWhole(cam, roundness, xn, least),
              RoundnessAgainstWhole(cam, roundness, xn) >= least);
    differ_from_raw += (roundness >= least) != (RoundnessAgainstWhole(cam, roundness, xn) >= least);
  }
  EXPECT_GT(differ_from_raw, 0);  // the lens's word mattered in some draws
}

// Whether a radial Brown-Conrady lens (no tangential terms) maps its image one to one, with 5%
// to spare, by walking the distorted radius out from the axis: it must reach 1.05 times the
// farthest corner's before it turns back.
bool RadialLensReachesItsCorner(const Camera& c) {
  const double k1 = c.params[4], k2 = c.params[5], k3 = c.params[8];
  const double corner = 1.05 * std::hypot(std::max(c.cx() + 0.5, c.width - 0.5 - c.cx()) / c.fx(),
                                          std::max(c.cy() + 0.5, c.height - 0.5 - c.cy()) / c.fy());
  double last = 0;
  for (double r = 1e-4;; r += 1e-4) {
    const double r2 = r * r, rd = r * (1 + r2 * (k1 + r2 * (k2 + r2 * k3)));
    if (rd >= corner) return true;
    if (rd <= last) return false;
    last = rd;
  }
}

double Uniform(std::mt19937_64* rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(*rng);
}

// Random image sizes and steps: every point lies on the border, each corner comes once, no point
// twice, and walking round the border no two neighbours are further apart than the step.
TEST(BorderPoints, WalkTheWholeBorderAtTheStep) {
  std::mt19937_64 rng(37);
  for (int trial = 0; trial < 200; ++trial) {
    Camera c;
    c.width = static_cast<int>(Uniform(&rng, 2, 2000));
    c.height = static_cast<int>(Uniform(&rng, 2, 1500));
    const double step = Uniform(&rng, 0.5, 40);
    const double right = c.width - 0.5, bottom = c.height - 0.5;
    const std::vector<Eigen::Vector2d> points = BorderPoints(c, step);
    std::vector<std::vector<double>> sides(4);  // top, bottom (by x), left, right (by y)
    for (const Eigen::Vector2d& p : points) {
      const bool on_x_edge = p.x() == -0.5 || p.x() == right;
      const bool on_y_edge = p.y() == -0.5 || p.y() == bottom;
      ASSERT_TRUE(on_x_edge || on_y_edge) << p.transpose();
      ASSERT_TRUE(p.x() >= -0.5 && p.x() <= right && p.y() >= -0.5 && p.y() <= bottom);
      if (p.y() == -0.5) sides[0].push_back(p.x());
      if (p.y() == bottom) sides[1].push_back(p.x());
      if (p.x() == -0.5) sides[2].push_back(p.y());
      if (p.x() == right) sides[3].push_back(p.y());
    }
    for (size_t i = 0; i < points.size(); ++i) {
      for (size_t j = i + 1; j < points.size(); ++j) ASSERT_NE(points[i], points[j]) << trial;
    }
    const double ends[4][2] = {{-0.5, right}, {-0.5, right}, {-0.5, bottom}, {-0.5, bottom}};
    for (int side = 0; side < 4; ++side) {
      std::vector<double>& along = sides[side];
      std::sort(along.begin(), along.end());
      ASSERT_GE(along.size(), 2u) << trial;
      EXPECT_EQ(along.front(), ends[side][0]) << trial << " side " << side;
      EXPECT_EQ(along.back(), ends[side][1]) << trial << " side " << side;
      for (size_t k = 1; k < along.size(); ++k)
        EXPECT_LE(along[k] - along[k - 1], step + 1e-9) << trial << " side " << side;
    }
  }
}

// Random radial lenses, some with distortion too strong for their field of view: LensProblem
// names exactly those that fold within 5% beyond their corner (by a walk along the radius,
// above), and names a pixel.
TEST(LensProblem, NamesExactlyTheLensesThatFoldBeforeTheirCorner) {
  std::mt19937_64 rng(31);
  int folded = 0, whole = 0, disagree = 0;
  for (int trial = 0; trial < 400; ++trial) {
    Camera c;
    c.model_id = BrownConradyModel::kId;
    c.width = 16 * static_cast<int>(Uniform(&rng, 30, 80));
    c.height = c.width * 3 / 4;
    const double f = 0.5 * c.height / Uniform(&rng, 0.3, 1.2);
    c.params = {f,
                f,
                0.5 * c.width + Uniform(&rng, -5, 5),
                0.5 * c.height + Uniform(&rng, -5, 5),
                Uniform(&rng, -0.3, 0.05),
                Uniform(&rng, -0.02, 0.1),
                0,
                0,
                Uniform(&rng, -0.02, 0.02)};
    const std::string problem = LensProblem(c);
    const bool reaches = RadialLensReachesItsCorner(c);
    // A lens whose fold lies within a hair of its corner may be judged either way.
    Camera wider = c, narrower = c;
    for (Camera* d : {&wider, &narrower}) {
      for (int k : {4, 5, 8}) d->params[k] *= d == &wider ? 1.02 : 0.98;
    }
    if (RadialLensReachesItsCorner(wider) != RadialLensReachesItsCorner(narrower)) continue;
    (reaches ? whole : folded) += 1;
    if (reaches != problem.empty()) {
      ++disagree;
      ADD_FAILURE() << "trial " << trial << ": '" << problem << "', the walk says "
                    << (reaches ? "whole" : "folded") << " f " << c.params[0] << " " << c.width
                    << "x" << c.height << " k " << c.params[4] << " " << c.params[5] << " "
                    << c.params[8];
    }
    if (!reaches) EXPECT_NE(problem.find("pixel ("), std::string::npos) << problem;
  }
  EXPECT_EQ(disagree, 0);
  EXPECT_GT(folded, 40);  // the draws hold both kinds
  EXPECT_GT(whole, 40);
}

TEST(LensProblem, ThePapersAndOpenCvsLensesAndAPixelRadialFoldAreJudged) {
  EXPECT_EQ(LensProblem(PaperCamera()), "");
  EXPECT_EQ(LensProblem(OpenCvCamera()), "");
  // Pixel radial with a negative k1 folds where 1 + 3 k1 r^2 turns negative (r = 289 px, the corner
  // 362 px).
  Camera fold = PaperCamera();
  fold.params[4] = -4e-6;
  EXPECT_NE(LensProblem(fold).find("folds the image back"), std::string::npos);
}

TEST(Registry, NamesRoundTrip) {
  EXPECT_EQ(CameraModelIdFromName("PIXEL_RADIAL"), PixelRadialModel::kId);
  EXPECT_EQ(CameraModelIdFromName("BROWN_CONRADY"), BrownConradyModel::kId);
  EXPECT_EQ(CameraModelIdFromName("FISHEYE_9000"), std::nullopt);
  EXPECT_EQ(CameraModelName(BrownConradyModel::kId), "BROWN_CONRADY");
  EXPECT_EQ(CameraModelNumParams(PixelRadialModel::kId), 5);
  EXPECT_EQ(CameraModelNumParams(42), -1);
}

}  // namespace
}  // namespace mocap::recon
