#include "recon/camera_models.h"

#include <algorithm>
#include <cmath>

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
#define MOCAP_CAMERA_MODEL_CASE(M)                                                    \
  if (camera.model_id == M::kId) {                                                    \
    M::ImgFromCam(camera.params.data(), p.x(), p.y(), p.z(), &uv.x(), &uv.y());       \
    return uv;                                                                        \
  }
  MOCAP_CAMERA_MODELS
#undef MOCAP_CAMERA_MODEL_CASE
  MOCAP_CHECK(false);
  return uv;
}

Eigen::Vector2d CamFromImg(const Camera& camera, const Eigen::Vector2d& pixel) {
  MOCAP_CHECK(static_cast<int>(camera.params.size()) == CameraModelNumParams(camera.model_id));
  Eigen::Vector2d xy;
#define MOCAP_CAMERA_MODEL_CASE(M)                                                      \
  if (camera.model_id == M::kId) {                                                      \
    M::CamFromImg(camera.params.data(), pixel.x(), pixel.y(), &xy.x(), &xy.y());        \
    return xy;                                                                          \
  }
  MOCAP_CAMERA_MODELS
#undef MOCAP_CAMERA_MODEL_CASE
  MOCAP_CHECK(false);
  return xy;
}

float WholeMarkerRoundness(const Camera& camera, const Eigen::Vector2d& xn) {
  // Second moments in normalized coordinates, per unit of the marker's angular radius: radial
  // variance 1 / cos^4, tangential 1 / cos^2 (cos^2 theta = 1 / (1 + |xn|^2)).
  const double r2 = xn.squaredNorm();
  const double cos2 = 1.0 / (1.0 + r2);
  const Eigen::Vector2d radial = r2 > 1e-12 ? Eigen::Vector2d(xn / std::sqrt(r2)) : Eigen::Vector2d::UnitX();
  const Eigen::Vector2d tangential(-radial.y(), radial.x());
  const Eigen::Matrix2d normalized =
      radial * radial.transpose() / (cos2 * cos2) + tangential * tangential.transpose() / cos2;
  // The model's Jacobian (pixels per normalized unit) at xn, by central differences.
  constexpr double kStep = 1e-5;
  Eigen::Matrix2d jacobian;
  for (int k = 0; k < 2; ++k) {
    Eigen::Vector2d d = Eigen::Vector2d::Zero();
    d(k) = kStep;
    jacobian.col(k) = (ImgFromCam(camera, (xn + d).homogeneous()) - ImgFromCam(camera, (xn - d).homogeneous())) / (2 * kStep);
  }
  const Eigen::Matrix2d pixel = jacobian * normalized * jacobian.transpose();
  // Eigenvalues of a symmetric 2 x 2: mean -+ the half difference.
  const double mean = 0.5 * pixel.trace();
  const double half = std::sqrt(0.25 * (pixel(0, 0) - pixel(1, 1)) * (pixel(0, 0) - pixel(1, 1)) + pixel(0, 1) * pixel(0, 1));
  if (!(mean + half > 0)) return 1.0f;
  return static_cast<float>(std::sqrt(std::max(0.0, mean - half) / (mean + half)));
}

float RoundnessAgainstWhole(const Camera& camera, float roundness, const Eigen::Vector2d& xn) {
  const float whole = WholeMarkerRoundness(camera, xn);
  return whole > 0 ? std::min(1.0f, roundness / whole) : roundness;
}

}  // namespace mocap::recon
