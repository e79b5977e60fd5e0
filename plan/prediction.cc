#include "plan/prediction.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "plan/pinhole.h"

namespace mocap::plan {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
// The "worst" marker: this quantile of the bound over the markers (see prediction.h).
constexpr double kWorstQuantile = 0.99;
// A marker is seen whole by a camera it faces within this angle: a 25 mm marker on a body
// 0.3 m across stays whole to 85 deg off its normal (cos = r / (R + r)), less the rim a
// sleeve or the arm's swing takes.
const double kWholeCos = std::cos(80.0 * M_PI / 180);
// Bodies: upright cylinders, radius and height as shares of the subject's height (a torso
// with its arms down; a crouch is lower and wider).
constexpr double kStandingRadius = 0.16 / 1.70, kCrouchRadius = 0.22 / 1.70, kCrouchHeight = 0.60;
// Marker rings on a body, as shares of its height, each of 8 markers round it.
constexpr double kRingHeights[] = {0.25, 0.50, 0.70, 0.85};
constexpr int kPerRing = 8;

// Grid coordinates along one axis of the volume, centred, `step` apart.
std::vector<double> Axis(double centre, double half, double step) {
  const int n = static_cast<int>(std::floor(2 * half / step + 1e-9));
  std::vector<double> v;
  for (int i = 0; i <= n; ++i) v.push_back(centre - n * step / 2 + i * step);
  return v;
}

// The bodies' footprint keeps clear of the obstacles.
bool BodyFits(const Room& room, const Eigen::Vector2d& xy, double radius) {
  for (const sim::Prop& o : room.obstacles) {
    const Eigen::Vector2d d = (xy - o.position.head<2>()).cwiseAbs();
    const double gap =
        o.shape == "cylinder" ? d.norm() - o.size.x() : (d - o.size.head<2>()).cwiseMax(0).norm();
    if (gap < radius + 0.05) return false;
  }
  return true;
}

void AddBody(const Eigen::Vector2d& xy, double floor_z, double radius, double height,
             std::vector<MarkerSample>* out, double marker_radius) {
  for (size_t ring = 0; ring < std::size(kRingHeights); ++ring) {
    const double z = floor_z + kRingHeights[ring] * height;
    for (int k = 0; k < kPerRing; ++k) {
      const double a = 2 * M_PI * (k + 0.5 * (ring % 2)) / kPerRing;
      const Eigen::Vector3d n(std::cos(a), std::sin(a), 0);
      out->push_back({Eigen::Vector3d(xy.x(), xy.y(), z) + (radius + marker_radius) * n, n, xy});
    }
  }
  // The head's four, facing out and 45 deg up, on a head a quarter of the body's width across.
  for (int k = 0; k < 4; ++k) {
    const double a = 2 * M_PI * (k + 0.5) / 4;
    const Eigen::Vector3d n = Eigen::Vector3d(std::cos(a), std::sin(a), 1).normalized();
    const Eigen::Vector3d head(xy.x(), xy.y(), floor_z + height - radius / 2);
    out->push_back({head + (radius / 2 + marker_radius) * n, n, xy});
  }
}

double TraceOfInverse(const std::array<double, 6>& f) {
  const double a = f[0], b = f[1], c = f[2], d = f[3], e = f[4], g = f[5];
  const double c00 = d * g - e * e, c11 = a * g - c * c, c22 = a * d - b * b;
  const double det = a * c00 - b * (b * g - c * e) + c * (b * e - c * d);
  // A pair of views along one line gives no depth: as unseen.
  if (!(det > 1e-12 * std::pow(a + d + g, 3))) return kNaN;
  return (c00 + c11 + c22) / det;
}

}  // namespace

