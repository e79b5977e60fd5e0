// The live rig measures the subject as the twin's pipeline does: a start that is not held still
// is refused by name, and the subject is measured from the still stretch that comes later
// (live::LivePipeline on detections computed from the twin).

#include <gtest/gtest.h>

#include "capture/analytic_observer.h"
#include "live/live_pipeline.h"
#include "scenarios/scenario.h"
#include "sim/test_support.h"
#include "sim/twin.h"

namespace mocap::scenarios {
namespace {

TEST(LiveSubject, MeasuredLaterWhenTheStartIsNotStill) {
  Scenario s = LoadScenario(sim::RepoRoot() + "/scenarios/default.yaml");
  s.subjects[0].motion = {{"squat", 1.5, 1.0, 1}, {"tpose", 3.0, 1.0, 1}};
  const auto model = BuildModel(s);
  const recon::Rig rig = MakeTrueRig(s);
  sim::Twin twin(*model, MakeMotion(s, *model), rig, s.source.twin);
  capture::AnalyticObserver observer(*model, rig, s.observation.analytic);
  live::LivePipelineOptions o;
  o.tpose_s = 2.0;  // the 1 s hold and half the squat: not a still start pose
  live::LivePipeline pipeline(rig, model->markers(),
                              sim::StartPoseMarkerTemplate(s.models_dir, model->markers()), o);
  std::string first_failure;
  int64_t frame = 0, measured_at = -1, solved = 0;
  do {
    const sim::GroundTruthFrame truth = twin.Truth(true);
    const live::LiveResult r = pipeline.Process(observer.Observe(twin.data(), truth));
    if (first_failure.empty()) first_failure = pipeline.subject_error();
    if (measured_at < 0 && pipeline.subject()) measured_at = frame;
    solved += r.figure.has_value();
    ++frame;
  } while (twin.Advance());
  EXPECT_NE(first_failure.find("does not hold the start pose still"), std::string::npos)
      << first_failure;
  ASSERT_TRUE(pipeline.subject().has_value()) << pipeline.subject_error();
  EXPECT_EQ(pipeline.subject_error(), "");
  // The still stretch starts after the hold and the squat (2.5 s); its 2 s end no earlier.
  EXPECT_GE(measured_at, static_cast<int64_t>(4.5 * rig.fps) - 1);
  EXPECT_NEAR(pipeline.subject()->scale, 1.0, 0.01);
  EXPECT_GT(solved, 0);
}

}  // namespace
}  // namespace mocap::scenarios
