// metrics.json's calibration block: a wand session whose world cannot be stood behind is named
// with its cause, and the run is then not computed (exit 3), whether the L-frame failed its
// check or was never fitted at all.
#include "scenarios/run_metrics.h"

#include <gtest/gtest.h>

#include "scenarios/scenario.h"
#include "sim/test_support.h"

namespace mocap::scenarios {
namespace {

PipelineResult WandRun(const std::string& world_frame, const std::string& world_problem) {
  PipelineResult r;
  r.calibration_source = "wand";
  RigCalibration c;
  c.result.world_frame = world_frame;
  c.result.world_problem = world_problem;
  c.result.lframe_residual_mm = world_frame == "lframe" ? 0.4 : 0;
  r.calibration = c;
  return r;
}

std::string CalibrationReason(const PipelineResult& r) {
  const Scenario s = LoadScenario(sim::RepoRoot() + "/scenarios/default.yaml");
  const nlohmann::json m = RunMetrics(s, r);
  for (const std::string& u : UncomputedBlocks(m)) {
    if (u.rfind("calibration: ", 0) == 0) return u;
  }
  return "";
}

TEST(RunMetrics, AWandSessionWithoutAFittedLFrameIsNamedAsHavingNoFloor) {
  EXPECT_EQ(CalibrationReason(WandRun("lframe", "")), "");
  EXPECT_NE(CalibrationReason(WandRun("lframe", "L-frame residual 61.2 mm"))
                .find("cannot be trusted: L-frame residual"),
            std::string::npos);
  const std::string none = CalibrationReason(WandRun("camera cam0", ""));
  EXPECT_NE(none.find("no L-frame was fitted"), std::string::npos) << none;
  EXPECT_NE(none.find("camera cam0's frame, not the floor's"), std::string::npos) << none;
}

}  // namespace
}  // namespace mocap::scenarios
