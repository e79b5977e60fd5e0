// The tracker's gap filling: a hidden marker placed from donors (markers that kept their
// distance to it), pivots (joint centres it turns about) and any ray that passes near.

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

void MarkerTracker::FillLost(const PreparedFrame& frame, FollowState* s, TrackedFrame* out) {
  bool any = false;
  for (int m = 0; m < num_markers(); ++m) {
    any = any || s->measured[m];
    if (s->measured[m]) continue;
    // Its images in cameras seeing it alone (one view, or views that did not agree: Fill keeps
    // only the rays that pass near where the other markers put it).
    TrackedMarker& tm = out->markers[m];
    const std::optional<FillPlace> filled = KeptFill(m, frame, s, out->markers);
    // A sliver's measurement set aside for its fill (WeighSliversAgainstFills) stood as
    // measured for the fills so far; for those after it, it no longer does.
    if (tm.state == MarkerState::kMeasured) ++s->fill_inputs;
    tm.state = filled ? MarkerState::kFilled : MarkerState::kMissing;
    tm.position = filled ? filled->position : last_[m].position;
    // A fill off its segment is followed as any fill (the marker's images, when they come back,
    // are looked for near it) but not reported (ReportOnlyFillsOnTheirSegment).
    if (filled && !filled->on_segment) off_segment_.push_back(m);
    tm.cameras.clear();
    tm.views.clear();
  }
  blackout_frames_ = any ? 0 : blackout_frames_ + 1;
  if (blackout_frames_ * (1.0 / options_.fps) >= options_.relabel_after_s) labeled_ = false;
}

void MarkerTracker::PrepareGap(int m) {
  Gap& g = gaps_[m];
  if (g.key == last_measured_[m]) return;
  g = Gap();
  g.key = last_measured_[m];
  const int64_t first = frames_ - static_cast<int64_t>(history_.size());
  // The last measurement from whole images, unless it is much older than the last one.
  const int64_t t0 =
      last_good_[m] >= std::max(first, last_measured_[m] - options_.tuning.max_good_lag_frames)
          ? last_good_[m]
          : last_measured_[m];
  g.t0 = t0;
  if (t0 < 0 || t0 < first) return;
  g.at_t0 = history_[t0 - first].position[m];
  const int64_t window_start =
      std::max(first, t0 - static_cast<int64_t>(options_.fill_window_s * options_.fps));
  ChooseDonors(m, window_start, &g);
  FindPivots(m, window_start, &g);
  LearnRelativeVelocity(m, &g);
}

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
  const double nearness_per_m = options_.tuning.nearness_per_m;
  auto rank = [nearness_per_m](const Candidate& k) { return k.spread + nearness_per_m * k.mean; };
  std::sort(c.begin(), c.end(),
            [&](const Candidate& a, const Candidate& b) { return rank(a) < rank(b); });
  // The steady ones (its segment's, and those across a joint it sits on), up to five; a donor
  // whose distance wandered (another limb) would drag it along. With none, the steadiest.
  for (const Candidate& k : c) {
    if (static_cast<int>(g->donors.size()) >= options_.fill_donors) break;
    if (!g->donors.empty() && k.spread > options_.tuning.loose_spread_m) continue;
    g->steady.push_back(k.spread <= options_.tuning.steady_spread_m || g->donors.empty());
    g->donors.push_back(k.marker);
    g->distance.push_back(k.mean);
    g->weight.push_back(1.0 / (k.spread * k.spread +
                               options_.tuning.donor_floor_m * options_.tuning.donor_floor_m));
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
    for (int64_t f = window_start; f <= g->t0; f += options_.tuning.pivot_stride) {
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
    const std::optional<FittedSphere> sphere =
        FitSphere(path, ref_cluster.rowwise().mean(), options_.tuning.pivot_ridge);
    if (!sphere || sphere->rms > options_.tuning.steady_spread_m || sphere->radius > 1.0) continue;
    g->pivots.push_back({static_cast<int>(ci), sphere->centre, sphere->radius,
                         1.0 / (sphere->rms * sphere->rms +
                                options_.tuning.donor_floor_m * options_.tuning.donor_floor_m)});
  }
}

