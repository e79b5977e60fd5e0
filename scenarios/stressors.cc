#include "scenarios/stressors.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <optional>

#include "core/random_draws.h"

namespace mocap::scenarios {
namespace {

// Cameras exposing off the rig's instant (Stressors::timing_jitter_us, camera_time_offsets_us):
// each image point of a marker moves to where that marker projected at the camera's own
// instant. A point is a marker's when the marker's true image is the nearest, within 3 px;
// other points (ghosts, reflections) stay.
void ShiftToCameraTimes(const Stressors& s, const recon::Rig& rig,
                        const sim::GroundTruthFrame& truth, std::mt19937_64* rng,
                        recon::ObservationFrame* frame) {
  constexpr double kOwnImagePx = 3.0;
  std::normal_distribution<double> jitter(0, s.timing_jitter_us * 1e-6);
  const size_t markers = truth.marker_world.size();
  std::vector<std::optional<Eigen::Vector2d>> now(markers);
  for (size_t c = 0; c < frame->cameras.size() && c < rig.cameras.size(); ++c) {
    const double dt =
        (s.camera_time_offsets_us.empty() ? 0.0 : s.camera_time_offsets_us[c] * 1e-6) +
        (s.timing_jitter_us > 0 ? jitter(*rng) : 0.0);
    for (size_t m = 0; m < markers; ++m) now[m] = rig.cameras[c].Project(truth.marker_world[m]);
    for (recon::ImagePoint& p : frame->cameras[c]) {
      int nearest = -1;
      double best = kOwnImagePx;
      for (size_t m = 0; m < markers; ++m) {
        if (!now[m]) continue;
        const double d = (*now[m] - p.pixel).norm();
        if (d < best) best = d, nearest = static_cast<int>(m);
      }
      if (nearest < 0) continue;
      const auto then =
          rig.cameras[c].Project(truth.marker_world[nearest] + dt * truth.marker_velocity[nearest]);
      if (then) p.pixel += *then - *now[nearest];
    }
  }
}

}  // namespace

void ApplyDetectionStressors(const Stressors& s, const recon::Rig& rig,
                             const sim::GroundTruthFrame& truth, std::mt19937_64* rng,
                             recon::ObservationFrame* frame) {
  const double time_s = truth.time_s;
  for (const TimeSpan& b : s.blackouts) {
    if (!b.Contains(time_s)) continue;
    for (auto& points : frame->cameras) points.clear();
    return;
  }
  if (s.timing_jitter_us > 0 || !s.camera_time_offsets_us.empty())
    ShiftToCameraTimes(s, rig, truth, rng, frame);
  const int cams = static_cast<int>(std::min(frame->cameras.size(), rig.cameras.size()));
  for (const CameraFailure& f : s.camera_failures) {
    if (f.camera < cams && f.span.Contains(time_s)) frame->cameras[f.camera].clear();
  }
  for (const CameraBump& b : s.camera_bumps) {
    if (b.camera >= cams || time_s < b.start_s) continue;
    // The camera turned, its calibration not: every point moves as the turned camera sees it.
    const recon::Camera& cam = rig.cameras[b.camera].intrinsics;
    const Eigen::Matrix3d turn =
        Eigen::AngleAxisd(b.angle_deg * M_PI / 180, b.axis).toRotationMatrix().transpose();
    std::vector<recon::ImagePoint> moved;
    for (recon::ImagePoint p : frame->cameras[b.camera]) {
      const Eigen::Vector2d xy = recon::CamFromImg(cam, p.pixel);
      const Eigen::Vector3d ray = turn * Eigen::Vector3d(xy.x(), xy.y(), 1);
      if (ray.z() <= 0) continue;
      p.pixel = recon::ImgFromCam(cam, ray);
      if (p.pixel.x() < 0 || p.pixel.y() < 0 || p.pixel.x() > cam.width - 1 ||
          p.pixel.y() > cam.height - 1)
        continue;
      moved.push_back(p);
    }
    frame->cameras[b.camera] = std::move(moved);
  }
  for (const Eigen::Vector3d& spot : s.reflections) {
    for (int c = 0; c < cams; ++c) {
      const auto pixel = rig.cameras[c].Project(spot);
      const recon::Camera& cam = rig.cameras[c].intrinsics;
      if (!pixel || pixel->x() < 0 || pixel->y() < 0 || pixel->x() > cam.width - 1 ||
          pixel->y() > cam.height - 1)
        continue;
      bool failed = false;
      for (const CameraFailure& f : s.camera_failures)
        failed = failed || (f.camera == c && f.span.Contains(time_s));
      if (!failed) frame->cameras[c].push_back({*pixel, false});
    }
  }
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, 1);
  for (size_t c = 0; c < frame->cameras.size(); ++c) {
    std::vector<recon::ImagePoint>& pts = frame->cameras[c];
    const size_t original = pts.size();
    if (s.blob_dropout > 0) {
      pts.erase(std::remove_if(pts.begin(), pts.end(),
                               [&](const recon::ImagePoint&) { return u(*rng) < s.blob_dropout; }),
                pts.end());
    }
    if (s.centroid_noise_px > 0) {
      for (recon::ImagePoint& p : pts) p.pixel += s.centroid_noise_px * Draw2(noise, *rng);
    }
    // Ghosts: on average ghost_blobs per real blob, anywhere in the image.
    if (s.ghost_blobs <= 0 || c >= rig.cameras.size()) continue;
    const double expected = s.ghost_blobs * static_cast<double>(original);
    int count = static_cast<int>(expected);
    if (u(*rng) < expected - count) ++count;
    const recon::Camera& cam = rig.cameras[c].intrinsics;
    for (int k = 0; k < count; ++k) {
      const Eigen::Vector2d at = Draw2(u, *rng);
      pts.push_back({Eigen::Vector2d(at.x() * (cam.width - 1), at.y() * (cam.height - 1)), false});
    }
  }
}