Samples SampleRoom(const Room& room) {
  Samples s;
  const CaptureVolume& v = room.volume;
  const double step = room.grid_step_m;
  for (double x : Axis(v.centre.x(), v.half_size.x(), step)) {
    for (double y : Axis(v.centre.y(), v.half_size.y(), step)) {
      for (double z : Axis(v.centre.z(), v.half_size.z(), step)) {
        const Eigen::Vector3d p(x, y, z);
        if (v.Contains(p, 1e-6) && !InsideObstacle(room.obstacles, p)) s.volume.push_back(p);
      }
    }
  }
  // Subjects stand on the volume's floor, half as densely as the grid (at least 0.5 m apart).
  const double body_step = s.body_step_m = std::max(0.5, 2 * step);
  const double floor_z = v.centre.z() - v.half_size.z();
  const double marker_radius = room.marker_diameter_m / 2;
  for (double x : Axis(v.centre.x(), v.half_size.x(), body_step)) {
    for (double y : Axis(v.centre.y(), v.half_size.y(), body_step)) {
      const Eigen::Vector2d xy(x, y);
      if (!v.Contains(Eigen::Vector3d(x, y, v.centre.z()), 1e-6)) continue;
      for (double h : room.subject_heights_m) {
        if (BodyFits(room, xy, kStandingRadius * h))
          AddBody(xy, floor_z, kStandingRadius * h, h, &s.markers, marker_radius);
        if (BodyFits(room, xy, kCrouchRadius * h)) {
          AddBody(xy, floor_z, kCrouchRadius * h, kCrouchHeight * h, &s.markers, marker_radius);
        }
      }
    }
  }
  return s;
}

bool Prediction::Better(const Prediction& o) const {
  if (uncovered != o.uncovered) return uncovered < o.uncovered;
  if (std::isinf(worst_rmse_mm) && std::isinf(o.worst_rmse_mm) &&
      unseen_markers != o.unseen_markers) {
    return unseen_markers < o.unseen_markers;
  }
  const auto less = [](double a, double b) {
    if (std::isnan(b)) return !std::isnan(a);
    return !std::isnan(a) && a < b * (1 - 1e-9);
  };
  if (less(worst_rmse_mm, o.worst_rmse_mm)) return true;
  if (less(o.worst_rmse_mm, worst_rmse_mm)) return false;
  return less(mean_rmse_mm, o.mean_rmse_mm);
}

LayoutEvaluator::LayoutEvaluator(const Room& room, const Samples& samples, int cameras)
    : room_(room),
      samples_(samples),
      sights_(cameras),
      volume_views_(samples.volume.size(), 0),
      marker_views_(samples.markers.size(), 0),
      fisher_(samples.markers.size(), std::array<double, 6>{}) {}

LayoutEvaluator::Sight LayoutEvaluator::SightOf(const PlannedCamera& camera) const {
  const Lens& lens = room_.lenses.at(camera.lens);
  const Pinhole cam(lens, camera.position, camera.look_at);
  Sight sight;
  sight.volume.assign(samples_.volume.size(), 0);
  sight.marker.assign(samples_.markers.size(), 0);
  sight.fisher.assign(samples_.markers.size(), std::array<double, 6>{});
  const double margin = 1.0;  // px inside the sensor's edge beyond the marker's own radius
  auto images = [&](const Eigen::Vector3d& p) {
    const std::optional<Eigen::Vector2d> px = cam.Pixel(p);
    if (!px) return false;
    const double span = cam.MarkerSpanPx(p, room_.marker_diameter_m);
    return span >= room_.min_marker_px && cam.InImage(*px, span / 2 + margin) &&
           !Blocked(room_.obstacles, p, camera.position);
  };
  for (size_t i = 0; i < samples_.volume.size(); ++i) sight.volume[i] = images(samples_.volume[i]);
  const double w = 1 / (lens.centroid_sigma_px * lens.centroid_sigma_px);
  for (size_t i = 0; i < samples_.markers.size(); ++i) {
    const MarkerSample& m = samples_.markers[i];
    const Eigen::Vector3d to_camera = (camera.position - m.position).normalized();
    if ((!m.normal.isZero() && to_camera.dot(m.normal) < kWholeCos) || !images(m.position))
      continue;
    const Eigen::Matrix<double, 2, 3> j = cam.Jacobian(m.position);
    const Eigen::Matrix3d f = w * j.transpose() * j;
    sight.marker[i] = 1;
    sight.fisher[i] = {f(0, 0), f(0, 1), f(0, 2), f(1, 1), f(1, 2), f(2, 2)};
  }
  return sight;
}

