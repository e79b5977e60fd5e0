#include "recon/camera_watch.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace mocap::recon {
namespace {

// Markers nearer a camera than this are not markers (as in correspondence).
constexpr double kMinDepthM = 0.3;
// A projection this far inside the image edge is expected to have a point. A marker's image
// cut by the edge has its centre pulled inwards by up to its radius (4 px at 2.5 m): markers
// along one edge would all seem shifted the same way. (In ideal pixels: the lens moves the
// corners by 2 px, which the margin covers.)
constexpr double kEdgeMarginPx = 8.0;
// The vote's bins (the peak is the best 2 x 2 block, so a shift on a bin edge is not split).
constexpr double kVoteBinPx = 2.0;
// Re-aiming: the gate shrinks by this factor per round of matching and alignment.
constexpr double kGateShrink = 0.7;
constexpr int kAlignRounds = 8;
// Then the pairs a robust gate keeps (kInlierMedians times their median residual, at least
// kInlierFloorPx) are fitted again: a point's image partly hidden behind another marker,
// which roundness does not always tell, would tilt the fit.
constexpr int kTrimRounds = 3;
constexpr double kInlierMedians = 4.0;
constexpr double kInlierFloorPx = 0.05;

Eigen::Vector2d IdealPixel(const Camera& k, const Eigen::Vector3d& p_in_cam) {
  return {k.fx() * p_in_cam.x() / p_in_cam.z() + k.cx(),
          k.fy() * p_in_cam.y() / p_in_cam.z() + k.cy()};
}

// The unit ray of an ideal pixel, in the camera frame.
Eigen::Vector3d RayOf(const Camera& k, const Eigen::Vector2d& ideal) {
  return NormalizedFromIdeal(k, ideal).homogeneous().normalized();
}

bool InsideImage(const Camera& k, const Eigen::Vector2d& px) {
  return px.x() >= kEdgeMarginPx && px.y() >= kEdgeMarginPx &&
         px.x() <= k.width - 1 - kEdgeMarginPx && px.y() <= k.height - 1 - kEdgeMarginPx;
}

// Index of the point nearest `q` within `radius`, or -1.
int NearestWithin(const std::vector<Eigen::Vector2d>& points, const Eigen::Vector2d& q,
                  double radius) {
  int best = -1;
  double best_d2 = radius * radius;
  for (size_t i = 0; i < points.size(); ++i) {
    const double d2 = (points[i] - q).squaredNorm();
    if (d2 <= best_d2) {
      best_d2 = d2;
      best = static_cast<int>(i);
    }
  }
  return best;
}

// One marker's projection matched to one of the camera's points.
struct Pair {
  Eigen::Vector3d marker;  // world
  Eigen::Vector2d point;   // ideal pixel
};

struct Matches {
  std::vector<Pair> pairs;
  int expected = 0;  // projections inside the image
  int matched = 0;   // ... matched to a point, whole or not
};

// Every sample's markers projected with `cam_from_world` and matched to its points: mutual
// nearest neighbours within `gate_px`. An image partly hidden, or touching another, has its
// centre off by 0.2-1 px: it is matched (so that no projection takes a neighbour's point
// instead) but not paired for fitting.
template <typename Sample>
Matches MatchAll(const std::vector<Sample>& samples, const Camera& k, const Rigid3d& cam_from_world,
                 double gate_px) {
  Matches m;
  std::vector<Eigen::Vector2d> projected;
  std::vector<int> marker_of, nearest;
  for (const Sample& s : samples) {
    projected.clear();
    marker_of.clear();
    for (size_t j = 0; j < s.markers.size(); ++j) {
      const Eigen::Vector3d p = cam_from_world * s.markers[j];
      if (p.z() < kMinDepthM) continue;
      const Eigen::Vector2d q = IdealPixel(k, p);
      if (!InsideImage(k, q)) continue;
      projected.push_back(q);
      marker_of.push_back(static_cast<int>(j));
    }
    m.expected += static_cast<int>(projected.size());
    nearest.assign(projected.size(), -1);
    for (size_t i = 0; i < projected.size(); ++i)
      nearest[i] = NearestWithin(s.points, projected[i], gate_px);
    for (size_t i = 0; i < projected.size(); ++i) {
      if (nearest[i] < 0) continue;
      if (NearestWithin(projected, s.points[nearest[i]], gate_px) != static_cast<int>(i)) continue;
      ++m.matched;
      if (!s.whole[nearest[i]]) continue;
      m.pairs.push_back({s.markers[marker_of[i]], s.points[nearest[i]]});
    }
  }
  return m;
}

// Reprojection RMS of the pairs, ideal pixels.
double Rms(const std::vector<Pair>& pairs, const Camera& k, const Rigid3d& cam_from_world) {
  if (pairs.empty()) return std::numeric_limits<double>::infinity();
  double sum = 0;
  for (const Pair& p : pairs)
    sum += (IdealPixel(k, cam_from_world * p.marker) - p.point).squaredNorm();
  return std::sqrt(sum / pairs.size());
}

// The pairs whose reprojection error is within the robust gate.
std::vector<Pair> Inliers(const std::vector<Pair>& pairs, const Camera& k,
                          const Rigid3d& cam_from_world) {
  std::vector<double> error;
  for (const Pair& p : pairs)
    error.push_back((IdealPixel(k, cam_from_world * p.marker) - p.point).norm());
  std::vector<double> sorted = error;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double gate = std::max(kInlierFloorPx, kInlierMedians * sorted[sorted.size() / 2]);
  std::vector<Pair> kept;
  for (size_t i = 0; i < pairs.size(); ++i) {
    if (error[i] <= gate) kept.push_back(pairs[i]);
  }
  return kept;
}

// The smaller principal standard deviation of the pairs' image points.
double Spread(const std::vector<Pair>& pairs) {
  if (pairs.size() < 3) return 0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const Pair& p : pairs) mean += p.point;
  mean /= pairs.size();
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const Pair& p : pairs) cov += (p.point - mean) * (p.point - mean).transpose();
  cov /= pairs.size();
  return std::sqrt(
      std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov).eigenvalues().minCoeff()));
}

