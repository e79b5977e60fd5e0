// Filming a scenario and its own wand session (scenarios/calibration_session.h), observed
// analytically (rendering is the render-labelled tests' part): the wand session films the tools
// alone in the scenario's studio; filming reports each frame, stops when asked and puts the
// points where the true markers image; a short wand session calibrates every camera near its
// truth; a stop while filming calibrates nothing; a camera that never sees the wand is named.

#include "scenarios/calibration_session.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/error.h"
#include "core/marker_set.h"
#include "sim/test_support.h"

namespace mocap::scenarios {
namespace {

std::string SessionModelsDir() {
  return std::filesystem::absolute(sim::RepoRoot() + "/models").lexically_normal().string();
}

// A humanoid scenario read from `rig` (a scenario's rig block) with the other keys fixed,
// observed analytically; the seed draws the cameras' deviations, the sensor's noise and the wand.
Scenario SessionScenario(const std::string& name, uint64_t seed, const std::string& rig,
                         double wand_s) {
  const std::string path =
      (std::filesystem::path(testing::TempDir()) /
       ("calibration_session_test_" + std::to_string(getpid()) + "_" + name + ".yaml"))
          .string();
  std::ofstream(path) << "name: " << name << "\nseed: " << seed << "\nrig: " << rig
                      << "\nsubject: {height_m: 1.70, models_dir: " << SessionModelsDir()
                      << ", marker_set: " << SessionModelsDir() << "/markers.yaml}"
                      << "\nmotion: [{type: walk, duration_s: 2.0, speed: 1.0}]"
                      << "\ncalibration: {lframe_s: 0.5, wand_s: " << wand_s << "}"
                      << "\nobservation: {path: analytic}\n";
  Scenario s = LoadScenario(path);
  std::filesystem::remove(path);
  return s;
}

// A scenario seed (the files take a signed 64-bit integer).
uint64_t SessionSeed(std::mt19937_64& rng) {
  return std::uniform_int_distribution<uint64_t>(1, 1000000)(rng);
}

// The paper's ring, its cameras off their nominal lens and aim as calibration.yaml's are.
const char* kSessionRing =
    "{cameras: 6, radius_m: 4.0, height_m: 3.0, focal_px: 750, width: 512, height: 512, fps: 262, "
    "k1_per_px2: 3.9e-8, focal_spread: 0.01, principal_spread_px: 3.0, k1_spread: 0.1, "
    "aim_spread_m: 0.1}";

TEST(CalibrationSession, TheWandSessionFilmsTheToolsAloneInTheScenariosStudio) {
  const Scenario base = LoadScenario(sim::RepoRoot() + "/scenarios/prop_and_drone.yaml");
  ASSERT_FALSE(base.rigid_bodies.empty());  // what the wand session must leave out
  std::mt19937_64 rng(59);
  std::uniform_real_distribution<double> share(0.01, 0.3);
  for (int trial = 0; trial < 3; ++trial) {
    Scenario s = base;
    s.seed = rng();
    s.calibration.lframe_s = std::uniform_real_distribution<double>(0.2, 1.0)(rng);
    s.calibration.wand_s = std::uniform_real_distribution<double>(1.0, 20.0)(rng);
    s.stressors.blob_dropout = share(rng);
    s.stressors.ghost_blobs = share(rng);
    s.stressors.centroid_noise_px = share(rng);
    const double blackout_start = share(rng);
    s.stressors.blackouts.push_back({blackout_start, share(rng)});
    s.stressors.camera_failures.push_back({1, {share(rng), 0}});
    s.source.ground_truth_views = false;
    s.props.push_back(
        {"pillar", "cylinder", Eigen::Vector3d(1.5, share(rng), 1), Eigen::Vector3d(0.1, 1, 0)});
    const Scenario w = WandSession(s);
    EXPECT_EQ(w.name, s.name + "_wand");
    EXPECT_EQ(w.subject, sim::Subject::kCalibrationTools);
    EXPECT_EQ(w.marker_set, s.models_dir + "/calibration_tools.yaml");
    EXPECT_EQ(w.subjects.size(), 1u);
    EXPECT_EQ(w.calibration_session.lframe_s, s.calibration.lframe_s);
    EXPECT_EQ(w.calibration_session.wand_s, s.calibration.wand_s);
    EXPECT_EQ(w.calibration_session.seed, s.seed);
    // The stressors are the capture's, not the wand session's.
    EXPECT_EQ(w.stressors.blob_dropout, 0);
    EXPECT_EQ(w.stressors.ghost_blobs, 0);
    EXPECT_EQ(w.stressors.centroid_noise_px, 0);
    EXPECT_TRUE(w.stressors.blackouts.empty());
    EXPECT_TRUE(w.stressors.camera_failures.empty());
    EXPECT_TRUE(w.rigid_bodies.empty());
    EXPECT_TRUE(w.source.twin.rigid_body_paths.empty());
    EXPECT_EQ(w.source.twin.mode, sim::SimMode::kKinematic);
    EXPECT_TRUE(w.source.ground_truth_views);  // the detector's error is scored against them
    // The studio, the sensor, the observation path and the seed stay the scenario's.
    EXPECT_EQ(w.seed, s.seed);
    EXPECT_EQ(w.observation.path, s.observation.path);
    EXPECT_EQ(w.source.image.read_noise_dn, s.source.image.read_noise_dn);
    EXPECT_EQ(w.source.image.psf_sigma_px, s.source.image.psf_sigma_px);
    ASSERT_EQ(w.props.size(), s.props.size());
    EXPECT_EQ(w.props.back().position, s.props.back().position);
    const recon::Rig truth = MakeTrueRig(s), wand_truth = MakeTrueRig(w);
    ASSERT_EQ(wand_truth.cameras.size(), truth.cameras.size());
    for (size_t c = 0; c < truth.cameras.size(); ++c) {
      EXPECT_TRUE(wand_truth.cameras[c].cam_from_world.translation.isApprox(
          truth.cameras[c].cam_from_world.translation))
          << "camera " << c;
    }
  }
  // The model it films holds the tools' markers and no one else's.
  const Scenario w = WandSession(base);
  EXPECT_EQ(BuildModel(w)->markers().size(), MarkerSet::Load(w.marker_set).size());
}

TEST(CalibrationSession, FilmingReportsEveryFrameAndPutsThePointsOnTheTrueImages) {
  std::mt19937_64 rng(61);
  const Scenario s = SessionScenario("film", SessionSeed(rng), kSessionRing, 2.0);
  const auto model = BuildModel(s);
  const recon::Rig rig = MakeTrueRig(s);
  const int64_t max_frames = std::uniform_int_distribution<int64_t>(5, 60)(rng);
  int64_t calls = 0;
  bool in_order = true;
  const FilmedSession filmed =
      FilmAndDetect(s, *model, rig, max_frames, nullptr, [&](int64_t done, int64_t total) {
        in_order = in_order && done == calls + 1 && total == max_frames;
        ++calls;
      });
  EXPECT_TRUE(in_order);
  EXPECT_EQ(calls, max_frames);
  ASSERT_EQ(static_cast<int64_t>(filmed.frames.size()), max_frames);
  for (size_t k = 0; k < filmed.frames.size(); ++k) {
    EXPECT_EQ(filmed.frames[k].cameras.size(), rig.cameras.size());
    if (k > 0) {
      EXPECT_EQ(filmed.frames[k].frame_id, filmed.frames[k - 1].frame_id + 1);
    }
  }
  // Measured at all (whole markers were matched), and small: the points are where the true
  // markers image, camera by camera.
  EXPECT_GT(filmed.detector_rms_px, 0);
  EXPECT_LT(filmed.detector_rms_px, 0.1);
  // Observed, not detected: no camera's detector chose thresholds.
  ASSERT_EQ(filmed.detection.size(), rig.cameras.size());
  for (const auto& d : filmed.detection) EXPECT_FALSE(d.has_value());
}

TEST(CalibrationSession, FilmingStopsAfterTheFrameTheStopCameIn) {
  std::mt19937_64 rng(67);
  const Scenario s = SessionScenario("film_stop", SessionSeed(rng), kSessionRing, 2.0);
  const auto model = BuildModel(s);
  const int64_t stop_at = std::uniform_int_distribution<int64_t>(1, 40)(rng);
  std::atomic<bool> stop{false};
  const FilmedSession filmed =
      FilmAndDetect(s, *model, MakeTrueRig(s), 0, &stop, [&](int64_t done, int64_t) {
        if (done == stop_at) stop = true;
      });
  EXPECT_EQ(static_cast<int64_t>(filmed.frames.size()), stop_at);
}

TEST(CalibrationSession, AShortWandSessionCalibratesEveryCameraNearItsTruth) {
  std::mt19937_64 rng(71);
  const Scenario s = SessionScenario("wand", SessionSeed(rng), kSessionRing, 2.0);
  int64_t calls = 0, total = 0;
  const RigCalibration r = CalibrateFromWandSession(s, nullptr, [&](int64_t done, int64_t all) {
    EXPECT_EQ(done, calls + 1);
    ++calls;
    total = all;
  });
  EXPECT_FALSE(r.interrupted);
  EXPECT_EQ(r.frames, total);
  EXPECT_EQ(calls, total);
  // The L-frame phase, the gap, the wand's: the whole session at the rig's rate.
  EXPECT_GE(r.frames,
            static_cast<int64_t>((s.calibration.lframe_s + s.calibration.wand_s) * s.rig.fps));
  EXPECT_EQ(r.result.world_frame, "lframe");
  EXPECT_EQ(r.result.world_problem, "");
  EXPECT_GT(r.detector_rms_px, 0);
  const recon::Rig truth = MakeTrueRig(s);
  ASSERT_EQ(r.rig.cameras.size(), truth.cameras.size());
  ASSERT_EQ(r.errors.size(), truth.cameras.size());
  for (const recon::CameraError& e : r.errors) {
    EXPECT_LT(e.center_error_mm, 3.0) << e.name;
    EXPECT_LT(e.rotation_error_deg, 0.05) << e.name;
    EXPECT_LT(e.focal_error_pct, 0.2) << e.name;
  }
  // Against where it started: the nominal rig is off by the cameras' spread.
  double nominal_worst_deg = 0;
  for (const recon::CameraError& e : recon::CompareWithTruth(MakeNominalRig(s), truth))
    nominal_worst_deg = std::max(nominal_worst_deg, e.rotation_error_deg);
  EXPECT_GT(nominal_worst_deg, 0.3) << "the nominal rig was no test of the calibration";
}

TEST(CalibrationSession, AStopWhileFilmingReturnsInterruptedWithNothingCalibrated) {
  std::mt19937_64 rng(73);
  const Scenario s = SessionScenario("wand_stop", SessionSeed(rng), kSessionRing, 2.0);
  const int64_t stop_at = std::uniform_int_distribution<int64_t>(1, 60)(rng);
  std::atomic<bool> stop{false};
  const RigCalibration r = CalibrateFromWandSession(s, &stop, [&](int64_t done, int64_t) {
    if (done == stop_at) stop = true;
  });
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.frames, stop_at);
  EXPECT_TRUE(r.rig.cameras.empty());
  EXPECT_TRUE(r.result.cameras.empty());
  EXPECT_TRUE(r.errors.empty());
}

TEST(CalibrationSession, ACameraThatNeverSeesTheWandIsARuntimeFailureNamingItAndTheWayOut) {
  std::mt19937_64 rng(79);
  // Four cameras on the ring and, at a drawn place in the list, one that looks at the ceiling.
  const int blind = std::uniform_int_distribution<int>(0, 4)(rng);
  std::string rig = "{fps: 262, aim_spread_m: 0.05, camera_list: [";
  for (int k = 0, ring = 0; k < 5; ++k) {
    if (k > 0) rig += ", ";
    if (k == blind) {
      rig += "{name: blind, position_m: [0.5, 0.5, 2.9], look_at_m: [0.5, 0.5, 9], up: [0, 1, 0]}";
      continue;
    }
    const double azimuth = M_PI / 4 + ring++ * M_PI / 2;
    rig += "{name: ring" + std::to_string(k) + ", position_m: [" +
           std::to_string(4 * std::cos(azimuth)) + ", " + std::to_string(4 * std::sin(azimuth)) +
           ", 3.0], look_at_m: [0, 0, 1]}";
  }
  rig += "]}";
  const Scenario s = SessionScenario("blind", SessionSeed(rng), rig, 2.0);
  try {
    CalibrateFromWandSession(s);
    FAIL() << "a camera that never saw the wand was taken as calibrated";
  } catch (const RuntimeFailure& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(s.file + ": ", 0), 0u) << what;
    EXPECT_NE(what.find("could not calibrate blind: never sees the wand"), std::string::npos)
        << what;
    EXPECT_NE(what.find("calibration: {source: truth}"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace mocap::scenarios