LayoutEvaluator::Sight LayoutEvaluator::Swap(int index, Sight next) {
  Sight& old = sights_.at(index);
  const bool had = !old.volume.empty();
  for (size_t i = 0; i < samples_.volume.size(); ++i)
    volume_views_[i] += next.volume[i] - (had ? old.volume[i] : 0);
  for (size_t i = 0; i < samples_.markers.size(); ++i) {
    marker_views_[i] += next.marker[i] - (had ? old.marker[i] : 0);
    for (int k = 0; k < 6; ++k) fisher_[i][k] += next.fisher[i][k] - (had ? old.fisher[i][k] : 0);
  }
  std::swap(old, next);
  return next;
}

void LayoutEvaluator::Set(int index, const PlannedCamera& camera) {
  last_sight_ = Swap(index, SightOf(camera));
  last_index_ = index;
}

void LayoutEvaluator::Undo() {
  if (last_index_ < 0 || last_sight_.volume.empty()) return;
  last_sight_ = Swap(last_index_, std::move(last_sight_));
  last_index_ = -1;
}

Prediction LayoutEvaluator::Evaluate(bool detail) const {
  Prediction p;
  p.volume_points = static_cast<int>(samples_.volume.size());
  for (int views : volume_views_) p.uncovered += views < room_.min_views;
  p.coverage_share =
      p.volume_points > 0 ? 1.0 - static_cast<double>(p.uncovered) / p.volume_points : kNaN;
  p.markers = static_cast<int>(samples_.markers.size());
  double largest = 0, sum = 0;
  int seen = 0;
  std::vector<double> traces;
  traces.reserve(samples_.markers.size());
  if (detail) p.marker_rmse_mm.assign(samples_.markers.size(), kNaN);
  for (size_t i = 0; i < samples_.markers.size(); ++i) {
    const double trace = marker_views_[i] >= 2 ? TraceOfInverse(fisher_[i]) : kNaN;
    if (std::isnan(trace)) {
      ++p.unseen_markers;
      traces.push_back(kInf);
      continue;
    }
    ++seen;
    traces.push_back(trace);
    largest = std::max(largest, trace);
    sum += trace;
    if (detail) p.marker_rmse_mm[i] = 1000 * std::sqrt(trace);
  }
  p.marker_share = p.markers > 0 ? static_cast<double>(seen) / p.markers : kNaN;
  p.max_rmse_mm = seen > 0 ? 1000 * std::sqrt(largest) : kNaN;
  p.mean_rmse_mm = seen > 0 ? 1000 * std::sqrt(sum / seen) : kNaN;
  p.worst_rmse_mm = kNaN;
  if (seen > 0) {
    const size_t k = std::min(traces.size() - 1,
                              static_cast<size_t>(std::ceil(kWorstQuantile * traces.size())) - 1);
    std::nth_element(traces.begin(), traces.begin() + k, traces.end());
    p.worst_rmse_mm = 1000 * std::sqrt(traces[k]);
  }
  if (detail) p.volume_views = volume_views_;
  return p;
}

Prediction Predict(const Room& room, const Samples& samples,
                   const std::vector<PlannedCamera>& cameras, bool detail) {
  LayoutEvaluator evaluator(room, samples, static_cast<int>(cameras.size()));
  for (size_t i = 0; i < cameras.size(); ++i) evaluator.Set(static_cast<int>(i), cameras[i]);
  return evaluator.Evaluate(detail);
}

}  // namespace mocap::plan
