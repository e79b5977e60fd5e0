// The calibration issue's acceptance test: the twin films the calibration scenario (L-frame,
// then a 10 s wand wave: 2620 frame sets from six cameras whose lenses and aim differ from the
// nominal ones), the detector finds the markers, and the calibration is scored against the
// true cameras. One filming serves every case (it is the slow part).

#include <gtest/gtest.h>

#include <random>

#include "capture/frame_set_detector.h"
#include "capture/sim_source.h"
#include "core/error.h"
#include "core/random_draws.h"
#include "recon/calibration.h"
#include "scenarios/scenario.h"
#include "sim/test_support.h"

namespace mocap::recon {
namespace {

struct Session {
  Rig truth, nominal;
  CalibrationTools tools;
  std::vector<ObservationFrame> frames;
  // The detector's own error: labeled wand images against the true pixels of their markers,
  // over the images the detection issue scores (wholly visible, unmerged, inside the frame;
  // a marker cut by the image border is off by up to a pixel and the adjustment drops it).
  double detector_rms_px = 0;
  int detector_samples = 0;
  double detector_rms_all_px = 0;  // over every labeled image, for the record
};

const Session& Filmed() {
  static const Session* session = [] {
    auto* s = new Session;
    const scenarios::Scenario sc =
        scenarios::LoadScenario(sim::RepoRoot() + "/scenarios/calibration.yaml");
    const auto model = scenarios::BuildModel(sc);
    s->truth = scenarios::MakeTrueRig(sc);
    s->nominal = scenarios::MakeNominalRig(sc);
    s->tools = CalibrationTools::FromMarkerSet(model->markers(), sc.marker_set);
    capture::SimSource source(*model, scenarios::MakeMotion(sc, *model), s->truth, sc.source);
    const int n = static_cast<int>(s->truth.cameras.size());
    capture::FrameSetDetector detector(n, sc.detection);
    double sum = 0, sum_all = 0;
    int all = 0;
    while (auto set = source.Next()) {
      s->frames.push_back(detector.Detect(*set));
      const sim::GroundTruthFrame& t = source.truth();
      for (int c = 0; c < n; ++c) {
        const auto w = LabelWand(s->frames.back().cameras[c], s->tools);
        if (!w) continue;
        for (int k = 0; k < 3; ++k) {  // markers 0..2 of the tool set are W0..W2
          const sim::MarkerView& v = t.views[c][k];
          const double e2 = ((*w)[k] - v.pixel).squaredNorm();
          sum_all += e2;
          ++all;
          const bool inside =
              v.pixel.x() > 4 && v.pixel.y() > 4 && v.pixel.x() < 507 && v.pixel.y() < 507;
          if (v.visible_fraction < 1.0f || v.merged || !inside) continue;
          sum += e2;
          ++s->detector_samples;
        }
      }
    }
    s->detector_rms_px = std::sqrt(sum / std::max(1, s->detector_samples));
    s->detector_rms_all_px = std::sqrt(sum_all / std::max(1, all));
    return s;
  }();
  return *session;
}

CalibrationInput InputFrom(const Session& s) {
  CalibrationInput in;
  in.initial = s.nominal;
  in.tools = s.tools;
  in.frames = s.frames;
  return in;
}

// The targets, camera by camera.
void ExpectWithinTargets(const CalibrationResult& r, const Session& s,
                         const std::vector<std::string>& expected_missing = {}) {
  EXPECT_EQ(r.world_frame, "lframe");
  EXPECT_EQ(r.rig.cameras.size() + expected_missing.size(), s.truth.cameras.size());
  const std::vector<CameraError> errors = CompareWithTruth(r.rig, s.truth);
  ASSERT_EQ(errors.size(), r.rig.cameras.size());
  for (const CameraError& e : errors) {
    SCOPED_TRACE(e.name);
    EXPECT_LE(e.center_error_mm, 2.0);
    EXPECT_LE(e.rotation_error_deg, 0.05);
    EXPECT_LE(e.focal_error_pct, 0.1);
    EXPECT_LE(e.distortion_error_pct, 5.0);
  }
  EXPECT_LE(r.reprojection_rms_px, 1.2 * s.detector_rms_px);
  EXPECT_LE(r.wand_length_std_mm, 0.3);
  EXPECT_NEAR(r.wand_length_mean_mm, 1000 * s.tools.wand_length_m(), 0.3);
  for (const CameraError& e : errors) {
    std::printf(
        "  %-5s centre %.3f mm  rotation %.4f deg  focal %.4f %%  principal %.3f px  k1 %.3f %%\n",
        e.name.c_str(), e.center_error_mm, e.rotation_error_deg, e.focal_error_pct,
        e.principal_error_px, e.distortion_error_pct);
  }
  std::printf(
      "  reprojection %.4f px (detector alone %.4f px over %d clean images, %.4f px over all), "
      "wand %.3f +- %.3f mm, %d/%d frames, "
      "%d iterations, %.2f s\n",
      r.reprojection_rms_px, s.detector_rms_px, s.detector_samples, s.detector_rms_all_px,
      r.wand_length_mean_mm, r.wand_length_std_mm, r.wand_frames_used, r.wand_frames_found,
      r.iterations, r.solve_s);
}

TEST(WandCalibration, SessionFilmedByTheTwinMeetsTheTargets) {
  const Session& s = Filmed();
  ASSERT_GT(s.frames.size(), 2000u);
  const CalibrationResult r = CalibrateRig(InputFrom(s));
  EXPECT_EQ(r.initialization, "wand pairs");
  ExpectWithinTargets(r, s);
}

TEST(WandCalibration, ConvergesFromAPoorFirstGuess) {
  const Session& s = Filmed();
  CalibrationInput in = InputFrom(s);
  // Every camera 0.5 m from its true centre and turned 10 deg about a random axis; the lens
  // nominal.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0, 1);
  in.initial = s.nominal;
  in.use_initial_poses = true;
  for (size_t c = 0; c < in.initial.cameras.size(); ++c) {
    const Rigid3d& t = s.truth.cameras[c].cam_from_world;
    const Eigen::Vector3d axis = Draw3(g, rng).normalized();
    const Eigen::Vector3d shift = 0.5 * Draw3(g, rng).normalized();
    Rigid3d guess;
    guess.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(10 * M_PI / 180, axis)) * t.rotation;
    guess.translation = -(guess.rotation * (s.truth.cameras[c].CenterInWorld() + shift));
    in.initial.cameras[c].cam_from_world = guess;
  }
  const std::vector<CameraError> start = CompareWithTruth(in.initial, s.truth);
  for (const CameraError& e : start) {
    EXPECT_NEAR(e.center_error_mm, 500, 1e-6);
    EXPECT_NEAR(e.rotation_error_deg, 10, 1.0);  // the aim's own spread adds to the turn
  }
  const CalibrationResult r = CalibrateRig(in);
  EXPECT_EQ(r.initialization, "initial poses");
  ExpectWithinTargets(r, s);
}

TEST(WandCalibration, CameraThatNeverSeesTheWandIsNamedAndTheOthersCalibrate) {
  const Session& s = Filmed();
  CalibrationInput in = InputFrom(s);
  for (ObservationFrame& f : in.frames) f.cameras[2].clear();
  const CalibrationResult r = CalibrateRig(in);
  EXPECT_FALSE(r.cameras[2].calibrated);
  EXPECT_EQ(r.cameras[2].problem, "never sees the wand");
  for (const RigCamera& c : r.rig.cameras) EXPECT_NE(c.name, "cam2");
  ExpectWithinTargets(r, s, {"cam2"});
}

TEST(WandCalibration, CameraThatRarelySeesTheWand) {
  const Session& s = Filmed();
  // cam4 keeps the wand in one frame of 25 (about 100 frames): it still calibrates.
  CalibrationInput in = InputFrom(s);
  for (size_t f = 0; f < in.frames.size(); ++f) {
    if (f % 25 != 0) in.frames[f].cameras[4].clear();
  }
  CalibrationResult r = CalibrateRig(in);
  EXPECT_TRUE(r.cameras[4].calibrated) << r.cameras[4].problem;
  EXPECT_GE(r.cameras[4].wand_frames, 50);
  ExpectWithinTargets(r, s);
  // In one frame of 100 (about 25 frames) it is named, and the others still calibrate.
  in = InputFrom(s);
  for (size_t f = 0; f < in.frames.size(); ++f) {
    if (f % 100 != 0) in.frames[f].cameras[4].clear();
  }
  r = CalibrateRig(in);
  EXPECT_FALSE(r.cameras[4].calibrated);
  EXPECT_NE(r.cameras[4].problem.find("sees the wand in only"), std::string::npos)
      << r.cameras[4].problem;
  ExpectWithinTargets(r, s, {"cam4"});
}

TEST(WandCalibration, TooFewWandFramesIsAClearError) {
  const Session& s = Filmed();
  CalibrationInput in = InputFrom(s);
  in.frames.resize(131 + 13 + 150);  // the L-frame, the gap and 150 wand frames
  try {
    CalibrateRig(in);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("too few wand frames"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mocap::recon