// The camera turned about its centre: the rotation that best turns each marker's direction
// from the centre onto its point's ray.
Rigid3d AlignRotation(const std::vector<Pair>& pairs, const Camera& k,
                      const Rigid3d& cam_from_world) {
  const Eigen::Vector3d centre = cam_from_world.Inverse().translation;
  std::vector<Eigen::Vector3d> from, to;
  for (const Pair& p : pairs) {
    from.push_back((cam_from_world.rotation * (p.marker - centre)).normalized());
    to.push_back(RayOf(k, p.point));
  }
  const Eigen::Quaterniond rotation(AlignDirections(from, to) *
                                    cam_from_world.rotation.toRotationMatrix());
  return {rotation.normalized(), -(rotation.normalized() * centre)};
}

}  // namespace

Eigen::Matrix3d AlignDirections(const std::vector<Eigen::Vector3d>& from,
                                const std::vector<Eigen::Vector3d>& to) {
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < from.size() && i < to.size(); ++i) h += to[i] * from[i].transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

const char* CameraCalibrationName(CameraCalibration state) {
  switch (state) {
    case CameraCalibration::kOutOfCalibration:
      return "out_of_calibration";
    case CameraCalibration::kReaimed:
      return "reaimed";
    default:
      return "in_calibration";
  }
}

