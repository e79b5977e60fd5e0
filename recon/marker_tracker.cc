#include "recon/marker_tracker.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "core/error.h"
#include "core/rigid3.h"
#include "core/sphere_fit.h"
#include "recon/assignment.h"
#include "recon/place_fit.h"

namespace mocap::recon {
namespace {

constexpr double kForbidden = 1e30;
// Two cluster labels are exchanged back when their distances misfit by more than this (RSS).
constexpr double kSwapMisfitM = 0.01;
// A marker whose steady distances misfit by this many spreads (root of the summed squares) may
// have swapped labels with another across segments.
constexpr double kSwapSigmas = 6.0;
// A lost marker's re-acquisition gate grows this fast with the gap, up to the maximum.
constexpr double kReacquireGrowthMps = 0.5;
constexpr double kReacquireGateMaxM = 0.15;
// A marker with no fill (lost before anything was learned of it) is looked for where the three
// markers measured now that stood nearest it in the start pose, within this, carry its place
// then; not where those three stood nearly in a line (twice their triangle's area below this).
constexpr double kStartCarryReachM = 0.35;
constexpr double kStartCarryMinArea2M2 = 0.002;
// Missing markers are sought among the unlabeled points in any pose this often.
constexpr double kCompletionIntervalS = 0.02;
// Measurements are weighed against the prediction once the noise has been learned from this
// many 3+-view measurements (each learned with weight kNoiseLearnRate, an exponential average).
constexpr int kMinNoiseSamples = 200;
constexpr double kNoiseLearnRate = 0.01;
// Once the image noise is learned, a marker's worst whole view among 3+ is dropped while it is
// off by more than this many sigmas of it (a disk 5-20 % hidden keeps its roundness and most of
// its light, yet its centre is off by 0.05-0.3 px: 10-40 sigma of the twin's detector).
constexpr double kViewOutlierSigmas = 5.0;

// Whether two calibrations place every camera alike (a re-aimed camera's differs).
bool SamePoses(const Rig& a, const Rig& b) {
  if (a.cameras.size() != b.cameras.size()) return false;
  for (size_t c = 0; c < a.cameras.size(); ++c) {
    const Rigid3d& pa = a.cameras[c].cam_from_world;
    const Rigid3d& pb = b.cameras[c].cam_from_world;
    if (pa.translation != pb.translation || pa.rotation.coeffs() != pb.rotation.coeffs()) return false;
  }
  return true;
}

// Every unused image of `frame` whose ray passes further than `radius` from `centre` (or
// points away from it), marked used and returned.
std::vector<RayView> HideImagesAwayFrom(PreparedFrame* frame, const Eigen::Vector3d& centre, double radius) {
  std::vector<RayView> hidden;
  for (int c = 0; c < frame->num_cameras(); ++c) {
    const Eigen::Matrix<double, 3, 4>& rt = frame->cam_from_world(c);
    const Eigen::Vector3d p = rt.leftCols<3>() * centre + rt.col(3);  // in the camera's frame
    if (p.norm() <= radius) continue;  // the camera is inside the region: every ray may reach it
    const Camera& k = frame->rig().cameras[c].intrinsics;
    for (int i = 0; i < frame->num_points(c); ++i) {
      if (frame->used(c, i)) continue;
      const Eigen::Vector2d& u = frame->ideal(c, i);
      const Eigen::Vector3d d = Eigen::Vector3d((u.x() - k.cx()) / k.fx(), (u.y() - k.cy()) / k.fy(), 1).normalized();
      const double along = p.dot(d);
      if (along > 0 && (p - along * d).norm() <= radius) continue;
      frame->set_used(c, i);
      hidden.push_back({c, i});
    }
  }
  return hidden;
}

// The marker is measured as `point`: its place, residuals and the cameras of its views.
void MeasureAs(const Point3D& point, TrackedMarker* tm) {
  tm->position = point.position;
  tm->state = MarkerState::kMeasured;
  tm->residual_mm = point.residual_mm;
  tm->residual_px = point.residual_px;
  tm->cameras.clear();
  for (const RayView& v : point.views) tm->cameras.push_back(v.camera);
  tm->views = point.views;
}
// An image is whole (not partly hidden, not touching another marker's) when it is this round
// and not known too dim for a whole marker's (MarkerTracker::JudgeLight).
bool IsWhole(const PreparedFrame& frame, const RayView& view, double min_roundness) {
  return frame.roundness(view.camera, view.point) >= min_roundness && !frame.partly_hidden(view.camera, view.point);
}
// How far (ideal px) a view's image lies from x's projection.
double ViewErrorPx(const PreparedFrame& frame, const RayView& view, const Eigen::Vector3d& x) {
  return (*frame.ProjectIdeal(view.camera, x) - frame.ideal(view.camera, view.point)).norm();
}
// The view farthest from x's projections (its error in `error_px`); -1 when every one is on it.
int WorstView(const PreparedFrame& frame, const std::vector<RayView>& views, const Eigen::Vector3d& x, double* error_px) {
  int worst = -1;
  *error_px = 0;
  for (size_t k = 0; k < views.size(); ++k) {
    const double e = ViewErrorPx(frame, views[k], x);
    if (e > *error_px) {
      *error_px = e;
      worst = static_cast<int>(k);
    }
  }
  return worst;
}
bool AllWhole(const PreparedFrame& frame, const std::vector<RayView>& views, double min_roundness) {
  return std::all_of(views.begin(), views.end(), [&](const RayView& v) { return IsWhole(frame, v, min_roundness); });
}
// The fill's relative velocity: measured over this many frames before a gap, followed this long.
constexpr int kRelativeVelocityFrames = 4;
constexpr double kRelativeMotionHorizonS = 0.1;
// A gap's reference is the last measurement from whole images if it is this recent.
constexpr int64_t kMaxGoodLagFrames = 4;
// A donor whose distance to the hidden marker varied less than this (1 sigma) moves with it
// (carries it rigidly); up to kLooseSpreadM it still says, by its weight, how far away it is.
constexpr double kSteadySpreadM = 0.0015;
constexpr double kLooseSpreadM = 0.010;
// Ranking donors: a metre of distance counts as this much spread.
constexpr double kNearnessPerM = 0.005;
// Loose donors join a fill as its gap begins, fully kLooseRampS later.
constexpr double kLooseRampS = 0.2;
// A camera's ray joins a fill only when it passes this near what the donors say.
constexpr double kRayGateM = 0.015;
// How far off a whole image's ray may pass, and a partly hidden one's (its centre off by up to
// a pixel): at the volume's far side.
constexpr double kWholeRaySigmaM = 0.0005;
constexpr double kPartialRaySigmaM = 0.005;
// So a partly hidden view weighs this much beside a whole one where both place a marker.
constexpr double kPartialViewWeight = (kWholeRaySigmaM / kPartialRaySigmaM) * (kWholeRaySigmaM / kPartialRaySigmaM);
// How far off a marker measured from a partly hidden image is taken to be, as a fill's donor.
constexpr double kPartialDonorSigmaM = 0.001;
// A marker lost this long may have a fill drifted off its images: it is sought among
// two-view points as one not seen since the labels came back is, and a loose pair away from
// its prediction is judged by its partners alone.
constexpr double kTwoViewSearchAfterS = 0.05;
// A marker measured from two views, one not whole, is pulled towards where they and the
// prediction put it with this weight (1 / (30 mm)^2) beside its steady partners' distances.
constexpr double kLoosePairPull = 1e3;
// Loose markers that are each other's partners are placed in turn this many times.
constexpr int kPinSweeps = 4;
// Pivot fits: every this many frames of the window; ridge pull towards the cluster, per frame.
constexpr int kPivotStride = 3;
constexpr double kPivotRidge = 1e-4;

// Rigid transform (no scale) taking `from` onto `to`, both 3 x n.
// A camera's ray through one of its image points. A whole image's ray is good to half a
// millimetre at the volume's far side; a partly hidden one's centre is off by up to a pixel
// (5 mm there), and pulls that much less.
Line RayLine(const PreparedFrame& frame, const RayView& rv, double min_roundness) {
  const RigCamera& rc = frame.rig().cameras[rv.camera];
  const Camera& k = rc.intrinsics;
  const Eigen::Vector2d& q = frame.ideal(rv.camera, rv.point);
  const Eigen::Vector3d d_cam = NormalizedFromIdeal(k, q).homogeneous();
  const double sigma = IsWhole(frame, rv, min_roundness) ? kWholeRaySigmaM : kPartialRaySigmaM;
  const Eigen::Matrix3d world_from_cam = frame.cam_from_world(rv.camera).leftCols<3>().transpose();
  return {rc.CenterInWorld(), (world_from_cam * d_cam).normalized(), 1.0 / (sigma * sigma)};
}
// How many of `partners` are measured otherwise than as a loose pair.
int Anchors(const std::vector<SteadyPartners::Partner>& partners, const std::vector<std::vector<RayView>>& loose_pair) {
  return static_cast<int>(std::count_if(partners.begin(), partners.end(),
                                        [&](const SteadyPartners::Partner& pa) { return loose_pair[pa.marker].empty(); }));
}

}  // namespace

int UndoClusterSwaps(const std::vector<std::vector<int>>& clusters, const Eigen::MatrixXd& reference,
                     std::vector<TrackedMarker>* markers) {
  std::vector<TrackedMarker>& mk = *markers;
  // Squared misfit of marker i's distances (placed at x) to the other measured cluster members.
  auto misfit = [&](const std::vector<int>& cl, int i, const Eigen::Vector3d& x, int skip) {
    double e = 0;
    for (int k : cl) {
      if (k == i || k == skip || mk[k].state != MarkerState::kMeasured || reference(i, k) < 0) continue;
      e += std::pow((x - mk[k].position).norm() - reference(i, k), 2);
    }
    return e;
  };
  int swaps = 0;
  for (const std::vector<int>& cl : clusters) {
    for (size_t a = 0; a < cl.size(); ++a) {
      for (size_t b = a + 1; b < cl.size(); ++b) {
        const int i = cl[a], j = cl[b];
        if (mk[i].state != MarkerState::kMeasured || mk[j].state != MarkerState::kMeasured) continue;
        const double now = misfit(cl, i, mk[i].position, j) + misfit(cl, j, mk[j].position, i);
        const double exchanged = misfit(cl, i, mk[j].position, j) + misfit(cl, j, mk[i].position, i);
        if (now > kSwapMisfitM * kSwapMisfitM && exchanged < 0.25 * now) {
          std::swap(mk[i], mk[j]);
          ++swaps;
        }
      }
    }
  }
  return swaps;
}

SteadyPartners FindSteadyPartners(const Eigen::MatrixXd& distance_mean, const Eigen::MatrixXd& distance_spread,
                                  double max_steady_spread_m) {
  SteadyPartners s;
  const int n = static_cast<int>(distance_mean.rows());
  if (distance_spread.rows() != n || distance_mean.cols() != n || distance_spread.cols() != n) {
    throw InputError("FindSteadyPartners: distance means " + std::to_string(n) + " x " +
                     std::to_string(distance_mean.cols()) + ", spreads " + std::to_string(distance_spread.rows()) +
                     " x " + std::to_string(distance_spread.cols()));
  }
  s.first.assign(n + 1, 0);
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) {
      if (a != b && distance_mean(a, b) >= 0 && distance_spread(a, b) <= max_steady_spread_m) {
        s.partner.push_back({b, distance_mean(a, b), distance_spread(a, b)});
      }
    }
    s.first[a + 1] = static_cast<int>(s.partner.size());
  }
  return s;
}

