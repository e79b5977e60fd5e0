// The tracker's view measurement (recon/tracker_views.cc) on synthetic frames of the ring rig:
// a view off by many sigmas dropped (the one that pulls the point, not the one it pushes off),
// an image too bright for one marker left out, a partly hidden view left out at the start and
// even when far off, two-view points weighed against their prediction.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>

#include "core/error.h"
#include "core/random_draws.h"
#include "recon/marker_tracker.h"
#include "recon/test_scene.h"

namespace mocap::recon {
namespace {

// The start pose moving 2 mm and 1 mm a frame: the scene's markers at frame f.
std::vector<Eigen::Vector3d> MovingStartPose(const Scene& s, int f) {
  std::vector<Eigen::Vector3d> pos;
  for (const auto& t : s.tmpl) pos.push_back(t + Eigen::Vector3d(0.002 * f, 0.001 * f, 0));
  return pos;
}

// The image point of a marker at x in camera c (nearest its exact pixel, within 0.2 px), or
// null.
ImagePoint* ImageOf(const Rig& rig, ObservationFrame* obs, size_t c, const Eigen::Vector3d& x) {
  const auto px = rig.cameras[c].Project(x);
  if (!px) return nullptr;
  for (ImagePoint& p : obs->cameras[c]) {
    if ((p.pixel - *px).norm() < 0.2) return &p;
  }
  return nullptr;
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
    EXPECT_EQ(std::count(tm.cameras.begin(), tm.cameras.end(), shifted), 0)
        << f << ": the off view was used (" << tm.cameras.size() << " views, residual "
        << tm.residual_px << " px)";
    EXPECT_LT((tm.position - pos[marker]).norm(), 0.0005) << f;
  }
}

// A view off by a fraction of a pixel pulls the point its way, the more the more it pins the
// point (a camera with a long lens), so that among four or five views another one can be the
// worst at the point they make: the one dropped is the one farthest from the point the others
// make without it. The ring with its first camera's focal length tripled; random markers in its
// view, offsets of 0.45-0.9 of its pixels in any direction (frames where the point's move takes the
// offset in, and nothing is dropped, are not judged).
TEST(MarkerTracker, TheViewThatPullsThePointIsTheOneDropped) {
  const Scene& s = TheScene();
  Rig rig = s.rig;
  rig.cameras[0].intrinsics.params[0] *= 3;
  rig.cameras[0].intrinsics.params[1] *= 3;
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> u(0, 1);
  int checked = 0, used = 0;
  for (int draw = 0; draw < 4; ++draw) {
    MarkerTracker tracker(rig, s.set, s.tmpl, TrackerOptions{});
    int marker = -1;
    while (marker < 0) {
      const int m = static_cast<int>(rng() % s.set.size());
      ObservationFrame probe = Observe(rig, {s.tmpl[m]}, 0, 1, 0);
      if (!probe.cameras[0].empty()) marker = m;
    }
    // In camera 0's pixels, a third of the others' (0.15-0.3 px of theirs).
    const double angle = 2 * M_PI * u(rng), offset = 3 * (0.15 + 0.15 * u(rng));
    const size_t keep = 4 + rng() % 2;  // the marker's views: four or five, camera 0's first
    for (int f = 0; f < 260; ++f) {
      const std::vector<Eigen::Vector3d> pos = MovingStartPose(s, f);
      ObservationFrame obs = Observe(rig, pos, 0, 4000 + 1000 * draw + f);
      obs.frame_id = f;
      GiveLight(rig, pos, &obs);
      bool off = false;
      if (f >= 200) {
        size_t views = 0;
        for (size_t c = 0; c < obs.cameras.size(); ++c) {
          ImagePoint* p = ImageOf(rig, &obs, c, pos[marker]);
          if (!p) continue;
          if (++views > keep) {
            obs.cameras[c].erase(obs.cameras[c].begin() + (p - obs.cameras[c].data()));
          } else if (c == 0) {
            p->pixel += offset * Eigen::Vector2d(std::cos(angle), std::sin(angle));
            off = true;
          }
        }
        ASSERT_TRUE(off) << "the marker left camera 0's view at frame " << f;
        ASSERT_GE(views, keep);
      }
      const TrackedFrame out = tracker.Track(obs);
      ASSERT_TRUE(out.labeled) << f;
      const TrackedMarker& tm = out.markers[marker];
      ASSERT_EQ(tm.state, MarkerState::kMeasured) << f;
      if (!off || tm.cameras.size() == keep) continue;
      ++checked;
      used += std::count(tm.cameras.begin(), tm.cameras.end(), 0) > 0;
    }
  }
  EXPECT_GE(checked, 100);
  // Measured: 1 of 210 (the point of every view but the worst agreeing better with itself, in
  // pixels, than that of every view but the off one); the worst-view rule used it in all 193.
  EXPECT_LE(used * 100, checked) << "the off view used in " << used << " of " << checked
                                 << " frames";
}

// An image with half as much light again as a whole marker's is two markers' touching, its
// centre between them, however round: of a marker's three views it is the one left out.
TEST(MarkerTracker, AnImageTooBrightForOneMarkerIsNotWhole) {
  const Scene& s = TheScene();
  std::mt19937_64 rng(37);
  std::uniform_real_distribution<double> u(0, 1);
  int checked = 0, used = 0;
  for (int draw = 0; draw < 3; ++draw) {
    MarkerTracker tracker(s.rig, s.set, s.tmpl, TrackerOptions{});
    const int marker = static_cast<int>(rng() % s.set.size());
    const double angle = 2 * M_PI * u(rng), offset = 0.1 + 0.15 * u(rng);
    for (int f = 0; f < 240; ++f) {
      const std::vector<Eigen::Vector3d> pos = MovingStartPose(s, f);
      ObservationFrame obs = Observe(s.rig, pos, 0, 9000 + 1000 * draw + f);
      obs.frame_id = f;
      GiveLight(s.rig, pos, &obs);
      int bright_camera = -1;
      if (f >= 200) {
        size_t views = 0;
        for (size_t c = 0; c < obs.cameras.size(); ++c) {
          ImagePoint* p = ImageOf(s.rig, &obs, c, pos[marker]);
          if (!p) continue;
          if (++views > 3) {
            obs.cameras[c].erase(obs.cameras[c].begin() + (p - obs.cameras[c].data()));
          } else if (bright_camera < 0) {
            p->pixel += offset * Eigen::Vector2d(std::cos(angle), std::sin(angle));
            p->intensity *= 1.5f;
            bright_camera = static_cast<int>(c);
          }
        }
      }
      const TrackedFrame out = tracker.Track(obs);
      ASSERT_TRUE(out.labeled) << f;
      const TrackedMarker& tm = out.markers[marker];
      if (bright_camera < 0 || tm.state != MarkerState::kMeasured) continue;
      ++checked;
      used += std::count(tm.cameras.begin(), tm.cameras.end(), bright_camera) > 0;
    }
  }
  EXPECT_GE(checked, 100);
  EXPECT_EQ(used, 0) << "the bright view used in " << used << " of " << checked << " frames";
}

// A marker partly hidden in one camera when the labels are taken (its image there less round,
// its centre 0.6-2.5 px off in any direction: past the 1.5 px a whole view may be off, within
// what a partly hidden one may be) is measured from its whole views from the first frame, as
// it is when followed, not from every view that found its point.
TEST(MarkerTracker, AMarkerPartlyHiddenInOneCameraAtTheStartIsMeasuredFromItsWholeViews) {
  const Scene& s = TheScene();
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(0, 1);
  for (int draw = 0; draw < 8; ++draw) {
    MarkerTracker tracker(s.rig, s.set, s.tmpl, TrackerOptions{});
    const int marker = static_cast<int>(rng() % s.set.size());
    const double angle = 2 * M_PI * u(rng), offset = 0.6 + 1.9 * u(rng);
    ObservationFrame obs = Observe(s.rig, s.tmpl, 0, 300 + draw);
    int hidden_in = -1, views = 0;
    for (size_t c = 0; c < obs.cameras.size(); ++c) {
      const auto px = s.rig.cameras[c].Project(s.tmpl[marker]);
      for (ImagePoint& p : obs.cameras[c]) {
        if (!px || (p.pixel - *px).norm() > 0.2) continue;
        ++views;
        if (hidden_in >= 0) break;
        p.pixel += offset * Eigen::Vector2d(std::cos(angle), std::sin(angle));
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
    EXPECT_EQ(std::count(tm.cameras.begin(), tm.cameras.end(), hidden_in), 0)
        << s.set.markers[marker].name << ", off by " << offset << " px";
    // The image noise alone leaves it 0.1-0.2 mm off here; the off view among all of them 0.8-3 mm.
    EXPECT_LT((tm.position - s.tmpl[marker]).norm(), 0.0004)
        << s.set.markers[marker].name << ", off by " << offset << " px";
  }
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
  // 1 m/s along +X after the start pose; from frame 300 the head marker is seen by cameras 0
  // and 1 alone.
  const std::vector<TwoViewFrame> run =
      TrackTwoViewMarker(&tracker, lone, Eigen::Vector3d(0.0038, 0, 0), 600, 300, kNoisePx, 900,
                         [&](int, const Eigen::Vector2d& px) {
                           return ImagePoint{px + Draw2(noise, rng), false, 1.0f};
                         });
  ASSERT_EQ(run.size(), 600u);
  double tracked_sq = 0, triangulated_sq = 0;  // along the bisector
  int measured = 0, frames = 0;
  for (size_t f = 0; f < run.size(); ++f) {
    ASSERT_TRUE(run[f].tracked.labeled) << f;
    if (!run[f].triangulated) continue;
    ++frames;
    const TrackedMarker& tm = run[f].tracked.markers[lone];
    if (tm.state != MarkerState::kMeasured) continue;
    ++measured;
    EXPECT_EQ(tm.cameras.size(), 2u);
    const Eigen::Vector3d& truth = run[f].truth;
    const Eigen::Vector3d bisector = ((truth - s.rig.cameras[0].CenterInWorld()).normalized() +
                                      (truth - s.rig.cameras[1].CenterInWorld()).normalized())
                                         .normalized();
    tracked_sq += std::pow((tm.position - truth).dot(bisector), 2);
    triangulated_sq += std::pow((run[f].triangulated->position - truth).dot(bisector), 2);
  }
  ASSERT_EQ(frames, 300);
  const double tracked = 1000 * std::sqrt(tracked_sq / measured),
               triangulated = 1000 * std::sqrt(triangulated_sq / measured);
  std::printf(
      "two views: measured %d of %d frames; RMS error along the bisector %.2f mm (triangulated "
      "alone %.2f mm)\n",
      measured, frames, tracked, triangulated);
  EXPECT_GE(measured * 100, frames * 95);
  // Measured: 2.27 mm against 3.43 (the marker's velocity comes from its own loose points).
  EXPECT_LT(tracked, 0.75 * triangulated);
}

}  // namespace
}  // namespace mocap::recon
