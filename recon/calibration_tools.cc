#include "recon/calibration_tools.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace mocap::recon {
namespace {

// Distance of m from the line through a and b.
double LineDistance(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& m) {
  const Eigen::Vector2d d = (b - a).normalized();
  const Eigen::Vector2d r = m - a;
  return std::abs(d.x() * r.y() - d.y() * r.x());
}

// Orders three roughly collinear points as (end, middle, end) by their spread along the line.
std::array<Eigen::Vector2d, 3> AlongLine(const Eigen::Vector2d& p, const Eigen::Vector2d& q,
                                         const Eigen::Vector2d& r) {
  std::array<Eigen::Vector2d, 3> pts{p, q, r};
  // The pair farthest apart are the ends.
  const double d01 = (p - q).squaredNorm(), d02 = (p - r).squaredNorm(),
               d12 = (q - r).squaredNorm();
  if (d01 >= d02 && d01 >= d12) return {pts[0], pts[2], pts[1]};
  if (d02 >= d01 && d02 >= d12) return {pts[0], pts[1], pts[2]};
  return {pts[1], pts[0], pts[2]};
}

}  // namespace

CalibrationTools CalibrationTools::FromMarkerSet(const MarkerSet& set, const std::string& file) {
  CalibrationTools tools;
  tools.marker_diameter_m = set.diameter_m;
  auto find = [&](const std::string& name, const std::string& body) {
    const int i = set.Find(name);
    if (i < 0)
      throw InputError(file + ": calibration tools need marker " + name + " (on body " + body +
                       ")");
    if (set.markers[i].body != body) {
      throw InputError(file + ": marker " + name + " must be on body " + body + ", not " +
                       set.markers[i].body);
    }
    return set.markers[i].offset;
  };
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d o = find("W" + std::to_string(k), "wand");
    if (std::abs(o.y()) > 1e-9 || std::abs(o.z()) > 1e-9) {
      throw InputError(file + ": wand marker W" + std::to_string(k) +
                       " must lie on the wand's +X axis");
    }
    tools.wand_offsets_m[k] = o.x();
  }
  const auto& w = tools.wand_offsets_m;
  if (!(w[0] == 0 && w[1] > 0 && w[2] > w[1] && w[1] < 0.45 * w[2] && w[1] > 0.1 * w[2])) {
    throw InputError(file +
                     ": wand offsets must be 0 < W1 < W2 with W1 between 0.1 and 0.45 of W2 "
                     "(so that its ends can be told apart)");
  }
  for (int k = 0; k < 4; ++k) tools.lframe_m[k] = find("L" + std::to_string(k), "lframe");
  return tools;
}

std::optional<std::array<Eigen::Vector2d, 3>> LabelWand(const std::vector<ImagePoint>& points,
                                                        const CalibrationTools& tools,
                                                        const WandLabelOptions& options) {
  if (points.size() != 3) return std::nullopt;
  for (const ImagePoint& p : points) {
    if (p.merged) return std::nullopt;
  }
  auto [a, m, b] = AlongLine(points[0].pixel, points[1].pixel, points[2].pixel);
  const double length = (b - a).norm();
  if (length < options.min_length_px) return std::nullopt;
  if (LineDistance(a, b, m) > options.line_tolerance_px + 0.01 * length) return std::nullopt;
  double t = (m - a).dot(b - a) / (length * length);
  if (t > 0.5) {
    std::swap(a, b);
    t = 1 - t;
  }
  const double expected = tools.wand_offsets_m[1] / tools.wand_offsets_m[2];
  if (std::abs(t - expected) > options.ratio_tolerance) return std::nullopt;
  return std::array<Eigen::Vector2d, 3>{a, m, b};
}

std::optional<std::array<Eigen::Vector2d, 4>> LabelLFrame(const std::vector<ImagePoint>& points,
                                                          const CalibrationTools& tools) {
  if (points.size() != 4) return std::nullopt;
  for (const ImagePoint& p : points) {
    if (p.merged) return std::nullopt;
  }
  // The off-line point is the one whose removal leaves the straightest triple.
  int best_off = -1;
  double best = 1e18;
  for (int off = 0; off < 4; ++off) {
    std::vector<Eigen::Vector2d> tri;
    for (int k = 0; k < 4; ++k) {
      if (k != off) tri.push_back(points[k].pixel);
    }
    auto [a, m, b] = AlongLine(tri[0], tri[1], tri[2]);
    const double length = (b - a).norm();
    const double dev = LineDistance(a, b, m) / std::max(length, 1e-9);
    if (dev < best) {
      best = dev;
      best_off = off;
    }
  }
  std::vector<Eigen::Vector2d> tri;
  for (int k = 0; k < 4; ++k) {
    if (k != best_off) tri.push_back(points[k].pixel);
  }
  auto [a, m, b] = AlongLine(tri[0], tri[1], tri[2]);
  const Eigen::Vector2d off = points[best_off].pixel;
  const double length = (b - a).norm();
  if (length < 20 || LineDistance(a, b, m) > 1.0 + 0.01 * length) return std::nullopt;
  if (LineDistance(a, b, off) < 0.2 * length) return std::nullopt;
  // The corner is the end of the long arm nearer the short arm's marker.
  if ((off - b).norm() < (off - a).norm()) std::swap(a, b);
  const double t = (m - a).dot(b - a) / (length * length);
  const Eigen::Vector3d& l = tools.lframe_m[0];
  const double expected = (tools.lframe_m[1] - l).norm() / (tools.lframe_m[2] - l).norm();
  if (std::abs(t - expected) > 0.15) return std::nullopt;
  return std::array<Eigen::Vector2d, 4>{a, m, b, off};
}

}  // namespace mocap::recon
