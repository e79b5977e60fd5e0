// The tracker on synthetic frames of the ring rig: labeling, following, fills, two-view
// points, re-acquisition after a blackout, swaps undone, bad input.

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

// Each image point's light: a whole marker's at its distance (ImageMagnification), times `share`
// for the images of `dim` (set where a marker's images are dimmer: partly hidden).
void GiveLight(const Rig& rig, const std::vector<Eigen::Vector3d>& markers, ObservationFrame* obs,
               const std::vector<std::pair<int, int>>& dim = {}, double share = 1) {
  for (size_t c = 0; c < obs->cameras.size(); ++c) {
    for (ImagePoint& p : obs->cameras[c]) {
      int nearest = -1;
      double best = 1e9;
      for (size_t m = 0; m < markers.size(); ++m) {
        const auto px = rig.cameras[c].Project(markers[m]);
        if (px && (*px - p.pixel).norm() < best) {
          best = (*px - p.pixel).norm();
          nearest = static_cast<int>(m);
        }
      }
      const bool is_dim = std::count(dim.begin(), dim.end(), std::make_pair(static_cast<int>(c), nearest)) > 0;
      p.intensity = static_cast<float>(1e-3 * ImageMagnification(rig.cameras[c], markers[nearest]) * (is_dim ? share : 1));
    }
  }
}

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
      EXPECT_EQ(std::count(seen.begin(), seen.end(), f % cams), 0) << f << ": the dim image was used";
    }
  }
}

// A disk a little hidden stays round and bright, yet its centre is off by a tenth of a pixel or
// more. Once the tracker has learned the images' noise (0.02 px here), such a view among four
// or more is dropped, though it is within the fixed 0.3 px outlier gate.
TEST(MarkerTracker, AViewOffByManyTimesTheLearnedNoiseIsDroppedAmongFour) {
  const Scene& s = TheScene();
  MarkerTracker tracker(s.rig, s.set, s.tmpl, TrackerOptions{});
  std::mt19937_64 rng(17);
  const int marker = static_cast<int>(rng() % s.set.size());
  for (int f = 0; f < 260; ++f) {
    std::vector<Eigen::Vector3d> pos;
    for (const auto& t : s.tmpl) pos.push_back(t + Eigen::Vector3d(0.002 * f, 0.001 * f, 0));
    ObservationFrame obs = Observe(s.rig, pos, 0, 900 + f);
    obs.frame_id = f;
    GiveLight(s.rig, pos, &obs);
    // From frame 200 on, the marker's image in the first camera seeing it is 0.25 px off.
    int shifted = -1;
    if (f >= 200) {
      for (size_t c = 0; c < obs.cameras.size() && shifted < 0; ++c) {
        const auto px = s.rig.cameras[c].Project(pos[marker]);
        for (ImagePoint& p : obs.cameras[c]) {
          if (px && (p.pixel - *px).norm() < 0.1) {
            p.pixel += Eigen::Vector2d(0.25, 0);
            shifted = static_cast<int>(c);
            break;
          }
        }
      }
      ASSERT_GE(shifted, 0);
    }
    const TrackedFrame out = tracker.Track(obs);
    ASSERT_TRUE(out.labeled) << f;
    const TrackedMarker& tm = out.markers[marker];
    ASSERT_EQ(tm.state, MarkerState::kMeasured) << f;
    if (shifted < 0) continue;
    ASSERT_GE(tm.cameras.size(), 3u) << f;
    if (tm.cameras.size() + 1 < 4) continue;  // seen by three: two could not tell which is off
    EXPECT_EQ(std::count(tm.cameras.begin(), tm.cameras.end(), shifted), 0) << f << ": the off view was used (" << tm.cameras.size() << " views, residual " << tm.residual_px << " px)";
    EXPECT_LT((tm.position - pos[marker]).norm(), 0.0005) << f;
  }
}

