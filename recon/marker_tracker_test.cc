// The tracker on synthetic frames of the ring rig: labeling from the start pose, following
// and filling, skipped frame ids, bad input. Each stage has its own tests beside its file
// (tracker_views_test.cc, tracker_gap_filling_test.cc, tracker_reacquisition_test.cc,
// tracker_loose_pairs_test.cc, tracker_swaps_test.cc).

#include "recon/marker_tracker.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <numeric>
#include <random>

#include "core/error.h"
#include "core/random_draws.h"
#include "recon/test_scene.h"

namespace mocap::recon {
namespace {

TEST(MarkerTracker, LabelsFromTheStartPoseThenFollowsAndFillsAHiddenMarker) {
  const Scene& s = TheScene();
  TrackerOptions o;
  MarkerTracker tracker(s.rig, s.set, s.tmpl, o);
  const int hidden = s.set.Find("LFHD");
  for (int f = 0; f < 300; ++f) {
    // The figure glides along +X; from frame 200 one head marker is hidden from every camera.
    std::vector<Eigen::Vector3d> pos;
    for (const auto& t : s.tmpl) pos.push_back(t + Eigen::Vector3d(0.002 * f, 0, 0));
    std::vector<Eigen::Vector3d> shown = pos;
    if (f >= 200) shown.erase(shown.begin() + hidden);
    ObservationFrame obs = Observe(s.rig, shown, 0, 100 + f);
    obs.frame_id = f;
    const TrackedFrame out = tracker.Track(obs);
    ASSERT_TRUE(out.labeled) << f;
    for (int m = 0; m < s.set.size(); ++m) {
      const TrackedMarker& tm = out.markers[m];
      if (m == hidden && f >= 200) {
        EXPECT_EQ(tm.state, MarkerState::kFilled) << f;
        EXPECT_LT((tm.position - pos[m]).norm(), 0.001) << f;
      } else {
        EXPECT_EQ(tm.state, MarkerState::kMeasured) << f << " " << m;
        EXPECT_LT((tm.position - pos[m]).norm(), 0.001) << f << " " << m;
      }
    }
    EXPECT_TRUE(out.unlabeled.empty());
  }
}

// Frame sets lost on the way (frame ids skipped) pass as time: a fast figure is followed across
// them, and a hidden marker's fill keeps up.
TEST(MarkerTracker, FollowsAcrossSkippedFrameIds) {
  const Scene& s = TheScene();
  MarkerTracker tracker(s.rig, s.set, s.tmpl, TrackerOptions{});
  const int hidden = s.set.Find("LFHD");
  int delivered = 0;
  for (int f = 0; f < 400; ++f) {
    // 2.6 m/s along +X after a second at rest; from frame 300 on, every 20th frame starts three
    // lost ones (10 mm a frame: 40 mm between two delivered frames).
    if (f >= 300 && f % 20 < 3) continue;
    std::vector<Eigen::Vector3d> pos;
    for (const auto& t : s.tmpl)
      pos.push_back(t + Eigen::Vector3d(0.01 * std::max(0, f - 262), 0, 0));
    std::vector<Eigen::Vector3d> shown = pos;
    if (f >= 330) shown.erase(shown.begin() + hidden);
    ObservationFrame obs = Observe(s.rig, shown, 0, 500 + f);
    obs.frame_id = f;
    const TrackedFrame out = tracker.Track(obs);
    ++delivered;
    ASSERT_TRUE(out.labeled) << f;
    for (int m = 0; m < s.set.size(); ++m) {
      const TrackedMarker& tm = out.markers[m];
      const bool filled = m == hidden && f >= 330;
      EXPECT_EQ(tm.state, filled ? MarkerState::kFilled : MarkerState::kMeasured) << f << " " << m;
      EXPECT_LT((tm.position - pos[m]).norm(), filled ? 0.002 : 0.001) << f << " " << m;
    }
    EXPECT_TRUE(out.unlabeled.empty()) << f;
  }
  EXPECT_EQ(delivered, 400 - 5 * 3);
}

TEST(MarkerTracker, BadInputIsAnInputError) {
  const Scene& s = TheScene();
  EXPECT_THROW(MarkerTracker(s.rig, s.set, {Eigen::Vector3d::Zero()}, {}), InputError);
  TrackerOptions bad;
  bad.gate_px = 0;
  EXPECT_THROW(MarkerTracker(s.rig, s.set, s.tmpl, bad), InputError);
  MarkerTracker t(s.rig, s.set, s.tmpl, {});
  EXPECT_THROW(t.StartFrom({Eigen::Vector3d::Zero()}), InputError);
}

}  // namespace
}  // namespace mocap::recon
