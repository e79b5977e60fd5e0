#pragma once
// The GL pass of the twin's cameras: MuJoCo renders the studio and the body (markers hidden)
// from a rig camera; we keep the linear depth, which hides markers behind the body or props,
// and a dim shade, which is how skin and clothes look to an IR camera. The markers themselves
// are drawn by image formation (sim/image_formation.h), which integrates them over pixel area.

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "recon/rig.h"
#include "sim/gl_context.h"

namespace mocap::sim {

// One GL view: an ideal pinhole (square pixels) covering the camera's image plus a margin,
// so that distortion and markers at the border stay inside it.
struct GlView {
  int width = 0;          // pixels
  int height = 0;         // pixels
  double focal = 0;       // pixels, same in x and y
  double cx = 0, cy = 0;  // principal point, pixels (pixel centres at integers)
  std::vector<float> depth_m;   // (height x width) z along the optical axis; kFarM where empty
  std::vector<uint8_t> shade;   // (height x width) GL luminance, top row first

  static constexpr float kFarM = 60.0f;
  static constexpr int kMarginPx = 8;
  // GL pixel nearest to a normalized ray (x/z, y/z); false when outside the view.
  bool PixelOf(double xn, double yn, int* i, int* j) const {
    const double u = focal * xn + cx, v = focal * yn + cy;
    *i = static_cast<int>(u + 0.5);
    *j = static_cast<int>(v + 0.5);
    return u > -0.5 && v > -0.5 && *i < width && *j < height;
  }
};

// The GL view geometry (size, focal, principal point) used for a camera; no pixels.
GlView GlViewFor(const recon::RigCamera& camera);

// Renders rig cameras through MuJoCo's renderer on a headless GL context it owns. Not thread
// safe: one renderer per thread, and (MuJoCo's limit) one GL backend per process.
class SceneRenderer {
 public:
  // `max_width`, `max_height`: largest camera image to be rendered. Throws RuntimeFailure when
  // no GL context can be made.
  SceneRenderer(const mjModel* model, GlBackend backend, int max_width, int max_height);
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  // Renders `camera`'s view of the state in `data` into `view`.
  void Render(mjData* data, const recon::RigCamera& camera, GlView* view);
  // The backend in use and its renderer string.
  std::string description() const { return gl_->description(); }
  GlBackend backend() const { return gl_->backend(); }

  // GL margin around the camera image, pixels.

 private:
  mjModel* model_;  // own copy: the offscreen size is set on it before the context is made
  std::unique_ptr<GlContext> gl_;
  mjvScene scene_;
  mjvOption option_;
  mjvCamera free_camera_;
  mjrContext context_;
  std::vector<uint8_t> rgb_;
  std::vector<float> depth_;
};

}  // namespace mocap::sim
