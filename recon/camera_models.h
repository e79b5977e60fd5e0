#pragma once
// Camera models, as a registry in the style of COLMAP's: each model is a small stateless struct
// with templated projection (so Ceres can differentiate it), an id, a name and a parameter list.
//
// Conventions:
//  - Camera frame is OpenCV's: x right, y down, z forward. Points with z <= 0 do not project.
//  - Pixel (0, 0) is the CENTRE of the top-left pixel; the image spans [-0.5, W-0.5] in u.
//  - ImgFromCam maps a point in the camera frame to a (distorted) pixel; CamFromImg maps a pixel
//    to normalized image coordinates (x/z, y/z) of the ray, undoing distortion.
//
// Adding a model: (1) write its struct below (ImgFromCam, CamFromImg and the Jacobian of the
// pixel in the normalized ray), (2) add it to MOCAP_CAMERA_MODELS, (3) add it to the cases of
// camera_models_test.cc.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

namespace mocap::recon {

// The paper's lens model: radial distortion about the principal point in PIXEL units,
// x_undistorted = x_distorted * (1 + k1 |x_distorted|^2), x measured in pixels from (cx, cy).
// (The paper fits k1 = 0.39e-7 px^-2.) Params: fx, fy, cx, cy, k1.
struct PixelRadialModel {
  static constexpr int kId = 0;
  static constexpr const char* kName = "PIXEL_RADIAL";
  static constexpr int kNumParams = 5;
  static constexpr const char* kParamNames = "fx, fy, cx, cy, k1";

  template <typename T>
  static void ImgFromCam(const T* params, const T& x, const T& y, const T& z, T* u, T* v) {
    const T ax = params[0] * x / z;
    const T ay = params[1] * y / z;
    // Solve s * (1 + k q s^2) = 1 for the shrink factor s of the ideal offset (q = |a|^2);
    // Newton without a square root keeps the Jacobian defined at the centre.
    const T s = Shrink(params[4] * (ax * ax + ay * ay));
    *u = ax * s + params[2];
    *v = ay * s + params[3];
  }

  // The shrink factor s of an ideal offset a: s * (1 + kq s^2) = 1 for kq = k1 |a|^2. A double
  // stops where a step leaves s as it was (every later step would too); a Ceres Jet takes all
  // six, its derivatives converging behind its value.
  template <typename T>
  static T Shrink(const T& kq) {
    T s(1.0);
    for (int i = 0; i < 6; ++i) {
      const T g = s + kq * s * s * s - T(1.0);
      const T dg = T(1.0) + T(3.0) * kq * s * s;
      const T next = s - g / dg;
      if constexpr (std::is_same_v<T, double>) {
        if (next == s) break;
      }
      s = next;
    }
    return s;
  }

  // Pixels per unit of the normalized ray at (xn, yn), row-major: the pixel is a s(q) + c for
  // the ideal offset a = (fx xn, fy yn) and q = |a|^2, and ds/dq follows from differentiating
  // s + k1 q s^3 = 1.
  static void Jacobian(const double* params, double xn, double yn, double* j) {
    const double ax = params[0] * xn, ay = params[1] * yn, k = params[4];
    const double q = ax * ax + ay * ay;
    const double s = Shrink(k * q);
    const double ds_dq = -k * s * s * s / (1.0 + 3.0 * k * q * s * s);
    j[0] = params[0] * (s + 2.0 * ax * ax * ds_dq);
    j[1] = params[1] * (2.0 * ax * ay * ds_dq);
    j[2] = params[0] * (2.0 * ay * ax * ds_dq);
    j[3] = params[1] * (s + 2.0 * ay * ay * ds_dq);
  }