FrameDropper::FrameDropper(const Stressors& s, uint64_t seed)
    : rate_(s.dropped_frames), burst_(s.dropped_frame_burst), rng_(seed * 6151 + 5) {}

bool FrameDropper::Drop() {
  if (rate_ > 0 && left_ == 0 && std::uniform_real_distribution<double>(0, 1)(rng_) < rate_)
    left_ = burst_;
  if (left_ == 0) return false;
  --left_;
  return true;
}

recon::Rig WithCalibrationError(const recon::Rig& rig, const Stressors::CalibrationError& error,
                                uint64_t seed) {
  recon::Rig off = rig;
  if (!error.any()) return off;
  std::mt19937_64 rng(seed * 104729 + 3);
  std::normal_distribution<double> normal(0, 1);
  auto gaussian3 = [&](double sigma) {  // drawn in x, y, z order (the same bytes everywhere)
    Eigen::Vector3d v;
    for (int k = 0; k < 3; ++k) v[k] = sigma * normal(rng);
    return v;
  };
  for (recon::RigCamera& cam : off.cameras) {
    const Eigen::Vector3d centre = cam.CenterInWorld() + gaussian3(error.position_mm / 1000);
    const Eigen::Vector3d turn =
        gaussian3(error.rotation_deg * M_PI / 180);  // in the camera's frame
    const Eigen::Quaterniond rotation =
        (Eigen::Quaterniond(Eigen::AngleAxisd(
             turn.norm(), turn.norm() > 0 ? turn.normalized() : Eigen::Vector3d::UnitX())) *
         cam.cam_from_world.rotation)
            .normalized();
    cam.cam_from_world = {rotation, -(rotation * centre)};
    const double scale = 1 + normal(rng) * error.focal_percent / 100;
    cam.intrinsics.params[0] *= scale;
    cam.intrinsics.params[1] *= scale;
  }
  return off;
}

}  // namespace mocap::scenarios
