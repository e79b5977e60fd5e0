// The tracker's association and view measurement: each camera's images given to the markers
// predicted near them, and each marker measured from its views (outliers dropped, partly hidden
// views weighed, slivers against fills).

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "core/error.h"
#include "core/rigid3.h"
#include "core/sphere_fit.h"
#include "recon/assignment.h"
#include "recon/marker_tracker.h"
#include "recon/place_fit.h"
#include "recon/tracker_rules.h"

namespace mocap::recon {

namespace {

// The view farthest from x's projections (its error in `error_px`); -1 when every one is on it.
int WorstView(const PreparedFrame& frame, const std::vector<RayView>& views,
              const Eigen::Vector3d& x, double* error_px) {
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

// The point the views make without each one in turn (null where the others make none), and
// the error of the worst of the others at it (px).
struct LeftOut {
  std::optional<Point3D> point;
  double worst_err = 0;
};
std::vector<LeftOut> LeaveEachOut(const PreparedFrame& frame, const std::vector<RayView>& views) {
  std::vector<LeftOut> out(views.size());
  std::vector<RayView> others;
  for (size_t i = 0; i < views.size(); ++i) {
    others = views;
    others.erase(others.begin() + static_cast<std::ptrdiff_t>(i));
    out[i].point = TriangulateViews(frame, others, nullptr);
    if (out[i].point) WorstView(frame, others, out[i].point->position, &out[i].worst_err);
  }
  return out;
}

// Markers whose candidate points overlap (transitively), grouped: one assignment per group
// keeps the cost near linear in the markers. Keyed by the group's root marker, in order.
std::map<int, std::vector<int>> ConflictGroups(const std::vector<int>& conflicted,
                                               const std::vector<std::vector<int>>& candidates,
                                               int num_points) {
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
    frame.Near(
        c, *q,
        last_[m].state != MarkerState::kMeasured ? options_.filled_gate_px : options_.gate_px,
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

std::vector<RayView> MarkerTracker::JudgeLight(PreparedFrame* frame,
                                               const std::vector<RayView>& views,
                                               const Eigen::Vector3d& x) {
  std::vector<RayView> in_sight;
  for (const RayView& rv : views) {
    const double share =
        light_.Share(rig_.cameras[rv.camera], rv.camera, x, frame->intensity(rv.camera, rv.point));
    if (share < options_.whole_light_share || share > 1 / options_.whole_light_share)
      frame->set_not_whole_by_light(rv.camera, rv.point);
    if (!(share < options_.min_light_share)) in_sight.push_back(rv);
  }
  return in_sight;
}

void MarkerTracker::LearnLight(const PreparedFrame& frame, const std::vector<RayView>& views,
                               const Eigen::Vector3d& x) {
  for (const RayView& rv : views) {
    const int c = rv.camera, p = rv.point;
    if (frame.merged(c, p) || frame.split_half(c, p) ||
        frame.roundness(c, p) < options_.min_roundness)
      continue;
    light_.Learn(rig_.cameras[c], c, x, frame.intensity(c, p));
  }
}

void MarkerTracker::AcceptMeasurement(const PreparedFrame& frame, int m,
                                      const std::vector<RayView>& v, const Point3D& p, bool partial,
                                      FollowState* s, TrackedFrame* out) {
  TrackedMarker& tm = out->markers[m];
  tm.position = p.position;
  if (v.size() >= 3 && !partial) LearnLight(frame, s->views[m], p.position);
  if (v.size() >= 3 && !partial && last_[m].state == MarkerState::kMeasured) {
    LearnNoise(p.position - s->predicted[m], p);
  }
  if (last_[m].state == MarkerState::kMeasured)
    tm.position = WeighViewsAgainstPrediction(p, s->predicted[m]);
  tm.state = MarkerState::kMeasured;
  tm.residual_mm = p.residual_mm;
  tm.residual_px = p.residual_px;
  for (const RayView& rv : v) tm.cameras.push_back(rv.camera);
  tm.views = v;
  good_now_[m] = AllWhole(frame, v, options_.min_roundness);
  const bool any_half = std::any_of(
      v.begin(), v.end(), [&](const RayView& rv) { return frame.split_half(rv.camera, rv.point); });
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
    if (Anchors(PinningPartners(m, pending[m]->point.position, s->measured, out->markers),
                s->loose_pair) >= pending[m]->anchors_needed) {
      AcceptMeasurement(*frame, m, pending[m]->views, pending[m]->point, true, s, out);
    }
  }
}

std::optional<MarkerTracker::PendingPair> MarkerTracker::MeasureMarker(PreparedFrame* frame, int m,
                                                                       FollowState* s,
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
  const bool partial =
      v.size() < 2 || (v.size() == 2 && views.size() > 2 && !CrossSteeply(v, s->predicted[m]));
  if (partial) v = views;
  // Triangulated (partly hidden views pulling less than whole ones); while they disagree, the
  // odd one of whole views dropped (OddView), the worst of partial ones.
  std::vector<double> weights;
  while (v.size() >= 2) {
    auto p =
        TriangulateViews(*frame, v, partial ? PartialViewWeights(*frame, v, &weights) : nullptr);
    if (!p) return std::nullopt;
    double worst_err = 0;
    const int worst = WorstView(*frame, v, p->position, &worst_err);
    const bool drop = worst_err > DropGatePx(v.size(), partial);
    if (!drop && !partial && v.size() == 3) {
      if (std::optional<Point3D> pair = PairWithoutTheOddView(*frame, v, *p, worst_err)) {
        p = std::move(pair);
        v = p->views;
      }
    }
    if (!drop && v.size() == 2 &&
        !TwoViewsAgreeWithPrediction(*frame, v, p->position, s->predicted[m],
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
    v.erase(v.begin() + (partial ? worst : OddView(*frame, v, worst)));
  }
  return std::nullopt;
}

void MarkerTracker::WeighSliversAgainstFills(const PreparedFrame& frame, FollowState* s,
                                             TrackedFrame* out) {
  for (int m = 0; m < num_markers(); ++m) {
    if (!s->slivers[m]) continue;
    // The fill's rays: the images in sight, not the slivers (off by up to their radius).
    s->views[m] = std::move(*s->slivers[m]);
    if (!s->measured[m]) continue;
    PrepareGap(m);
    const std::optional<FillPlace> filled = KeptFill(m, frame, s, out->markers);
    // A sliver's centre lies within the marker's radius of the marker's: a right fill is within
    // its diameter of the measurement, and then the better place; one further off is the wrong one.
    if (!filled || (filled->position - out->markers[m].position).norm() > markers_.diameter_m)
      continue;
    s->measured[m] = false;  // filled with the others (FillLost)
    s->loose_pair[m].clear();
    // Its images no longer taken as whole, it pins the others' fills less (AddDonorSpheres):
    // those computed so far are computed again. Its own does not read it.
    if (good_now_[m]) ++s->fill_inputs;
    good_now_[m] = 0;
    s->fill_at[m] = s->fill_inputs;
  }
}

bool MarkerTracker::CrossSteeply(const std::vector<RayView>& v, const Eigen::Vector3d& x) const {
  const Eigen::Vector3d a = (x - rig_.cameras[v[0].camera].CenterInWorld()).normalized();
  const Eigen::Vector3d b = (x - rig_.cameras[v[1].camera].CenterInWorld()).normalized();
  return std::acos(std::clamp(a.dot(b), -1.0, 1.0)) * 180 / M_PI >= options_.two_view_min_angle_deg;
}

bool MarkerTracker::TwoViewsAgreeWithPrediction(const PreparedFrame& frame,
                                                const std::vector<RayView>& v,
                                                const Eigen::Vector3d& point,
                                                const Eigen::Vector3d& predicted,
                                                bool filled) const {
  if (!CrossSteeply(v, point)) return false;
  const bool weak = !AllWhole(frame, v, options_.min_roundness);
  // A partly hidden image is off by up to a pixel: only near where the marker should be is it
  // trusted, whether that was measured or filled.
  if (weak) return (point - predicted).norm() <= options_.two_view_weak_gate_m;
  return (point - predicted).norm() <=
         (filled ? options_.filled_two_view_gate_m : options_.two_view_gate_m);
}

void MarkerTracker::LearnNoise(const Eigen::Vector3d& innovation, const Point3D& point) {
  const double n = static_cast<double>(point.views.size());
  // RMS reprojection error of n views: sigma^2 (2n - 3) / n for a noise of sigma per axis.
  const double pixel_var = point.residual_px * point.residual_px * n / (2 * n - 3);
  const double prediction_var = innovation.squaredNorm() / 3;
  const double rate = noise_samples_ < options_.tuning.min_noise_samples
                          ? 1.0 / (noise_samples_ + 1)
                          : options_.tuning.noise_learn_rate;
  pixel_var_ += rate * (pixel_var - pixel_var_);
  prediction_var_ += rate * (prediction_var - prediction_var_);
  ++noise_samples_;
}

const std::vector<double>* MarkerTracker::PartialViewWeights(const PreparedFrame& frame,
                                                             const std::vector<RayView>& v,
                                                             std::vector<double>* weights) const {
  weights->clear();
  int whole = 0;
  for (const RayView& rv : v) {
    const bool w = IsWhole(frame, rv, options_.min_roundness);
    whole += w;
    weights->push_back(w ? 1.0 : options_.tuning.partial_view_weight());
  }
  return whole >= 2 ? weights : nullptr;
}

Point3D MarkerTracker::ByWholeViews(const PreparedFrame& frame, const Point3D& point) const {
  std::vector<RayView> v;
  for (const RayView& rv : point.views) {
    if (IsWhole(frame, rv, options_.min_roundness)) v.push_back(rv);
  }
  if (v.size() < 2 || (v.size() == 2 && point.views.size() > 2 && !CrossSteeply(v, point.position)))
    return point;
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
      // A partly hidden view left out may be off by up to its image's radius besides.
      for (const RayView& rv : point.views) {
        const double tolerance_px =
            options_.max_residual_px + (IsWhole(frame, rv, options_.min_roundness)
                                            ? 0
                                            : ImageRadiusPx(frame, rv, p->position));
        if (ViewErrorPx(frame, rv, p->position) > tolerance_px) return point;
      }
      return *p;
    }
    v.erase(v.begin() + OddView(frame, v, worst));
  }
  return point;
}

std::optional<Point3D> MarkerTracker::PairWithoutTheOddView(const PreparedFrame& frame,
                                                            const std::vector<RayView>& v,
                                                            const Point3D& point,
                                                            double worst_err) const {
  if (noise_samples_ < options_.tuning.min_noise_samples || !(worst_err > WholeViewGatePx()))
    return std::nullopt;
  std::optional<Point3D> agreeing;
  int pairs_agreeing = 0;
  for (LeftOut& pair : LeaveEachOut(frame, v)) {
    if (!pair.point) return std::nullopt;
    if (pair.worst_err > WholeViewGatePx()) continue;
    ++pairs_agreeing;
    if (CrossSteeply(pair.point->views, point.position)) agreeing = std::move(pair.point);
  }
  if (pairs_agreeing != 1) return std::nullopt;
  return agreeing;
}

int MarkerTracker::OddView(const PreparedFrame& frame, const std::vector<RayView>& v,
                           int worst) const {
  if (v.size() < 4) return worst;
  const std::vector<LeftOut> left = LeaveEachOut(frame, v);
  int farthest = worst;
  double most_off = -1;
  for (size_t i = 0; i < v.size(); ++i) {
    if (!left[i].point) continue;
    const double off = ViewErrorPx(frame, v[i], left[i].point->position);
    if (off > most_off) {
      most_off = off;
      farthest = static_cast<int>(i);
    }
  }
  if (farthest == worst) return worst;
  // Two views off (another marker's images in a crowd) can make a right one the farthest: the
  // one dropped is the one that leaves the others agreeing better.
  if (!left[farthest].point) return worst;
  if (!left[worst].point) return farthest;
  return left[farthest].worst_err < left[worst].worst_err ? farthest : worst;
}

double MarkerTracker::ImageRadiusPx(const PreparedFrame& frame, const RayView& view,
                                    const Eigen::Vector3d& x) const {
  const double depth = (frame.cam_from_world(view.camera) * x.homogeneous()).z();
  return rig_.cameras[view.camera].intrinsics.fx() * markers_.diameter_m / 2 / depth;
}

double MarkerTracker::DropGatePx(size_t views, bool partial) const {
  if (partial || views <= 2) return options_.max_residual_px;
  // Down to three whole views by the noise learned; from three, the two left could not tell
  // which is off (unless only one pair of the three agrees: PairWithoutTheOddView).
  return views > 3 ? WholeViewGatePx() : options_.view_outlier_px;
}

double MarkerTracker::WholeViewGatePx() const {
  if (noise_samples_ < options_.tuning.min_noise_samples || !(pixel_var_ > 0))
    return options_.view_outlier_px;
  return std::min(options_.view_outlier_px,
                  options_.tuning.view_outlier_sigmas * std::sqrt(pixel_var_));
}

Eigen::Vector3d MarkerTracker::WeighViewsAgainstPrediction(const Point3D& triangulated,
                                                           const Eigen::Vector3d& predicted) const {
  const Eigen::Vector3d& point = triangulated.position;
  if (noise_samples_ < options_.tuning.min_noise_samples || !(pixel_var_ > 0) ||
      !(prediction_var_ > 0))
    return point;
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

bool MarkerTracker::RaysPassNear(const PreparedFrame& frame, const std::vector<RayView>& views,
                                 const Eigen::Vector3d& x) const {
  for (const RayView& rv : views) {
    if (LineDistance(RayLine(frame, rv, options_), x) > options_.two_view_weak_gate_m) return false;
  }
  return true;
}

}  // namespace mocap::recon
