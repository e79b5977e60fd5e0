// The long session of the scenario library (20000+ frames), in a binary of its own so that it
// runs once, in one process, and ctest starts it first: it meets its thresholds and resident
// memory stays flat.

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

#include "scenarios/pipeline.h"
#include "scenarios/run_metrics.h"
#include "sim/test_support.h"

namespace mocap::scenarios {
namespace {

// Resident memory of this process, bytes (/proc/self/statm).
double ResidentBytes() {
  std::ifstream statm("/proc/self/statm");
  double size = 0, resident = 0;
  statm >> size >> resident;
  return resident * static_cast<double>(sysconf(_SC_PAGESIZE));
}

// After the first 2000 frames (the tracker's history and the figure's start-pose frames filled,
// the subject measured) resident memory stays flat: the scorers keep quantile sketches, not
// every frame's errors, and the tracker, the figure and the observer are bounded. Measured: +0.0
// MB over the 18437 frames that follow (it was +12 MB, 0.65 KB a frame, while the scorers kept
// every error). "Flat" is then within 1 MB in all (glibc's heap rounding and the like), i.e.
// under 55 bytes a frame: anything that kept a double per marker per frame (4 MB here) fails.
// What it cannot see: a few bytes a frame, served from heap pages glibc already holds (the
// stage timings' medians are sketches too, so nothing known grows).
//
// Its thresholds: 20437 frames of walks and turns (it was accuracy 0.955 with 25 wrist-marker
// swaps while the motion made the root jump up to 13 cm in a frame at each clip's seam;
// measured since: accuracy 0.99997, no swaps, joints 0.488 deg).
TEST(LongSession, MeetsItsThresholdsWithResidentMemoryFlatAfterFrame2000) {
  const Scenario scenario = LoadScenario(sim::RepoRoot() + "/scenarios/long_session.yaml");
  int64_t frames = 0;
  double at_2000 = 0, at_11000 = 0, at_end = 0;
  PipelineOptions options;
  options.on_frame = [&](const sim::GroundTruthFrame&, const recon::TrackedFrame&) {
    if (++frames == 2000) at_2000 = ResidentBytes();
    if (frames == 11000) at_11000 = ResidentBytes();
    at_end = ResidentBytes();
  };
  const nlohmann::json metrics = RunMetrics(scenario, RunPipeline(scenario, options));
  std::printf(
      "long_session: %lld frames, accuracy %.5f, recall %.4f, swaps %d, joints mean %.3f deg; "
      "resident "
      "%.1f MB at frame 2000, %.1f MB at 11000, %.1f MB at the end (+%.2f MB, +%.2f MB in the "
      "second half)\n",
      static_cast<long long>(frames), metrics["labeling"]["accuracy"].get<double>(),
      metrics["marker3d"]["recall"].get<double>(), metrics["labeling"]["swaps"].get<int>(),
      metrics["joints"]["rmse_deg_mean"].get<double>(), at_2000 / 1e6, at_11000 / 1e6, at_end / 1e6,
      (at_end - at_2000) / 1e6, (at_end - at_11000) / 1e6);
  EXPECT_EQ(scenario.calibration.source, CalibrationSettings::Source::kTruth);
  EXPECT_GE(frames, 20000);
  EXPECT_LT(at_end - at_2000, 1e6);  // bytes
  for (const std::string& failed : FailedThresholds(scenario, metrics))
    ADD_FAILURE() << "long_session.yaml: " << failed;
}

}  // namespace
}  // namespace mocap::scenarios
