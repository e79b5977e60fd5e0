#include "sim/renderer.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "sim/humanoid_model.h"
#include "sim/mujoco_util.h"

namespace mocap::sim {

GlView GlViewFor(const recon::RigCamera& camera) {
  const recon::Camera& in = camera.intrinsics;
  // An ideal pinhole with the camera's vertical focal length and square pixels, large enough
  // to contain the camera's whole (distorted) image plus a margin.
  GlView view;
  const int margin = GlView::kMarginPx;
  view.focal = in.fy();
  view.width = static_cast<int>(std::ceil(in.width * in.fy() / in.fx())) + 2 * margin;
  view.height = in.height + 2 * margin;
  view.cx = in.cx() * in.fy() / in.fx() + margin;
  view.cy = in.cy() + margin;
  return view;
}

SceneRenderer::SceneRenderer(const mjModel* model, GlBackend backend, int max_width, int max_height) {
  InstallMujocoHandlers();
  model_ = mj_copyModel(nullptr, model);
  // Room for the largest camera plus margins, with the aspect of any camera (fx may differ from
  // fy, so the GL view may be wider than the image).
  const int side = std::max(max_width, max_height) * 3 / 2 + 2 * GlView::kMarginPx;
  model_->vis.global.offwidth = side;
  model_->vis.global.offheight = side;
  gl_ = GlContext::Create(backend);
  mjv_defaultScene(&scene_);
  mjv_defaultOption(&option_);
  mjv_defaultCamera(&free_camera_);
  mjr_defaultContext(&context_);
  mjv_makeScene(model_, &scene_, 2000);
  mjr_makeContext(model_, &context_, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  if (context_.currentBuffer != mjFB_OFFSCREEN) {
    throw RuntimeFailure("GL: offscreen framebuffer not available (" + gl_->description() + ")");
  }
  // Markers are formed analytically; sites, tendons and decor are not what a camera sees.
  option_.geomgroup[kMarkerGeomGroup] = 0;
  for (int i = 0; i < mjNGROUP; ++i) option_.sitegroup[i] = 0;
  scene_.flags[mjRND_SHADOW] = 0;
  scene_.flags[mjRND_REFLECTION] = 0;
  scene_.flags[mjRND_SKYBOX] = 0;
  scene_.flags[mjRND_FOG] = 0;
  scene_.flags[mjRND_HAZE] = 0;
}

SceneRenderer::~SceneRenderer() {
  mjr_freeContext(&context_);
  mjv_freeScene(&scene_);
  mj_deleteModel(model_);
}

void SceneRenderer::Render(mjData* data, const recon::RigCamera& camera, GlView* view) {
  const GlView geometry = GlViewFor(camera);
  view->width = geometry.width;
  view->height = geometry.height;
  view->focal = geometry.focal;
  view->cx = geometry.cx;
  view->cy = geometry.cy;
  MOCAP_CHECK(view->width <= model_->vis.global.offwidth &&
              view->height <= model_->vis.global.offheight);

  mjv_updateScene(model_, data, &option_, nullptr, &free_camera_, mjCAT_ALL, &scene_);
  // The one place where OpenCV's camera frame (x right, y down, z forward) becomes MuJoCo's GL
  // camera (looks along -z with +y up): forward = +z_cv, up = -y_cv, both in world coordinates.
  const Eigen::Matrix3d world_from_cam = camera.cam_from_world.rotation.conjugate().toRotationMatrix();
  const Eigen::Vector3d centre = camera.CenterInWorld();
  const Eigen::Vector3d forward = world_from_cam.col(2);
  const Eigen::Vector3d up = -world_from_cam.col(1);
  const double near = 0.05, far = GlView::kFarM;
  // Frustum at the near plane. GL's image spans pixel edges [-0.5, W - 0.5]; pixel centres are
  // at integers (our convention), so the edges sit half a pixel outside the centres.
  const double top = near * (view->cy + 0.5) / view->focal;
  const double bottom = -near * (view->height - 0.5 - view->cy) / view->focal;
  const double left = -near * (view->cx + 0.5) / view->focal;
  const double right = near * (view->width - 0.5 - view->cx) / view->focal;
  for (mjvGLCamera& c : scene_.camera) {
    for (int k = 0; k < 3; ++k) {
      c.pos[k] = static_cast<float>(centre[k]);
      c.forward[k] = static_cast<float>(forward[k]);
      c.up[k] = static_cast<float>(up[k]);
    }
    c.frustum_near = static_cast<float>(near);
    c.frustum_far = static_cast<float>(far);
    c.frustum_top = static_cast<float>(top);
    c.frustum_bottom = static_cast<float>(bottom);
    c.frustum_center = static_cast<float>(0.5 * (left + right));
  }
  const mjrRect viewport{0, 0, view->width, view->height};
  mjr_render(viewport, &scene_, &context_);
  const size_t n = static_cast<size_t>(view->width) * view->height;
  rgb_.resize(3 * n);
  depth_.resize(n);
  mjr_readPixels(rgb_.data(), depth_.data(), viewport, &context_);

  view->depth_m.resize(n);
  view->shade.resize(n);
  // GL rows are bottom-up; depth is non-linear: z = n f / (f - d (f - n)).
  for (int j = 0; j < view->height; ++j) {
    const size_t src = static_cast<size_t>(view->height - 1 - j) * view->width;
    const size_t dst = static_cast<size_t>(j) * view->width;
    for (int i = 0; i < view->width; ++i) {
      const float d = depth_[src + i];
      view->depth_m[dst + i] =
          d >= 1.0f ? GlView::kFarM : static_cast<float>(near * far / (far - d * (far - near)));
      view->shade[dst + i] = rgb_[3 * (src + i) + 1];
    }
  }
}

}  // namespace mocap::sim
