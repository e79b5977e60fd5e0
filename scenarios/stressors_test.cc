// The stressors the pipeline applies: how they are read, and that each does what its comment
// says (scenarios/stressors.h).

#include "scenarios/stressors.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"
#include "recon/calibration.h"
#include "sim/studio.h"
#include "sim/test_support.h"

namespace mocap::scenarios {
namespace {

const char* kBase = "name: x\nsubject: {}\nmotion: [{type: walk}]\nstressors:\n";

Scenario Load(const std::string& stressors) {
  const std::string path = testing::TempDir() + "/stressors_scenario.yaml";
  std::ofstream(path) << kBase << stressors;
  return LoadScenario(path);
}

std::string StressorsErrorOf(const std::string& stressors) {
  try {
    Load(stressors);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Stressors, AreReadWithTheirDefaults) {
  const Scenario s = Load(
      "  dropped_frames: 0.02\n  dropped_frame_burst: 4\n  timing_jitter_us: 30\n"
      "  camera_time_offsets_us: [0, 10, 0, 0, -20, 0]\n"
      "  calibration_error: {position_mm: 0.5, rotation_deg: 0.01}\n  soft_tissue: {mm_per_rad: "
      "8}\n");
  EXPECT_DOUBLE_EQ(s.stressors.dropped_frames, 0.02);
  EXPECT_EQ(s.stressors.dropped_frame_burst, 4);
  EXPECT_DOUBLE_EQ(s.stressors.timing_jitter_us, 30);
  EXPECT_EQ(s.stressors.camera_time_offsets_us, (std::vector<double>{0, 10, 0, 0, -20, 0}));
  EXPECT_DOUBLE_EQ(s.stressors.calibration_error.position_mm, 0.5);
  EXPECT_DOUBLE_EQ(s.stressors.calibration_error.focal_percent, 0);
  EXPECT_DOUBLE_EQ(s.source.twin.soft_tissue.mm_per_rad, 8);
  EXPECT_DOUBLE_EQ(s.source.twin.soft_tissue.max_mm, 20);
  const Scenario none = Load("  blob_dropout: 0\n");
  EXPECT_FALSE(none.stressors.calibration_error.any());
  EXPECT_EQ(none.source.twin.soft_tissue.mm_per_rad, 0);
}

TEST(Stressors, BadValuesNameFileLineAndKey) {
  std::string msg = StressorsErrorOf("  dropped_frames: 0.7\n");
  EXPECT_NE(msg.find("stressors_scenario.yaml:5: stressors.dropped_frames: must be in [0, 0.5)"),
            std::string::npos)
      << msg;
  msg = StressorsErrorOf("  dropped_frame_burst: 0\n");
  EXPECT_NE(msg.find(":5: stressors.dropped_frame_burst"), std::string::npos) << msg;
  msg = StressorsErrorOf("  timing_jitter_us: 5000\n");
  EXPECT_NE(msg.find("stressors.timing_jitter_us: must be 0 .. one frame period"),
            std::string::npos)
      << msg;
  msg = StressorsErrorOf("  camera_time_offsets_us: [0, 10]\n");
  EXPECT_NE(msg.find("stressors.camera_time_offsets_us: needs one offset per camera (6), got 2"),
            std::string::npos)
      << msg;
  msg = StressorsErrorOf("  calibration_error: {rotation_deg: 9}\n");
  EXPECT_NE(msg.find("stressors.calibration_error.rotation_deg: must be in [0, 5] deg"),
            std::string::npos)
      << msg;
  msg = StressorsErrorOf("  calibration_error: {position: 1}\n");
  EXPECT_NE(msg.find("stressors.calibration_error.position: unknown key"), std::string::npos)
      << msg;
  msg = StressorsErrorOf("  soft_tissue: {mm_per_rad: -1}\n");
  EXPECT_NE(msg.find("stressors.soft_tissue.mm_per_rad"), std::string::npos) << msg;
  msg = StressorsErrorOf("  soft_tissue: {amplitude_mm: 5}\n");
  EXPECT_NE(msg.find("stressors.soft_tissue.amplitude_mm: unknown key"), std::string::npos) << msg;
}

// A camera exposing dt late sees each marker where it was dt later; other points stay.
TEST(Stressors, ACameraOffTheRigsInstantSeesTheMarkersThen) {
  const recon::Rig rig = sim::MakeRingRig({});
  sim::GroundTruthFrame truth;
  truth.marker_world = {{0.1, 0.2, 1.0}, {-0.3, 0.1, 1.4}};
  truth.marker_velocity = {{2.0, -1.0, 0.5}, {0.0, 0.0, 0.0}};
  recon::ObservationFrame frame;
  for (const recon::RigCamera& cam : rig.cameras) {
    std::vector<recon::ImagePoint> points;
    for (const Eigen::Vector3d& p : truth.marker_world) points.push_back({*cam.Project(p)});
    points.push_back({Eigen::Vector2d(5, 5)});  // a ghost
    frame.cameras.push_back(points);
  }
  Stressors s;
  s.camera_time_offsets_us = {1000, 0, 0, 0, 0, -500};
  std::mt19937_64 rng(1);
  recon::ObservationFrame shifted = frame;
  ApplyDetectionStressors(s, rig, truth, &rng, &shifted);
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const double dt = s.camera_time_offsets_us[c] * 1e-6;
    const Eigen::Vector2d moving =
        *rig.cameras[c].Project(truth.marker_world[0] + dt * truth.marker_velocity[0]);
    EXPECT_LT((shifted.cameras[c][0].pixel - moving).norm(), 1e-9) << c;
    EXPECT_EQ(shifted.cameras[c][1].pixel, frame.cameras[c][1].pixel) << c;  // not moving
    EXPECT_EQ(shifted.cameras[c][2].pixel, frame.cameras[c][2].pixel) << c;  // the ghost
    if (dt != 0) {
      EXPECT_GT((shifted.cameras[c][0].pixel - frame.cameras[c][0].pixel).norm(), 0.01) << c;
    }
  }
  // Jitter: each camera its own draw, about the given sigma.
  s.camera_time_offsets_us.clear();
  s.timing_jitter_us = 200;
  double sum2 = 0;
  int n = 0;
  for (int k = 0; k < 400; ++k) {
    recon::ObservationFrame jittered = frame;
    ApplyDetectionStressors(s, rig, truth, &rng, &jittered);
    for (size_t c = 0; c < rig.cameras.size(); ++c) {
      const Eigen::Vector2d image_velocity =
          (*rig.cameras[c].Project(truth.marker_world[0] + 1e-6 * truth.marker_velocity[0]) -
           frame.cameras[c][0].pixel) /
          1e-6;
      const Eigen::Vector2d moved = jittered.cameras[c][0].pixel - frame.cameras[c][0].pixel;
      const double dt = moved.dot(image_velocity) / image_velocity.squaredNorm();
      sum2 += dt * dt;
      ++n;
    }
  }
  EXPECT_NEAR(std::sqrt(sum2 / n) * 1e6, 200, 15);
}

// Lost frame sets come in runs of whole bursts, at the rate asked.
TEST(Stressors, FramesAreDroppedInBurstsAtTheRateAsked) {
  Stressors s;
  s.dropped_frames = 0.01;
  s.dropped_frame_burst = 3;
  FrameDropper dropper(s, 7);
  int dropped = 0, run = 0;
  const int sets = 200000;
  for (int k = 0; k < sets; ++k) {
    if (dropper.Drop()) {
      ++dropped;
      ++run;
    } else {
      EXPECT_EQ(run % 3, 0);
      run = 0;
    }
  }
  // Kept sets between bursts are geometric with mean (1 - p) / p: the lost share is 3p / (1 + 2p).
  EXPECT_NEAR(static_cast<double>(dropped) / sets, 0.03 / 1.02, 0.002);
  FrameDropper never(Stressors{}, 7);
  for (int k = 0; k < 1000; ++k) ASSERT_FALSE(never.Drop());
}

TEST(Stressors, CalibrationErrorMovesTurnsAndScalesEveryCameraBySeed) {
  sim::RingRigOptions ring;
  ring.cameras = 24;
  const recon::Rig rig = sim::MakeRingRig(ring);
  const recon::Rig same = WithCalibrationError(rig, {}, 1);
  EXPECT_TRUE(recon::CompareWithTruth(same, rig)[0].center_error_mm == 0);
  const Stressors::CalibrationError error{1.0, 0.05, 0.1};
  const recon::Rig off = WithCalibrationError(rig, error, 1);
  double centre2 = 0, turn2 = 0, focal2 = 0;
  for (const recon::CameraError& e : recon::CompareWithTruth(off, rig)) {
    centre2 += e.center_error_mm * e.center_error_mm;
    turn2 += e.rotation_error_deg * e.rotation_error_deg;
    focal2 += e.focal_error_pct * e.focal_error_pct;
  }
  // Per camera: |centre| and |turn| are sigma times a chi with 3 degrees of freedom (rms sqrt 3).
  EXPECT_NEAR(std::sqrt(centre2 / 24), std::sqrt(3.0) * 1.0, 0.5);
  EXPECT_NEAR(std::sqrt(turn2 / 24), std::sqrt(3.0) * 0.05, 0.025);
  EXPECT_NEAR(std::sqrt(focal2 / 24), 0.1, 0.05);
  const recon::Rig again = WithCalibrationError(rig, error, 1),
                   other = WithCalibrationError(rig, error, 2);
  EXPECT_EQ(again.cameras[3].CenterInWorld(), off.cameras[3].CenterInWorld());
  EXPECT_NE(other.cameras[3].CenterInWorld(), off.cameras[3].CenterInWorld());
}

}  // namespace
}  // namespace mocap::scenarios