std::string CameraWatchOptions::Validate() const {
  if (window_frames < 1) return "window_frames must be at least 1";
  if (min_expected < 1) return "min_expected must be at least 1";
  if (!(match_px > 0 && match_px < 20)) return "match_px must be in (0, 20)";
  if (!(search_px > match_px && search_px <= 200)) return "search_px must be in (match_px, 200]";
  if (!(min_shift_px >= match_px && min_shift_px < search_px))
    return "min_shift_px must be in [match_px, search_px)";
  if (!(min_support > 0 && min_support <= 1)) return "min_support must be in (0, 1]";
  if (min_other_cameras < 2) return "min_other_cameras must be at least 2";
  if (!(max_residual_px > 0)) return "max_residual_px must be positive";
  if (!(min_roundness >= 0 && min_roundness <= 1)) return "min_roundness must be in [0, 1]";
  if (reaim_frames < 1 || reaim_retry_frames < 1)
    return "reaim_frames and reaim_retry_frames must be at least 1";
  if (!(reaim_first_gate_px >= match_px)) return "reaim_first_gate_px must be at least match_px";
  if (min_reaim_pairs < 10) return "min_reaim_pairs must be at least 10";
  if (!(max_reaim_rms_px > 0)) return "max_reaim_rms_px must be positive";
  if (!(min_reaim_share > 0 && min_reaim_share <= 1)) return "min_reaim_share must be in (0, 1]";
  if (!(min_spread_px >= 0)) return "min_spread_px must not be negative";
  return "";
}

CameraWatch::CameraWatch(const Rig& rig, const CameraWatchOptions& options)
    : rig_(rig), options_(options) {
  if (const std::string problem = options.Validate(); !problem.empty())
    throw InputError("camera watch: " + problem);
  states_.resize(rig.cameras.size());
  watched_.resize(rig.cameras.size());
  for (size_t c = 0; c < rig.cameras.size(); ++c)
    states_[c].calibrated_pose = rig.cameras[c].cam_from_world;
}

bool CameraWatch::all_trusted() const {
  return std::all_of(states_.begin(), states_.end(), [](const CameraWatchState& s) {
    return s.state != CameraCalibration::kOutOfCalibration;
  });
}

ObservationFrame CameraWatch::TrustedPoints(const ObservationFrame& frame) const {
  ObservationFrame out = frame;
  for (size_t c = 0; c < out.cameras.size() && c < states_.size(); ++c) {
    if (!trusted(static_cast<int>(c))) out.cameras[c].clear();
  }
  return out;
}

CameraWatch::Sample CameraWatch::MakeSample(int c, int64_t frame_id,
                                            const std::vector<ImagePoint>& points,
                                            const std::vector<WatchedMarker>& markers) const {
  const RigCamera& rc = rig_.cameras[c];
  const Camera& k = rc.intrinsics;
  Sample s;
  s.frame_id = frame_id;
  s.points.reserve(points.size());
  s.whole.reserve(points.size());
  s.markers.reserve(markers.size());
  for (const ImagePoint& p : points) {
    // A merged blob's centre lies between two markers: it is neither one's image.
    if (p.merged) continue;
    const Eigen::Vector2d xn = CamFromImg(k, p.pixel);
    s.points.push_back(IdealPixel(k, xn.homogeneous()));
    s.whole.push_back(RoundAsWhole(k, p.roundness, xn, options_.min_roundness));
  }
  for (const WatchedMarker& m : markers) {
    if (m.residual_px > options_.max_residual_px) continue;
    const int others = static_cast<int>(
        std::count_if(m.cameras.begin(), m.cameras.end(), [&](int v) { return v != c; }));
    if (others < options_.min_other_cameras) continue;
    const Eigen::Vector3d p = rc.cam_from_world * m.position;
    if (p.z() < kMinDepthM) continue;
    s.markers.push_back(m.position);
    const Eigen::Vector2d q = IdealPixel(k, p);
    if (!InsideImage(k, q)) continue;
    ++s.expected;
    // A view in this camera that the tracker used for the marker is its image (the marker's
    // residual is within max_residual_px, far inside match_px): found without a search.
    const bool seen_here = std::find(m.cameras.begin(), m.cameras.end(), c) != m.cameras.end();
    if (seen_here || NearestWithin(s.points, q, options_.match_px) >= 0) ++s.matched;
  }
  return s;
}