int UndoSteadySwaps(const SteadyPartners& steady, double noise_floor_m, std::vector<TrackedMarker>* markers) {
  std::vector<TrackedMarker>& mk = *markers;
  const int n = static_cast<int>(mk.size());
  if (steady.num_markers() != n) return 0;
  // Marker i placed at x: its squared misfit, in spreads, to its steady partners (not `skip`),
  // how many there are, and how many misfit by kSwapSigmas or more. Each partner's term is
  // capped there, so that a partner that is itself swapped (or badly measured) counts once.
  const double cap = kSwapSigmas * kSwapSigmas;
  auto misfit = [&](int i, const Eigen::Vector3d& x, int skip, int* partners, int* far) {
    double e = 0;
    *partners = *far = 0;
    for (int p = steady.first[i]; p < steady.first[i + 1]; ++p) {
      const SteadyPartners::Partner& partner = steady.partner[p];
      const int k = partner.marker;
      if (k == skip || mk[k].state != MarkerState::kMeasured) continue;
      const double sigma = std::max(partner.spread, noise_floor_m);
      const double z2 = std::pow(((x - mk[k].position).norm() - partner.mean) / sigma, 2);
      e += std::min(z2, cap);
      ++*partners;
      *far += z2 >= cap;
    }
    return e;
  };
  // A swapped marker is far from its partners' distances where it is: only those are paired
  // (with the markers whose partner it is).
  std::vector<int> suspects;
  for (int i = 0; i < n; ++i) {
    if (mk[i].state != MarkerState::kMeasured) continue;
    int partners = 0, far = 0;
    misfit(i, mk[i].position, -1, &partners, &far);
    if (far > 0) suspects.push_back(i);
  }
  int swaps = 0;
  for (size_t a = 0; a < suspects.size(); ++a) {
    for (size_t b = a + 1; b < suspects.size(); ++b) {
      // (Suspects are measured, and an exchange keeps both so.)
      const int i = suspects[a], j = suspects[b];
      int pi = 0, pj = 0, unused = 0;
      const double now = misfit(i, mk[i].position, j, &pi, &unused) + misfit(j, mk[j].position, i, &pj, &unused);
      const double exchanged = misfit(i, mk[j].position, j, &unused, &unused) + misfit(j, mk[i].position, i, &unused, &unused);
      if (pi > 0 && pj > 0 && now >= cap && exchanged < 0.25 * now) {
        std::swap(mk[i], mk[j]);
        ++swaps;
      }
    }
  }
  return swaps;
}

std::string TrackerOptions::Validate() const {
  const std::string c = correspondence.Validate();
  if (!c.empty()) return c;
  if (!(fps > 0)) return "fps must be positive";
  if (!(gate_px > 0 && gate_px < 100)) return "gate_px must be in (0, 100)";
  if (!(max_residual_px > 0)) return "max_residual_px must be positive";
  if (!(view_outlier_px > 0)) return "view_outlier_px must be positive";
  if (fill_donors < 1) return "fill_donors must be at least 1";
  if (!(max_acceleration > 0)) return "max_acceleration must be positive";
  if (!(filled_gate_px > 0 && filled_gate_px < 100)) return "filled_gate_px must be in (0, 100)";
  if (!(min_roundness >= 0 && min_roundness <= 1)) return "min_roundness must be in [0, 1]";
  if (!(min_light_share >= 0 && min_light_share <= whole_light_share)) return "min_light_share must be in [0, whole_light_share]";
  if (!(whole_light_share >= 0 && whole_light_share <= 1)) return "whole_light_share must be in [0, 1]";
  if (!(two_view_gate_m > 0) || !(two_view_weak_gate_m > 0)) return "two_view_gate_m must be positive";
  if (!(two_view_min_angle_deg >= 0 && two_view_min_angle_deg < 90)) return "two_view_min_angle_deg must be in [0, 90)";
  if (!(reacquire_gate_m > 0)) return "reacquire_gate_m must be positive";
  if (!(fill_window_s > 0 && fill_window_s <= 10)) return "fill_window_s must be in (0, 10]";
  if (!(max_fill_s >= 0 && max_fill_s <= 10)) return "max_fill_s must be in [0, 10]";
  if (!(relabel_after_s > 0)) return "relabel_after_s must be positive";
  if (!(learn_every_s > 0)) return "learn_every_s must be positive";
  if (min_learned_frames < 10) return "min_learned_frames must be at least 10";
  if (const std::string p = any_pose.Validate(); !p.empty()) return "any_pose: " + p;
  if (const std::string w = camera_watch.Validate(); !w.empty()) return "camera_watch: " + w;
  return "";
}

MarkerTracker::MarkerTracker(const Rig& rig, const MarkerSet& markers, std::vector<Eigen::Vector3d> tpose_template,
                             const TrackerOptions& options)
    : rig_(rig), light_(static_cast<int>(rig.cameras.size())), markers_(markers), template_(std::move(tpose_template)),
      options_(options), learner_(markers), pair_distances_(markers.size()) {
  const std::string problem = options.Validate();
  if (!problem.empty()) throw InputError("tracker: " + problem);
  if (static_cast<int>(template_.size()) != markers_.size()) {
    throw InputError("tracker: the start-pose template has " + std::to_string(template_.size()) +
                     " markers, the marker set " + std::to_string(markers_.size()));
  }
  last_.resize(template_.size());
  velocity_.assign(template_.size(), Eigen::Vector3d::Zero());
  std::map<std::string, std::vector<int>> by_body;
  for (int m = 0; m < markers_.size(); ++m) by_body[markers_.markers[m].body].push_back(m);
  cluster_of_.assign(template_.size(), -1);
  for (const auto& [body, members] : by_body) {
    if (members.size() < 3) continue;
    for (int m : members) cluster_of_[m] = static_cast<int>(clusters_.size());
    clusters_.push_back(members);
  }
  last_measured_.assign(template_.size(), -1);
  last_good_.assign(template_.size(), -1);
  good_now_.assign(template_.size(), 0);
  gaps_.resize(template_.size());
  if (options_.watch_cameras) watch_.emplace(rig_, options_.camera_watch);
}

const std::vector<CameraWatchState>& MarkerTracker::camera_states() const {
  static const std::vector<CameraWatchState> kNone;
  return watch_ ? watch_->states() : kNone;
}

ObservationFrame MarkerTracker::TrustedPoints(const ObservationFrame& frame) const {
  return trusts_every_camera() ? frame : watch_->TrustedPoints(frame);
}

bool MarkerTracker::trusts_every_camera() const { return !watch_ || watch_->all_trusted(); }

void MarkerTracker::UseCalibration(const Rig& rig) {
  MOCAP_CHECK(rig.cameras.size() == rig_.cameras.size());
  rig_ = rig;
}

void MarkerTracker::WatchCameras(const ObservationFrame& frame, const TrackedFrame& out) {
  std::vector<WatchedMarker> well;
  for (const TrackedMarker& tm : out.markers) {
    if (tm.state == MarkerState::kMeasured) well.push_back({tm.position, tm.cameras, tm.residual_px});
  }
  if (watch_->Observe(frame, well)) rig_ = watch_->rig();
}

