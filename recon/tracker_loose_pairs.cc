// The tracker's loose pairs: a marker seen by two views only, one of them not whole, placed by
// its rays and pinned by its steady partners' distances.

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

bool MarkerTracker::PinsAcross(int m, int partner) const {
  return !(cluster_of_[m] >= 0 && cluster_of_[partner] >= 0 &&
           cluster_of_[m] != cluster_of_[partner]);
}

bool MarkerTracker::DistanceHolds(double distance, double mean, double spread) const {
  return std::abs(distance - mean) <=
         options_.any_pose.gate_sigmas * std::max(spread, options_.any_pose.noise_floor_m);
}

std::vector<SteadyPartners::Partner> MarkerTracker::PinningPartners(
    int m, const Eigen::Vector3d& x, const std::vector<bool>& measured,
    const std::vector<TrackedMarker>& markers) const {
  std::vector<SteadyPartners::Partner> out;
  if (steady_partners_.num_markers() != num_markers()) return out;
  for (int q = steady_partners_.first[m]; q < steady_partners_.first[m + 1]; ++q) {
    const SteadyPartners::Partner& pa = steady_partners_.partner[q];
    if (!measured[pa.marker] || !PinsAcross(m, pa.marker) ||
        pa.spread > options_.tuning.steady_spread_m)
      continue;
    if (DistanceHolds((markers[pa.marker].position - x).norm(), pa.mean, pa.spread))
      out.push_back(pa);
  }
  return out;
}

void MarkerTracker::PinLoosePairs(const PreparedFrame& frame,
                                  const std::vector<std::vector<RayView>>& loose_pair,
                                  const std::vector<bool>& measured,
                                  std::vector<TrackedMarker>* markers) const {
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
    for (const RayView& rv : loose_pair[m]) lines[m].push_back(RayLine(frame, rv, options_));
  }
  for (int sweep = 0; sweep < options_.tuning.pin_sweeps; ++sweep) {
    for (int m : loose) {
      // Pinned only by a partner measured otherwise: loose ones alone would drift together.
      if (Anchors(partners[m], loose_pair) == 0) continue;
      std::vector<Sphere> spheres;
      for (const SteadyPartners::Partner& pa : partners[m]) {
        const double sigma = std::max(pa.spread, floor);
        spheres.push_back({(*markers)[pa.marker].position, pa.mean, 1 / (sigma * sigma)});
      }
      TrackedMarker& tm = (*markers)[m];
      tm.position =
          FitSpheresAndLines(tm.position, options_.tuning.loose_pair_pull, spheres, lines[m]);
    }
  }
}

int MarkerTracker::SteadyDistancesKept(int m, const Eigen::Vector3d& x,
                                       const std::vector<bool>& measured,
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

}  // namespace mocap::recon