bool CameraWatch::Observe(const ObservationFrame& frame,
                          const std::vector<WatchedMarker>& markers) {
  static const std::vector<ImagePoint> kNone;
  bool changed = false;
  for (int c = 0; c < static_cast<int>(rig_.cameras.size()); ++c) {
    const std::vector<ImagePoint>& points =
        c < static_cast<int>(frame.cameras.size()) ? frame.cameras[c] : kNone;
    Watched& w = watched_[c];
    Sample s = MakeSample(c, frame.frame_id, points, markers);
    if (trusted(c)) {
      w.recent.push_back(std::move(s));
      while (static_cast<int>(w.recent.size()) > options_.window_frames) w.recent.pop_front();
      Judge(c);
      continue;
    }
    w.since_flag.push_back(std::move(s));
    if (static_cast<int>(w.since_flag.size()) > options_.reaim_frames)
      w.since_flag.erase(w.since_flag.begin());
    if (++w.frames_flagged >= w.next_reaim) {
      if (Reaim(c)) {
        changed = true;
      } else {
        w.next_reaim = w.frames_flagged + options_.reaim_retry_frames;
      }
    }
  }
  return changed;
}

void CameraWatch::Judge(int c) {
  Watched& w = watched_[c];
  int expected = 0, matched = 0, points = 0;
  for (const Sample& s : w.recent) {
    expected += s.expected;
    matched += s.matched;
    points += static_cast<int>(std::count(s.whole.begin(), s.whole.end(), 1));
  }
  // Too little seen to judge; or its points fall where the markers are; or it has too few
  // points for a shift to explain them (hidden, failed): no evidence against its calibration.
  if (expected < options_.min_expected || matched >= options_.min_support * expected ||
      points < options_.min_support * expected) {
    return;
  }
  // Every whole image near a projection votes for its offset. (Partly hidden ones are off by a
  // pixel or two, and a limb passing in front of a few markers moves them all the same way.)
  const Camera& k = rig_.cameras[c].intrinsics;
  const Rigid3d& pose = rig_.cameras[c].cam_from_world;
  const int bins = static_cast<int>(std::ceil(2 * options_.search_px / kVoteBinPx));
  std::vector<int> votes(bins * bins, 0);
  std::vector<std::vector<Eigen::Vector2d>> projected(w.recent.size()), whole(w.recent.size());
  for (size_t f = 0; f < w.recent.size(); ++f) {
    const Sample& s = w.recent[f];
    for (size_t i = 0; i < s.points.size(); ++i) {
      if (s.whole[i]) whole[f].push_back(s.points[i]);
    }
    for (const Eigen::Vector3d& x : w.recent[f].markers) {
      const Eigen::Vector3d p = pose * x;
      if (p.z() < kMinDepthM) continue;
      const Eigen::Vector2d q = IdealPixel(k, p);
      if (InsideImage(k, q)) projected[f].push_back(q);
    }
    for (const Eigen::Vector2d& q : projected[f]) {
      for (const Eigen::Vector2d& u : whole[f]) {
        const Eigen::Vector2d d = u - q;
        if (std::abs(d.x()) >= options_.search_px || std::abs(d.y()) >= options_.search_px)
          continue;
        const int bx = static_cast<int>((d.x() + options_.search_px) / kVoteBinPx);
        const int by = static_cast<int>((d.y() + options_.search_px) / kVoteBinPx);
        ++votes[std::min(by, bins - 1) * bins + std::min(bx, bins - 1)];
      }
    }
  }
  int best = -1, best_x = 0, best_y = 0;
  for (int by = 0; by + 1 < bins; ++by) {
    for (int bx = 0; bx + 1 < bins; ++bx) {
      const int sum = votes[by * bins + bx] + votes[by * bins + bx + 1] +
                      votes[(by + 1) * bins + bx] + votes[(by + 1) * bins + bx + 1];
      if (sum > best) {
        best = sum;
        best_x = bx;
        best_y = by;
      }
    }
  }
  // The 2 x 2 block's centre, then the mean offset of the points it puts on projections.
  Eigen::Vector2d shift((best_x + 1) * kVoteBinPx - options_.search_px,
                        (best_y + 1) * kVoteBinPx - options_.search_px);
  int support = 0;
  for (int round = 0; round < 3; ++round) {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    support = 0;
    const double gate = round == 0 ? 2 * kVoteBinPx : options_.match_px;
    for (size_t f = 0; f < w.recent.size(); ++f) {
      for (const Eigen::Vector2d& q : projected[f]) {
        const int i = NearestWithin(whole[f], q + shift, gate);
        if (i < 0) continue;
        sum += whole[f][i] - q;
        ++support;
      }
    }
    if (support == 0) return;
    shift = sum / support;
  }
  if (shift.norm() < options_.min_shift_px || support < options_.min_support * expected) return;
  CameraWatchState& st = states_[c];
  st.state = CameraCalibration::kOutOfCalibration;
  ++st.times_flagged;
  st.flagged_frame = w.recent.back().frame_id;
  st.flag_shift_px = shift;
  st.flag_support = static_cast<double>(support) / expected;
  w.recent.clear();
  w.since_flag.clear();
  w.frames_flagged = 0;
  w.next_reaim = options_.reaim_frames;
}

