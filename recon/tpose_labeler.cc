#include "recon/tpose_labeler.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>

#include "recon/assignment.h"

namespace mocap::recon {
namespace {

struct Fit {
  TPoseMatch match;
  double score = 1e18;
};

// ICP from a first similarity (s, R, t: point = s R template + t).
Fit Refine(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& tmpl,
           double s, Eigen::Matrix3d r, Eigen::Vector3d t, const TPoseOptions& o) {
  const int m = static_cast<int>(tmpl.size()), n = static_cast<int>(points.size());
  Fit fit;
  std::vector<int> assign;
  for (int iter = 0; iter < 10; ++iter) {
    const double gate = o.gate_m * (iter < 3 ? 2.0 : 1.0);
    Eigen::MatrixXd cost(m, n);
    for (int j = 0; j < m; ++j) {
      const Eigen::Vector3d q = s * (r * tmpl[j]) + t;
      for (int i = 0; i < n; ++i) cost(j, i) = (points[i] - q).squaredNorm();
    }
    // More markers than points: assign points to markers instead.
    std::vector<int> marker_point(m, -1);
    if (m <= n) {
      marker_point = SolveAssignment(cost, gate * gate);
    } else {
      const std::vector<int> point_marker = SolveAssignment(cost.transpose(), gate * gate);
      for (int i = 0; i < n; ++i) {
        if (point_marker[i] >= 0) marker_point[point_marker[i]] = i;
      }
    }
    int matched = 0;
    for (int p : marker_point) matched += p >= 0;
    if (matched < 4) return fit;
    Eigen::Matrix3Xd src(3, matched), dst(3, matched);
    int k = 0;
    for (int j = 0; j < m; ++j) {
      if (marker_point[j] < 0) continue;
      src.col(k) = tmpl[j];
      dst.col(k) = points[marker_point[j]];
      ++k;
    }
    const Eigen::Matrix4d sim = Eigen::umeyama(src, dst, /*with_scaling=*/true);
    const Eigen::Matrix3d sr = sim.topLeftCorner<3, 3>();
    s = std::cbrt(sr.determinant());
    r = sr / s;
    t = sim.topRightCorner<3, 1>();
    double sum = 0;
    for (int j = 0; j < m; ++j) {
      if (marker_point[j] >= 0)
        sum += (points[marker_point[j]] - (s * (r * tmpl[j]) + t)).squaredNorm();
    }
    fit.match.point_of_marker = marker_point;
    fit.match.matched = matched;
    fit.match.rms_m = std::sqrt(sum / matched);
    fit.match.scale = s;
    // Unmatched markers cost a full gate each.
    fit.score = sum + (m - matched) * o.gate_m * o.gate_m;
    if (assign == marker_point) break;
    assign = marker_point;
  }
  return fit;
}

}  // namespace

std::optional<TPoseMatch> LabelFromTPose(const std::vector<Eigen::Vector3d>& points,
                                         const std::vector<Eigen::Vector3d>& tmpl,
                                         const TPoseOptions& o) {
  const int m = static_cast<int>(tmpl.size());
  if (m == 0 || static_cast<int>(points.size()) < o.min_matched_share * m) return std::nullopt;
  // Scale from the height of the points over the template's.
  double pz0 = 1e9, pz1 = -1e9, tz0 = 1e9, tz1 = -1e9;
  Eigen::Vector3d pc = Eigen::Vector3d::Zero(), tc = Eigen::Vector3d::Zero();
  for (const auto& p : points) {
    pz0 = std::min(pz0, p.z());
    pz1 = std::max(pz1, p.z());
    pc += p;
  }
  for (const auto& p : tmpl) {
    tz0 = std::min(tz0, p.z());
    tz1 = std::max(tz1, p.z());
    tc += p;
  }
  pc /= static_cast<double>(points.size());
  tc /= static_cast<double>(m);
  const double s0 = std::clamp((pz1 - pz0) / std::max(tz1 - tz0, 1e-6), o.min_scale, o.max_scale);
  // The arms are the longest horizontal extent: the template's +Y maps onto that line.
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& p : points) {
    const Eigen::Vector2d d = (p - pc).head<2>();
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  const Eigen::Vector2d arms = eig.eigenvectors().col(1);
  const double arms_heading = std::atan2(arms.y(), arms.x());
  Fit best;
  for (int k = 0; k < 4; ++k) {
    // Both ways round along the arms, and the two headings across them (when the spread of
    // the points is round, e.g. arms hidden).
    const double heading = arms_heading - M_PI / 2 + k * M_PI / 2;
    const Eigen::Matrix3d r =
        Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d t = pc - s0 * (r * tc);
    const Fit fit = Refine(points, tmpl, s0, r, t, o);
    if (fit.score < best.score) best = fit;
  }
  if (best.match.matched < o.min_matched_share * m || best.match.rms_m > o.max_rms_m)
    return std::nullopt;
  if (best.match.scale < o.min_scale || best.match.scale > o.max_scale) return std::nullopt;
  return best.match;
}

}  // namespace mocap::recon
