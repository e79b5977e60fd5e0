// Studios other than the paper's: the wider 5 m ring at 2.6 m (six and eight 640 x 480 cameras,
// f = 900 px), where the L-frame on the floor is seen foreshortened and some cameras see its
// long arm the other way round. Calibrated from the twin's wand session (rendered for six
// cameras, computed for eight) to the calibration targets, and the eight-camera studio tracks
// the default walk from its own wand session.

#include <gtest/gtest.h>

#include <cstdio>

#include "recon/calibration.h"
#include "scenarios/calibration_session.h"
#include "scenarios/pipeline.h"
#include "scenarios/run_metrics.h"
#include "sim/test_support.h"

namespace mocap::scenarios {
namespace {

void ExpectCalibrated(const std::string& file) {
  const Scenario s = LoadScenario(sim::RepoRoot() + "/scenarios/" + file);
  const auto model = BuildModel(s);
  const recon::Rig truth = MakeTrueRig(s);
  FilmedSession filmed = FilmAndDetect(s, *model, truth);
  recon::CalibrationInput input;
  input.initial = MakeNominalRig(s);
  input.tools = recon::CalibrationTools::FromMarkerSet(model->markers(), s.marker_set);
  input.frames = std::move(filmed.frames);
  const recon::CalibrationResult r = recon::CalibrateRig(input);
  EXPECT_EQ(r.world_frame, "lframe");
  EXPECT_EQ(r.world_problem, "");
  EXPECT_LE(r.lframe_residual_mm, 1.0);
  ASSERT_EQ(r.rig.cameras.size(), truth.cameras.size());
  std::printf("%s: L-frame residual %.3f mm, relabeled %zu cameras, left out %zu\n", file.c_str(),
              r.lframe_residual_mm, r.lframe_relabeled.size(), r.lframe_left_out.size());
  for (const recon::CameraError& e : recon::CompareWithTruth(r.rig, truth)) {
    std::printf("  %-5s centre %.3f mm  rotation %.4f deg\n", e.name.c_str(), e.center_error_mm,
                e.rotation_error_deg);
    EXPECT_LE(e.center_error_mm, 2.0) << e.name;
    EXPECT_LE(e.rotation_error_deg, 0.05) << e.name;
  }
}

TEST(Studio, SixCamerasOnAFiveMetreRingCalibrate) { ExpectCalibrated("calibration_ring5_6.yaml"); }

TEST(Studio, EightCamerasOnAFiveMetreRingCalibrate) {
  ExpectCalibrated("calibration_ring5_8.yaml");
}

// A studio run from its own wand session to its file's thresholds (calibration and tracking).
void ExpectRunMeetsItsThresholds(const std::string& file) {
  const Scenario s = LoadScenario(sim::RepoRoot() + "/scenarios/" + file);
  ASSERT_EQ(s.calibration.source, CalibrationSettings::Source::kWand);
  const nlohmann::json m = RunMetrics(s, RunPipeline(s));
  std::printf(
      "%s: centres %.3f mm, rotation %.4f deg, recall %.4f, accuracy %.5f, swaps %d, joints %.3f "
      "deg\n",
      file.c_str(), m["calibration"]["center_error_mm_max"].get<double>(),
      m["calibration"]["rotation_error_deg_max"].get<double>(),
      m["marker3d"]["recall"].get<double>(), m["labeling"]["accuracy"].get<double>(),
      m["labeling"]["swaps"].get<int>(), m["joints"]["rmse_deg_mean"].get<double>());
  EXPECT_TRUE(UncomputedBlocks(m).empty());
  ASSERT_FALSE(s.thresholds.empty());
  for (const std::string& failed : FailedThresholds(s, m)) ADD_FAILURE() << file << ": " << failed;
}

// The run calibrates from its own wand session, then tracks (it was recall 3.6%, 26 ghosts per
// frame and exit 0 before the L-frame fit was checked and mended).
TEST(Studio, EightCamerasOnAFiveMetreRingTrackFromTheirOwnWandSession) {
  ExpectRunMeetsItsThresholds("studio_ring5_8.yaml");
}

// Cameras placed one by one: corners and two walls, three heights, three lenses (two models).
TEST(Studio, CamerasInCornersAndOnWallsTrack) { ExpectRunMeetsItsThresholds("studio_walls.yaml"); }

// The twin films through a calibration file's cameras.
TEST(Studio, ARigFromItsCalibrationFileTracks) {
  ExpectRunMeetsItsThresholds("studio_from_calibration.yaml");
}

}  // namespace
}  // namespace mocap::scenarios