TrackedFrame MarkerTracker::Track(const ObservationFrame& frame, const std::vector<RayView>& taken,
                                  const PreparedFrame* shared) {
  // Frame ids the source skipped (sets lost on the way) pass as time, so that predictions,
  // velocities and gaps keep the rig's clock; a pause longer than a blackout drops the labels.
  if (last_frame_id_ >= 0 && frame.frame_id > last_frame_id_ + 1 && labeled_) {
    const int64_t skipped = frame.frame_id - last_frame_id_ - 1;
    if (skipped / options_.fps >= options_.relabel_after_s) {
      labeled_ = false;
    } else {
      PassSkippedFrames(skipped);
    }
  }
  last_frame_id_ = frame.frame_id;
  // A camera out of calibration would put its points where no marker is: none of them is used.
  const bool drop = !trusts_every_camera();
  ObservationFrame trusted;
  if (drop) trusted = watch_->TrustedPoints(frame);
  PreparedFrame prepared = shared && !drop && SamePoses(shared->rig(), rig_) ? *shared
                                                                            : PreparedFrame(rig_, drop ? trusted : frame);
  for (const RayView& v : taken) {
    if (v.camera < prepared.num_cameras() && v.point < prepared.num_points(v.camera)) prepared.set_used(v.camera, v.point);
  }
  TrackedFrame out;
  out.frame_id = frame.frame_id;
  out.markers.resize(template_.size());
  if (!labeled_) {
    Label(&prepared, &out);
    if (labeled_) LearnClusterDistances(out.markers);
  } else {
    Follow(&prepared, &out);
    UndoClusterSwaps(clusters_, cluster_distance_, &out.markers);
    steady_swaps_ += UndoSteadySwaps(steady_partners_, options_.any_pose.noise_floor_m, &out.markers);
  }
  if (labeled_) Complete(&out);
  out.labeled = labeled_;
  Remember(out);
  if (watch_) WatchCameras(frame, out);
  return out;
}

void MarkerTracker::PassSkippedFrames(int64_t count) {
  const double dt = 1.0 / options_.fps;
  for (int64_t k = 0; k < count; ++k) {
    History h;
    h.measured.assign(num_markers(), 0);  // nothing was seen: the fills' statistics skip it
    for (int m = 0; m < num_markers(); ++m) {
      last_[m].position += velocity_[m] * dt;
      h.position.push_back(last_[m].position);
    }
    history_.push_back(std::move(h));
    ++frames_;
  }
  while (history_.size() > HistoryFrames()) history_.pop_front();
}

size_t MarkerTracker::HistoryFrames() const {
  return static_cast<size_t>((options_.fill_window_s + options_.max_fill_s) * options_.fps) + 2;
}

void MarkerTracker::StartFrom(const std::vector<Eigen::Vector3d>& positions) {
  if (static_cast<int>(positions.size()) != num_markers()) {
    throw InputError("tracker: " + std::to_string(positions.size()) + " start positions for " +
                     std::to_string(num_markers()) + " markers");
  }
  TrackedFrame start;
  start.labeled = true;
  start.markers.resize(positions.size());
  for (size_t m = 0; m < positions.size(); ++m) {
    start.markers[m].position = positions[m];
    start.markers[m].state = MarkerState::kMeasured;
    good_now_[m] = 1;
  }
  labeled_ = true;
  blackout_frames_ = 0;
  LearnClusterDistances(start.markers);
  Remember(start);
}

void MarkerTracker::LearnClusterDistances(const std::vector<TrackedMarker>& markers) {
  cluster_distance_ = Eigen::MatrixXd::Constant(num_markers(), num_markers(), -1.0);
  for (const std::vector<int>& cl : clusters_) {
    for (int i : cl) {
      for (int k : cl) {
        if (i != k && markers[i].state == MarkerState::kMeasured && markers[k].state == MarkerState::kMeasured) {
          cluster_distance_(i, k) = (markers[i].position - markers[k].position).norm();
        }
      }
    }
  }
}

void MarkerTracker::Label(PreparedFrame* frame, TrackedFrame* out) {
  std::vector<Point3D> points = FindPoints(frame, options_.correspondence);
  std::vector<Eigen::Vector3d> xyz;
  for (const Point3D& p : points) xyz.push_back(p.position);
  // A subject tracked before (labels dropped after a blackout) is labeled in any pose from
  // what was learned of it; otherwise it must stand in the start pose.
  if (const SubjectShape* shape = Shape()) {
    const auto any = LabelAnyPose(xyz, *shape, options_.any_pose);
    if (any) {
      labeled_ = true;
      relabeled_at_ = frames_;
      blackout_frames_ = 0;
      std::vector<bool> taken(points.size(), false);
      for (int m = 0; m < num_markers(); ++m) {
        TrackedMarker& tm = out->markers[m];
        const int p = any->point_of_marker[m];
        velocity_[m].setZero();
        if (p < 0) {
          tm.position = last_[m].position;  // missing: Complete labels it when it is found
          continue;
        }
        MeasureAs(ByWholeViews(*frame, points[p]), &tm);
        good_now_[m] = 1;
        taken[p] = true;
      }
      for (size_t i = 0; i < points.size(); ++i) {
        if (!taken[i]) out->unlabeled.push_back(points[i]);
      }
      return;
    }
  }
  // The start pose is looked for at the subject's mark where it has one (several subjects in
  // the volume), else among all points: `candidate[i]` is the point the labeler's i-th is.
  std::vector<int> candidate;
  xyz.clear();
  auto consider = [&](size_t first) {
    for (size_t i = first; i < points.size(); ++i) {
      if (options_.start_mark_m &&
          (points[i].position.head<2>() - *options_.start_mark_m).norm() > options_.start_mark_radius_m)
        continue;
      candidate.push_back(static_cast<int>(i));
      xyz.push_back(points[i].position);
    }
  };
  consider(0);
  auto match = LabelFromTPose(xyz, template_, options_.tpose);
  const size_t seen_by_three = points.size();
  if (!match && options_.correspondence.min_cameras > 2) {
    // Too few markers in sight of three cameras (four or five cameras: the body hides many from
    // the third): the points two cameras see are added, the template's fit to take them or not.
    // Unlabeled, two-camera points are not reported: most are where two rays merely cross.
    CorrespondenceOptions pairs = options_.correspondence;
    pairs.min_cameras = 2;
    for (Point3D& p : FindPoints(frame, pairs)) points.push_back(std::move(p));
    consider(seen_by_three);
    match = LabelFromTPose(xyz, template_, options_.tpose);
    if (!match) points.resize(seen_by_three);
  }
  if (match) {
    for (int& p : match->point_of_marker) p = p < 0 ? -1 : candidate[p];
  }
  if (!match) {
    out->unlabeled = std::move(points);
    return;
  }
  labeled_ = true;
  blackout_frames_ = 0;
  // Where the unmatched markers should be: the fitted template, for re-acquisition.
  Eigen::Matrix3Xd src(3, match->matched), dst(3, match->matched);
  int k = 0;
  std::vector<bool> taken(points.size(), false);
  for (int m = 0; m < num_markers(); ++m) {
    const int p = match->point_of_marker[m];
    if (p < 0) continue;
    src.col(k) = template_[m];
    dst.col(k) = points[p].position;
    ++k;
    taken[p] = true;
  }
  const Eigen::Matrix4d sim = Eigen::umeyama(src, dst, true);
  start_place_.assign(num_markers(), Eigen::Vector3d::Zero());
  start_labeled_at_ = frames_;
  for (int m = 0; m < num_markers(); ++m) {
    TrackedMarker& tm = out->markers[m];
    const int p = match->point_of_marker[m];
    if (p >= 0) {
      MeasureAs(ByWholeViews(*frame, points[p]), &tm);
      good_now_[m] = 1;
    } else {
      tm.position = sim.topLeftCorner<3, 3>() * template_[m] + sim.topRightCorner<3, 1>();
    }
    velocity_[m].setZero();
    start_place_[m] = tm.position;
  }
  for (size_t i = 0; i < seen_by_three; ++i) {
    if (!taken[i]) out->unlabeled.push_back(points[i]);
  }
}

