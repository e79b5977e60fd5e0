// The camera watch on synthetic frames: the studio's ring rig, the start-pose markers gliding
// and turning through the volume, projected with noise by the TRUE rig while the watch (or
// the tracker) keeps the calibration it was given. A bumped camera must be flagged within a
// few frames and re-aimed to its true pose; a healthy, failed or ghost-seeing one never flagged.

#include "recon/camera_watch.h"

#include <gtest/gtest.h>

#include <random>

#include "core/error.h"
#include "core/random_draws.h"
#include "recon/marker_tracker.h"
#include "sim/humanoid_model.h"
#include "sim/studio.h"
#include "sim/test_support.h"

namespace mocap::recon {
namespace {

constexpr double kNoisePx = 0.02;  // the detector's centroid noise is 0.007 px at the default noise

struct Scene {
  Rig rig = sim::MakeRingRig({});
  MarkerSet set = MarkerSet::Load(sim::RepoRoot() + "/models/markers.yaml");
  std::vector<Eigen::Vector3d> tmpl =
      sim::StartPoseMarkerTemplate(sim::RepoRoot() + "/models", set);
};

const Scene& TheScene() {
  static const Scene scene;
  return scene;
}

// The markers at frame f: gliding along +X, swaying, turning slowly about the vertical.
std::vector<Eigen::Vector3d> MarkersAt(const Scene& s, int f) {
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(0.004 * f, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d at(-0.4 + 0.002 * f, 0.1 * std::sin(0.02 * f), 0);
  std::vector<Eigen::Vector3d> out;
  for (const Eigen::Vector3d& t : s.tmpl) out.push_back(turn * t + at);
  return out;
}

// `rig` with camera c turned by `angle_deg` about `axis` (its own frame), as the pipeline's
// camera_bumps stressor turns it: its centre stays.
Rig Bumped(const Rig& rig, int c, double angle_deg, const Eigen::Vector3d& axis) {
  Rig out = rig;
  Rigid3d& pose = out.cameras[c].cam_from_world;
  const Eigen::Vector3d centre = pose.Inverse().translation;
  pose.rotation =
      (Eigen::AngleAxisd(-angle_deg * M_PI / 180, axis.normalized()) * pose.rotation).normalized();
  pose.translation = -(pose.rotation * centre);
  return out;
}

struct Sighting {
  int dropped_camera = -1;  // sees nothing
  int ghost_camera = -1;    // sees only random spots
  double hide_share = 0;    // each marker's image is missing this often (occlusion)
  int ghosts = 0;           // random spots added in every camera
};

// Every marker projected by the true rig, with noise.
ObservationFrame Observe(const Rig& truth, const std::vector<Eigen::Vector3d>& markers,
                         const Sighting& how, std::mt19937_64* rng, int64_t frame_id) {
  std::normal_distribution<double> noise(0, kNoisePx);
  std::uniform_real_distribution<double> u(0, 1);
  ObservationFrame f;
  f.frame_id = frame_id;
  f.cameras.resize(truth.cameras.size());
  for (int c = 0; c < static_cast<int>(truth.cameras.size()); ++c) {
    const Camera& k = truth.cameras[c].intrinsics;
    if (c == how.dropped_camera) continue;
    const int ghosts = c == how.ghost_camera ? 25 : how.ghosts;
    for (int g = 0; g < ghosts; ++g)
      f.cameras[c].push_back(
          {Draw2(u, *rng).cwiseProduct(Eigen::Vector2d(k.width - 1, k.height - 1))});
    if (c == how.ghost_camera) continue;
    for (const Eigen::Vector3d& x : markers) {
      const auto px = truth.cameras[c].Project(x);
      if (!px || px->x() < 0 || px->y() < 0 || px->x() > k.width - 1 || px->y() > k.height - 1)
        continue;
      if (u(*rng) < how.hide_share) continue;
      f.cameras[c].push_back({*px + Draw2(noise, *rng)});
    }
  }
  return f;
}

// What the tracker would hand the watch: the markers (to a tenth of a millimetre), each with
// the cameras whose views it used: those with an image where the calibration in use (`believed`)
// puts the marker (a bumped camera's are off, and a camera that sees nothing has none).
std::vector<WatchedMarker> WellMeasured(const ObservationFrame& obs, const Rig& believed,
                                        const std::vector<Eigen::Vector3d>& markers,
                                        std::mt19937_64* rng) {
  std::normal_distribution<double> noise(0, 0.0001);
  std::vector<WatchedMarker> out;
  for (const Eigen::Vector3d& x : markers) {
    WatchedMarker m;
    m.position = x + Draw3(noise, *rng);
    m.residual_px = 0.05;
    for (int c = 0; c < static_cast<int>(believed.cameras.size()); ++c) {
      const auto px = believed.cameras[c].Project(x);
      if (!px) continue;
      for (const ImagePoint& p : obs.cameras[c]) {
        if ((p.pixel - *px).norm() < 0.5) {
          m.cameras.push_back(c);
          break;
        }
      }
    }
    out.push_back(std::move(m));
  }
  return out;
}

double RotationErrorDeg(const Rigid3d& a, const Rigid3d& b) {
  return a.rotation.angularDistance(b.rotation) * 180 / M_PI;
}

// Runs `frames` frames through a watch given `s.rig`, filmed by `truth` from frame `from` on
// (by `s.rig` before), and returns the watch.
CameraWatch RunWatch(const Scene& s, const Rig& truth, int from, int frames, const Sighting& how,
                     uint64_t seed) {
  CameraWatch watch(s.rig, {});
  std::mt19937_64 rng(seed);
  for (int f = 0; f < frames; ++f) {
    const Rig& filming = f >= from ? truth : s.rig;
    const std::vector<Eigen::Vector3d> x = MarkersAt(s, f);
    const ObservationFrame obs = Observe(filming, x, f >= from ? how : Sighting{}, &rng, f);
    watch.Observe(obs, WellMeasured(obs, watch.rig(), x, &rng));
  }
  return watch;
}

TEST(AlignDirections, RecoversARotationFromNoiselessDirections) {
  std::mt19937_64 rng(4);
  std::normal_distribution<double> n(0, 1);
  const Eigen::Matrix3d truth =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  std::vector<Eigen::Vector3d> from, to;
  for (int i = 0; i < 20; ++i) {
    from.push_back(Draw3(n, rng).normalized());
    to.push_back(truth * from.back());
  }
  EXPECT_LT((AlignDirections(from, to) - truth).norm(), 1e-12);
}

TEST(CameraWatch, NeverFlagsAHealthyRig) {
  const Scene& s = TheScene();
  // 2000 frames (7.6 s at 262 fps) with a fifth of every camera's images hidden and ghosts.
  Sighting how;
  how.hide_share = 0.2;
  how.ghosts = 3;
  const CameraWatch watch = RunWatch(s, s.rig, 0, 2000, how, 11);
  for (size_t c = 0; c < s.rig.cameras.size(); ++c) {
    EXPECT_EQ(watch.states()[c].times_flagged, 0) << "camera " << c;
    EXPECT_EQ(watch.states()[c].state, CameraCalibration::kInCalibration) << "camera " << c;
    EXPECT_TRUE(watch.trusted(static_cast<int>(c)));
  }
}

// A bump of `angle_deg` about camera 1's y axis (a pan) at frame 100.
void ExpectBumpFlaggedAndReaimed(double angle_deg) {
  const Scene& s = TheScene();
  const Rig truth = Bumped(s.rig, 1, angle_deg, Eigen::Vector3d::UnitY());
  Sighting how;
  how.hide_share = 0.1;
  const CameraWatch watch = RunWatch(s, truth, 100, 400, how, 12);
  const CameraWatchState& st = watch.states()[1];
  EXPECT_EQ(st.times_flagged, 1);
  // Flagged by the fourth frame bumped (the window is 4 frames: 15 ms).
  EXPECT_GE(st.flagged_frame, 100);
  EXPECT_LE(st.flagged_frame, 103);
  // A pan by +angle about y turns the camera's view to the left of its image: points move -x.
  const double expected_shift = -750 * std::tan(angle_deg * M_PI / 180);
  EXPECT_NEAR(st.flag_shift_px.x(), expected_shift, 0.15 * std::abs(expected_shift));
  EXPECT_NEAR(st.flag_shift_px.y(), 0, 0.5);
  EXPECT_EQ(st.state, CameraCalibration::kReaimed);
  EXPECT_EQ(st.times_reaimed, 1);
  EXPECT_LE(st.reaimed_frame, st.flagged_frame + 60);
  EXPECT_LT(st.reaim_rms_px, 0.1);
  EXPECT_GE(st.reaim_pairs, 300);
  const RigCamera& got = watch.rig().cameras[1];
  const RigCamera& want = truth.cameras[1];
  EXPECT_LT(RotationErrorDeg(got.cam_from_world, want.cam_from_world), 0.02) << angle_deg;
  EXPECT_LT((got.CenterInWorld() - want.CenterInWorld()).norm(), 0.002) << angle_deg;
  EXPECT_TRUE(watch.trusted(1));
  // The others never.
  for (int c : {0, 2, 3, 4, 5}) EXPECT_EQ(watch.states()[c].times_flagged, 0) << c;
}

TEST(CameraWatch, FlagsACameraTurnedOneDegreeAndReaimsIt) { ExpectBumpFlaggedAndReaimed(1.0); }
TEST(CameraWatch, FlagsACameraTurnedAThirdOfADegreeAndReaimsIt) {
  ExpectBumpFlaggedAndReaimed(0.3);
}

TEST(CameraWatch, ATiltIsFoundAsWell) {
  const Scene& s = TheScene();
  const Rig truth = Bumped(s.rig, 4, 0.7, Eigen::Vector3d(1, 0, 0.2));
  const CameraWatch watch = RunWatch(s, truth, 50, 300, {}, 13);
  const CameraWatchState& st = watch.states()[4];
  EXPECT_EQ(st.times_flagged, 1);
  EXPECT_LE(st.flagged_frame, 53);
  EXPECT_EQ(st.state, CameraCalibration::kReaimed);
  EXPECT_LT(
      RotationErrorDeg(watch.rig().cameras[4].cam_from_world, truth.cameras[4].cam_from_world),
      0.02);
}

// A camera whose points are gone or are all ghosts gives no evidence against its calibration:
// nothing is flagged.
void ExpectNoFlag(const Sighting& how, int camera, uint64_t seed) {
  const Scene& s = TheScene();
  const CameraWatch watch = RunWatch(s, s.rig, 100, 400, how, seed);
  for (size_t c = 0; c < s.rig.cameras.size(); ++c)
    EXPECT_EQ(watch.states()[c].times_flagged, 0) << c;
  EXPECT_TRUE(watch.trusted(camera));
}

TEST(CameraWatch, AFailedCameraIsNotOutOfCalibration) {
  Sighting how;
  how.dropped_camera = 2;
  ExpectNoFlag(how, 2, 14);
}

TEST(CameraWatch, ACameraSeeingOnlyGhostsIsNotOutOfCalibration) {
  Sighting how;
  how.ghost_camera = 3;
  ExpectNoFlag(how, 3, 15);
}

TEST(CameraWatch, FlaggedPointsAreDroppedAndBadOptionsRefused) {
  const Scene& s = TheScene();
  const Rig truth = Bumped(s.rig, 1, 1.0, Eigen::Vector3d::UnitY());
  CameraWatch watch(s.rig, {});
  std::mt19937_64 rng(16);
  bool seen_flagged = false;
  for (int f = 0; f < 20 && !seen_flagged; ++f) {
    const ObservationFrame obs = Observe(truth, MarkersAt(s, f), {}, &rng, f);
    watch.Observe(obs, WellMeasured(obs, watch.rig(), MarkersAt(s, f), &rng));
    if (watch.trusted(1)) continue;
    seen_flagged = true;
    EXPECT_FALSE(watch.all_trusted());
    const ObservationFrame kept = watch.TrustedPoints(obs);
    EXPECT_TRUE(kept.cameras[1].empty());
    EXPECT_FALSE(obs.cameras[1].empty());
    EXPECT_EQ(kept.cameras[0].size(), obs.cameras[0].size());
  }
  EXPECT_TRUE(seen_flagged);
  CameraWatchOptions bad;
  bad.min_shift_px = 0.5;  // inside the match gate: a healthy camera's noise would flag it
  EXPECT_THROW(CameraWatch(s.rig, bad), InputError);
}

// The tracker with the watch: camera 1 bumped 1 deg at frame 100. While it is flagged no
// marker uses it; after the re-aim it is used again, with its true pose; no label is wrong.
TEST(MarkerTrackerWithWatch, DropsABumpedCameraThenUsesItReaimed) {
  const Scene& s = TheScene();
  const Rig truth = Bumped(s.rig, 1, 1.0, Eigen::Vector3d::UnitY());
  MarkerTracker tracker(s.rig, s.set, s.tmpl, {});
  std::mt19937_64 rng(17);
  int frames_flagged = 0, used_after_reaim = 0;
  for (int f = 0; f < 400; ++f) {
    const std::vector<Eigen::Vector3d> x = MarkersAt(s, f);
    const TrackedFrame out = tracker.Track(Observe(f >= 100 ? truth : s.rig, x, {}, &rng, f));
    ASSERT_TRUE(out.labeled) << f;
    const CameraWatchState& st = tracker.camera_states()[1];
    bool uses_1 = false;
    for (int m = 0; m < s.set.size(); ++m) {
      const TrackedMarker& tm = out.markers[m];
      ASSERT_EQ(tm.state, MarkerState::kMeasured) << f << " " << m;
      EXPECT_LT((tm.position - x[m]).norm(), 0.001) << f << " " << m;
      uses_1 = uses_1 || std::count(tm.cameras.begin(), tm.cameras.end(), 1) > 0;
    }
    EXPECT_TRUE(out.unlabeled.empty()) << f;
    if (st.state == CameraCalibration::kOutOfCalibration) {
      ++frames_flagged;
      EXPECT_FALSE(uses_1) << f;
    }
    if (st.state == CameraCalibration::kReaimed && f > st.reaimed_frame) used_after_reaim += uses_1;
  }
  const CameraWatchState& st = tracker.camera_states()[1];
  EXPECT_LE(st.flagged_frame, 103);
  EXPECT_EQ(st.times_flagged, 1);
  EXPECT_EQ(st.state, CameraCalibration::kReaimed);
  EXPECT_GT(frames_flagged, 0);
  EXPECT_EQ(used_after_reaim, 399 - st.reaimed_frame);
  EXPECT_LT(
      RotationErrorDeg(tracker.rig().cameras[1].cam_from_world, truth.cameras[1].cam_from_world),
      0.02);
  // With the watch off there is no state to report.
  TrackerOptions off;
  off.watch_cameras = false;
  EXPECT_TRUE(MarkerTracker(s.rig, s.set, s.tmpl, off).camera_states().empty());
}

}  // namespace
}  // namespace mocap::recon