// A marker partly hidden in one camera when the labels are taken (its image there less round,
// its centre 0.6 px off) is measured from its whole views from the first frame, as it is when
// followed, not from every view that found its point.
TEST(MarkerTracker, AMarkerPartlyHiddenInOneCameraAtTheStartIsMeasuredFromItsWholeViews) {
  const Scene& s = TheScene();
  std::mt19937_64 rng(23);
  for (int draw = 0; draw < 6; ++draw) {
    MarkerTracker tracker(s.rig, s.set, s.tmpl, TrackerOptions{});
    const int marker = static_cast<int>(rng() % s.set.size());
    ObservationFrame obs = Observe(s.rig, s.tmpl, 0, 300 + draw);
    int hidden_in = -1, views = 0;
    for (size_t c = 0; c < obs.cameras.size(); ++c) {
      const auto px = s.rig.cameras[c].Project(s.tmpl[marker]);
      for (ImagePoint& p : obs.cameras[c]) {
        if (!px || (p.pixel - *px).norm() > 0.2) continue;
        ++views;
        if (hidden_in >= 0) break;
        p.pixel += Eigen::Vector2d(0.6, 0);
        p.roundness = 0.6f;
        hidden_in = static_cast<int>(c);
        break;
      }
    }
    ASSERT_GE(views, 3) << s.set.markers[marker].name;
    const TrackedFrame out = tracker.Track(obs);
    ASSERT_TRUE(out.labeled);
    const TrackedMarker& tm = out.markers[marker];
    ASSERT_EQ(tm.state, MarkerState::kMeasured);
    EXPECT_EQ(std::count(tm.cameras.begin(), tm.cameras.end(), hidden_in), 0) << s.set.markers[marker].name;
    // The image noise alone leaves it 0.1-0.2 mm off here; the off view among all six 0.8-1.2 mm.
    EXPECT_LT((tm.position - s.tmpl[marker]).norm(), 0.0004) << s.set.markers[marker].name;
  }
}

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
    for (const auto& t : s.tmpl) pos.push_back(centre + r * (t - centre) + Eigen::Vector3d(0.001 * f, 0, 0));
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
    for (const auto& t : s.tmpl) pos.push_back(t + Eigen::Vector3d(0.01 * std::max(0, f - 262), 0, 0));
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

// A marker only two cameras see is loose along their rays' bisector: at 0.5 px noise its
// triangulation is off by millimetres there. Weighed against its prediction (by the noise the
// tracker learned from the markers more cameras see) it holds to its path.
TEST(MarkerTracker, TwoViewPointsAreHeldToTheirPrediction) {
  const Scene& s = TheScene();
  TrackerOptions o;  // the gates of the 0.5 px scenario (scenarios/noise_05px.yaml)
  o.view_outlier_px = 1.5;
  o.max_residual_px = 3.0;
  o.gate_px = 6;
  o.two_view_gate_m = 0.02;
  MarkerTracker tracker(s.rig, s.set, s.tmpl, o);
  const int lone = s.set.Find("LFHD");
  constexpr double kNoisePx = 0.5;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0, kNoisePx);
  double tracked_sq = 0, triangulated_sq = 0;  // along the bisector
  int measured = 0, frames = 0;
  for (int f = 0; f < 600; ++f) {
    // 1 m/s along +X after the start pose; from frame 300 the head marker is seen by cameras
    // 0 and 1 alone.
    std::vector<Eigen::Vector3d> pos;
    for (const auto& t : s.tmpl) pos.push_back(t + Eigen::Vector3d(0.0038 * std::max(0, f - 100), 0, 0));
    std::vector<Eigen::Vector3d> shown = pos;
    if (f >= 300) shown.erase(shown.begin() + lone);
    ObservationFrame obs = Observe(s.rig, shown, 0, 900 + f, kNoisePx);
    obs.frame_id = f;
    std::vector<RayView> views;
    if (f >= 300) {
      for (int c : {0, 1}) {
        const auto px = s.rig.cameras[c].Project(pos[lone]);
        ASSERT_TRUE(px.has_value());
        views.push_back({c, static_cast<int>(obs.cameras[c].size())});
        obs.cameras[c].push_back({*px + Draw2(noise, rng), false, 1.0f});
      }
    }
    const TrackedFrame out = tracker.Track(obs);
    ASSERT_TRUE(out.labeled) << f;
    if (f < 300) continue;
    ++frames;
    const auto plain = TriangulateViews(PreparedFrame(s.rig, obs), views);
    ASSERT_TRUE(plain.has_value());
    const TrackedMarker& tm = out.markers[lone];
    if (tm.state != MarkerState::kMeasured) continue;
    ++measured;
    EXPECT_EQ(tm.cameras.size(), 2u);
    const Eigen::Vector3d bisector = ((pos[lone] - s.rig.cameras[0].CenterInWorld()).normalized() +
                                      (pos[lone] - s.rig.cameras[1].CenterInWorld()).normalized())
                                         .normalized();
    tracked_sq += std::pow((tm.position - pos[lone]).dot(bisector), 2);
    triangulated_sq += std::pow((plain->position - pos[lone]).dot(bisector), 2);
  }
  const double tracked = 1000 * std::sqrt(tracked_sq / measured), triangulated = 1000 * std::sqrt(triangulated_sq / measured);
  std::printf("two views: measured %d of %d frames; RMS error along the bisector %.2f mm (triangulated alone %.2f mm)\n",
              measured, frames, tracked, triangulated);
  EXPECT_GE(measured * 100, frames * 95);
  // Measured: 2.27 mm against 3.43 (the marker's velocity comes from its own loose points).
  EXPECT_LT(tracked, 0.75 * triangulated);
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
    const Eigen::Matrix3d down = Eigen::AngleAxisd(left ? -1.4 : 1.4, Eigen::Vector3d::UnitX()).toRotationMatrix();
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
    for (const auto& t : figure) pos.push_back(t + Eigen::Vector3d(0.002 * std::min(f, kDarkFrom) + (f >= kDarkTo ? 0.5 : 0), 0, 0));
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
  std::printf("the two-camera marker measured in %d of %d frames after the blackout\n", lone_measured, kEnd - kDarkTo);
  EXPECT_GE(lone_measured, 90);
}