namespace {

// Assigns `pts` (sorted) to `group` by `cost` (group x pts): each marker at most one point,
// each point at most one marker, whichever side is smaller decides. -1: none.
std::vector<int> AssignGroup(const Eigen::MatrixXd& cost) {
  if (cost.rows() <= cost.cols()) return SolveAssignment(cost, kForbidden);
  std::vector<int> assigned(cost.rows(), -1);
  const std::vector<int> by_point = SolveAssignment(cost.transpose(), kForbidden);
  for (size_t col = 0; col < by_point.size(); ++col) {
    if (by_point[col] >= 0) assigned[by_point[col]] = static_cast<int>(col);
  }
  return assigned;
}

// Markers whose candidate points overlap (transitively), grouped: one assignment per group
// keeps the cost near linear in the markers. Keyed by the group's root marker, in order.
std::map<int, std::vector<int>> ConflictGroups(const std::vector<int>& conflicted,
                                               const std::vector<std::vector<int>>& candidates, int num_points) {
  std::vector<int> owner(num_points, -1);  // point -> a marker claiming it
  std::vector<int> parent(candidates.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (int m : conflicted) {
    for (int i : candidates[m]) {
      if (owner[i] < 0) {
        owner[i] = m;
      } else {
        parent[root(m)] = root(owner[i]);
      }
    }
  }
  std::map<int, std::vector<int>> groups;
  for (int m : conflicted) groups[root(m)].push_back(m);
  return groups;
}

}  // namespace

void MarkerTracker::Follow(PreparedFrame* frame, TrackedFrame* out) {
  const int n = num_markers();
  FollowState s;
  s.predicted.resize(n);
  // A missing marker still has a last place (or, never seen, where the start-pose fit put it):
  // it is looked for there, as a filled one is.
  const double dt = 1.0 / options_.fps;
  for (int m = 0; m < n; ++m) s.predicted[m] = last_[m].position + velocity_[m] * dt;
  s.views.resize(n);
  for (int c = 0; c < frame->num_cameras(); ++c) AssociateViews(*frame, c, &s);
  s.measured.assign(n, false);
  s.loose_pair.resize(n);
  s.slivers.assign(n, std::nullopt);
  MeasureFromViews(frame, &s, out);
  WeighSliversAgainstFills(*frame, &s, out);
  PinLoosePairs(*frame, s.loose_pair, s.measured, &out->markers);
  ReacquireFromPoints(frame, &s, out);
  ReacquireFromTwoViews(frame, &s.measured, out);
  FillLost(*frame, s, out);
}

void MarkerTracker::AssociateViews(const PreparedFrame& frame, int c, FollowState* s) const {
  const int n = num_markers();
  // The points within the gate of each marker's predicted image, and how many markers claim each.
  std::vector<std::vector<int>>& candidates = s->candidates;
  std::vector<int>& claims = s->claims;
  candidates.resize(n);
  claims.assign(frame.num_points(c), 0);
  for (int m = 0; m < n; ++m) {
    candidates[m].clear();
    const auto q = frame.ProjectIdeal(c, s->predicted[m]);
    if (!q) continue;
    frame.Near(c, *q, last_[m].state != MarkerState::kMeasured ? options_.filled_gate_px : options_.gate_px,
               &candidates[m]);
    for (int i : candidates[m]) ++claims[i];
  }
  std::vector<int> conflicted;
  for (int m = 0; m < n; ++m) {
    if (candidates[m].empty()) continue;
    if (candidates[m].size() == 1 && claims[candidates[m][0]] == 1) {
      s->views[m].push_back({c, candidates[m][0]});
    } else {
      conflicted.push_back(m);
    }
  }
  if (conflicted.empty()) return;
  for (const auto& [key, group] : ConflictGroups(conflicted, candidates, frame.num_points(c))) {
    std::vector<int> pts;
    for (int m : group) pts.insert(pts.end(), candidates[m].begin(), candidates[m].end());
    std::sort(pts.begin(), pts.end());
    pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
    Eigen::MatrixXd cost = Eigen::MatrixXd::Constant(group.size(), pts.size(), kForbidden);
    for (size_t r = 0; r < group.size(); ++r) {
      const int m = group[r];
      const Eigen::Vector2d q = *frame.ProjectIdeal(c, s->predicted[m]);
      for (int i : candidates[m]) {
        const size_t col = std::lower_bound(pts.begin(), pts.end(), i) - pts.begin();
        cost(r, col) = (frame.ideal(c, i) - q).squaredNorm();
      }
    }
    const std::vector<int> assigned = AssignGroup(cost);
    for (size_t r = 0; r < group.size(); ++r) {
      if (assigned[r] >= 0) s->views[group[r]].push_back({c, pts[assigned[r]]});
    }
  }
}

std::vector<RayView> MarkerTracker::JudgeLight(PreparedFrame* frame, const std::vector<RayView>& views,
                                               const Eigen::Vector3d& x) {
  std::vector<RayView> in_sight;
  for (const RayView& rv : views) {
    const double share = light_.Share(rig_.cameras[rv.camera], rv.camera, x, frame->intensity(rv.camera, rv.point));
    if (share < options_.whole_light_share) frame->set_partly_hidden(rv.camera, rv.point);
    if (!(share < options_.min_light_share)) in_sight.push_back(rv);
  }
  return in_sight;
}

void MarkerTracker::LearnLight(const PreparedFrame& frame, const std::vector<RayView>& views, const Eigen::Vector3d& x) {
  for (const RayView& rv : views) {
    const int c = rv.camera, p = rv.point;
    if (frame.merged(c, p) || frame.split_half(c, p) || frame.roundness(c, p) < options_.min_roundness) continue;
    light_.Learn(rig_.cameras[c], c, x, frame.intensity(c, p));
  }
}

void MarkerTracker::AcceptMeasurement(const PreparedFrame& frame, int m, const std::vector<RayView>& v,
                                      const Point3D& p, bool partial, FollowState* s, TrackedFrame* out) {
  TrackedMarker& tm = out->markers[m];
  tm.position = p.position;
  if (v.size() >= 3 && !partial) LearnLight(frame, s->views[m], p.position);
  if (v.size() >= 3 && !partial && last_[m].state == MarkerState::kMeasured) {
    LearnNoise(p.position - s->predicted[m], p);
  }
  if (last_[m].state == MarkerState::kMeasured) tm.position = WeighViewsAgainstPrediction(p, s->predicted[m]);
  tm.state = MarkerState::kMeasured;
  tm.residual_mm = p.residual_mm;
  tm.residual_px = p.residual_px;
  for (const RayView& rv : v) tm.cameras.push_back(rv.camera);
  tm.views = v;
  good_now_[m] = AllWhole(frame, v, options_.min_roundness);
  const bool any_half = std::any_of(v.begin(), v.end(), [&](const RayView& rv) { return frame.split_half(rv.camera, rv.point); });
  if ((v.size() == 2 && !good_now_[m]) || (partial && any_half)) s->loose_pair[m] = v;
  s->measured[m] = true;
}

void MarkerTracker::MeasureFromViews(PreparedFrame* frame, FollowState* s, TrackedFrame* out) {
  const int n = num_markers();
  // A loose pair whose point strayed from the prediction (PendingPair) waits for its partners.
  std::vector<std::optional<PendingPair>> pending(n);
  for (int m = 0; m < n; ++m) pending[m] = MeasureMarker(frame, m, s, out);
  // A loose pair whose point strayed from the prediction along the rays' bisector (a partly
  // hidden image's centre drifting as it hides more) while each ray still passes near it, or
  // whose marker's fill may have drifted: measured where partners measured otherwise will
  // place it, not measured otherwise.
  for (int m = 0; m < n; ++m) {
    if (!pending[m]) continue;
    if (Anchors(PinningPartners(m, pending[m]->point.position, s->measured, out->markers), s->loose_pair) >=
        pending[m]->anchors_needed) {
      AcceptMeasurement(*frame, m, pending[m]->views, pending[m]->point, true, s, out);
    }
  }
}

std::optional<MarkerTracker::PendingPair> MarkerTracker::MeasureMarker(PreparedFrame* frame, int m, FollowState* s,
                                                                       TrackedFrame* out) {
  const std::vector<RayView>& views = s->views[m];
  std::vector<RayView> in_sight = JudgeLight(frame, views, s->predicted[m]);
  if (views.size() >= 2 && in_sight.size() < 2) s->slivers[m] = std::move(in_sight);
  std::vector<RayView> v;
  for (const RayView& rv : views) {
    if (IsWhole(*frame, rv, options_.min_roundness)) v.push_back(rv);
  }
  // Fewer than two whole images, or two that hardly cross (two cameras side by side, the others'
  // images merged or partly hidden): the partial ones are needed, each off by up to a pixel, so
  // they are held to the looser tolerance.
  const bool partial = v.size() < 2 || (v.size() == 2 && views.size() > 2 && !CrossSteeply(v, s->predicted[m]));
  if (partial) v = views;
  // Triangulated (partly hidden views pulling less than whole ones); the worst view dropped
  // while they disagree.
  std::vector<double> weights;
  while (v.size() >= 2) {
    const auto p = TriangulateViews(*frame, v, partial ? PartialViewWeights(*frame, v, &weights) : nullptr);
    if (!p) return std::nullopt;
    double worst_err = 0;
    const int worst = WorstView(*frame, v, p->position, &worst_err);
    const bool drop = worst_err > DropGatePx(v.size(), partial);
    if (!drop && v.size() == 2 && !TwoViewsAgreeWithPrediction(*frame, v, p->position, s->predicted[m],
                                                                   last_[m].state != MarkerState::kMeasured)) {
      for (const RayView& rv : views) frame->set_used(rv.camera, rv.point);
      // A fill this old may have drifted off the marker's images (FillMayHaveDrifted): then the
      // pair is judged by its partners alone, and two of them must place it, since one distance
      // leaves it anywhere on a sphere.
      if (AllWhole(*frame, v, options_.min_roundness)) return std::nullopt;
      if (RaysPassNear(*frame, v, s->predicted[m])) return PendingPair{v, *p, 1};
      if (FillMayHaveDrifted(m)) return PendingPair{v, *p, 2};
      return std::nullopt;
    }
    if (!drop) {
      AcceptMeasurement(*frame, m, v, *p, partial, s, out);
      // The views dropped are this marker's images too (partly hidden, or touching another
      // marker's): nothing else should be built from them.
      for (const RayView& rv : views) frame->set_used(rv.camera, rv.point);
      return std::nullopt;
    }
    v.erase(v.begin() + worst);
  }
  return std::nullopt;
}

void MarkerTracker::WeighSliversAgainstFills(const PreparedFrame& frame, FollowState* s, TrackedFrame* out) {
  for (int m = 0; m < num_markers(); ++m) {
    if (!s->slivers[m]) continue;
    // The fill's rays: the images in sight, not the slivers (off by up to their radius).
    s->views[m] = std::move(*s->slivers[m]);
    if (!s->measured[m]) continue;
    PrepareGap(m);
    const auto filled = Fill(m, frame, s->views[m], out->markers);
    // A sliver's centre lies within the marker's radius of the marker's: a right fill is within
    // its diameter of the measurement, and then the better place; one further off is the wrong one.
    if (!filled || (*filled - out->markers[m].position).norm() > markers_.diameter_m) continue;
    s->measured[m] = false;  // filled with the others (FillLost)
    s->loose_pair[m].clear();
    good_now_[m] = 0;
  }
}

void MarkerTracker::ReacquireFromPoints(PreparedFrame* frame, FollowState* s, TrackedFrame* out) {
  // Points from what is left; lost markers take the nearest within a gate of their guess.
  // Beside other subjects, only near this one: their images are theirs to use, and matching
  // them all costs each subject the whole volume's correspondence search.
  std::vector<RayView> hidden;
  if (options_.new_points_within_m > 0) {
    // Beside others the points no one takes are found once, from what all left: with none of
    // its markers lost, there is nothing to look for here.
    if (std::all_of(s->measured.begin(), s->measured.end(), [](bool m) { return m; })) return;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& p : s->predicted) centre += p / static_cast<double>(s->predicted.size());
    double radius = 0;
    for (const Eigen::Vector3d& p : s->predicted) radius = std::max(radius, (p - centre).norm());
    hidden = HideImagesAwayFrom(frame, centre, radius + options_.new_points_within_m);
  }
  const std::vector<Point3D> points = FindPoints(frame, options_.correspondence);
  for (const RayView& v : hidden) frame->set_used(v.camera, v.point, false);
  std::vector<int> lost;
  std::vector<Eigen::Vector3d> guess;
  for (int m = 0; m < num_markers(); ++m) {
    if (s->measured[m]) continue;
    PrepareGap(m);
    lost.push_back(m);
    auto filled = Fill(m, *frame, s->views[m], out->markers);
    if (!filled) filled = CarriedFromStartPose(m, s->measured, out->markers);
    guess.push_back(filled.value_or(last_[m].position));
  }
  std::vector<bool> taken(points.size(), false);
  if (!lost.empty() && !points.empty()) {
    Eigen::MatrixXd cost(lost.size(), points.size());
    for (size_t r = 0; r < lost.size(); ++r) {
      // The longer a marker has been out of sight, the less sure its fill: the gate widens.
      const double age_s = last_measured_[lost[r]] < 0 ? 0 : (frames_ - last_measured_[lost[r]]) / options_.fps;
      const double gate = std::min(options_.reacquire_gate_m + kReacquireGrowthMps * age_s, kReacquireGateMaxM);
      for (size_t i = 0; i < points.size(); ++i) {
        const double d2 = (points[i].position - guess[r]).squaredNorm();
        // Where its fill has drifted, the nearest point can be another marker's: a point that
        // breaks a learned steady distance to a marker measured now is not this one.
        const bool fits = d2 <= gate * gate && SteadyDistancesKept(lost[r], points[i].position, s->measured, out->markers) >= 0;
        cost(r, i) = fits ? d2 : kForbidden;
      }
    }
    const std::vector<int> assigned = AssignGroup(cost);
    for (size_t r = 0; r < lost.size(); ++r) {
      if (assigned[r] < 0) continue;
      const Point3D p = ByWholeViews(*frame, points[assigned[r]]);
      MeasureAs(p, &out->markers[lost[r]]);
      s->measured[lost[r]] = true;
      taken[assigned[r]] = true;
      good_now_[lost[r]] = AllWhole(*frame, p.views, options_.min_roundness);
    }
  }
  for (size_t i = 0; i < points.size(); ++i) {
    if (!taken[i]) out->unlabeled.push_back(points[i]);
  }
}