bool CameraWatch::Reaim(int c) {
  Watched& w = watched_[c];
  CameraWatchState& st = states_[c];
  const Camera& k = rig_.cameras[c].intrinsics;
  const Rigid3d& old_pose = rig_.cameras[c].cam_from_world;
  const Eigen::Vector3d centre = old_pose.Inverse().translation;
  // The flag's shift as a turn: the principal ray onto the shifted one.
  const Eigen::Vector3d shifted(st.flag_shift_px.x() / k.fx(), st.flag_shift_px.y() / k.fy(), 1.0);
  const Eigen::Quaterniond first_turn =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), shifted);
  const Eigen::Quaterniond first_rotation = (first_turn * old_pose.rotation).normalized();
  Rigid3d pose{first_rotation, -(first_rotation * centre)};
  double gate = options_.reaim_first_gate_px;
  for (int round = 0; round < kAlignRounds; ++round) {
    const Matches m = MatchAll(w.since_flag, k, pose, gate);
    if (m.pairs.size() < 3) break;
    pose = AlignRotation(m.pairs, k, pose);
    gate = std::max(options_.match_px, gate * kGateShrink);
  }
  Matches m = MatchAll(w.since_flag, k, pose, options_.match_px);
  for (int round = 0; round < kTrimRounds && m.pairs.size() >= 3; ++round) {
    pose = AlignRotation(Inliers(m.pairs, k, pose), k, pose);
    m = MatchAll(w.since_flag, k, pose, options_.match_px);
  }
  st.reaim_pairs = static_cast<int>(m.pairs.size());
  st.reaim_rms_px = Rms(m.pairs, k, pose);
  const bool good = st.reaim_pairs >= options_.min_reaim_pairs &&
                    st.reaim_rms_px <= options_.max_reaim_rms_px &&
                    m.matched >= options_.min_reaim_share * m.expected &&
                    Spread(m.pairs) >= options_.min_spread_px;
  if (!good) {
    ++st.rejected_reaims;
    return false;
  }
  rig_.cameras[c].cam_from_world = pose;
  st.state = CameraCalibration::kReaimed;
  ++st.times_reaimed;
  st.reaimed_frame = w.since_flag.back().frame_id;
  w.since_flag.clear();
  w.recent.clear();
  return true;
}

}  // namespace mocap::recon
