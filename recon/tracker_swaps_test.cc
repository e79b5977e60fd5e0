// The tracker's swap repair (recon/tracker_swaps.cc): within a rigid cluster and across
// segments.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <numeric>
#include <random>

#include "core/error.h"
#include "core/random_draws.h"
#include "recon/marker_tracker.h"
#include "recon/test_scene.h"

namespace mocap::recon {
namespace {

TEST(MarkerTracker, SwapsInsideARigidClusterAreUndone) {
  const Scene& s = TheScene();
  const TrackerTuning tuning;
  // The pelvis cluster (LASI, RASI, LPSI, RPSI) and the head (LFHD, RFHD, BHD), as labeled.
  const std::vector<std::vector<int>> clusters = {{0, 1, 2, 3}, {8, 9, 10}};
  Eigen::MatrixXd reference = Eigen::MatrixXd::Constant(27, 27, -1.0);
  for (const auto& cl : clusters) {
    for (int i : cl) {
      for (int k : cl) {
        if (i != k) reference(i, k) = (s.tmpl[i] - s.tmpl[k]).norm();
      }
    }
  }
  std::vector<TrackedMarker> markers(27);
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (int m = 0; m < 27; ++m) {
    markers[m].position = turn * s.tmpl[m] + Eigen::Vector3d(0.3, -0.2, 0.1);
    markers[m].state = MarkerState::kMeasured;
  }
  const std::vector<TrackedMarker> right = markers;
  EXPECT_EQ(UndoClusterSwaps(clusters, reference, tuning.swap_misfit_m, &markers), 0);
  std::swap(markers[1], markers[2]);   // RASI <-> LPSI
  std::swap(markers[8], markers[10]);  // LFHD <-> BHD
  EXPECT_EQ(UndoClusterSwaps(clusters, reference, tuning.swap_misfit_m, &markers), 2);
  for (int m = 0; m < 27; ++m) EXPECT_EQ(markers[m].position, right[m].position) << m;
  // With a member hidden the rest still decide; a filled marker is never exchanged.
  std::swap(markers[1], markers[2]);
  markers[0].state = MarkerState::kFilled;
  EXPECT_EQ(UndoClusterSwaps(clusters, reference, tuning.swap_misfit_m, &markers), 1);
  EXPECT_EQ(markers[1].position, right[1].position);
  // A misfit under the one given is left as it is.
  std::swap(markers[1], markers[2]);
  EXPECT_EQ(UndoClusterSwaps(clusters, reference, 1.0, &markers), 0);
  EXPECT_EQ(markers[1].position, right[2].position);
}

// Swaps across segments (no cluster holds both) are undone by the learned steady distances.
TEST(MarkerTracker, SwapsAcrossSegmentsAreUndone) {
  const Scene& s = TheScene();
  // The subject's distances as learned from the start pose, steady to 0.3 mm; the hand's to
  // the rest of the arm vary by 2 cm (the wrist turns), and say nothing.
  Eigen::MatrixXd mean(27, 27), spread = Eigen::MatrixXd::Constant(27, 27, 0.0003);
  for (int a = 0; a < 27; ++a) {
    for (int b = 0; b < 27; ++b) mean(a, b) = (s.tmpl[a] - s.tmpl[b]).norm();
  }
  for (int k : {11, 12, 13}) spread(14, k) = spread(k, 14) = 0.02;
  const AnyPoseOptions o;
  const TrackerTuning tuning;
  std::vector<TrackedMarker> markers(27);
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (int m = 0; m < 27; ++m) {
    markers[m].position = turn * s.tmpl[m] + Eigen::Vector3d(0.5, 0.2, 0);
    markers[m].state = MarkerState::kMeasured;
  }
  const std::vector<TrackedMarker> right = markers;
  const SteadyPartners steady = FindSteadyPartners(mean, spread, o.max_steady_spread_m);
  EXPECT_EQ(UndoSteadySwaps(steady, o.noise_floor_m, tuning.swap_sigmas, &markers), 0);
  std::swap(markers[12], markers[14]);  // LWRA <-> LFIN: forearm and hand
  std::swap(markers[19], markers[20]);  // LKNE <-> LANK: thigh and shank
  EXPECT_EQ(UndoSteadySwaps(steady, o.noise_floor_m, tuning.swap_sigmas, &markers), 2);
  for (int m = 0; m < 27; ++m) EXPECT_EQ(markers[m].position, right[m].position) << m;
  // A filled marker is never exchanged.
  std::swap(markers[12], markers[14]);
  markers[14].state = MarkerState::kFilled;
  EXPECT_EQ(UndoSteadySwaps(steady, o.noise_floor_m, tuning.swap_sigmas, &markers), 0);
  // Means and spreads of different sizes are refused, naming both.
  EXPECT_THROW(FindSteadyPartners(mean, Eigen::MatrixXd::Zero(3, 3), o.max_steady_spread_m),
               InputError);
}

}  // namespace
}  // namespace mocap::recon
