// The tracker's re-acquisition (recon/tracker_reacquisition.cc) on synthetic frames of the ring
// rig: a marker hidden from the start taken back, a two-view marker taken back after a blackout.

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

// A marker hidden from the start (never measured, so nothing learned to fill it by) is looked
// for where the markers that stood nearest it in the start pose carry it: after the figure has
// turned a quarter turn and moved on, it is taken back within a few frames of coming into sight.
TEST(MarkerTracker, AMarkerHiddenFromTheStartIsTakenBackWhereItsStartPoseNeighboursCarryIt) {
  const Scene& s = TheScene();
  MarkerTracker tracker(s.rig, s.set, s.tmpl, TrackerOptions{});
  const int hidden = s.set.Find("LPSI");
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& t : s.tmpl) centre += t / s.tmpl.size();
  constexpr int kTurnFrames = 200, kEnd = 260;
  int first_measured = -1;
  for (int f = 0; f < kEnd; ++f) {
    const double turn = M_PI / 2 * std::min(f, kTurnFrames) / kTurnFrames;
    const Eigen::Matrix3d r = Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    std::vector<Eigen::Vector3d> pos;
    for (const auto& t : s.tmpl)
      pos.push_back(centre + r * (t - centre) + Eigen::Vector3d(0.001 * f, 0, 0));
    std::vector<Eigen::Vector3d> shown = pos;
    if (f < kTurnFrames) shown.erase(shown.begin() + hidden);
    ObservationFrame obs = Observe(s.rig, shown, 0, 900 + f);
    obs.frame_id = f;
    const TrackedFrame out = tracker.Track(obs);
    ASSERT_TRUE(out.labeled) << f;
    const TrackedMarker& tm = out.markers[hidden];
    if (f < kTurnFrames) {
      EXPECT_NE(tm.state, MarkerState::kMeasured) << f;
      continue;
    }
    if (tm.state == MarkerState::kMeasured) {
      if (first_measured < 0) first_measured = f;
      EXPECT_LT((tm.position - pos[hidden]).norm(), 0.001) << f;
    }
  }
  ASSERT_GE(first_measured, 0) << "never taken back";
  EXPECT_LE(first_measured - kTurnFrames, 5);
}

// After a blackout long enough to drop the labels (and longer than any fill lasts), the labels
// are taken again in any pose; a marker that two cameras see now, and no more, makes no new
// point (three are needed) and has no fill to be found near. It is taken from a point of its two
// images that keeps its learned distances to the measured markers.
TEST(MarkerTracker, AMarkerTwoCamerasSeeIsTakenBackAfterABlackout) {
  const Scene& s = TheScene();
  // The figure with its arms lowered 80 degrees about the shoulder markers (not the start pose,
  // which would be labeled from the template, the hidden marker's place with it).
  std::vector<Eigen::Vector3d> figure = s.tmpl;
  for (int m = 0; m < s.set.size(); ++m) {
    const std::string& body = s.set.markers[m].body;
    if (body.find("arm") == std::string::npos && body.find("hand") == std::string::npos) continue;
    const bool left = body.back() == 'l';
    const Eigen::Vector3d shoulder = s.tmpl[s.set.Find(left ? "LSHO" : "RSHO")];
    const Eigen::Matrix3d down =
        Eigen::AngleAxisd(left ? -1.4 : 1.4, Eigen::Vector3d::UnitX()).toRotationMatrix();
    figure[m] = shoulder + down * (s.tmpl[m] - shoulder);
  }
  MarkerTracker tracker(s.rig, s.set, s.tmpl, TrackerOptions{});
  tracker.StartFrom(figure);
  const int lone = s.set.Find("LFHD");
  constexpr int kDarkFrom = 300, kDarkTo = 300 + 655, kEnd = kDarkTo + 100;  // 2.5 s dark
  int lone_measured = 0;
  for (int f = 1; f < kEnd; ++f) {
    // The figure glides along +X (and on, 0.5 m further, while dark); after the blackout the
    // head marker is seen by cameras 0 and 1 alone.
    std::vector<Eigen::Vector3d> pos;
    for (const auto& t : figure)
      pos.push_back(
          t + Eigen::Vector3d(0.002 * std::min(f, kDarkFrom) + (f >= kDarkTo ? 0.5 : 0), 0, 0));
    std::vector<Eigen::Vector3d> shown = pos;
    if (f >= kDarkTo) shown.erase(shown.begin() + lone);
    if (f >= kDarkFrom && f < kDarkTo) shown.clear();
    ObservationFrame obs = Observe(s.rig, shown, 0, 3000 + f);
    obs.frame_id = f;
    if (f >= kDarkTo) {
      for (int c : {0, 1}) {
        const auto px = s.rig.cameras[c].Project(pos[lone]);
        ASSERT_TRUE(px.has_value());
        obs.cameras[c].push_back({*px, false, 1.0f});
      }
    }
    const TrackedFrame out = tracker.Track(obs);
    if (f < kDarkTo) continue;
    ASSERT_TRUE(out.labeled) << f;
    for (int m = 0; m < s.set.size(); ++m) {
      const TrackedMarker& tm = out.markers[m];
      if (tm.state == MarkerState::kMeasured) {
        EXPECT_LT((tm.position - pos[m]).norm(), 0.001) << f << " " << m;
      }
    }
    if (out.markers[lone].state == MarkerState::kMeasured) {
      ++lone_measured;
      EXPECT_EQ(out.markers[lone].cameras.size(), 2u) << f;
    }
  }
  // Back within the first frames after the labels (measured 99 of 100).
  std::printf("the two-camera marker measured in %d of %d frames after the blackout\n",
              lone_measured, kEnd - kDarkTo);
  EXPECT_GE(lone_measured, 90);
}

}  // namespace
}  // namespace mocap::recon
