// The tracker's loose pairs (recon/tracker_loose_pairs.cc) on synthetic frames of the ring rig:
// a marker seen by two cameras, one image partly hidden (not round, its centre off), is placed
// by its rays and pinned by its steady partners.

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

// A wrist marker two cameras see from frame 300 on, one of its images partly hidden: not round
// and its centre off by 0.8 px in a direction of its own (plus 0.3 px noise). Its two rays alone
// put it millimetres off along their bisector; pinned by its steady partners (the forearm's
// other marker, the hand's) it keeps their distances and lands nearer the truth.
TEST(MarkerTracker, ALoosePairIsPinnedByItsSteadyPartners) {
  const Scene& s = TheScene();
  MarkerTracker tracker(s.rig, s.set, s.tmpl, TrackerOptions());
  const int loose = s.set.Find("LWRA"), partner = s.set.Find("LWRB");
  ASSERT_GE(loose, 0);
  ASSERT_GE(partner, 0);
  std::mt19937_64 rng(31);
  std::normal_distribution<double> noise(0, 0.3);
  std::uniform_real_distribution<double> angle(0, 2 * M_PI);
  // Along +Y at 0.8 m/s; camera 1's image partly hidden: less round, its centre off towards
  // the visible side.
  const std::vector<TwoViewFrame> run = TrackTwoViewMarker(
      &tracker, loose, Eigen::Vector3d(0, 0.003, 0), 500, 300, 0.02, 500,
      [&](int camera, const Eigen::Vector2d& px) {
        ImagePoint point{px, false, 1.0f};
        if (camera == 1) {
          const double a = angle(rng);
          point.pixel += 0.8 * Eigen::Vector2d(std::cos(a), std::sin(a)) + Draw2(noise, rng);
          point.roundness = 0.4f;
        }
        return point;
      });
  ASSERT_EQ(run.size(), 500u);
  double pinned_sq = 0, triangulated_sq = 0, worst_distance_error = 0;
  int measured = 0, frames = 0;
  const double partner_distance = (s.tmpl[loose] - s.tmpl[partner]).norm();
  for (size_t f = 0; f < run.size(); ++f) {
    ASSERT_TRUE(run[f].tracked.labeled) << f;
    if (!run[f].triangulated) continue;
    ++frames;
    const TrackedMarker& tm = run[f].tracked.markers[loose];
    if (tm.state != MarkerState::kMeasured) continue;
    ++measured;
    pinned_sq += (tm.position - run[f].truth).squaredNorm();
    triangulated_sq += (run[f].triangulated->position - run[f].truth).squaredNorm();
    const double distance = (tm.position - run[f].tracked.markers[partner].position).norm();
    worst_distance_error = std::max(worst_distance_error, std::abs(distance - partner_distance));
  }
  ASSERT_EQ(frames, 200);
  const double pinned = 1000 * std::sqrt(pinned_sq / std::max(1, measured));
  const double triangulated = 1000 * std::sqrt(triangulated_sq / std::max(1, measured));
  std::printf(
      "loose pair: measured %d of %d frames; RMS error %.2f mm (its two rays alone %.2f mm); "
      "worst distance to its partner off by %.2f mm\n",
      measured, frames, pinned, triangulated, 1000 * worst_distance_error);
  EXPECT_GE(measured * 100, frames * 95);
  EXPECT_LT(pinned, 0.5 * triangulated);
  // Its steady partner's distance holds within the gate (4 spreads of the 2 mm floor).
  EXPECT_LT(worst_distance_error, 0.008);
}

}  // namespace
}  // namespace mocap::recon
