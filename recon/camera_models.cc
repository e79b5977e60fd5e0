#include "recon/camera_models.h"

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

}  // namespace mocap::recon
