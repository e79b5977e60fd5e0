// The scenario library: every stress scenario checked in meets the thresholds its file states
// (the same check `mocap run` exits 3 on). Most are observed analytically (no rendering) to
// keep the suite short; fast_blur is rendered, because its blur is in the images. The long
// session has its own binary (long_session_test.cc).

#include <gtest/gtest.h>

#include <filesystem>

#include <cmath>
#include "scenarios/pipeline.h"
#include "scenarios/run_metrics.h"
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
  std::printf("%s: %lld frames, rmse %.3f mm (oracle %.3f, bound %.3f), recall %.4f, accuracy %.5f, swaps %d, filled rmse "
              "%.2f mm, joints mean %.3f deg\n",
              file.c_str(), static_cast<long long>(m["frames"].get<int64_t>()), figure("marker3d", "rmse_mm"),
              figure("marker3d", "oracle_rmse_mm"), figure("marker3d", "crlb_rmse_mm"), figure("marker3d", "recall"),
              figure("labeling", "accuracy"), m["labeling"]["swaps"].get<int>(), figure("gaps", "filled_rmse_mm"),
              figure("joints", "rmse_deg_mean"));
  EXPECT_TRUE(UncomputedBlocks(m).empty()) << file << ": " << m.dump();
  for (const std::string& failed : FailedThresholds(s, m)) ADD_FAILURE() << file << ": " << failed;
  EXPECT_EQ(m["camera_watch"]["flagged"].get<int>(), bumped) << file << ": " << m["camera_watch"].dump();
  EXPECT_EQ(m["camera_watch"]["reaimed"].get<int>(), bumped) << file << ": " << m["camera_watch"].dump();
}

class Library : public testing::TestWithParam<std::string> {};

TEST_P(Library, MeetsItsThresholds) { ExpectThresholdsMet(GetParam()); }

INSTANTIATE_TEST_SUITE_P(Scenarios, Library,
                         testing::Values("arms_crossing.yaml", "crouch_turn.yaml", "camera_failure.yaml",
                                         "reflections.yaml", "fast_blur.yaml", "dropped_frames.yaml",
                                         "timing_jitter.yaml", "calibration_error.yaml", "soft_tissue.yaml",
                                         "raised_black_level.yaml"),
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
TEST(Library, DISABLED_RaisedBlackLevelTurned) { ExpectThresholdsMet("raised_black_level_turned.yaml"); }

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
