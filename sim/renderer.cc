#include "sim/renderer.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "recon/camera_models.h"
#include "sim/humanoid_model.h"
#include "sim/mujoco_util.h"

namespace mocap::sim {
namespace {
constexpr double kNearM = 0.05;

// The normalized rays (x/z, y/z) a region of the image plane spans.
struct RayBox {
  double x0, x1, y0, y1;
};

// The rays of the sensor's border, through the lens: a lens that bends the image's edge
// outwards (barrel distortion) sees beyond the pinhole's edge of the same focal length.
RayBox BorderRays(const recon::Camera& in) {
  RayBox box{1e300, -1e300, 1e300, -1e300};
  constexpr double kStepPx = 4;  // the border's bend changes little over a few pixels
  for (const Eigen::Vector2d& pixel : recon::BorderPoints(in, kStepPx)) {
    const Eigen::Vector2d ray = recon::CamFromImg(in, pixel);
    box.x0 = std::min(box.x0, ray.x());
    box.x1 = std::max(box.x1, ray.x());
    box.y0 = std::min(box.y0, ray.y());
    box.y1 = std::max(box.y1, ray.y());
  }
  return box;
}

}  // namespace

GlView GlViewFor(const recon::RigCamera& camera, double scale) {
  const recon::Camera& in = camera.intrinsics;
  // An ideal pinhole with square pixels, `scale` times the camera's vertical resolution, whose
  // pixel edges line up with the sensor's image edges, plus a margin all round.
  GlView view;
  const int m = GlView::kMarginPx;
  view.scale = scale;
  view.focal = in.fy() * scale;
  view.width = static_cast<int>(std::ceil(scale * in.width * in.fy() / in.fx())) + 2 * m;
  view.height = static_cast<int>(std::ceil(scale * in.height)) + 2 * m;
  view.cx = m - 0.5 + view.focal * (0.5 + in.cx()) / in.fx();
  view.cy = m - 0.5 + scale * (0.5 + in.cy());
  // Where the lens sees beyond that pinhole's edge by more than the margin takes in, whole GL
  // pixels more on that side, so that every sensor pixel's ray has a depth (a ray outside the
  // view reads empty: nothing there would hide a marker, not even the floor).
  const RayBox lens = BorderRays(in);
  const RayBox pinhole{(-0.5 - in.cx()) / in.fx(), (in.width - 0.5 - in.cx()) / in.fx(),
                       (-0.5 - in.cy()) / in.fy(), (in.height - 0.5 - in.cy()) / in.fy()};
  constexpr double kInsidePx = 1;  // the lens's edge stays this far inside the view
  auto beyond = [&](double by) {
    return std::max(0, static_cast<int>(std::ceil(view.focal * by + kInsidePx - m)));
  };
  const int left = beyond(pinhole.x0 - lens.x0), right = beyond(lens.x1 - pinhole.x1);
  const int top = beyond(pinhole.y0 - lens.y0), bottom = beyond(lens.y1 - pinhole.y1);
  view.width += left + right;
  view.height += top + bottom;
  view.cx += left;
  view.cy += top;
  return view;
}

SceneRenderer::SceneRenderer(const mjModel* model, GlBackend backend, const recon::Rig& rig,
                             double scale)
    : rig_(rig) {
  InstallMujocoHandlers();
  if (!(scale >= 0.25 && scale <= 1.0)) throw InputError("render: gl_scale must be 0.25 .. 1");
  // Tiles in a near-square grid, one per camera.
  const int n = static_cast<int>(rig.cameras.size());
  int tile_w = 0, tile_h = 0;
  for (const recon::RigCamera& cam : rig.cameras) {
    geometry_.push_back(GlViewFor(cam, scale));
    tile_w = std::max(tile_w, geometry_.back().width);
    tile_h = std::max(tile_h, geometry_.back().height);
  }
  const int cols = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n)))));
  const int rows = (n + cols - 1) / cols;
  for (int k = 0; k < n; ++k) {
    tiles_.push_back(
        {(k % cols) * tile_w, (k / cols) * tile_h, geometry_[k].width, geometry_[k].height});
  }
  buffer_width_ = cols * tile_w;
  buffer_height_ = rows * tile_h;

  model_ = mj_copyModel(nullptr, model);
  model_->vis.global.offwidth = buffer_width_;
  model_->vis.global.offheight = buffer_height_;
  gl_ = GlContext::Create(backend);
  mjv_defaultScene(&scene_);
  mjv_defaultOption(&option_);
  mjv_defaultCamera(&free_camera_);
  mjr_defaultContext(&context_);
  mjv_makeScene(model_, &scene_, 2000);
  mjr_makeContext(model_, &context_, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  if (context_.currentBuffer != mjFB_OFFSCREEN || context_.offWidth < buffer_width_ ||
      context_.offHeight < buffer_height_) {
    throw RuntimeFailure("GL: offscreen framebuffer of " + std::to_string(buffer_width_) + " x " +
                         std::to_string(buffer_height_) + " not available (" + gl_->description() +
                         ")");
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

void SceneRenderer::RenderAll(mjData* data, std::vector<GlView>* views) {
  views->resize(rig_.cameras.size());
  mjv_updateScene(model_, data, &option_, nullptr, &free_camera_, mjCAT_ALL, &scene_);
  const double near = kNearM, far = GlView::kFarM;
  for (size_t k = 0; k < rig_.cameras.size(); ++k) {
    const recon::RigCamera& camera = rig_.cameras[k];
    const GlView& g = geometry_[k];
    // The one place where OpenCV's camera frame (x right, y down, z forward) becomes MuJoCo's
    // GL camera (looks along -z with +y up): forward = +z_cv, up = -y_cv, in world coordinates.
    const Eigen::Matrix3d world_from_cam =
        camera.cam_from_world.rotation.conjugate().toRotationMatrix();
    const Eigen::Vector3d centre = camera.CenterInWorld();
    const Eigen::Vector3d forward = world_from_cam.col(2);
    const Eigen::Vector3d up = -world_from_cam.col(1);
    // Frustum at the near plane. GL's image spans pixel edges [-0.5, W - 0.5] (pixel centres
    // at integers, our convention).
    const double top = near * (g.cy + 0.5) / g.focal;
    const double bottom = -near * (g.height - 0.5 - g.cy) / g.focal;
    const double left = -near * (g.cx + 0.5) / g.focal;
    const double right = near * (g.width - 0.5 - g.cx) / g.focal;
    for (mjvGLCamera& c : scene_.camera) {
      for (int i = 0; i < 3; ++i) {
        c.pos[i] = static_cast<float>(centre[i]);
        c.forward[i] = static_cast<float>(forward[i]);
        c.up[i] = static_cast<float>(up[i]);
      }
      c.frustum_near = static_cast<float>(near);
      c.frustum_far = static_cast<float>(far);
      c.frustum_top = static_cast<float>(top);
      c.frustum_bottom = static_cast<float>(bottom);
      c.frustum_center = static_cast<float>(0.5 * (left + right));
    }
    mjr_render(tiles_[k], &scene_, &context_);
  }
  const mjrRect all{0, 0, buffer_width_, buffer_height_};
  const size_t n = static_cast<size_t>(buffer_width_) * buffer_height_;
  rgb_.resize(3 * n);
  depth_.resize(n);
  mjr_readPixels(rgb_.data(), depth_.data(), all, &context_);

  for (size_t k = 0; k < rig_.cameras.size(); ++k) {
    GlView& view = (*views)[k];
    const GlView& g = geometry_[k];
    view.width = g.width;
    view.height = g.height;
    view.focal = g.focal;
    view.cx = g.cx;
    view.cy = g.cy;
    view.scale = g.scale;
    view.depth_m.resize(static_cast<size_t>(g.width) * g.height);
    view.shade.resize(view.depth_m.size());
    const mjrRect& tile = tiles_[k];
    // GL rows are bottom-up; depth is non-linear: z = n f / (f - d (f - n)).
    for (int j = 0; j < g.height; ++j) {
      const size_t src =
          static_cast<size_t>(tile.bottom + g.height - 1 - j) * buffer_width_ + tile.left;
      const size_t dst = static_cast<size_t>(j) * g.width;
      for (int i = 0; i < g.width; ++i) {
        const float d = depth_[src + i];
        view.depth_m[dst + i] =
            d >= 1.0f ? GlView::kFarM : static_cast<float>(near * far / (far - d * (far - near)));
        view.shade[dst + i] = rgb_[3 * (src + i) + 1];
      }
    }
  }
}

}  // namespace mocap::sim
