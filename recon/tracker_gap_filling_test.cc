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

}  // namespace
}  // namespace mocap::recon