void MarkerTracker::FillLost(const PreparedFrame& frame, const FollowState& s, TrackedFrame* out) {
  bool any = false;
  for (int m = 0; m < num_markers(); ++m) {
    any = any || s.measured[m];
    if (s.measured[m]) continue;
    // Its images in cameras seeing it alone (one view, or views that did not agree: Fill keeps
    // only the rays that pass near where the other markers put it).
    TrackedMarker& tm = out->markers[m];
    const auto filled = Fill(m, frame, s.views[m], out->markers);
    tm.state = filled ? MarkerState::kFilled : MarkerState::kMissing;
    tm.position = filled.value_or(last_[m].position);
    tm.cameras.clear();
    tm.views.clear();
  }
  blackout_frames_ = any ? 0 : blackout_frames_ + 1;
  if (blackout_frames_ * (1.0 / options_.fps) >= options_.relabel_after_s) labeled_ = false;
}

std::optional<Eigen::Vector3d> MarkerTracker::CarriedFromStartPose(int m, const std::vector<bool>& measured,
                                                                   const std::vector<TrackedMarker>& markers) const {
  // Only for a marker lost before the fill could learn what carries it: soon after the start
  // pose, the labels not taken again since (the start pose's places are stale by then).
  if (start_place_.empty() || relabeled_at_ > start_labeled_at_ ||
      last_measured_[m] > start_labeled_at_ + options_.fill_window_s * options_.fps) {
    return std::nullopt;
  }
  // The markers measured now that stood nearest it then, within a segment's reach.
  std::vector<std::pair<double, int>> near;
  for (int q = 0; q < num_markers(); ++q) {
    const double d = (start_place_[q] - start_place_[m]).norm();
    if (q != m && measured[q] && d <= kStartCarryReachM) near.push_back({d, q});
  }
  if (near.size() < 3) return std::nullopt;
  std::partial_sort(near.begin(), near.begin() + 3, near.end());
  Eigen::Matrix3Xd then(3, 3), now(3, 3);
  for (int k = 0; k < 3; ++k) {
    then.col(k) = start_place_[near[k].second];
    now.col(k) = markers[near[k].second].position;
  }
  // Three in a line leave it free to turn about them.
  const Eigen::Vector3d a = then.col(1) - then.col(0), b = then.col(2) - then.col(0);
  if (a.cross(b).norm() < kStartCarryMinArea2M2) return std::nullopt;
  const Eigen::Matrix4d moved = RigidFit(then, now);
  return moved.topLeftCorner<3, 3>() * start_place_[m] + moved.topRightCorner<3, 1>();
}

bool MarkerTracker::FillMayHaveDrifted(int m) const {
  return frames_ - last_measured_[m] > kTwoViewSearchAfterS * options_.fps;
}

bool MarkerTracker::RaysPassNear(const PreparedFrame& frame, const std::vector<RayView>& views,
                                 const Eigen::Vector3d& x) const {
  for (const RayView& rv : views) {
    if (LineDistance(RayLine(frame, rv, options_.min_roundness), x) > options_.two_view_weak_gate_m) return false;
  }
  return true;
}

bool MarkerTracker::PinsAcross(int m, int partner) const {
  return !(cluster_of_[m] >= 0 && cluster_of_[partner] >= 0 && cluster_of_[m] != cluster_of_[partner]);
}

bool MarkerTracker::DistanceHolds(double distance, double mean, double spread) const {
  return std::abs(distance - mean) <= options_.any_pose.gate_sigmas * std::max(spread, options_.any_pose.noise_floor_m);
}

std::vector<SteadyPartners::Partner> MarkerTracker::PinningPartners(int m, const Eigen::Vector3d& x,
                                                                  const std::vector<bool>& measured,
                                                                  const std::vector<TrackedMarker>& markers) const {
  std::vector<SteadyPartners::Partner> out;
  if (steady_partners_.num_markers() != num_markers()) return out;
  for (int q = steady_partners_.first[m]; q < steady_partners_.first[m + 1]; ++q) {
    const SteadyPartners::Partner& pa = steady_partners_.partner[q];
    if (!measured[pa.marker] || !PinsAcross(m, pa.marker) || pa.spread > kSteadySpreadM) continue;
    if (DistanceHolds((markers[pa.marker].position - x).norm(), pa.mean, pa.spread)) out.push_back(pa);
  }
  return out;
}

void MarkerTracker::PinLoosePairs(const PreparedFrame& frame, const std::vector<std::vector<RayView>>& loose_pair,
                                  const std::vector<bool>& measured, std::vector<TrackedMarker>* markers) const {
  const int n = num_markers();
  if (steady_partners_.num_markers() != n) return;
  const double floor = options_.any_pose.noise_floor_m;
  std::vector<int> loose;
  for (int m = 0; m < n; ++m) {
    if (!loose_pair[m].empty()) loose.push_back(m);
  }
  // Loose markers that are each other's partners (a wrist's two markers and the hand's) are
  // placed together: a few sweeps, each placing one from where the others are now, settle
  // near the joint least-squares place of all of them.
  // The partners are chosen once, where the views put the marker.
  std::vector<std::vector<SteadyPartners::Partner>> partners(n);
  std::vector<std::vector<Line>> lines(n);
  for (int m : loose) {
    partners[m] = PinningPartners(m, (*markers)[m].position, measured, *markers);
    for (const RayView& rv : loose_pair[m]) lines[m].push_back(RayLine(frame, rv, options_.min_roundness));
  }
  for (int sweep = 0; sweep < kPinSweeps; ++sweep) {
    for (int m : loose) {
      // Pinned only by a partner measured otherwise: loose ones alone would drift together.
      if (Anchors(partners[m], loose_pair) == 0) continue;
      std::vector<Sphere> spheres;
      for (const SteadyPartners::Partner& pa : partners[m]) {
        const double sigma = std::max(pa.spread, floor);
        spheres.push_back({(*markers)[pa.marker].position, pa.mean, 1 / (sigma * sigma)});
      }
      TrackedMarker& tm = (*markers)[m];
      tm.position = FitSpheresAndLines(tm.position, kLoosePairPull, spheres, lines[m]);
    }
  }
}

