#include "recon/rigid_body.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "core/number_text.h"

namespace mocap::recon {
namespace {

std::string MarkerName(int i) { return "M" + std::to_string(i + 1); }

[[noreturn]] void Refuse(const RigidBodyDefinition& body, const std::string& why) {
  throw InputError("rigid body '" + body.name + "': " + why);
}

// The readings of a body among points, grown marker by marker: a marker takes a point whose
// distances to the points the markers before it took agree with the layout, or none while
// enough markers are left to reach `min_markers`.
class BodySearch {
 public:
  BodySearch(const RigidBodyDefinition& body, const std::vector<Eigen::Vector3d>& points,
             const std::vector<bool>& taken, int min_markers, double tolerance)
      : body_(body),
        points_(points),
        taken_(taken),
        min_markers_(min_markers),
        tolerance_(tolerance),
        point_of_marker_(body.markers.size(), -1),
        used_(points.size(), false) {}

  std::vector<BodyMatch> Run() {
    Extend(0, 0);
    return std::move(found_);
  }

 private:
  // Readings past this many are not looked for: only a cloud packed with the body's distances
  // has them, and the best are among the first found as well as any.
  static constexpr size_t kMaxReadings = 2000;

  bool Consistent(int marker, int point) const {
    for (int j = 0; j < marker; ++j) {
      const int q = point_of_marker_[j];
      if (q < 0) continue;
      const double layout = (body_.markers[marker] - body_.markers[j]).norm();
      const double measured = (points_[point] - points_[q]).norm();
      if (std::abs(layout - measured) > tolerance_) return false;
    }
    return true;
  }

  void Extend(int marker, int seen) {
    const int n = static_cast<int>(body_.markers.size());
    if (found_.size() >= kMaxReadings) return;
    if (marker == n) {
      if (seen >= min_markers_) Record(seen);
      return;
    }
    for (int p = 0; p < static_cast<int>(points_.size()); ++p) {
      if (used_[p] || (!taken_.empty() && taken_[p]) || !Consistent(marker, p)) continue;
      point_of_marker_[marker] = p;
      used_[p] = true;
      Extend(marker + 1, seen + 1);
      used_[p] = false;
    }
    point_of_marker_[marker] = -1;
    if (seen + (n - marker - 1) >= min_markers_) Extend(marker + 1, seen);
  }

  void Record(int seen) {
    std::vector<Eigen::Vector3d> from, to;
    for (size_t m = 0; m < body_.markers.size(); ++m) {
      if (point_of_marker_[m] < 0) continue;
      from.push_back(body_.markers[m]);
      to.push_back(points_[point_of_marker_[m]]);
    }
    BodyMatch match;
    match.point_of_marker = point_of_marker_;
    match.seen = seen;
    match.world_from_body = FitRigid(from, to, std::vector<double>(from.size(), 1.0));
    double sum = 0;
    for (size_t i = 0; i < from.size(); ++i) {
      const double e = (match.world_from_body * from[i] - to[i]).norm();
      sum += e * e;
      match.max_m = std::max(match.max_m, e);
    }
    match.rms_m = std::sqrt(sum / from.size());
    // The distances agree with a mirror image as well: the proper fit tells it.
    if (match.max_m <= tolerance_) found_.push_back(std::move(match));
  }

