// The tracker's gap filling (recon/tracker_gap_filling.cc) on synthetic frames of the ring rig.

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

// A marker going behind the body from every camera at once: each camera sees a sliver, dim and
// off towards its visible side, consistently, so that its images agree on a place 8 mm off. Its
// light tells: it is filled from its partners, not measured off. Dim in one camera only, it is
// measured from the others.
TEST(MarkerTracker, AMarkerMostlyHiddenFromEveryCameraIsFilledNotMeasuredOff) {
  const Scene& s = TheScene();
  MarkerTracker tracker(s.rig, s.set, s.tmpl, TrackerOptions{});
  const int hidden = s.set.Find("LFHD"), one_dim = s.set.Find("RFHD");
  const int cams = static_cast<int>(s.rig.cameras.size());
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> u(-1, 1);
  const Eigen::Vector3d off = 0.008 * Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
  for (int f = 0; f < 300; ++f) {
    std::vector<Eigen::Vector3d> pos;
    for (const auto& t : s.tmpl) pos.push_back(t + Eigen::Vector3d(0.002 * f, 0, 0));
    const bool dark = f >= 200;
    std::vector<Eigen::Vector3d> shown = pos;
    if (dark) shown[hidden] += off;  // the visible slivers' centres agree on a place off it
    ObservationFrame obs = Observe(s.rig, shown, 0, 500 + f);
    obs.frame_id = f;
    std::vector<std::pair<int, int>> dim;
    if (dark) {
      for (int c = 0; c < cams; ++c) dim.push_back({c, hidden});
      dim.push_back({f % cams, one_dim});
    }
    GiveLight(s.rig, shown, &obs, dim, 0.3);
    const TrackedFrame out = tracker.Track(obs);
    ASSERT_TRUE(out.labeled) << f;
    for (int m = 0; m < s.set.size(); ++m) {
      const TrackedMarker& tm = out.markers[m];
      if (m == hidden && dark) {
        EXPECT_EQ(tm.state, MarkerState::kFilled) << f;
        EXPECT_LT((tm.position - pos[m]).norm(), 0.004) << f;
      } else {
        EXPECT_EQ(tm.state, MarkerState::kMeasured) << f << " " << m;
        EXPECT_LT((tm.position - pos[m]).norm(), 0.001) << f << " " << m;
      }
    }
    if (dark) {
      const auto& seen = out.markers[one_dim].cameras;
      EXPECT_EQ(std::count(seen.begin(), seen.end(), f % cams), 0)
          << f << ": the dim image was used";
    }
  }
}

// A hidden marker whose nearest donors drift away from it (radially, 40 mm) while the rest of
// the body holds still against it: the donors no longer keep the distances they kept, so no
// place answers them all, and a compromise between them is no place on the body. The fill is
// reported missing while they disagree, and comes back, right, once they agree again.
struct DriftingDonors {
  int hidden = 0;
  std::vector<int> drifting;  // the hidden marker's four nearest markers
};

DriftingDonors DrawDriftingDonors(const Scene& s, std::mt19937_64* rng) {
  DriftingDonors d;
  d.hidden = std::uniform_int_distribution<int>(0, s.set.size() - 1)(*rng);
  std::vector<int> others;
  for (int m = 0; m < s.set.size(); ++m) {
    if (m != d.hidden) others.push_back(m);
  }
  const Eigen::Vector3d at = s.tmpl[d.hidden];
  std::sort(others.begin(), others.end(),
            [&](int a, int b) { return (s.tmpl[a] - at).norm() < (s.tmpl[b] - at).norm(); });
  d.drifting.assign(others.begin(), others.begin() + 4);
  return d;
}

// The drift (m) at frame f: none before 230, out over 20 frames, held, back over 20 by 310.
double DriftAt(int f) {
  const double out = std::clamp((f - 230) / 20.0, 0.0, 1.0);
  const double back = std::clamp((f - 290) / 20.0, 0.0, 1.0);
  return 0.040 * (out - back);
}

TEST(MarkerTracker, AFillIsNotReportedWhileItsDonorsDisagreeWithTheDistancesTheyKept) {
  const Scene& s = TheScene();
  std::mt19937_64 rng(73);
  for (int draw = 0; draw < 4; ++draw) {
    const DriftingDonors d = DrawDriftingDonors(s, &rng);
    MarkerTracker tracker(s.rig, s.set, s.tmpl, TrackerOptions{});
    int refused = 0, held_frames = 0;
    for (int f = 0; f < 340; ++f) {
      std::vector<Eigen::Vector3d> pos;
      for (const auto& t : s.tmpl) pos.push_back(t + Eigen::Vector3d(0.002 * f, 0, 0));
      for (int k : d.drifting) pos[k] += DriftAt(f) * (s.tmpl[k] - s.tmpl[d.hidden]).normalized();
      const bool gap = f >= 200 && f < 330;
      std::vector<Eigen::Vector3d> shown;
      for (int m = 0; m < s.set.size(); ++m) {
        if (!(gap && m == d.hidden)) shown.push_back(pos[m]);
      }
      ObservationFrame obs = Observe(s.rig, shown, 0, 900 + f);
      obs.frame_id = f;
      GiveLight(s.rig, shown, &obs);
      const TrackedFrame out = tracker.Track(obs);
      ASSERT_TRUE(out.labeled) << f;
      const std::string at = s.set.markers[d.hidden].name + " at frame " + std::to_string(f);
      const TrackedMarker& tm = out.markers[d.hidden];
      if (!gap) continue;
      if (DriftAt(f) == 0) {  // the donors agree: a fill, right
        EXPECT_EQ(tm.state, MarkerState::kFilled) << at;
        EXPECT_LT((tm.position - pos[d.hidden]).norm(), 0.004) << at;
      } else if (DriftAt(f) == 0.040) {
        ++held_frames;
        refused += tm.state == MarkerState::kMissing;
      }
      if (tm.state == MarkerState::kFilled) {
        EXPECT_LT((tm.position - pos[d.hidden]).norm(), 0.020) << at;
      }
    }
    EXPECT_EQ(refused, held_frames)
        << s.set.markers[d.hidden].name << ": filled while its donors disagree";
  }
}

}  // namespace
}  // namespace mocap::recon