int MarkerTracker::SteadyDistancesKept(int m, const Eigen::Vector3d& x, const std::vector<bool>& measured,
                                       const std::vector<TrackedMarker>& markers) const {
  if (steady_partners_.num_markers() != num_markers()) return 0;
  int count = 0;
  for (int q = steady_partners_.first[m]; q < steady_partners_.first[m + 1]; ++q) {
    const SteadyPartners::Partner& pa = steady_partners_.partner[q];
    if (!measured[pa.marker]) continue;
    if (!DistanceHolds((markers[pa.marker].position - x).norm(), pa.mean, pa.spread)) return -1;
    ++count;
  }
  return count;
}

void MarkerTracker::ReacquireFromTwoViews(PreparedFrame* frame, std::vector<bool>* measured, TrackedFrame* out) {
  const int n = num_markers();
  if (!shape_ || steady_partners_.num_markers() != n) return;
  std::vector<int> sought;
  for (int m = 0; m < n; ++m) {
    if (!(*measured)[m] && (last_measured_[m] < relabeled_at_ || FillMayHaveDrifted(m))) sought.push_back(m);
  }
  if (sought.empty()) return;
  CorrespondenceOptions pair_options = options_.correspondence;
  pair_options.min_cameras = 2;
  const std::vector<Point3D> points = FindPoints(frame, pair_options);
  if (points.empty()) return;
  // The clusters measured whole now, fitted: their pivots' centres.
  const SubjectShape& shape = *shape_;
  std::vector<std::optional<Eigen::Matrix4d>> cluster_pose(shape.clusters.size());
  for (size_t c = 0; c < shape.clusters.size(); ++c) {
    const SubjectShape::Cluster& cl = shape.clusters[c];
    bool all = true;
    for (int k : cl.markers) all = all && (*measured)[k];
    if (!all) continue;
    Eigen::Matrix3Xd from(3, cl.markers.size()), to(3, cl.markers.size());
    for (size_t k = 0; k < cl.markers.size(); ++k) {
      from.col(k) = cl.shape[k];
      to.col(k) = out->markers[cl.markers[k]].position;
    }
    cluster_pose[c] = RigidFit(from, to);
  }
  auto pivot_centre = [&](const SubjectShape::Pivot& pv) -> std::optional<Eigen::Vector3d> {
    if (!cluster_pose[pv.cluster]) return std::nullopt;
    const Eigen::Matrix4d& t = *cluster_pose[pv.cluster];
    return Eigen::Vector3d(t.topLeftCorner<3, 3>() * pv.centre + t.topRightCorner<3, 1>());
  };
  // How many learned distances point x keeps as marker m (steady partners measured now, pivots
  // of clusters measured whole); -1 where one is broken.
  auto held = [&](int m, const Eigen::Vector3d& x) {
    int count = SteadyDistancesKept(m, x, *measured, out->markers);
    if (count < 0) return -1;
    for (const SubjectShape::Pivot& pv : shape.pivots) {
      if (pv.marker != m) continue;
      const std::optional<Eigen::Vector3d> centre = pivot_centre(pv);
      if (!centre) continue;
      if (!DistanceHolds((*centre - x).norm(), pv.radius, pv.rms)) return -1;
      ++count;
    }
    return count;
  };
  // A marker held by two distances or more at exactly one point, which no other marker not
  // measured would take (twins: the two wrist markers are as far from the elbow's).
  // Points on a measured marker are its images met by chance.
  std::vector<bool> free(points.size(), true);
  for (size_t i = 0; i < points.size(); ++i) {
    for (int k = 0; k < n && free[i]; ++k) {
      free[i] = !(*measured)[k] || (out->markers[k].position - points[i].position).norm() >= options_.min_separation_m;
    }
  }
  std::vector<int> only(n, -1), fits(n, 0), takers(points.size(), 0);
  for (int m = 0; m < n; ++m) {
    if ((*measured)[m]) continue;
    for (size_t i = 0; i < points.size(); ++i) {
      if (!free[i] || held(m, points[i].position) < 2) continue;
      only[m] = static_cast<int>(i);
      ++fits[m];
      ++takers[i];
    }
  }
  for (int m : sought) {
    if (fits[m] != 1 || takers[only[m]] != 1) continue;
    MeasureAs(points[only[m]], &out->markers[m]);
    (*measured)[m] = true;
    velocity_[m].setZero();
  }
}

bool MarkerTracker::CrossSteeply(const std::vector<RayView>& v, const Eigen::Vector3d& x) const {
  const Eigen::Vector3d a = (x - rig_.cameras[v[0].camera].CenterInWorld()).normalized();
  const Eigen::Vector3d b = (x - rig_.cameras[v[1].camera].CenterInWorld()).normalized();
  return std::acos(std::clamp(a.dot(b), -1.0, 1.0)) * 180 / M_PI >= options_.two_view_min_angle_deg;
}

bool MarkerTracker::TwoViewsAgreeWithPrediction(const PreparedFrame& frame, const std::vector<RayView>& v,
                                                const Eigen::Vector3d& point, const Eigen::Vector3d& predicted,
                                                bool filled) const {
  if (!CrossSteeply(v, point)) return false;
  const bool weak = !AllWhole(frame, v, options_.min_roundness);
  // A partly hidden image is off by up to a pixel: only near where the marker should be is it
  // trusted, whether that was measured or filled.
  if (weak) return (point - predicted).norm() <= options_.two_view_weak_gate_m;
  return (point - predicted).norm() <= (filled ? options_.filled_two_view_gate_m : options_.two_view_gate_m);
}

void MarkerTracker::LearnNoise(const Eigen::Vector3d& innovation, const Point3D& point) {
  const double n = static_cast<double>(point.views.size());
  // RMS reprojection error of n views: sigma^2 (2n - 3) / n for a noise of sigma per axis.
  const double pixel_var = point.residual_px * point.residual_px * n / (2 * n - 3);
  const double prediction_var = innovation.squaredNorm() / 3;
  const double rate = noise_samples_ < kMinNoiseSamples ? 1.0 / (noise_samples_ + 1) : kNoiseLearnRate;
  pixel_var_ += rate * (pixel_var - pixel_var_);
  prediction_var_ += rate * (prediction_var - prediction_var_);
  ++noise_samples_;
}

const std::vector<double>* MarkerTracker::PartialViewWeights(const PreparedFrame& frame, const std::vector<RayView>& v,
                                                             std::vector<double>* weights) const {
  weights->clear();
  int whole = 0;
  for (const RayView& rv : v) {
    const bool w = IsWhole(frame, rv, options_.min_roundness);
    whole += w;
    weights->push_back(w ? 1.0 : kPartialViewWeight);
  }
  return whole >= 2 ? weights : nullptr;
}

Point3D MarkerTracker::ByWholeViews(const PreparedFrame& frame, const Point3D& point) const {
  std::vector<RayView> v;
  for (const RayView& rv : point.views) {
    if (IsWhole(frame, rv, options_.min_roundness)) v.push_back(rv);
  }
  if (v.size() < 2 || (v.size() == 2 && point.views.size() > 2 && !CrossSteeply(v, point.position))) return point;
  while (v.size() >= 2) {
    const std::optional<Point3D> p = TriangulateViews(frame, v, nullptr);
    if (!p) return point;
    double worst_err = 0;
    const int worst = WorstView(frame, v, p->position, &worst_err);
    if (worst_err <= DropGatePx(v.size(), false)) {
      // The views left out must still agree with it as a measured marker's views do
      // (max_residual_px): a point whose views disagree more may be a crossing of other
      // markers' rays (images of 2-3 px in a crowd), which its whole views alone would make
      // look sound.
      for (const RayView& rv : point.views) {
        if (ViewErrorPx(frame, rv, p->position) > options_.max_residual_px) return point;
      }
      return *p;
    }
    v.erase(v.begin() + worst);
  }
  return point;
}

double MarkerTracker::DropGatePx(size_t views, bool partial) const {
  if (partial || views <= 2) return options_.max_residual_px;
  // Down to three whole views by the noise learned: two could not tell which is off.
  return views > 3 ? WholeViewGatePx() : options_.view_outlier_px;
}

double MarkerTracker::WholeViewGatePx() const {
  if (noise_samples_ < kMinNoiseSamples || !(pixel_var_ > 0)) return options_.view_outlier_px;
  return std::min(options_.view_outlier_px, kViewOutlierSigmas * std::sqrt(pixel_var_));
}

Eigen::Vector3d MarkerTracker::WeighViewsAgainstPrediction(const Point3D& triangulated,
                                                           const Eigen::Vector3d& predicted) const {
  const Eigen::Vector3d& point = triangulated.position;
  if (noise_samples_ < kMinNoiseSamples || !(pixel_var_ > 0) || !(prediction_var_ > 0)) return point;
  // The learned prediction error is the innovation's: the measurement's own noise is in it, so
  // the prediction is never trusted beyond what the measurements bear out.
  const double prior = 1 / prediction_var_, pixel = 1 / pixel_var_;
  // The triangulated point is the views' own optimum, and their reprojection cost is nearly
  // quadratic over the few millimetres the prior moves it: pixel (x - point)^T N (x - point)
  // with N its J^T J. One solve gives the minimum with the prior added (a Gauss-Newton step
  // from there moved it by micrometres).
  const Eigen::Matrix3d a = pixel * triangulated.normal + prior * Eigen::Matrix3d::Identity();
  return point - a.ldlt().solve(prior * (point - predicted));
}

