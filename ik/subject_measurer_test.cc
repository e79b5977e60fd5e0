// The subject measured as frames come (ik::SubjectMeasurer): over exactly the window, and again
// a quarter window later while the start pose is not held.

#include "ik/subject_measurer.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <random>

#include "core/marker_set.h"
#include "core/random_draws.h"

namespace mocap::ik {
namespace {

Figure Reference() {
  const char* root = std::getenv("MOCAP_ROOT");
  return Figure::Reference(
      MarkerSet::Load(std::string(root ? root : ".") + "/models/markers.yaml"));
}

// The reference figure's markers in its start pose at `at`, with 0.5 mm of noise.
MarkerFrame StartPose(const Figure& figure, const Eigen::Vector3d& at, std::mt19937* rng) {
  std::normal_distribution<double> noise(0, 0.0005);
  const PoseInWorld placed = figure.Place(figure.ZeroPose(at));
  MarkerFrame f;
  for (const Eigen::Vector3d& p : placed.marker) {
    f.position.push_back(p + Draw3(noise, *rng));
    f.weight.push_back(1);
  }
  return f;
}

TEST(SubjectMeasurer, MeasuresOverExactlyItsWindow) {
  const Figure reference = Reference();
  std::mt19937 rng(1);
  SubjectMeasurer measurer(reference, 196);
  for (int k = 0; k < 195; ++k)
    ASSERT_EQ(measurer.Add(StartPose(reference, {0, 0, 0.9}, &rng)),
              SubjectMeasurer::Outcome::kWaiting);
  EXPECT_EQ(measurer.Add(StartPose(reference, {0, 0, 0.9}, &rng)),
            SubjectMeasurer::Outcome::kMeasured);
  ASSERT_TRUE(measurer.subject());
  EXPECT_EQ(measurer.subject()->tpose_frames, 196);
  EXPECT_EQ(measurer.attempts(), 1);
  EXPECT_EQ(measurer.frames().size(), 196u);
  EXPECT_NEAR(measurer.subject()->scale, 1.0, 0.01);
  EXPECT_EQ(measurer.Add(StartPose(reference, {0, 0, 0.9}, &rng)),
            SubjectMeasurer::Outcome::kMeasured);
  EXPECT_EQ(measurer.frames().size(), 196u);  // no more held
}

// Walking in (the pose moving 1 m/s), then standing: the first windows fail, each forgets a
// quarter of the start-pose window, and the first still window measures it.
TEST(SubjectMeasurer, TriesAgainAQuarterWindowLaterUntilThePoseIsHeld) {
  const Figure reference = Reference();
  std::mt19937 rng(2);
  SubjectMeasurer measurer(reference, 100);
  int frame = 0, failures = 0;
  std::optional<int> measured_at;
  for (; frame < 1000 && !measured_at; ++frame) {
    const double x = std::min(frame, 150) / 100.0;  // moving for 1.5 s at 100 frames a second
    const SubjectMeasurer::Outcome o = measurer.Add(StartPose(reference, {x, 0, 0.9}, &rng));
    if (o == SubjectMeasurer::Outcome::kFailed) {
      ++failures;
      EXPECT_EQ(measurer.forgotten(), 25u);
      EXPECT_EQ(measurer.frames().size(), 75u);
    }
    if (o == SubjectMeasurer::Outcome::kMeasured) measured_at = frame;
  }
  ASSERT_TRUE(measured_at);
  EXPECT_GT(failures, 0);
  EXPECT_EQ(measurer.attempts(), failures + 1);
  EXPECT_NE(measurer.first_failure().find("still"), std::string::npos) << measurer.first_failure();
  EXPECT_TRUE(measurer.last_failure().empty());
  // Measured from frames where it stood (from frame 150 on): the window's first frame.
  EXPECT_GE(*measured_at - 99, 150 - 25);
}

}  // namespace
}  // namespace mocap::ik
