#include "recon/camera_models.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "core/error.h"

namespace mocap::recon {

std::optional<int> CameraModelIdFromName(const std::string& name) {
#define MOCAP_CAMERA_MODEL_CASE(M) \
  if (name == M::kName) return M::kId;
  MOCAP_CAMERA_MODELS
#undef MOCAP_CAMERA_MODEL_CASE
  return std::nullopt;
}

std::string CameraModelName(int model_id) {
#define MOCAP_CAMERA_MODEL_CASE(M) \
  if (model_id == M::kId) return M::kName;
  MOCAP_CAMERA_MODELS
#undef MOCAP_CAMERA_MODEL_CASE
  return "UNKNOWN";
}

int CameraModelNumParams(int model_id) {
#define MOCAP_CAMERA_MODEL_CASE(M) \
  if (model_id == M::kId) return M::kNumParams;
  MOCAP_CAMERA_MODELS
#undef MOCAP_CAMERA_MODEL_CASE
  return -1;
}

std::string CameraModelParamNames(int model_id) {
#define MOCAP_CAMERA_MODEL_CASE(M) \
  if (model_id == M::kId) return M::kParamNames;
  MOCAP_CAMERA_MODELS
#undef MOCAP_CAMERA_MODEL_CASE
  return "";
}

std::string CameraModelNames() {
  std::string out;
#define MOCAP_CAMERA_MODEL_CASE(M) out += (out.empty() ? "" : ", ") + std::string(M::kName);
  MOCAP_CAMERA_MODELS
#undef MOCAP_CAMERA_MODEL_CASE
  return out;
}

Eigen::Vector2d ImgFromCam(const Camera& camera, const Eigen::Vector3d& p) {
  MOCAP_CHECK(static_cast<int>(camera.params.size()) == CameraModelNumParams(camera.model_id));
  Eigen::Vector2d uv;
#define MOCAP_CAMERA_MODEL_CASE(M)                                              \
  if (camera.model_id == M::kId) {                                              \
    M::ImgFromCam(camera.params.data(), p.x(), p.y(), p.z(), &uv.x(), &uv.y()); \
    return uv;                                                                  \
  }
  MOCAP_CAMERA_MODELS
#undef MOCAP_CAMERA_MODEL_CASE
  MOCAP_CHECK(false);
  return uv;
}

Eigen::Vector2d CamFromImg(const Camera& camera, const Eigen::Vector2d& pixel) {
  MOCAP_CHECK(static_cast<int>(camera.params.size()) == CameraModelNumParams(camera.model_id));
  Eigen::Vector2d xy;
#define MOCAP_CAMERA_MODEL_CASE(M)                                               \
  if (camera.model_id == M::kId) {                                               \
    M::CamFromImg(camera.params.data(), pixel.x(), pixel.y(), &xy.x(), &xy.y()); \
    return xy;                                                                   \
  }
  MOCAP_CAMERA_MODELS
#undef MOCAP_CAMERA_MODEL_CASE
  MOCAP_CHECK(false);
  return xy;
}

Eigen::Matrix2d PixelJacobian(const Camera& camera, const Eigen::Vector2d& xn) {
  MOCAP_CHECK(static_cast<int>(camera.params.size()) == CameraModelNumParams(camera.model_id));
  Eigen::Matrix<double, 2, 2, Eigen::RowMajor> j;
#define MOCAP_CAMERA_MODEL_CASE(M)                               \
  if (camera.model_id == M::kId) {                               \
    M::Jacobian(camera.params.data(), xn.x(), xn.y(), j.data()); \
    return j;                                                    \
  }
  MOCAP_CAMERA_MODELS
#undef MOCAP_CAMERA_MODEL_CASE
  MOCAP_CHECK(false);
  return j;
}

float WholeMarkerRoundness(const Camera& camera, const Eigen::Vector2d& xn) {
  // Second moments in normalized coordinates, per unit of the marker's angular radius: radial
  // variance 1 / cos^4, tangential 1 / cos^2 (cos^2 theta = 1 / (1 + |xn|^2)); that is
  // (1 + |xn|^2) (I + xn xn^T), whose scale the roundness does not see.
  // Carried into pixels by the model's Jacobian J at xn: J J^T + (J xn) (J xn)^T.
  const Eigen::Matrix2d jacobian = PixelJacobian(camera, xn);
  const Eigen::Vector2d along = jacobian * xn;
  const Eigen::Matrix2d pixel = jacobian * jacobian.transpose() + along * along.transpose();
  // Eigenvalues of a symmetric 2 x 2: mean -+ the half difference.
  const double mean = 0.5 * pixel.trace();
  const double half = std::sqrt(0.25 * (pixel(0, 0) - pixel(1, 1)) * (pixel(0, 0) - pixel(1, 1)) +
                                pixel(0, 1) * pixel(0, 1));
  if (!(mean + half > 0)) return 1.0f;
  return static_cast<float>(std::sqrt(std::max(0.0, mean - half) / (mean + half)));
}

float RoundnessAgainstWhole(const Camera& camera, float roundness, const Eigen::Vector2d& xn) {
  const float whole = WholeMarkerRoundness(camera, xn);
  return whole > 0 ? std::min(1.0f, roundness / whole) : roundness;
}

bool RoundAsWhole(const Camera& camera, float roundness, const Eigen::Vector2d& xn, double least) {
  return roundness >= least || RoundnessAgainstWhole(camera, roundness, xn) >= least;
}

namespace {

// Why the lens does not map the rays out to `pixel` (on the image's border) one to one, with
// room to spare; empty when it does.
std::string FoldAt(const Camera& camera, const Eigen::Vector2d& pixel) {
  constexpr double kRoundTripPx = 0.01;
  constexpr int kSteps = 32;  // along the ray from the axis out
  // The lens must keep turning outwards a little beyond its image: a lens that folds just at
  // its border is one small change (a spread, a refit) from folding inside it, and near the
  // fold undistortion is ill-conditioned.
  constexpr double kBeyondBorder = 1.05;
  const Eigen::Vector2d centre(camera.cx(), camera.cy());
  const Eigen::Vector2d beyond = centre + kBeyondBorder * (pixel - centre);
  const Eigen::Vector2d ray = CamFromImg(camera, beyond);
  const Eigen::Vector2d back = ImgFromCam(camera, Eigen::Vector3d(ray.x(), ray.y(), 1));
  auto where = [&] {
    char text[64];
    std::snprintf(text, sizeof(text), "pixel (%.1f, %.1f)", pixel.x(), pixel.y());
    return std::string(text);
  };
  bool folds = !ray.allFinite() || !((back - beyond).norm() < kRoundTripPx);
  for (int k = 1; k <= kSteps && !folds; ++k) {
    folds = !(PixelJacobian(camera, ray * (static_cast<double>(k) / kSteps)).determinant() > 0);
  }
  if (!folds) return "";
  return "the distortion folds the image back on itself near " + where() +
         " (too strong for this field of view; a lens must turn its image outwards to 5% "
         "beyond the border)";
}

}  // namespace

std::vector<Eigen::Vector2d> BorderPoints(const Camera& camera, double step_px) {
  MOCAP_CHECK(step_px > 0);
  const double right = camera.width - 0.5, bottom = camera.height - 0.5;
  std::vector<Eigen::Vector2d> points;
  for (double u = -0.5;; u = std::min(u + step_px, right)) {
    points.push_back({u, -0.5});
    points.push_back({u, bottom});
    if (u == right) break;
  }
  for (double v = -0.5 + step_px; v < bottom; v += step_px) {  // the corners are in already
    points.push_back({-0.5, v});
    points.push_back({right, v});
  }
  return points;
}

std::string LensProblem(const Camera& camera) {
  for (const Eigen::Vector2d& pixel : BorderPoints(camera, 8)) {
    if (std::string fold = FoldAt(camera, pixel); !fold.empty()) return fold;
  }
  return "";
}

}  // namespace mocap::recon