void MarkerTracker::PrepareGap(int m) {
  Gap& g = gaps_[m];
  if (g.key == last_measured_[m]) return;
  g = Gap();
  g.key = last_measured_[m];
  const int64_t first = frames_ - static_cast<int64_t>(history_.size());
  // The last measurement from whole images, unless it is much older than the last one.
  const int64_t t0 = last_good_[m] >= std::max(first, last_measured_[m] - kMaxGoodLagFrames) ? last_good_[m]
                                                                                               : last_measured_[m];
  g.t0 = t0;
  if (t0 < 0 || t0 < first) return;
  g.at_t0 = history_[t0 - first].position[m];
  const int64_t window_start = std::max(first, t0 - static_cast<int64_t>(options_.fill_window_s * options_.fps));
  ChooseDonors(m, window_start, &g);
  FindPivots(m, window_start, &g);
  LearnRelativeVelocity(m, &g);
}

namespace {
// A donor's weight floor: its distance is never taken as surer than half a millimetre.
constexpr double kDonorFloorM = 0.0005;
}  // namespace

void MarkerTracker::ChooseDonors(int m, int64_t window_start, Gap* g) const {
  const int64_t first = frames_ - static_cast<int64_t>(history_.size());
  const History& ref = history_[g->t0 - first];
  struct Candidate {
    int marker;
    double mean, spread;
  };
  std::vector<Candidate> c;
  for (int d = 0; d < num_markers(); ++d) {
    if (d == m || !ref.measured[d]) continue;
    double sum = 0, sum2 = 0;
    int count = 0;
    for (int64_t k = window_start; k <= g->t0; ++k) {
      const History& h = history_[k - first];
      if (!h.measured[m] || !h.measured[d]) continue;
      const double dist = (h.position[m] - h.position[d]).norm();
      sum += dist;
      sum2 += dist * dist;
      ++count;
    }
    if (count < 3) continue;
    const double mean = sum / count;
    c.push_back({d, mean, std::sqrt(std::max(0.0, sum2 / count - mean * mean))});
  }
  // Steadiest first, nearer ones preferred: when the body has barely moved (the start pose),
  // every marker looks steady, and only the near ones (its own limb) stay so when it moves.
  auto rank = [](const Candidate& k) { return k.spread + kNearnessPerM * k.mean; };
  std::sort(c.begin(), c.end(), [&](const Candidate& a, const Candidate& b) { return rank(a) < rank(b); });
  // The steady ones (its segment's, and those across a joint it sits on), up to five; a donor
  // whose distance wandered (another limb) would drag it along. With none, the steadiest.
  for (const Candidate& k : c) {
    if (static_cast<int>(g->donors.size()) >= options_.fill_donors) break;
    if (!g->donors.empty() && k.spread > kLooseSpreadM) continue;
    g->steady.push_back(k.spread <= kSteadySpreadM || g->donors.empty());
    g->donors.push_back(k.marker);
    g->distance.push_back(k.mean);
    g->weight.push_back(1.0 / (k.spread * k.spread + kDonorFloorM * kDonorFloorM));
    g->donor_at_t0.push_back(ref.position[k.marker]);
  }
}

void MarkerTracker::FindPivots(int m, int64_t window_start, Gap* g) const {
  const int64_t first = frames_ - static_cast<int64_t>(history_.size());
  const History& ref = history_[g->t0 - first];
  for (size_t ci = 0; ci < clusters_.size(); ++ci) {
    const std::vector<int>& cl = clusters_[ci];
    if (std::find(cl.begin(), cl.end(), m) != cl.end()) continue;
    bool at_ref = true;
    for (int k : cl) at_ref = at_ref && ref.measured[k];
    if (!at_ref) continue;
    Eigen::Matrix3Xd ref_cluster(3, cl.size());
    for (size_t k = 0; k < cl.size(); ++k) ref_cluster.col(k) = ref.position[cl[k]];
    std::vector<Eigen::Vector3d> path;
    for (int64_t f = window_start; f <= g->t0; f += kPivotStride) {
      const History& h = history_[f - first];
      bool all = h.measured[m];
      for (int k : cl) all = all && h.measured[k];
      if (!all) continue;
      Eigen::Matrix3Xd now(3, cl.size());
      for (size_t k = 0; k < cl.size(); ++k) now.col(k) = h.position[cl[k]];
      const Eigen::Matrix4d t = RigidFit(now, ref_cluster);
      path.push_back(t.topLeftCorner<3, 3>() * h.position[m] + t.topRightCorner<3, 1>());
    }
    if (path.size() < 20) continue;
    const std::optional<FittedSphere> sphere = FitSphere(path, ref_cluster.rowwise().mean(), kPivotRidge);
    if (!sphere || sphere->rms > kSteadySpreadM || sphere->radius > 1.0) continue;
    g->pivots.push_back({static_cast<int>(ci), sphere->centre, sphere->radius,
                         1.0 / (sphere->rms * sphere->rms + kDonorFloorM * kDonorFloorM)});
  }
}

void MarkerTracker::LearnRelativeVelocity(int m, Gap* g) const {
  const int64_t first = frames_ - static_cast<int64_t>(history_.size());
  const int64_t back = g->t0 - kRelativeVelocityFrames;
  if (back < first || g->donors.empty()) return;
  const History& earlier = history_[back - first];
  if (g->donors.size() < 3) {
    if (earlier.measured[m] && earlier.measured[g->donors[0]]) {
      const Eigen::Vector3d own = g->at_t0 - earlier.position[m];
      const Eigen::Vector3d donor = g->donor_at_t0[0] - earlier.position[g->donors[0]];
      g->relative_velocity = (own - donor) * options_.fps / kRelativeVelocityFrames;
    }
    return;
  }
  bool all = earlier.measured[m];
  for (int k = 0; k < 3; ++k) all = all && earlier.measured[g->donors[k]];
  if (!all) return;
  Eigen::Matrix3Xd from(3, 3), to(3, 3);
  for (int k = 0; k < 3; ++k) {
    from.col(k) = earlier.position[g->donors[k]];
    to.col(k) = g->donor_at_t0[k];
  }
  const Eigen::Matrix4d t = RigidFit(from, to);
  const Eigen::Vector3d carried = t.topLeftCorner<3, 3>() * earlier.position[m] + t.topRightCorner<3, 1>();
  g->relative_velocity = (g->at_t0 - carried) * options_.fps / kRelativeVelocityFrames;
}

std::optional<Eigen::Vector3d> MarkerTracker::Fill(int m, const PreparedFrame& frame, const std::vector<RayView>& rays,
                                                   const std::vector<TrackedMarker>& markers) const {
  const Gap& g = gaps_[m];
  if (g.t0 < 0 || g.key != last_measured_[m] || g.donors.empty()) return std::nullopt;
  if ((frames_ - g.t0) / options_.fps > options_.max_fill_s) return std::nullopt;
  // The donors seen now, best first.
  std::vector<int> seen;
  for (size_t k = 0; k < g.donors.size(); ++k) {
    if (markers[g.donors[k]].state == MarkerState::kMeasured) seen.push_back(static_cast<int>(k));
  }
  if (seen.empty()) return std::nullopt;
  std::vector<int> steady_seen;  // only the steady ones pin it by distance: a loose donor's
                                 // mean distance is off by its spread
  for (int k : seen) {
    if (g.steady[k]) steady_seen.push_back(k);
  }
  Eigen::Vector3d x = CarriedGuess(m, steady_seen.empty() ? std::vector<int>{seen.front()} : steady_seen, markers);
  // The distances, as they held, pin it down; Gauss-Newton from the rigid guess keeps it on the
  // right side of the donors' plane. With two donors the distances leave a circle: a weak pull
  // towards the first guess picks the point on it. A camera that still sees the marker puts it
  // on that camera's ray.
  std::vector<Sphere> spheres = PivotSpheres(g, markers);
  // Loose donors (other limbs, a mean distance off by its spread) only rein in the drift of a
  // fill with nothing better: a pivot and a steady donor pin it far more truly.
  const bool pinned = !spheres.empty() && !steady_seen.empty();
  const double loose_share = pinned ? 0.0 : std::clamp((frames_ - g.t0) / options_.fps / kLooseRampS, 0.0, 1.0);
  AddDonorSpheres(g, seen, loose_share, markers, &spheres);
  // Two passes: the donors alone, then with the rays that pass near that answer (a ray far
  // from it is another marker's image or a ghost, and following it would run away).
  const double pull = 1e3;  // beside weights of about 1 / (1 mm)^2
  x = FitSpheresAndLines(x, pull, spheres, {});
  std::vector<Line> near;
  for (const RayView& rv : rays) {
    const Line l = RayLine(frame, rv, options_.min_roundness);
    if (LineDistance(l, x) < kRayGateM) near.push_back(l);
  }
  if (!near.empty()) x = FitSpheresAndLines(x, pull, spheres, near);
  // A fill on top of another marker's measured point has followed the wrong donors.
  for (int d = 0; d < num_markers(); ++d) {
    if (d != m && markers[d].state == MarkerState::kMeasured &&
        (markers[d].position - x).norm() < options_.min_separation_m) {
      return std::nullopt;
    }
  }
  return x;
}

