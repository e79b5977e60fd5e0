// The twin's pipeline (scenarios/pipeline.h) on the first seconds of the default scenario,
// observed analytically at the true calibration: every callback is called for what it names,
// in order; a stop request ends the run after the frame it came in; a scenario that films no
// humanoid is refused by name.

#include "scenarios/pipeline.h"

#include <gtest/gtest.h>

#include <atomic>

#include "core/error.h"
#include "scenarios/scenario.h"
#include "sim/test_support.h"

namespace mocap::scenarios {
namespace {

Scenario ShortDefault() {
  Scenario s = LoadScenario(sim::RepoRoot() + "/scenarios/default.yaml");
  s.observation.path = ObservationPath::kAnalytic;
  s.calibration.source = CalibrationSettings::Source::kTruth;
  return s;
}

TEST(Pipeline, EveryCallbackHearsOfEachFrameInOrder) {
  const Scenario s = ShortDefault();
  PipelineOptions options;
  options.max_frames = 400;  // the 1 s start pose and a little walking
  int64_t last_progress = 0, frames = 0, blobs = 0, poses = 0, last_pose = -1;
  double last_time = -1;
  bool ordered = true;
  options.progress = [&](int64_t done, int64_t total) {
    ordered = ordered && done == last_progress + 1 && total == 400;
    last_progress = done;
  };
  options.on_frame = [&](const sim::GroundTruthFrame& truth, const recon::TrackedFrame& tracked) {
    ordered = ordered && truth.time_s > last_time;
    last_time = truth.time_s;
    EXPECT_EQ(tracked.markers.size(), 27u);
    ++frames;
  };
  const size_t cameras = MakeTrueRig(s).cameras.size();
  options.on_blobs = [&](const recon::ObservationFrame& f, double) {
    EXPECT_EQ(f.cameras.size(), cameras);
    ++blobs;
  };
  options.on_pose = [&](int subject, int64_t frame, const ik::IkResult&) {
    EXPECT_EQ(subject, 0);
    ordered = ordered && frame > last_pose;
    last_pose = frame;
    ++poses;
  };
  const PipelineResult r = RunPipeline(s, options);
  EXPECT_TRUE(ordered);
  EXPECT_EQ(r.frames, 400);
  EXPECT_EQ(frames, 400);
  EXPECT_EQ(blobs, 400);
  EXPECT_EQ(last_progress, 400);
  EXPECT_FALSE(r.interrupted);
  ASSERT_TRUE(r.subject.has_value()) << r.subject_error;
  // Every labeled frame is solved once the subject is measured, the waiting ones too.
  EXPECT_EQ(poses, r.joints.frames);
  EXPECT_GE(poses, 400 - r.first_labeled_frame - 2);
}

TEST(Pipeline, AStopRequestEndsTheRunAfterItsFrame) {
  const Scenario s = ShortDefault();
  std::atomic<bool> stop{false};
  PipelineOptions options;
  options.stop = &stop;
  options.progress = [&](int64_t done, int64_t) {
    if (done == 120) stop = true;
  };
  const PipelineResult r = RunPipeline(s, options);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.frames, 120);
}

TEST(Pipeline, AScenarioOfTheCalibrationToolsIsRefusedByName) {
  const Scenario s = LoadScenario(sim::RepoRoot() + "/scenarios/calibration.yaml");
  try {
    RunPipeline(s);
    FAIL() << "the calibration session was run as a capture";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("mocap calibrate"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mocap::scenarios
