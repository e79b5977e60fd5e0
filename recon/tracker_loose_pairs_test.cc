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
  double pinned_sq = 0, triangulated_sq = 0, worst_distance_error = 0;
  int measured = 0, frames = 0;
  const double partner_distance = (s.tmpl[loose] - s.tmpl[partner]).norm();
  for (int f = 0; f < 500; ++f) {
    std::vector<Eigen::Vector3d> pos;
    for (const auto& t : s.tmpl)
      pos.push_back(t + Eigen::Vector3d(0, 0.003 * std::max(0, f - 100), 0));
    std::vector<Eigen::Vector3d> shown = pos;
    if (f >= 300) shown.erase(shown.begin() + loose);
    ObservationFrame obs = Observe(s.rig, shown, 0, 500 + f, 0.02);
    obs.frame_id = f;
    std::vector<RayView> views;
    if (f >= 300) {
      for (int c : {0, 1}) {
        auto px = s.rig.cameras[c].Project(pos[loose]);
        ASSERT_TRUE(px.has_value());
        ImagePoint point{*px, false, 1.0f};
        if (c == 1) {  // partly hidden: less round, its centre off towards the visible side
          const double a = angle(rng);
          point.pixel += 0.8 * Eigen::Vector2d(std::cos(a), std::sin(a)) + Draw2(noise, rng);
          point.roundness = 0.4f;
        }
        views.push_back({c, static_cast<int>(obs.cameras[c].size())});
        obs.cameras[c].push_back(point);
      }
    }
    const TrackedFrame out = tracker.Track(obs);
    ASSERT_TRUE(out.labeled) << f;
    if (f < 300) continue;
    ++frames;
    const auto plain = TriangulateViews(PreparedFrame(s.rig, obs), views);
    ASSERT_TRUE(plain.has_value());
    const TrackedMarker& tm = out.markers[loose];
    if (tm.state != MarkerState::kMeasured) continue;
    ++measured;
    pinned_sq += (tm.position - pos[loose]).squaredNorm();
    triangulated_sq += (plain->position - pos[loose]).squaredNorm();
    worst_distance_error =
        std::max(worst_distance_error,
                 std::abs((tm.position - out.markers[partner].position).norm() - partner_distance));
  }
  const double pinned = 1000 * std::sqrt(pinned_sq / std::max(1, measured));
  const double triangulated = 1000 * std::sqrt(triangulated_sq / std::max(1, measured));
  std::printf(
      "loose pair: measured %d of %d frames; RMS error %.2f mm (its two rays alone %.2f mm); worst "
      "distance "
      "to its partner off by %.2f mm\n",
      measured, frames, pinned, triangulated, 1000 * worst_distance_error);
  EXPECT_GE(measured * 100, frames * 95);
  EXPECT_LT(pinned, 0.5 * triangulated);
  // Its steady partner's distance holds within the gate (4 spreads of the 2 mm floor).
  EXPECT_LT(worst_distance_error, 0.008);
}

}  // namespace
}  // namespace mocap::recon
