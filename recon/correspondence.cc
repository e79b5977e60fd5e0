#include "recon/correspondence.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "recon/triangulation.h"

namespace mocap::recon {
namespace {

constexpr int kCell = 16;    // grid cell, ideal pixels
constexpr int kMargin = 64;  // undistortion can move points outside the image

}  // namespace

std::string CorrespondenceOptions::Validate() const {
  if (!(epipolar_tolerance_px > 0 && epipolar_tolerance_px < 50))
    return "epipolar_tolerance_px must be in (0, 50)";
  if (!(reprojection_tolerance_px > 0 && reprojection_tolerance_px < 50))
    return "reprojection_tolerance_px must be in (0, 50)";
  if (min_cameras < 2) return "min_cameras must be at least 2";
  return "";
}

PreparedFrame::PreparedFrame(const Rig& rig, const ObservationFrame& frame) : rig_(rig) {
  const int n = static_cast<int>(rig.cameras.size());
  auto images = std::make_shared<std::vector<CameraPoints>>(n);
  int marks = 0;
  for (int c = 0; c < n; ++c) {
    const Camera& cam = rig.cameras[c].intrinsics;
    CameraPoints& cp = (*images)[c];
    cp.cam_from_world = rig.cameras[c].cam_from_world.ToMatrix();
    cp.grid_w = (cam.width + 2 * kMargin) / kCell + 1;
    cp.grid_h = (cam.height + 2 * kMargin) / kCell + 1;
    cp.head.assign(cp.grid_w * cp.grid_h, -1);
    cp.first_mark = marks;
    if (c >= static_cast<int>(frame.cameras.size())) continue;
    const std::vector<ImagePoint>& pts = frame.cameras[c];
    auto add = [&](const Eigen::Vector2d& pixel, bool merged, float roundness, float intensity) {
      const int i = static_cast<int>(cp.ideal.size());
      const Eigen::Vector2d xn = CamFromImg(cam, pixel);
      cp.ideal.push_back(IdealFromNormalized(cam, xn));
      cp.merged.push_back(merged);
      cp.roundness.push_back(RoundnessAgainstWhole(cam, roundness, xn));
      cp.intensity.push_back(intensity);
      int gx, gy;
      const int cell = CellOf(cp, cp.ideal[i], &gx, &gy);
      cp.next.push_back(cp.head[cell]);
      cp.head[cell] = i;
    };
    for (const ImagePoint& p : pts) add(p.pixel, p.merged, p.roundness, p.intensity);
    cp.blobs = static_cast<int>(pts.size());
    // A merged blob's two halves follow the frame's own points (whose indices stay those of
    // the frame): each is one marker's image, off by what the equal-disk split misses, and as
    // round as the blob (not whole: used only where too few whole images are left).
    for (const ImagePoint& p : pts) {
      if (!p.merged || p.split_px.isZero()) continue;
      const Eigen::Vector2d split = p.split_px.cast<double>();
      add(p.pixel + split, false, p.roundness, 0);
      add(p.pixel - split, false, p.roundness, 0);
    }
    marks += static_cast<int>(cp.ideal.size());
  }
  images_ = std::move(images);
  marks_.assign(marks, 0);
}

int PreparedFrame::CellOf(const CameraPoints& cp, const Eigen::Vector2d& p, int* cx, int* cy) {
  // Truncation is floor wherever the clamp keeps it (it differs only below 0), and cheaper.
  *cx = std::clamp(static_cast<int>((p.x() + kMargin) * (1.0 / kCell)), 0, cp.grid_w - 1);
  *cy = std::clamp(static_cast<int>((p.y() + kMargin) * (1.0 / kCell)), 0, cp.grid_h - 1);
  return *cy * cp.grid_w + *cx;
}

template <typename Fn>
void PreparedFrame::ForWithin(int camera, const Eigen::Vector2d& q, double radius_px, Fn fn) const {
  const CameraPoints& cp = points(camera);
  if (cp.ideal.empty()) return;
  int x0, y0, x1, y1;
  CellOf(cp, q - Eigen::Vector2d(radius_px, radius_px), &x0, &y0);
  CellOf(cp, q + Eigen::Vector2d(radius_px, radius_px), &x1, &y1);
  const double r2 = radius_px * radius_px;
  for (int gy = y0; gy <= y1; ++gy) {
    for (int gx = x0; gx <= x1; ++gx) {
      for (int i = cp.head[gy * cp.grid_w + gx]; i >= 0; i = cp.next[i]) {
        const double d2 = (cp.ideal[i] - q).squaredNorm();
        if (d2 <= r2) fn(i, d2);
      }
    }
  }
}

void PreparedFrame::Near(int camera, const Eigen::Vector2d& q, double radius_px,
                         std::vector<int>* out) const {
  const CameraPoints& cp = points(camera);
  ForWithin(camera, q, radius_px, [&](int i, double) {
    if (!used(camera, i) && !cp.merged[i]) out->push_back(i);
  });
}

int PreparedFrame::Nearest(int camera, const Eigen::Vector2d& q, double radius_px,
                           bool include_used) const {
  int best = -1;
  double best_d2 = radius_px * radius_px;
  ForWithin(camera, q, radius_px, [&](int i, double d2) {
    if ((used(camera, i) && !include_used) || d2 > best_d2) return;
    best_d2 = d2;
    best = i;
  });
  return best;
}

template <typename Fn>
void PreparedFrame::ForNearLine(int camera, const Eigen::Vector3d& l, double tol, Fn fn) const {
  const CameraPoints& cp = points(camera);
  if (cp.ideal.empty()) return;
  const int w = cp.grid_w, h = cp.grid_h;
  auto visit = [&](int gx, int gy) {
    for (int i = cp.head[gy * w + gx]; i >= 0; i = cp.next[i]) {
      if (used(camera, i)) continue;
      if (std::abs(l.x() * cp.ideal[i].x() + l.y() * cp.ideal[i].y() + l.z()) <= tol) fn(i);
    }
  };
  // Walk columns when the line is more horizontal, rows otherwise; in each, visit the cells
  // the band of half-width `tol` around the line crosses.
  const bool by_column = std::abs(l.y()) >= std::abs(l.x());
  const int n_major = by_column ? w : h, n_minor = by_column ? h : w;
  const double a = by_column ? l.x() : l.y(), b = by_column ? l.y() : l.x();
  for (int i = 0; i < n_major; ++i) {
    const double s0 = i * kCell - kMargin, s1 = s0 + kCell;
    // minor = -(a s + c) / b at both ends of the cell span, widened by tol / |b|.
    const double m0 = -(a * s0 + l.z()) / b, m1 = -(a * s1 + l.z()) / b;
    const double pad = tol / std::abs(b);
    const double lo = std::min(m0, m1) - pad, hi = std::max(m0, m1) + pad;
    const int j0 = std::max(0, static_cast<int>(std::floor((lo + kMargin) / kCell)));
    const int j1 = std::min(n_minor - 1, static_cast<int>(std::floor((hi + kMargin) / kCell)));
    for (int j = j0; j <= j1; ++j) by_column ? visit(i, j) : visit(j, i);
  }
}

std::optional<Eigen::Vector2d> PreparedFrame::ProjectIdeal(int camera,
                                                           const Eigen::Vector3d& world) const {
  const Eigen::Matrix<double, 3, 4>& rt = points(camera).cam_from_world;
  const Eigen::Vector3d p = rt.leftCols<3>() * world + rt.col(3);
  if (p.z() <= RigCamera::kLeastDepthM) return std::nullopt;
  const Camera& c = rig_.cameras[camera].intrinsics;
  return Eigen::Vector2d(c.fx() * p.x() / p.z() + c.cx(), c.fy() * p.y() / p.z() + c.cy());
}

Eigen::Vector3d EpipolarLine(const Rig& rig, int a, int b, const Eigen::Vector2d& p) {
  const RigCamera& ca = rig.cameras[a];
  const RigCamera& cb = rig.cameras[b];
  const Rigid3d b_from_a = cb.cam_from_world * ca.cam_from_world.Inverse();
  const Eigen::Vector2d xn = NormalizedFromIdeal(ca.intrinsics, p);
  const Eigen::Vector3d ray = b_from_a.rotation * Eigen::Vector3d(xn.x(), xn.y(), 1.0);
  // Line through the epipole (image of a's centre) and the ray's vanishing point, in b's
  // normalized coordinates: l = t x R x.
  const Eigen::Vector3d ln = b_from_a.translation.cross(ray);
  const Camera& k = cb.intrinsics;
  // Into ideal pixels: x = (u - cx) / fx.
  Eigen::Vector3d l(ln.x() / k.fx(), ln.y() / k.fy(),
                    ln.z() - ln.x() * k.cx() / k.fx() - ln.y() * k.cy() / k.fy());
  return l / l.head<2>().norm();
}

namespace {

// Adds the Gauss-Newton normal equations of the views' ideal-pixel reprojection error at `x`
// (J^T J to `jtj`, J^T r to `jtr`; pinhole, as ideal pixels are undistorted). False, adding
// nothing more, where `x` is behind a view's camera.
bool AddReprojectionNormalEquations(const PreparedFrame& frame, const std::vector<RayView>& views,
                                    const std::vector<double>* weights, const Eigen::Vector3d& x,
                                    Eigen::Matrix3d* jtj, Eigen::Vector3d* jtr) {
  for (size_t i = 0; i < views.size(); ++i) {
    const RayView& v = views[i];
    const double w = weights ? (*weights)[i] : 1.0;
    const RigCamera& rc = frame.rig().cameras[v.camera];
    const Eigen::Matrix<double, 3, 4>& rt = frame.cam_from_world(v.camera);
    const auto r = rt.leftCols<3>();
    const Eigen::Vector3d p = r * x + rt.col(3);
    if (p.z() <= RigCamera::kLeastDepthM) return false;
    const double iz = 1.0 / p.z();
    const Eigen::Vector2d& obs = frame.ideal(v.camera, v.point);
    const double fx = rc.intrinsics.fx(), fy = rc.intrinsics.fy();
    const Eigen::Vector2d res(fx * p.x() * iz + rc.intrinsics.cx() - obs.x(),
                              fy * p.y() * iz + rc.intrinsics.cy() - obs.y());
    Eigen::Matrix<double, 2, 3> dp;
    dp << fx * iz, 0, -fx * p.x() * iz * iz, 0, fy * iz, -fy * p.y() * iz * iz;
    const Eigen::Matrix<double, 2, 3> j = dp * r;
    jtj->noalias() += w * j.transpose() * j;
    jtr->noalias() += w * j.transpose() * res;
  }
  return true;
}

}  // namespace

std::optional<Point3D> TriangulateViews(const PreparedFrame& frame,
                                        const std::vector<RayView>& views,
                                        const std::vector<double>* weights) {
  if (views.size() < 2 || (weights && weights->size() != views.size())) return std::nullopt;
  const Rig& rig = frame.rig();
  DltAccumulator dlt;
  for (size_t i = 0; i < views.size(); ++i) {
    const RayView& v = views[i];
    const Camera& k = rig.cameras[v.camera].intrinsics;
    dlt.Add(frame.cam_from_world(v.camera), k,
            NormalizedFromIdeal(k, frame.ideal(v.camera, v.point)), weights ? (*weights)[i] : 1.0);
  }
  const auto linear = dlt.Solve();
  if (!linear) return std::nullopt;
  Eigen::Vector3d x = *linear;
  Point3D out;
  // Gauss-Newton on the ideal-pixel residuals.
  for (int iter = 0; iter < 3; ++iter) {
    Eigen::Matrix3d jtj = Eigen::Matrix3d::Zero();
    Eigen::Vector3d jtr = Eigen::Vector3d::Zero();
    if (!AddReprojectionNormalEquations(frame, views, weights, x, &jtj, &jtr)) return std::nullopt;
    const Eigen::Vector3d step = jtj.ldlt().solve(-jtr);
    x += step;
    out.normal = jtj;
    if (step.squaredNorm() < 1e-16) break;
  }
  out.position = x;
  out.views = views;
  double sum_px = 0, sum_mm = 0;
  for (const RayView& v : views) {
    const Eigen::Matrix<double, 3, 4>& rt = frame.cam_from_world(v.camera);
    const Eigen::Vector3d p = rt.leftCols<3>() * x + rt.col(3);
    if (p.z() <= RigCamera::kLeastDepthM) return std::nullopt;
    const Camera& k = rig.cameras[v.camera].intrinsics;
    const Eigen::Vector2d& seen = frame.ideal(v.camera, v.point);
    sum_px +=
        (Eigen::Vector2d(k.fx() * p.x() / p.z() + k.cx(), k.fy() * p.y() / p.z() + k.cy()) - seen)
            .squaredNorm();
    // Distance from the ray through the seen pixel, in the camera's frame.
    const Eigen::Vector2d xn = NormalizedFromIdeal(k, seen);
    const Eigen::Vector3d dir = Eigen::Vector3d(xn.x(), xn.y(), 1.0).normalized();
    sum_mm += (p - p.dot(dir) * dir).squaredNorm();
  }
  out.residual_px = std::sqrt(sum_px / views.size());
  out.residual_mm = 1000 * std::sqrt(sum_mm / views.size());
  return out;
}

namespace {

// The views of `frame` at `x`: the seed pair, and in every other camera the unused image
// nearest x's projection within the reprojection tolerance (appended to `views`, cleared).
void GatherViews(const PreparedFrame& frame, const RayView& a, const RayView& b,
                 const Eigen::Vector3d& x, double tolerance_px, std::vector<RayView>* views) {
  views->assign({a, b});
  for (int c = 0; c < frame.num_cameras(); ++c) {
    if (c == a.camera || c == b.camera) continue;
    const auto q = frame.ProjectIdeal(c, x);
    if (!q) continue;
    const int k = frame.Nearest(c, *q, tolerance_px);
    if (k >= 0 && !frame.merged(c, k)) views->push_back({c, k});
  }
}

bool HoldsView(const std::vector<RayView>& views, int camera, int point) {
  return std::any_of(views.begin(), views.end(),
                     [&](const RayView& v) { return v.camera == camera && v.point == point; });
}

// Whether two lists hold the same views, in any order (a camera gives a list one view at most).
bool SameViews(const std::vector<RayView>& a, const std::vector<RayView>& b) {
  return a.size() == b.size() && std::all_of(a.begin(), a.end(), [&](const RayView& v) {
           return HoldsView(b, v.camera, v.point);
         });
}

}  // namespace

std::vector<Point3D> FindPoints(PreparedFrame* frame, const CorrespondenceOptions& o) {
  std::vector<Point3D> found;
  const int n = frame->num_cameras();
  const Rig& rig = frame->rig();
  std::vector<RayView> views, best_views;
  for (int a = 0; a < n; ++a) {
    for (int i = 0; i < frame->num_points(a); ++i) {
      if (frame->used(a, i) || frame->merged(a, i)) continue;
      const Eigen::Vector2d& pa = frame->ideal(a, i);
      best_views.clear();
      std::optional<Point3D> best;
      // Weighs a set of views; the best set is the largest, then the closest.
      auto weigh = [&](const std::vector<RayView>& v) {
        if (static_cast<int>(v.size()) < o.min_cameras || v.size() < best_views.size()) return;
        if (SameViews(v, best_views)) return;  // weighed already
        std::optional<Point3D> p = TriangulateViews(*frame, v);
        if (!p || p->residual_px > o.reprojection_tolerance_px) return;
        if (v.size() > best_views.size() || p->residual_px < best->residual_px) {
          best_views = v;
          best = std::move(p);
        }
      };
      for (int b = a + 1; b < n; ++b) {
        const Eigen::Vector3d line = EpipolarLine(rig, a, b, pa);
        frame->ForNearLine(b, line, o.epipolar_tolerance_px, [&](int j) {
          // A view of the best set as the partner would gather that set again (its pair's
          // point lies as near the marker as the first's).
          if (frame->merged(b, j) || HoldsView(best_views, b, j)) return;
          const auto pair = TriangulateViews(*frame, {{a, i}, {b, j}});
          if (!pair) return;
          // Each camera's ray must reach the point in front of it, not too near.
          for (int c : {a, b}) {
            if ((rig.cameras[c].cam_from_world * pair->position).z() < o.min_depth_m) return;
          }
          GatherViews(*frame, {a, i}, {b, j}, pair->position, o.reprojection_tolerance_px, &views);
          weigh(views);
        });
      }
      if (!best) continue;
      for (const RayView& v : best->views) frame->set_used(v.camera, v.point);
      found.push_back(std::move(*best));
    }
  }
  return found;
}

}  // namespace mocap::recon
