// The tracker's swap repair: labels exchanged within a rigid cluster or between two markers
// across segments, found by their misfit to learned distances and undone.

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

int UndoClusterSwaps(const std::vector<std::vector<int>>& clusters,
                     const Eigen::MatrixXd& reference, double misfit_m,
                     std::vector<TrackedMarker>* markers) {
  std::vector<TrackedMarker>& mk = *markers;
  // Squared misfit of marker i's distances (placed at x) to the other measured cluster members.
  auto misfit = [&](const std::vector<int>& cl, int i, const Eigen::Vector3d& x, int skip) {
    double e = 0;
    for (int k : cl) {
      if (k == i || k == skip || mk[k].state != MarkerState::kMeasured || reference(i, k) < 0)
        continue;
      e += std::pow((x - mk[k].position).norm() - reference(i, k), 2);
    }
    return e;
  };
  int swaps = 0;
  for (const std::vector<int>& cl : clusters) {
    for (size_t a = 0; a < cl.size(); ++a) {
      for (size_t b = a + 1; b < cl.size(); ++b) {
        const int i = cl[a], j = cl[b];
        if (mk[i].state != MarkerState::kMeasured || mk[j].state != MarkerState::kMeasured)
          continue;
        const double now = misfit(cl, i, mk[i].position, j) + misfit(cl, j, mk[j].position, i);
        const double exchanged =
            misfit(cl, i, mk[j].position, j) + misfit(cl, j, mk[i].position, i);
        if (now > misfit_m * misfit_m && exchanged < 0.25 * now) {
          std::swap(mk[i], mk[j]);
          ++swaps;
        }
      }
    }
  }
  return swaps;
}

SteadyPartners FindSteadyPartners(const Eigen::MatrixXd& distance_mean,
                                  const Eigen::MatrixXd& distance_spread,
                                  double max_steady_spread_m) {
  SteadyPartners s;
  const int n = static_cast<int>(distance_mean.rows());
  if (distance_spread.rows() != n || distance_mean.cols() != n || distance_spread.cols() != n) {
    throw InputError("FindSteadyPartners: distance means " + std::to_string(n) + " x " +
                     std::to_string(distance_mean.cols()) + ", spreads " +
                     std::to_string(distance_spread.rows()) + " x " +
                     std::to_string(distance_spread.cols()));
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

int UndoSteadySwaps(const SteadyPartners& steady, double noise_floor_m, double swap_sigmas,
                    std::vector<TrackedMarker>* markers) {
  std::vector<TrackedMarker>& mk = *markers;
  const int n = static_cast<int>(mk.size());
  if (steady.num_markers() != n) return 0;
  // Marker i placed at x: its squared misfit, in spreads, to its steady partners (not `skip`),
  // how many there are, and how many misfit by swap_sigmas or more. Each partner's term is
  // capped there, so that a partner that is itself swapped (or badly measured) counts once.
  const double cap = swap_sigmas * swap_sigmas;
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
      const double now =
          misfit(i, mk[i].position, j, &pi, &unused) + misfit(j, mk[j].position, i, &pj, &unused);
      const double exchanged = misfit(i, mk[j].position, j, &unused, &unused) +
                               misfit(j, mk[i].position, i, &unused, &unused);
      if (pi > 0 && pj > 0 && now >= cap && exchanged < 0.25 * now) {
        std::swap(mk[i], mk[j]);
        ++swaps;
      }
    }
  }
  return swaps;
}

}  // namespace mocap::recon