  const RigidBodyDefinition& body_;
  const std::vector<Eigen::Vector3d>& points_;
  const std::vector<bool>& taken_;
  const int min_markers_;
  const double tolerance_;
  std::vector<int> point_of_marker_;
  std::vector<bool> used_;
  std::vector<BodyMatch> found_;
};

// `a` places a subset of what `b` places, on the same points.
bool Extends(const BodyMatch& b, const BodyMatch& a) {
  for (size_t m = 0; m < a.point_of_marker.size(); ++m)
    if (a.point_of_marker[m] >= 0 && a.point_of_marker[m] != b.point_of_marker[m]) return false;
  return b.seen > a.seen;
}

std::vector<BodyMatch> KeepUnextended(std::vector<BodyMatch> readings) {
  std::sort(readings.begin(), readings.end(), [](const BodyMatch& a, const BodyMatch& b) {
    return a.seen != b.seen ? a.seen > b.seen : a.rms_m < b.rms_m;
  });
  std::vector<BodyMatch> kept;
  for (BodyMatch& r : readings) {
    const bool extended =
        std::any_of(kept.begin(), kept.end(), [&](const BodyMatch& k) { return Extends(k, r); });
    if (!extended) kept.push_back(std::move(r));
  }
  return kept;
}

void CheckMarkersApart(const RigidBodyDefinition& body) {
  for (size_t i = 0; i < body.markers.size(); ++i)
    for (size_t j = i + 1; j < body.markers.size(); ++j) {
      const double d = (body.markers[i] - body.markers[j]).norm();
      if (d < body.diameter_m)
        Refuse(body, MarkerName(i) + " and " + MarkerName(j) + " lie " + MillimetresText(d) +
                         " apart, closer than their " + MillimetresText(body.diameter_m) +
                         " diameter: their images merge");
    }
}

void CheckNotOnALine(const RigidBodyDefinition& body, const RigidBodyOptions& options) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& m : body.markers) centre += m;
  centre /= body.markers.size();
  // The line that fits them best: along the scatter's first principal axis.
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& m : body.markers) scatter += (m - centre) * (m - centre).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(scatter, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d axis = svd.matrixU().col(0);
  double off_line = 0;
  for (const Eigen::Vector3d& m : body.markers) {
    const Eigen::Vector3d c = m - centre;
    off_line = std::max(off_line, (c - axis.dot(c) * axis).norm());
  }
  if (off_line < options.min_distinct_m)
    Refuse(body, "its markers lie on one line (none " + MillimetresText(off_line) +
                     " or more off it): its turn about the line cannot be seen");
}

void CheckNotSymmetric(const RigidBodyDefinition& body, const RigidBodyOptions& options) {
  const int n = static_cast<int>(body.markers.size());
  const std::vector<BodyMatch> readings =
      BodySearch(body, body.markers, {}, n, options.min_distinct_m).Run();
  for (const BodyMatch& r : readings) {
    std::string exchanged;
    for (int m = 0; m < n; ++m)
      if (r.point_of_marker[m] != m)
        exchanged += (exchanged.empty() ? "" : ", ") + MarkerName(m) + " on " +
                     MarkerName(r.point_of_marker[m]);
    if (exchanged.empty()) continue;
    Refuse(
        body,
        "its layout fits itself with " + exchanged + " (every marker within " +
            MillimetresText(r.max_m) + " of the other's place; " +
            MillimetresText(options.min_distinct_m) +
            " needed): its mirror or a turn of it reads the same, so its markers and orientation "
            "cannot be told; move a marker");
  }
}

}  // namespace

void ValidateRigidBody(const RigidBodyDefinition& body, const RigidBodyOptions& options) {
  if (body.name.empty()) throw InputError("a rigid body has no name");
  if (body.markers.size() < 3)
    Refuse(body, std::to_string(body.markers.size()) + " marker(s); a body needs three or more");
  if (!(body.diameter_m > 0)) Refuse(body, "the marker diameter must be above 0");
  for (size_t i = 0; i < body.markers.size(); ++i)
    if (!body.markers[i].allFinite()) Refuse(body, MarkerName(i) + " is not a finite point");
  CheckMarkersApart(body);
  CheckNotOnALine(body, options);
  CheckNotSymmetric(body, options);
}

bool SameLayout(const RigidBodyDefinition& a, const RigidBodyDefinition& b,
                const RigidBodyOptions& options) {
  if (a.markers.size() != b.markers.size()) return false;
  const int n = static_cast<int>(a.markers.size());
  return !BodySearch(a, b.markers, {}, n, options.min_distinct_m).Run().empty();
}