void MarkerTracker::LearnRelativeVelocity(int m, Gap* g) const {
  const int64_t first = frames_ - static_cast<int64_t>(history_.size());
  const int64_t back = g->t0 - options_.tuning.relative_velocity_frames;
  if (back < first || g->donors.empty()) return;
  const History& earlier = history_[back - first];
  if (g->donors.size() < 3) {
    if (earlier.measured[m] && earlier.measured[g->donors[0]]) {
      const Eigen::Vector3d own = g->at_t0 - earlier.position[m];
      const Eigen::Vector3d donor = g->donor_at_t0[0] - earlier.position[g->donors[0]];
      g->relative_velocity =
          (own - donor) * options_.fps / options_.tuning.relative_velocity_frames;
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
  const Eigen::Vector3d carried =
      t.topLeftCorner<3, 3>() * earlier.position[m] + t.topRightCorner<3, 1>();
  g->relative_velocity =
      (g->at_t0 - carried) * options_.fps / options_.tuning.relative_velocity_frames;
}

std::optional<FillPlace> MarkerTracker::Fill(int m, const PreparedFrame& frame,
                                             const std::vector<RayView>& rays,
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
  Eigen::Vector3d x =
      CarriedGuess(m, steady_seen.empty() ? std::vector<int>{seen.front()} : steady_seen, markers);
  // The distances, as they held, pin it down; Gauss-Newton from the rigid guess keeps it on the
  // right side of the donors' plane. With two donors the distances leave a circle: a weak pull
  // towards the first guess picks the point on it. A camera that still sees the marker puts it
  // on that camera's ray.
  std::vector<Sphere> spheres = PivotSpheres(g, markers);
  const size_t pivots_seen = spheres.size();
  // Loose donors (other limbs, a mean distance off by its spread) only rein in the drift of a
  // fill with nothing better: a pivot and a steady donor pin it far more truly.
  const bool pinned = !spheres.empty() && !steady_seen.empty();
  const double loose_share =
      pinned ? 0.0
             : std::clamp((frames_ - g.t0) / options_.fps / options_.tuning.loose_ramp_s, 0.0, 1.0);
  AddDonorSpheres(g, seen, loose_share, markers, &spheres);
  // Two passes: the donors alone, then with the rays that pass near that answer (a ray far
  // from it is another marker's image or a ghost, and following it would run away).
  const double pull = 1e3;  // beside weights of about 1 / (1 mm)^2
  x = FitSpheresAndLines(x, pull, spheres, {});
  std::vector<Line> near;
  for (const RayView& rv : rays) {
    const Line l = RayLine(frame, rv, options_);
    if (LineDistance(l, x) < options_.tuning.ray_gate_m) near.push_back(l);
  }
  if (!near.empty()) x = FitSpheresAndLines(x, pull, spheres, near);
  // A fill on top of another marker's measured point has followed the wrong donors.
  for (int d = 0; d < num_markers(); ++d) {
    if (d != m && markers[d].state == MarkerState::kMeasured &&
        (markers[d].position - x).norm() < options_.min_separation_m) {
      return std::nullopt;
    }
  }
  // Off its own segment's spheres, the fit is a compromise between donors that disagree (one of
  // them mislabeled, or moved with another limb): it belongs to no body, and carried on at its
  // velocity it ran metres away (a sweep's wrist marker, 4 m off in 0.5 s, under the floor).
  // The pivots' spheres come first in `spheres`.
  const bool on_segment =
      RigidMisfit(g, steady_seen, std::span<const Sphere>(spheres.data(), pivots_seen), markers,
                  x) <= options_.tuning.max_fill_misfit_m;
  return FillPlace{x, on_segment};
}

double MarkerTracker::RigidMisfit(const Gap& g, const std::vector<int>& steady_seen,
                                  std::span<const Sphere> pivots,
                                  const std::vector<TrackedMarker>& markers,
                                  const Eigen::Vector3d& x) const {
  double worst = 0;
  for (const Sphere& p : pivots)
    worst = std::max(worst, std::abs((x - p.centre).norm() - p.radius));
  for (int k : steady_seen) {
    const double off = (x - markers[g.donors[k]].position).norm() - g.distance[k];
    worst = std::max(worst, std::abs(off));
  }
  return worst;
}

std::optional<FillPlace> MarkerTracker::KeptFill(int m, const PreparedFrame& frame, FollowState* s,
                                                 const std::vector<TrackedMarker>& markers) const {
  if (s->fill_at[m] != s->fill_inputs) {
    s->fill[m] = Fill(m, frame, s->views[m], markers);
    s->fill_at[m] = s->fill_inputs;
  }
#ifndef NDEBUG
  // The kept fill is right only while fill_inputs counts every change a fill reads: builds with
  // checks (the sanitized tests) compute it again and compare.
  MOCAP_CHECK(Fill(m, frame, s->views[m], markers) == s->fill[m]);
#endif
  return s->fill[m];
}

Eigen::Vector3d MarkerTracker::CarriedGuess(int m, const std::vector<int>& carriers,
                                            const std::vector<TrackedMarker>& markers) const {
  const Gap& g = gaps_[m];
  // Inside a gap, the last frame's fill carried on at its velocity: the distances can leave two
  // places close together, or a whole arc (a circle about a pivot that a sphere about a donor
  // barely cuts, when the knee is straight), and where the marker was going tells them apart.
  if (last_[m].state == MarkerState::kFilled && frames_ - 1 > g.t0)
    return last_[m].position + velocity_[m] / options_.fps;
  // Carried rigidly, plus the motion against the donors it had, for a while (joints turn back;
  // a tenth of a second of it at most).
  const int rigid = std::min<int>(3, static_cast<int>(carriers.size()));
  const double elapsed =
      std::min((frames_ - g.t0) / options_.fps, options_.tuning.relative_motion_horizon_s);
  if (rigid == 3) {
    Eigen::Matrix3Xd from(3, 3), to(3, 3);
    for (int i = 0; i < 3; ++i) {
      from.col(i) = g.donor_at_t0[carriers[i]];
      to.col(i) = markers[g.donors[carriers[i]]].position;
    }
    const Eigen::Matrix4d t = RigidFit(from, to);
    return t.topLeftCorner<3, 3>() * (g.at_t0 + g.relative_velocity * elapsed) +
           t.topRightCorner<3, 1>();
  }
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  for (int i = 0; i < rigid; ++i)
    shift += markers[g.donors[carriers[i]]].position - g.donor_at_t0[carriers[i]];
  return g.at_t0 + shift / rigid + g.relative_velocity * elapsed;
}

std::vector<Sphere> MarkerTracker::PivotSpheres(const Gap& g,
                                                const std::vector<TrackedMarker>& markers) const {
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
                                    const std::vector<TrackedMarker>& markers,
                                    std::vector<Sphere>* spheres) const {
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
    if (!good_now_[g.donors[k]])
      w = 1 /
          (1 / w + options_.tuning.partial_donor_sigma_m * options_.tuning.partial_donor_sigma_m);
    spheres->push_back({markers[g.donors[k]].position, g.distance[k], w});
  }
}

}  // namespace mocap::recon
