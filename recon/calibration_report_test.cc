#include "recon/calibration_report.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "sim/test_support.h"

namespace mocap::recon {
namespace {

CalibrationInput ToolsInput(int frames) {
  const std::string path = sim::RepoRoot() + "/models/calibration_tools.yaml";
  CalibrationInput input;
  input.tools = CalibrationTools::FromMarkerSet(MarkerSet::Load(path), path);
  input.frames.resize(static_cast<size_t>(frames));
  return input;
}

// Drawn results: some cameras calibrated (with errors against a truth), some not; a world fitted
// to the L-frame or left in a camera's frame.
TEST(CalibrationReport, SaysWhatTheCalibrationFoundOnRandomDraws) {
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> unit(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const CalibrationInput input = ToolsInput(static_cast<int>(rng() % 500) + 1);
    CalibrationResult r;
    r.world_frame = trial % 3 == 0 ? "camera cam0" : "lframe";
    r.lframe_residual_mm = unit(rng);
    r.reprojection_rms_px = unit(rng);
    std::vector<CameraError> errors;
    const int cameras = static_cast<int>(rng() % 8) + 1;
    double worst_centre = 0, worst_focal = 0;
    for (int c = 0; c < cameras; ++c) {
      CameraCalibrationReport report;
      report.name = "cam" + std::to_string(c);
      report.calibrated = unit(rng) < 0.7;
      if (!report.calibrated) report.problem = "never sees the wand";
      r.cameras.push_back(report);
      if (!report.calibrated) continue;
      CameraError e{report.name, 5 * unit(rng), unit(rng), unit(rng), unit(rng), unit(rng)};
      worst_centre = std::max(worst_centre, e.center_error_mm);
      worst_focal = std::max(worst_focal, e.focal_error_pct);
      errors.push_back(e);
    }
    const bool truth = trial % 2 == 0;
    const nlohmann::json j =
        CalibrationReportJson({"session.yaml", truth ? 0.02 : -1, {}, truth}, input, r,
                              truth ? errors : std::vector<CameraError>{});
    EXPECT_EQ(j["input"], "session.yaml");
    EXPECT_EQ(j["frames"], input.frames.size());
    EXPECT_DOUBLE_EQ(j["wand_length_mm"]["nominal"].get<double>(),
                     1000 * input.tools.wand_length_m());
    // No L-frame fitted: no residual, not a zero one.
    if (r.world_frame == "lframe") {
      EXPECT_DOUBLE_EQ(j["lframe"]["residual_mm"].get<double>(), r.lframe_residual_mm);
    } else {
      EXPECT_TRUE(j["lframe"]["residual_mm"].is_null());
    }
    EXPECT_EQ(j.contains("detector_rms_px"), truth);
    EXPECT_FALSE(j.contains("detection"));  // none chosen here
    ASSERT_EQ(j["cameras"].size(), static_cast<size_t>(cameras));
    for (int c = 0; c < cameras; ++c) {
      const nlohmann::json& cj = j["cameras"][c];
      EXPECT_EQ(cj["name"], r.cameras[c].name);
      EXPECT_EQ(cj.contains("problem"), !r.cameras[c].calibrated);
      EXPECT_EQ(cj.contains("truth"), truth && r.cameras[c].calibrated);
    }
    ASSERT_EQ(j.contains("truth"), truth);
    if (truth) {
      EXPECT_DOUBLE_EQ(j["truth"]["center_error_mm_max"].get<double>(), worst_centre);
      EXPECT_DOUBLE_EQ(j["truth"]["focal_error_pct_max"].get<double>(), worst_focal);
    }
  }
}

}  // namespace
}  // namespace mocap::recon