  template <typename T>
  static void CamFromImg(const T* params, const T& u, const T& v, T* x, T* y) {
    const T dx = u - params[2];
    const T dy = v - params[3];
    const T scale = T(1.0) + params[4] * (dx * dx + dy * dy);
    *x = dx * scale / params[0];
    *y = dy * scale / params[1];
  }
};

// OpenCV's Brown-Conrady model on normalized coordinates. Params: fx, fy, cx, cy, k1, k2, p1, p2,
// k3 (OpenCV's order).
struct BrownConradyModel {
  static constexpr int kId = 1;
  static constexpr const char* kName = "BROWN_CONRADY";
  static constexpr int kNumParams = 9;
  static constexpr const char* kParamNames = "fx, fy, cx, cy, k1, k2, p1, p2, k3";

  template <typename T>
  static void Distort(const T* params, const T& xn, const T& yn, T* xd, T* yd) {
    const T r2 = xn * xn + yn * yn;
    const T radial = T(1.0) + r2 * (params[4] + r2 * (params[5] + r2 * params[8]));
    const T p1 = params[6];
    const T p2 = params[7];
    *xd = xn * radial + T(2.0) * p1 * xn * yn + p2 * (r2 + T(2.0) * xn * xn);
    *yd = yn * radial + p1 * (r2 + T(2.0) * yn * yn) + T(2.0) * p2 * xn * yn;
  }

  // Pixels per unit of the normalized ray at (xn, yn), row-major: Distort's derivatives, scaled
  // by the focal lengths.
  static void Jacobian(const double* params, double xn, double yn, double* j) {
    const double r2 = xn * xn + yn * yn;
    const double radial = 1.0 + r2 * (params[4] + r2 * (params[5] + r2 * params[8]));
    const double dradial_dr2 = params[4] + r2 * (2.0 * params[5] + 3.0 * r2 * params[8]);
    const double p1 = params[6], p2 = params[7];
    const double cross =
        2.0 * xn * yn * dradial_dr2 + 2.0 * p1 * xn + 2.0 * p2 * yn;  // d xd / d yn = d yd / d xn
    j[0] = params[0] * (radial + 2.0 * xn * xn * dradial_dr2 + 2.0 * p1 * yn + 6.0 * p2 * xn);
    j[1] = params[0] * cross;
    j[2] = params[1] * cross;
    j[3] = params[1] * (radial + 2.0 * yn * yn * dradial_dr2 + 6.0 * p1 * yn + 2.0 * p2 * xn);
  }

  template <typename T>
  static void ImgFromCam(const T* params, const T& x, const T& y, const T& z, T* u, T* v) {
    T xd, yd;
    Distort(params, x / z, y / z, &xd, &yd);
    *u = params[0] * xd + params[2];
    *v = params[1] * yd + params[3];
  }

  // Undistortion has no closed form: Newton's method on the 2x2 system, with a numeric Jacobian.
  template <typename T>
  static void CamFromImg(const T* params, const T& u, const T& v, T* x, T* y) {
    const T xd = (u - params[2]) / params[0];
    const T yd = (v - params[3]) / params[1];
    T xn = xd, yn = yd, last_xn(0.0), last_yn(0.0);  // the axis: before the first step
    const T h(1e-7);
    for (int i = 0; i < 20; ++i) {
      T fx, fy, fxa, fya, fxb, fyb;
      Distort(params, xn, yn, &fx, &fy);
      Distort(params, xn + h, yn, &fxa, &fya);
      Distort(params, xn, yn + h, &fxb, &fyb);
      const T j00 = (fxa - fx) / h, j10 = (fya - fy) / h;
      const T j01 = (fxb - fx) / h, j11 = (fyb - fy) / h;
      const T ex = fx - xd, ey = fy - yd;
      const T det = j00 * j11 - j01 * j10;
      if (!(det > T(0))) {
        // Past the fold of a strongly distorted lens (the image turns back there): half way
        // back to the last point (the axis, at the start), so that Newton stays on the branch
        // that starts at the axis.
        xn = T(0.5) * (xn + last_xn);
        yn = T(0.5) * (yn + last_yn);
        continue;
      }
      last_xn = xn;
      last_yn = yn;
      xn = xn - (j11 * ex - j01 * ey) / det;
      yn = yn - (-j10 * ex + j00 * ey) / det;
    }
    *x = xn;
    *y = yn;
  }
};

// The one list that drives every switch over models.
#define MOCAP_CAMERA_MODELS \
  MOCAP_CAMERA_MODEL_CASE(PixelRadialModel) MOCAP_CAMERA_MODEL_CASE(BrownConradyModel)

// Intrinsics of one camera: model id, image size, parameter vector (model's order).
struct Camera {
  int model_id = PixelRadialModel::kId;
  int width = 0;   // pixels
  int height = 0;  // pixels
  std::vector<double> params;