Rigid3d FitRigid(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to,
                 const std::vector<double>& weights) {
  MOCAP_CHECK(from.size() == to.size() && from.size() == weights.size() && !from.empty());
  double total = 0;
  Eigen::Vector3d from_mean = Eigen::Vector3d::Zero(), to_mean = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < from.size(); ++i) {
    total += weights[i];
    from_mean += weights[i] * from[i];
    to_mean += weights[i] * to[i];
  }
  from_mean /= total;
  to_mean /= total;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < from.size(); ++i)
    covariance += weights[i] * (to[i] - to_mean) * (from[i] - from_mean).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance,
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d flip = Eigen::Matrix3d::Identity();
  flip(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  const Eigen::Matrix3d rotation = svd.matrixU() * flip * svd.matrixV().transpose();
  Rigid3d fit;
  fit.rotation = Eigen::Quaterniond(rotation).normalized();
  fit.translation = to_mean - rotation * from_mean;
  return fit;
}

std::vector<BodyMatch> FindBody(const RigidBodyDefinition& body,
                                const std::vector<Eigen::Vector3d>& points,
                                const std::vector<bool>& taken, int min_markers,
                                const RigidBodyOptions& options) {
  const int n = static_cast<int>(body.markers.size());
  min_markers = std::clamp(min_markers, std::min(3, n), n);
  return KeepUnextended(
      BodySearch(body, points, taken, min_markers, options.match_tolerance_m).Run());
}

MeasuredBody MeasureRigidBody(
    const std::string& name, const std::vector<std::vector<std::optional<Eigen::Vector3d>>>& frames,
    const std::optional<Eigen::Vector3d>& pivot_world, double diameter_m) {
  std::vector<std::vector<Eigen::Vector3d>> whole;
  for (const auto& frame : frames) {
    if (frame.empty() ||
        !std::all_of(frame.begin(), frame.end(), [](const auto& p) { return p.has_value(); }))
      continue;
    whole.emplace_back();
    for (const auto& p : frame) whole.back().push_back(*p);
  }
  if (whole.empty())
    throw InputError("rigid body '" + name + "': no frame shows all of its markers");
  const size_t n = whole.front().size();
  std::vector<Eigen::Vector3d> layout = whole.front();
  const std::vector<double> weights(n, 1.0);
  double sum = 0;
  for (int round = 0; round < 3; ++round) {
    std::vector<Eigen::Vector3d> mean(n, Eigen::Vector3d::Zero());
    sum = 0;
    for (const std::vector<Eigen::Vector3d>& frame : whole) {
      const Rigid3d layout_from_frame = FitRigid(frame, layout, weights);
      for (size_t m = 0; m < n; ++m) {
        const Eigen::Vector3d p = layout_from_frame * frame[m];
        mean[m] += p / static_cast<double>(whole.size());
        sum += (p - layout[m]).squaredNorm();
      }
    }
    layout = mean;
  }
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& m : layout) centroid += m / static_cast<double>(n);
  MeasuredBody measured;
  measured.body.name = name;
  measured.body.diameter_m = diameter_m;
  for (const Eigen::Vector3d& m : layout) measured.body.markers.push_back(m - centroid);
  if (pivot_world) measured.body.pivot = *pivot_world - centroid;
  measured.frames = static_cast<int>(whole.size());
  measured.spread_mm = 1000 * std::sqrt(sum / (whole.size() * n));
  return measured;
}

std::vector<Eigen::Vector3d> PlaceMarkers(const RigidBodyDefinition& body,
                                          const Rigid3d& world_from_body) {
  std::vector<Eigen::Vector3d> placed;
  placed.reserve(body.markers.size());
  for (const Eigen::Vector3d& m : body.markers) placed.push_back(world_from_body * m);
  return placed;
}

}  // namespace mocap::recon