Eigen::Vector3d MarkerTracker::CarriedGuess(int m, const std::vector<int>& carriers,
                                            const std::vector<TrackedMarker>& markers) const {
  const Gap& g = gaps_[m];
  // Inside a gap, the last frame's fill carried on at its velocity: the distances can leave two
  // places close together, or a whole arc (a circle about a pivot that a sphere about a donor
  // barely cuts, when the knee is straight), and where the marker was going tells them apart.
  if (last_[m].state == MarkerState::kFilled && frames_ - 1 > g.t0) return last_[m].position + velocity_[m] / options_.fps;
  // Carried rigidly, plus the motion against the donors it had, for a while (joints turn back;
  // a tenth of a second of it at most).
  const int rigid = std::min<int>(3, static_cast<int>(carriers.size()));
  const double elapsed = std::min((frames_ - g.t0) / options_.fps, kRelativeMotionHorizonS);
  if (rigid == 3) {
    Eigen::Matrix3Xd from(3, 3), to(3, 3);
    for (int i = 0; i < 3; ++i) {
      from.col(i) = g.donor_at_t0[carriers[i]];
      to.col(i) = markers[g.donors[carriers[i]]].position;
    }
    const Eigen::Matrix4d t = RigidFit(from, to);
    return t.topLeftCorner<3, 3>() * (g.at_t0 + g.relative_velocity * elapsed) + t.topRightCorner<3, 1>();
  }
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  for (int i = 0; i < rigid; ++i) shift += markers[g.donors[carriers[i]]].position - g.donor_at_t0[carriers[i]];
  return g.at_t0 + shift / rigid + g.relative_velocity * elapsed;
}

std::vector<Sphere> MarkerTracker::PivotSpheres(const Gap& g, const std::vector<TrackedMarker>& markers) const {
  std::vector<Sphere> spheres;
  const int64_t first = frames_ - static_cast<int64_t>(history_.size());
  if (g.t0 < first) return spheres;
  const History& ref = history_[g.t0 - first];
  for (const Gap::Pivot& pv : g.pivots) {
    // The cluster's pose from its markers measured now: three place it (a hip marker hidden by
    // the swinging arm leaves the knee its hip centre).
    std::vector<int> cl;
    for (int k : clusters_[pv.cluster]) {
      if (markers[k].state == MarkerState::kMeasured) cl.push_back(k);
    }
    if (cl.size() < 3) continue;
    Eigen::Matrix3Xd from(3, cl.size()), to(3, cl.size());
    for (size_t k = 0; k < cl.size(); ++k) {
      from.col(k) = ref.position[cl[k]];
      to.col(k) = markers[cl[k]].position;
    }
    const Eigen::Matrix4d t = RigidFit(from, to);
    const Eigen::Vector3d c = t.topLeftCorner<3, 3>() * pv.centre_at_t0 + t.topRightCorner<3, 1>();
    spheres.push_back({c, pv.radius, pv.weight});
  }
  return spheres;
}

void MarkerTracker::AddDonorSpheres(const Gap& g, const std::vector<int>& seen, double loose_share,
                                    const std::vector<TrackedMarker>& markers, std::vector<Sphere>* spheres) const {
  for (int k : seen) {
    // Steady donors pin it by distance, even one alone: it then keeps the fill on a sphere
    // about the donor where the carried guess falls, instead of letting it run on at the
    // velocity it had (a heel's fill, with only the ankle marker seen, ran 0.5 m onto the other
    // foot's images). Loose ones (a mean distance off by their spread) only rein in the drift
    // of a longer gap, more as it grows.
    double w = g.steady[k] ? g.weight[k] : g.weight[k] * loose_share;
    if (w <= 0) continue;
    // A donor measured from a partly hidden image is off by about a millimetre itself: its
    // distance pins the fill that much less (an elbow marker measured so dragged a wrist
    // marker's fill 1-2 mm along its one ray).
    if (!good_now_[g.donors[k]]) w = 1 / (1 / w + kPartialDonorSigmaM * kPartialDonorSigmaM);
    spheres->push_back({markers[g.donors[k]].position, g.distance[k], w});
  }
}

void MarkerTracker::Remember(const TrackedFrame& out) {
  const double dt = 1.0 / options_.fps;
  History h;
  h.position.resize(num_markers());
  h.measured.resize(num_markers());
  for (int m = 0; m < num_markers(); ++m) {
    const TrackedMarker& now = out.markers[m];
    const TrackedMarker& before = last_[m];
    if (now.state != MarkerState::kMissing && before.state != MarkerState::kMissing && frames_ > 0) {
      // One bad measurement must not throw the next prediction off: the change of velocity is
      // limited to what a body can do in a frame.
      const Eigen::Vector3d v = (now.position - before.position) / dt;
      Eigen::Vector3d change = v - velocity_[m];
      const double limit = options_.max_acceleration * dt;
      if (change.norm() > limit) change *= limit / change.norm();
      velocity_[m] += change;
    } else {
      velocity_[m].setZero();
    }
    h.position[m] = now.position;
    h.measured[m] = now.state == MarkerState::kMeasured;
    if (h.measured[m]) last_measured_[m] = frames_;
    if (h.measured[m] && good_now_[m]) last_good_[m] = frames_;
    good_now_[m] = 0;
  }
  // Learn the subject's geometry from well-measured frames (for re-acquisition in any pose).
  if (out.labeled && (frames_ - last_learned_) * dt >= options_.learn_every_s) {
    const int measured = static_cast<int>(std::count(h.measured.begin(), h.measured.end(), 1));
    if (measured * 5 >= num_markers() * 4) {
      learner_.Add(h.position, h.measured);
      last_learned_ = frames_;
      LearnPairDistances(h);
    }
  }
  last_ = out.markers;
  history_.push_back(std::move(h));
  while (history_.size() > HistoryFrames()) history_.pop_front();
  ++frames_;
}

void MarkerTracker::LearnPairDistances(const History& h) {
  pair_distances_.Add(h.position, h.measured);
  if (learner_.frames() < options_.min_learned_frames) return;
  // Pairs seen together in fewer than half the frames learned say too little.
  Eigen::MatrixXd mean, spread;
  pair_distances_.MeanAndSpread(0.5 * learner_.frames(), &mean, &spread);
  steady_partners_ = FindSteadyPartners(mean, spread, options_.any_pose.max_steady_spread_m);
}

const SubjectShape* MarkerTracker::Shape() {
  const int frames = learner_.frames();
  if (frames < options_.min_learned_frames) return nullptr;
  if (!shape_ || frames * 4 >= shape_frames_ * 5) {
    shape_ = learner_.Result();
    shape_frames_ = frames;
  }
  return &*shape_;
}

void MarkerTracker::Complete(TrackedFrame* out) {
  // Only where a marker is not measured and points went unlabeled; a few times a second is
  // enough (labeling costs about 0.4 ms). A filled marker counts: after re-acquisition its fill
  // comes from before the blackout.
  const double dt = 1.0 / options_.fps;
  if (out->unlabeled.empty() || (frames_ - last_completion_) * dt < kCompletionIntervalS) return;
  const int n = num_markers();
  bool any_lost = false;
  for (const TrackedMarker& tm : out->markers) any_lost = any_lost || tm.state != MarkerState::kMeasured;
  if (!any_lost) return;
  const SubjectShape* shape = Shape();
  if (!shape) return;
  last_completion_ = frames_;
  // The measured markers first (point k is marker own[k]), then the unlabeled points.
  std::vector<Eigen::Vector3d> xyz;
  std::vector<int> own;
  for (int m = 0; m < n; ++m) {
    if (out->markers[m].state != MarkerState::kMeasured) continue;
    xyz.push_back(out->markers[m].position);
    own.push_back(m);
  }
  const int labeled_points = static_cast<int>(xyz.size());
  for (const Point3D& p : out->unlabeled) xyz.push_back(p.position);
  const auto match = LabelAnyPose(xyz, *shape, options_.any_pose);
  // A labeling in any pose counts only where every measured marker it names is named as the
  // tracker has it.
  std::vector<int> point_of_marker(n, -1);  // into out->unlabeled
  bool agrees = match.has_value();
  for (int m = 0; m < n && agrees; ++m) {
    const int p = match->point_of_marker[m];
    if (p < 0) continue;
    const bool tracked = out->markers[m].state == MarkerState::kMeasured;
    agrees = tracked == (p < labeled_points) && (!tracked || own[p] == m);
  }
  std::vector<bool> taken(out->unlabeled.size(), false);
  if (agrees) {
    for (int m = 0; m < n; ++m) {
      const int p = match->point_of_marker[m];
      if (p < labeled_points) continue;
      point_of_marker[m] = p - labeled_points;
      taken[p - labeled_points] = true;
    }
  }
  // What is left (a limb whose pivoted marker is hidden, ...), by elimination.
  std::vector<std::optional<Eigen::Vector3d>> known(n);
  for (int m = 0; m < n; ++m) {
    if (out->markers[m].state == MarkerState::kMeasured) known[m] = out->markers[m].position;
    if (point_of_marker[m] >= 0) known[m] = out->unlabeled[point_of_marker[m]].position;
  }
  std::vector<Eigen::Vector3d> free_points;
  std::vector<int> free_index;
  for (size_t i = 0; i < out->unlabeled.size(); ++i) {
    if (taken[i]) continue;
    free_points.push_back(out->unlabeled[i].position);
    free_index.push_back(static_cast<int>(i));
  }
  if (!free_points.empty()) {
    const std::vector<int> steady = LabelBySteadyDistances(known, free_points, *shape, options_.any_pose);
    for (int m = 0; m < n; ++m) {
      if (steady[m] < 0) continue;
      point_of_marker[m] = free_index[steady[m]];
      taken[point_of_marker[m]] = true;
    }
  }
  for (int m = 0; m < n; ++m) {
    if (point_of_marker[m] < 0) continue;
    MeasureAs(out->unlabeled[point_of_marker[m]], &out->markers[m]);
    velocity_[m].setZero();
    good_now_[m] = 1;
  }
  std::vector<Point3D> left;
  for (size_t i = 0; i < out->unlabeled.size(); ++i) {
    if (!taken[i]) left.push_back(std::move(out->unlabeled[i]));
  }
  out->unlabeled = std::move(left);
}

}  // namespace mocap::recon