  double fx() const { return params[0]; }
  double fy() const { return params[1]; }
  double cx() const { return params[2]; }
  double cy() const { return params[3]; }
};

// Model id for a name ("PIXEL_RADIAL"), or nullopt when unknown.
std::optional<int> CameraModelIdFromName(const std::string& name);
// Name of a model id; "UNKNOWN" for a bad id.
std::string CameraModelName(int model_id);
// Number of parameters of a model; -1 for a bad id.
int CameraModelNumParams(int model_id);
// Comma-separated parameter names of a model.
std::string CameraModelParamNames(int model_id);
// All model names, for error messages.
std::string CameraModelNames();

// An ideal pixel is where the pinhole alone (no distortion) puts a ray: from and to its
// normalized ray (x/z, y/z).
inline Eigen::Vector2d IdealFromNormalized(const Camera& c, const Eigen::Vector2d& xn) {
  return {c.fx() * xn.x() + c.cx(), c.fy() * xn.y() + c.cy()};
}
inline Eigen::Vector2d NormalizedFromIdeal(const Camera& c, const Eigen::Vector2d& ideal) {
  return {(ideal.x() - c.cx()) / c.fx(), (ideal.y() - c.cy()) / c.fy()};
}

// The roundness (sqrt(minor / major) of the second moments) of a whole marker's image whose
// centre's normalized ray is `xn`: a sphere off the optical axis by theta projects through a
// pinhole to an ellipse stretched radially by 1 / cos(theta) (0.77 round at 40 deg), which the
// lens's distortion then squeezes or stretches further (barrel distortion rounds it again). For
// a small image: the pinhole ellipse carried into pixels by the model's Jacobian at xn.
float WholeMarkerRoundness(const Camera& camera, const Eigen::Vector2d& xn);
// A blob's roundness against a whole marker's image where it lies (at most 1): a whole marker
// reads about 1 anywhere in the image of any lens, a partly hidden one less.
float RoundnessAgainstWhole(const Camera& camera, float roundness, const Eigen::Vector2d& xn);
// Whether RoundnessAgainstWhole reads at least `least` (at most 1); the lens is asked only for
// a blob less round than that (against a whole image a blob reads at least as round as it is).
bool RoundAsWhole(const Camera& camera, float roundness, const Eigen::Vector2d& xn, double least);

// Pixel of a point in the camera frame (z must be > 0).
Eigen::Vector2d ImgFromCam(const Camera& camera, const Eigen::Vector3d& p_in_cam);
// Normalized ray (x/z, y/z) of a pixel, distortion removed.
Eigen::Vector2d CamFromImg(const Camera& camera, const Eigen::Vector2d& pixel);
// Pixels per unit of the normalized ray at `xn`: d ImgFromCam / d (x/z, y/z).
Eigen::Matrix2d PixelJacobian(const Camera& camera, const Eigen::Vector2d& xn);

// Points along the image's outer edge (x at -0.5 and width - 0.5, y at -0.5 and height - 0.5,
// pixel centres at integers), every `step_px`, the four corners included once each.
std::vector<Eigen::Vector2d> BorderPoints(const Camera& camera, double step_px);

// Empty when the lens maps its whole image one to one, as a real lens does, with room to spare:
// out to 5% beyond the border, each pixel's ray projects back onto it and the image turns
// outwards all along the way there from the optical axis (the pixel Jacobian's determinant
// stays positive). Otherwise names the border pixel where it does not: distortion too strong
// for the field of view folds the image back on itself, and rays beyond the fold would land
// inside the image again.
std::string LensProblem(const Camera& camera);

}  // namespace mocap::recon
