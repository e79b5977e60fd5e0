#pragma once
// The GL pass of the twin's cameras: MuJoCo renders the studio and the body (markers hidden)
// from every rig camera; we keep the linear depth, which hides markers behind the body or
// props, and a dim shade, which is how skin and clothes look to an IR camera. The markers
// themselves are drawn by image formation (sim/image_formation.h), which integrates them over
// pixel area and re-casts exact rays where an occluding edge crosses a marker, so the GL pass
// may run below the sensor's resolution.
//
// All cameras of a frame set are rendered as tiles of one offscreen buffer: one scene update,
// one draw per camera, one read back (on llvmpipe the read is where the work waits).

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "recon/rig.h"
#include "sim/gl_context.h"

namespace mocap::sim {

// One GL view: an ideal pinhole (square pixels) covering the camera's image plus a margin,
// so that distortion and markers at the border stay inside it, and wider on a side where the
// lens sees beyond that (barrel distortion): every sensor pixel's ray lies inside the view.
struct GlView {
  int width = 0;               // pixels
  int height = 0;              // pixels
  double focal = 0;            // pixels, same in x and y
  double cx = 0, cy = 0;       // principal point, pixels (pixel centres at integers)
  double scale = 1;            // GL pixels per sensor pixel (vertically)
  std::vector<float> depth_m;  // (height x width) z along the optical axis; kFarM where empty
  std::vector<uint8_t> shade;  // (height x width) GL luminance, top row first

  static constexpr float kFarM = 60.0f;
  static constexpr int kMarginPx = 6;
  // GL pixel nearest to a normalized ray (x/z, y/z); false when outside the view.
  bool PixelOf(double xn, double yn, int* i, int* j) const {
    const double u = focal * xn + cx, v = focal * yn + cy;
    *i = static_cast<int>(u + 0.5);
    *j = static_cast<int>(v + 0.5);
    return u > -0.5 && v > -0.5 && *i < width && *j < height;
  }
  // Depth seen along a normalized ray; kFarM outside the view.
  float DepthAt(double xn, double yn) const {
    int i, j;
    return PixelOf(xn, yn, &i, &j) ? depth_m[static_cast<size_t>(j) * width + i] : kFarM;
  }
};

// The GL view geometry (size, focal, principal point) of a camera at `scale` GL pixels per
// sensor pixel; no pixels.
GlView GlViewFor(const recon::RigCamera& camera, double scale);

// Renders the cameras of a rig through MuJoCo's renderer on a headless GL context it owns.
// Not thread safe: one renderer per thread, and (MuJoCo's limit) one GL backend per process.
class SceneRenderer {
 public:
  // Keeps a reference to `rig`. `scale`: GL resolution relative to the sensors (0.25 .. 1).
  // Throws RuntimeFailure when no GL context can be made, InputError for a bad scale.
  SceneRenderer(const mjModel* model, GlBackend backend, const recon::Rig& rig, double scale);
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  // Renders every camera's view of the state in `data`; views has one entry per camera.
  void RenderAll(mjData* data, std::vector<GlView>* views);
  // The backend in use and its renderer string.
  std::string description() const { return gl_->description(); }
  GlBackend backend() const { return gl_->backend(); }

 private:
  const recon::Rig& rig_;
  std::vector<GlView> geometry_;  // per camera
  std::vector<mjrRect> tiles_;    // per camera, in the offscreen buffer
  int buffer_width_ = 0, buffer_height_ = 0;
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