TEST(MarkerTracker, SwapsInsideARigidClusterAreUndone) {
  const Scene& s = TheScene();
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
  EXPECT_EQ(UndoClusterSwaps(clusters, reference, &markers), 0);
  std::swap(markers[1], markers[2]);   // RASI <-> LPSI
  std::swap(markers[8], markers[10]);  // LFHD <-> BHD
  EXPECT_EQ(UndoClusterSwaps(clusters, reference, &markers), 2);
  for (int m = 0; m < 27; ++m) EXPECT_EQ(markers[m].position, right[m].position) << m;
  // With a member hidden the rest still decide; a filled marker is never exchanged.
  std::swap(markers[1], markers[2]);
  markers[0].state = MarkerState::kFilled;
  EXPECT_EQ(UndoClusterSwaps(clusters, reference, &markers), 1);
  EXPECT_EQ(markers[1].position, right[1].position);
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
  std::vector<TrackedMarker> markers(27);
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (int m = 0; m < 27; ++m) {
    markers[m].position = turn * s.tmpl[m] + Eigen::Vector3d(0.5, 0.2, 0);
    markers[m].state = MarkerState::kMeasured;
  }
  const std::vector<TrackedMarker> right = markers;
  const SteadyPartners steady = FindSteadyPartners(mean, spread, o.max_steady_spread_m);
  EXPECT_EQ(UndoSteadySwaps(steady, o.noise_floor_m, &markers), 0);
  std::swap(markers[12], markers[14]);  // LWRA <-> LFIN: forearm and hand
  std::swap(markers[19], markers[20]);  // LKNE <-> LANK: thigh and shank
  EXPECT_EQ(UndoSteadySwaps(steady, o.noise_floor_m, &markers), 2);
  for (int m = 0; m < 27; ++m) EXPECT_EQ(markers[m].position, right[m].position) << m;
  // A filled marker is never exchanged.
  std::swap(markers[12], markers[14]);
  markers[14].state = MarkerState::kFilled;
  EXPECT_EQ(UndoSteadySwaps(steady, o.noise_floor_m, &markers), 0);
  // Means and spreads of different sizes are refused, naming both.
  EXPECT_THROW(FindSteadyPartners(mean, Eigen::MatrixXd::Zero(3, 3), o.max_steady_spread_m), InputError);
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
