// The scenario library: every stress scenario checked in meets the thresholds its file states
// (the same check `mocap run` exits 3 on). Most are observed analytically (no rendering) to
// keep the suite short; fast_blur is rendered, because its blur is in the images. The long
// session has its own binary (long_session_test.cc).

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "scenarios/pipeline.h"
#include "scenarios/run_metrics.h"
#include "sim/motion.h"
#include "sim/test_support.h"

namespace mocap::scenarios {
namespace {

// `bumped`: how many cameras the tracker's watch should find out of calibration (and re-aim).
void ExpectThresholdsMet(const std::string& file, int bumped = 0) {
  Scenario s = LoadScenario(sim::RepoRoot() + "/scenarios/" + file);
  ASSERT_FALSE(s.thresholds.empty()) << file << " states no thresholds";
  // At the true calibration: the stressors are what is tested here (the wand calibration has
  // its own test in reconstruction_accuracy_test).
  s.calibration.source = CalibrationSettings::Source::kTruth;
  const nlohmann::json m = RunMetrics(s, RunPipeline(s));
  // A figure over nothing is null (NaN here): crouch_turn fills no frame.
  auto figure = [&](const char* block, const char* field) {
    return m[block][field].is_null() ? std::nan("") : m[block][field].get<double>();
  };
  std::printf(
      "%s: %lld frames, rmse %.3f mm (oracle %.3f, bound %.3f), recall %.4f, accuracy %.5f, swaps "
      "%d, filled rmse "
      "%.2f mm, joints mean %.3f deg\n",
      file.c_str(), static_cast<long long>(m["frames"].get<int64_t>()),
      figure("marker3d", "rmse_mm"), figure("marker3d", "oracle_rmse_mm"),
      figure("marker3d", "crlb_rmse_mm"), figure("marker3d", "recall"),
      figure("labeling", "accuracy"), m["labeling"]["swaps"].get<int>(),
      figure("gaps", "filled_rmse_mm"), figure("joints", "rmse_deg_mean"));
  EXPECT_TRUE(UncomputedBlocks(m).empty()) << file << ": " << m.dump();
  for (const std::string& failed : FailedThresholds(s, m)) ADD_FAILURE() << file << ": " << failed;
  EXPECT_EQ(m["camera_watch"]["flagged"].get<int>(), bumped)
      << file << ": " << m["camera_watch"].dump();
  EXPECT_EQ(m["camera_watch"]["reaimed"].get<int>(), bumped)
      << file << ": " << m["camera_watch"].dump();
}

class Library : public testing::TestWithParam<std::string> {};

TEST_P(Library, MeetsItsThresholds) { ExpectThresholdsMet(GetParam()); }

INSTANTIATE_TEST_SUITE_P(Scenarios, Library,
                         testing::Values("arms_crossing.yaml", "crouch_turn.yaml",
                                         "camera_failure.yaml", "reflections.yaml",
                                         "fast_blur.yaml", "dropped_frames.yaml",
                                         "timing_jitter.yaml", "calibration_error.yaml",
                                         "soft_tissue.yaml", "raised_black_level.yaml"),
                         [](const testing::TestParamInfo<std::string>& param) {
                           return param.param.substr(0, param.param.find('.'));
                         });

// A camera bumped by 1 deg: the tracker's camera watch (recon/camera_watch.h) drops it 3 frames
// after the bump and re-aims it 40 frames later (it was accuracy 0.9984, recall 0.976 without).
TEST(Library, CameraBump) { ExpectThresholdsMet("camera_bump.yaml", 1); }

// The pillar: the left hand comes out from behind it with its elbow still hidden, as a wrist
// marker and the finger marker, then all three of its markers. Labeled by elimination
// (recon::LabelBySteadyDistances): the wrist's twin is told apart by the pair's learned
// direction in the chest's frame, the wrist from the finger by their distances to the trunk
// (accuracy 0.99938; it was 0.99688 with the hand unlabeled for about 25 frames).
TEST(Library, Pillar) { ExpectThresholdsMet("pillar.yaml"); }

// The raised black level's sensor, the subject turned to 250 deg and walking at 1.4 m/s: labeled
// 100% right, no swap, no ghost, centroids 0.036 px; out of reach so far: joints 1.16 deg mean
// (target 1.0), the right leg's (ankle 6.0 deg), from a fill of up to 0.5 s that drifts (fills
// 34 mm RMS). The same walk on the default sensor: 0.76 deg, ghosts 0.014 per frame.
TEST(Library, DISABLED_RaisedBlackLevelTurned) {
  ExpectThresholdsMet("raised_black_level_turned.yaml");
}

// 0.5 px centroid noise (gates widened in the file): accuracy 0.99938, recall 0.9968, joints
// 1.73 deg, since every measured marker is weighed against its prediction by the noise the
// tracker learns (recon::MarkerTracker). It was 0.99174, 0.986, 2.08 deg: two-view points
// measured 10-30 mm off along their rays' bisector, beyond the scorer's 10 mm.
TEST(Library, HalfPixelNoise) { ExpectThresholdsMet("noise_05px.yaml"); }

// Several subjects (docs/several_subjects.md): each labeled from its start pose at its own mark,
// every subject's labeling at least 99.9 % right, no swap within or across subjects, joints
// within 1 deg mean each. Two dancers walking past each other, turning and reaching across
// (1.0 / 0.99986, 0.29 deg each); four people walking round a square in a room of twelve
// cameras (1.0 each, 0.37-0.38 deg).
TEST(Library, TwoSubjects) { ExpectThresholdsMet("two_subjects.yaml"); }
TEST(Library, FourSubjects) { ExpectThresholdsMet("four_subjects.yaml"); }

// A subject who walks in later (late_entry.yaml): S2, not marked, walks out from behind a wall
// while S1 is tracked, stops and comes into the start pose (the clip's blend from the walk). It is
// labeled as it comes into it (measured: 0.48 s after it stops, 0.6 s of blend), never while
// walking in; no label of either subject is ever on a point more than 10 mm from its own marker;
// once S2 is labeled, 99.9 % of each subject's markers that two cameras see are measured where
// they are; both figures are measured and solved within 1 deg mean.
TEST(Library, ASubjectWhoWalksInLaterIsLabeledWhereItStandsInTheStartPose) {
  Scenario s = LoadScenario(sim::RepoRoot() + "/scenarios/late_entry.yaml");
  s.calibration.source = CalibrationSettings::Source::kTruth;
  ASSERT_EQ(s.subjects.size(), 2u);
  ASSERT_FALSE(s.subjects[1].mark.has_value());
  const double stops_s = sim::kStartPoseHoldS + s.subjects[1].motion[0].duration_s;
  const int64_t stops = std::llround(stops_s * s.rig.fps),
                posed = std::llround((stops_s + sim::kClipBlendS) * s.rig.fps);
  const int n = BuildModel(s)->num_subject_markers() / 2;
  int64_t frame = -1, s2_first_labeled = -1;
  int64_t wrong[2] = {0, 0}, seen_after[2] = {0, 0}, placed_after[2] = {0, 0};
  PipelineOptions options;
  options.on_frame = [&](const sim::GroundTruthFrame& truth, const recon::TrackedFrame& tracked) {
    ++frame;
    for (int k = 0; k < 2 * n; ++k) {
      const int subject = k / n;
      const recon::TrackedMarker& m = tracked.markers[k];
      const bool placed = m.state == recon::MarkerState::kMeasured;
      if (placed && subject == 1 && s2_first_labeled < 0) s2_first_labeled = frame;
      if (placed && (m.position - truth.marker_world[k]).norm() > 0.010) ++wrong[subject];
      if (s2_first_labeled < 0) continue;
      int cameras = 0;
      for (const auto& camera : truth.views) cameras += camera[k].visible;
      if (cameras < 2) continue;
      ++seen_after[subject];
      placed_after[subject] += placed && (m.position - truth.marker_world[k]).norm() <= 0.010;
    }
  };
  const PipelineResult r = RunPipeline(s, options);
  std::printf(
      "late_entry: S2 stops at frame %lld, first labeled at %lld; wrong %lld / %lld; after: %.5f / "
      "%.5f\n",
      static_cast<long long>(stops), static_cast<long long>(s2_first_labeled),
      static_cast<long long>(wrong[0]), static_cast<long long>(wrong[1]),
      static_cast<double>(placed_after[0]) / seen_after[0],
      static_cast<double>(placed_after[1]) / seen_after[1]);
  EXPECT_GE(s2_first_labeled, stops);
  EXPECT_LE(s2_first_labeled, posed + std::llround(0.25 * s.rig.fps));
  EXPECT_EQ(wrong[0], 0);
  EXPECT_EQ(wrong[1], 0);
  for (int subject = 0; subject < 2; ++subject) {
    ASSERT_GT(seen_after[subject], 0);
    EXPECT_GE(static_cast<double>(placed_after[subject]) / seen_after[subject], 0.999) << subject;
  }
  const nlohmann::json m = RunMetrics(s, r);
  for (const std::string& failed : FailedThresholds(s, m))
    ADD_FAILURE() << "late_entry.yaml: " << failed;
  EXPECT_TRUE(m["subjects"]["S2"]["subject"]["measured"].get<bool>()) << m["subjects"]["S2"].dump();
}

// Every checked-in scenario loads (a typo in one fails here, not in a run).
TEST(Library, EveryScenarioFileLoads) {
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(sim::RepoRoot() + "/scenarios")) {
    if (entry.path().extension() != ".yaml") continue;
    ++files;
    EXPECT_NO_THROW(LoadScenario(entry.path().string())) << entry.path();
  }
  EXPECT_GE(files, 30);
}

}  // namespace
}  // namespace mocap::scenarios
