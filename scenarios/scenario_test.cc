#include "scenarios/scenario.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "core/error.h"
#include "scenarios/scenario_test_support.h"
#include "sim/test_support.h"

namespace mocap::scenarios {
namespace {

TEST(Scenario, DefaultLoads) {
  const Scenario s = LoadScenario(sim::RepoRoot() + "/scenarios/default.yaml");
  EXPECT_EQ(s.name, "default");
  EXPECT_EQ(s.rig.cameras, 6);
  EXPECT_EQ(s.subjects[0].motion.size(), 1u);
  EXPECT_EQ(s.subjects[0].motion[0].type, "walk");
}

// `--gl` on the command line: a backend's name replaces the scenario's, an empty one keeps it,
// anything else is refused naming the flag and the value.
TEST(Scenario, GlBackendOverride) {
  Scenario s = LoadScenario(sim::RepoRoot() + "/scenarios/default.yaml");
  s.source.gl = sim::GlBackend::kAuto;
  OverrideGlBackend("", &s);
  EXPECT_EQ(s.source.gl, sim::GlBackend::kAuto);
  OverrideGlBackend("osmesa", &s);
  EXPECT_EQ(s.source.gl, sim::GlBackend::kOsmesa);
  try {
    OverrideGlBackend("vulkan", &s);
    ADD_FAILURE() << "an unknown backend was taken";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--gl"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("vulkan"), std::string::npos) << e.what();
  }
  EXPECT_EQ(s.source.gl, sim::GlBackend::kOsmesa);
}

std::string ScenarioErrorOf(const std::string& text) {
  return LoadErrorOf(text, "bad_scenario.yaml");
}

TEST(Scenario, ErrorsNameFileLineAndKey) {
  std::string msg =
      ScenarioErrorOf("name: x\nsubject: {}\nmotion:\n  - {type: walk, durration_s: 2}\n");
  EXPECT_NE(msg.find("bad_scenario.yaml:4"), std::string::npos) << msg;
  EXPECT_NE(msg.find("motion[0].durration_s: unknown key"), std::string::npos) << msg;
  msg = ScenarioErrorOf("name: x\nsubject: {}\nmotion:\n  - {type: moonwalk}\n");
  EXPECT_NE(msg.find("motion[0].type: unknown motion type 'moonwalk'"), std::string::npos) << msg;
  msg = ScenarioErrorOf("name: x\nsubject: {height_m: 3.5}\nmotion: [{type: walk}]\n");
  EXPECT_NE(msg.find("subject.height_m"), std::string::npos) << msg;
  msg = ScenarioErrorOf("name: x\nrig: {cameras: 0}\nsubject: {}\nmotion: [{type: walk}]\n");
  EXPECT_NE(msg.find(":2: rig.cameras: must be in [1, 64]"), std::string::npos) << msg;
  msg =
      ScenarioErrorOf("name: x\nsubject: {}\nmotion: [{type: walk}]\nrender: {backend: vulkan}\n");
  EXPECT_NE(msg.find("render.backend"), std::string::npos) << msg;
  msg = ScenarioErrorOf(
      "name: x\nsubject: {}\nmotion: [{type: walk}]\nprops:\n  - {name: p, shape: cone, "
      "position_m: [0, 0, 1], size_m: [1, 1]}\n");
  EXPECT_NE(msg.find("bad_scenario.yaml:5: props[0].shape"), std::string::npos) << msg;
  msg = ScenarioErrorOf(
      "name: x\nsubject: {}\nmotion: [{type: walk}]\nprops:\n  - {name: p, shape: cylinder, "
      "position_m: [0, 0, 1], size_m: [1, 1, 1]}\n");
  EXPECT_NE(msg.find("props[0].size_m: expected [radius, half height]"), std::string::npos) << msg;
  // A lens whose distortion folds its image back on itself (k1 -0.3 at 45 deg off axis).
  msg = ScenarioErrorOf(
      "name: x\nsubject: {}\nmotion: [{type: walk}]\nrig:\n  camera_list:\n"
      "    - {name: ok, position_m: [4, 0, 2], look_at_m: [0, 0, 1]}\n"
      "    - {name: wide, position_m: [0, 4, 2], look_at_m: [0, 0, 1], width: 640, height: 480,\n"
      "       focal_px: 240, model: brown_conrady, distortion: [-0.3, 0, 0, 0, 0]}\n");
  EXPECT_NE(msg.find("bad_scenario.yaml:7"), std::string::npos) << msg;
  EXPECT_NE(msg.find("folds the image back on itself near pixel ("), std::string::npos) << msg;
  EXPECT_NE(ScenarioErrorOf("name: [x\n").find("YAML syntax error"), std::string::npos);
  EXPECT_NE(ScenarioErrorOf("").find("empty document"), std::string::npos);
}

TEST(Scenario, RigidBodiesLoadWithTheirPathsAndBadOnesAreNamed) {
  const Scenario s = LoadScenario(sim::RepoRoot() + "/scenarios/prop_and_drone.yaml");
  ASSERT_EQ(s.rigid_bodies.size(), 2u);
  EXPECT_EQ(s.rigid_bodies[0].definition.name, "box");
  EXPECT_EQ(s.rigid_bodies[0].path.type, sim::RigidBodyPathType::kCarried);
  EXPECT_EQ(s.rigid_bodies[0].path.segment, "hand_r");
  EXPECT_EQ(s.rigid_bodies[1].path.type, sim::RigidBodyPathType::kFigureEight);
  EXPECT_EQ(s.source.twin.rigid_body_paths.size(), 2u);
  const auto model = BuildModel(s);
  EXPECT_EQ(model->num_markers(), 27 + 5 + 4);
  const std::string head = "name: x\nsubject: {}\nmotion: [{type: walk}]\nrigid_bodies:\n";
  const std::string layout =
      "markers: [[0.07, 0.05, 0.06], [-0.08, 0.06, 0.04], [0.06, -0.07, 0.07]]";
  std::string msg = ScenarioErrorOf(head + "  - {name: b, " + layout + ", path: {type: orbit}}\n");
  EXPECT_NE(msg.find("rigid_bodies[0].path.type: expected still, figure_eight or carried"),
            std::string::npos)
      << msg;
  msg = ScenarioErrorOf(head +
                        "  - {name: b, markers: [[0, 0, 0], [0.1, 0, 0]], path: {type: still, "
                        "position_m: [0, 0, 1]}}\n");
  EXPECT_NE(msg.find("bad_scenario.yaml:5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("rigid body 'b': 2 marker(s)"), std::string::npos) << msg;
  msg = ScenarioErrorOf(head + "  - {name: \"a b\", " + layout +
                        ", path: {type: still, position_m: [0, 0, 1]}}\n");
  EXPECT_NE(msg.find("a body's name is letters, digits"), std::string::npos) << msg;
  msg = ScenarioErrorOf(head + "  - {name: b, " + layout +
                        ", path: {type: figure_eight, centre_m: [0, 0, 2], size_m: [2, 1], "
                        "height_m: 2, speed_mps: 1}}\n");
  EXPECT_NE(msg.find("path.centre_m: expected [x, y]"), std::string::npos) << msg;
  msg = ScenarioErrorOf(head + "  - {name: b, " + layout +
                        ", path: {type: carried, subject: S2, segment: hand_r}}\n");
  EXPECT_NE(msg.find("path.subject: no subject 'S2' (the scenario's: S1)"), std::string::npos)
      << msg;
  msg = ScenarioErrorOf(head + "  - {name: b, " + layout +
                        ", path: {type: still, position_m: [0, 0, 1]}}\n  - {name: b, " + layout +
                        ", path: {type: still, position_m: [1, 0, 1]}}\n");
  EXPECT_NE(msg.find("a second body named 'b'"), std::string::npos) << msg;
  // A body's threshold names its block (its field is checked against the run's metrics).
  EXPECT_EQ(ScenarioErrorOf("name: x\nsubject: {}\nmotion: [{type: walk}]\nthresholds: "
                            "{rigid_bodies.b.swaps_max: 0}\n"),
            "");
}

// subjects: a list, each with its name (S1, S2, ... by default), height, start and motion; the
// model holds one humanoid per subject and a carried body names the subject that carries it.
TEST(Scenario, SeveralSubjectsLoadAndBadOnesAreNamed) {
  const Scenario two = LoadScenario(sim::RepoRoot() + "/scenarios/two_subjects.yaml");
  ASSERT_EQ(two.subjects.size(), 2u);
  EXPECT_EQ(SubjectNames(two), (std::vector<std::string>{"S1", "S2"}));
  EXPECT_DOUBLE_EQ(two.subjects[1].height_m, 1.90);
  EXPECT_NEAR(two.subjects[1].start.heading_rad, M_PI, 1e-12);
  EXPECT_EQ(two.subjects[1].motion.size(), 3u);
  EXPECT_EQ(BuildModel(two)->num_subjects(), 2);
  // Each is marked where it starts unless told otherwise.
  ASSERT_TRUE(two.subjects[1].mark.has_value());
  EXPECT_EQ(*two.subjects[1].mark, two.subjects[1].start.position);

  const std::string walk = "motion: [{type: walk}]";
  const std::string layout =
      "markers: [[0.07, 0.05, 0.06], [-0.08, 0.06, 0.04], [0.06, -0.07, 0.07]]";
  const std::string head = "name: x\nsubject: {}\nsubjects:\n  - {start_xy_m: [-1, 0], " + walk +
                           "}\n" + "  - {name: dancer, start_xy_m: [1, 0], " + walk + "}\n";
  const std::string path =
      ScenarioErrorOf(head + "rigid_bodies:\n  - {name: b, " + layout +
                      ", path: {type: carried, subject: dancer, segment: hand_r}}\n");
  EXPECT_EQ(path, "");
  {
    std::string msg = ScenarioErrorOf(head + "motion: [{type: walk}]\n");
    EXPECT_NE(msg.find("motion: with a subjects list, each subject has its own motion"),
              std::string::npos)
        << msg;
    msg = ScenarioErrorOf("name: x\nsubject: {height_m: 1.8}\nsubjects:\n  - {" + walk + "}\n");
    EXPECT_NE(msg.find("subject.height_m: unknown key"), std::string::npos) << msg;
    msg = ScenarioErrorOf("name: x\nsubject: {}\nsubjects:\n  - {name: a, " + walk +
                          "}\n  - {name: a, " + walk + "}\n");
    EXPECT_NE(msg.find("subjects[1].name: a second subject named 'a'"), std::string::npos) << msg;
    msg = ScenarioErrorOf("name: x\nsubject: {}\nsubjects:\n  - {name: \"S 1\", " + walk + "}\n");
    EXPECT_NE(msg.find("a subject's name is letters, digits"), std::string::npos) << msg;
    msg = ScenarioErrorOf("name: x\nsubject: {}\nsubjects:\n  - {height_m: 1.7}\n");
    EXPECT_NE(msg.find("subjects[0]: missing required key 'motion'"), std::string::npos) << msg;
    msg = ScenarioErrorOf("name: x\nsubject: {}\nsubjects: []\n");
    EXPECT_NE(msg.find("subjects: needs at least one subject"), std::string::npos) << msg;
    msg = ScenarioErrorOf(head + "rigid_bodies:\n  - {name: b, " + layout +
                          ", path: {type: carried, subject: S3, segment: hand_r}}\n");
    EXPECT_NE(msg.find("no subject 'S3' (the scenario's: S1, dancer)"), std::string::npos) << msg;
    msg = ScenarioErrorOf("name: x\nsubject: {}\nsubjects:\n  - {mark_xy_m: [1, 2, 3], " + walk +
                          "}\n");
    EXPECT_NE(msg.find("subjects[0].mark_xy_m: expected [x, y] in metres, or none"),
              std::string::npos)
        << msg;
  }
  // A threshold per subject names its block.
  EXPECT_EQ(ScenarioErrorOf(head + "thresholds: {subjects.S1.labeling.accuracy_min: 0.999}\n"), "");
}

// The twin's figures do not collide: two subjects walking into each other are refused, naming
// them and when; the same walks side by side are not.
TEST(Scenario, SubjectsWhoseMotionsMeetAreRefused) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> y(-0.8, 0.8);
  const std::string dir = testing::TempDir() + "/scenario_test_" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  for (int draw = 0; draw < 3; ++draw) {
    const double y0 = y(rng);
    auto text = [&](double y1) {
      const std::string models = sim::RepoRoot() + "/models";
      return "name: x\nsubject: {models_dir: " + models + ", marker_set: " + models +
             "/markers.yaml}\nsubjects:\n  - {name: a, start_xy_m: [-1.2, " + std::to_string(y0) +
             "], heading_deg: 0, motion: [{type: walk_line, duration_s: 2, speed: 0.9}]}\n  - "
             "{name: b, start_xy_m: [1.2, " +
             std::to_string(y1) +
             "], heading_deg: 180, motion: [{type: walk_line, duration_s: 2, speed: 0.9}]}\n";
    };
    const std::string path = dir + "/meeting.yaml";
    std::ofstream(path) << text(y0);
    const Scenario meeting = LoadScenario(path);
    try {
      MakeMotion(meeting, *BuildModel(meeting));
      ADD_FAILURE() << "subjects walking into each other were filmed";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("subjects a and b come within"), std::string::npos)
          << e.what();
    }
    std::ofstream(path) << text(y0 > 0 ? y0 - 1.2 : y0 + 1.2);
    const Scenario apart = LoadScenario(path);
    EXPECT_NO_THROW(MakeMotion(apart, *BuildModel(apart)));
  }
}

TEST(Scenario, CalibrationSessionLoads) {
  const Scenario s = LoadScenario(sim::RepoRoot() + "/scenarios/calibration.yaml");
  EXPECT_EQ(s.subject, sim::Subject::kCalibrationTools);
  EXPECT_EQ(s.source.twin.mode, sim::SimMode::kKinematic);
  EXPECT_TRUE(s.subjects[0].motion.empty());
  EXPECT_DOUBLE_EQ(s.calibration_session.wand_s, 10.0);
  EXPECT_DOUBLE_EQ(s.rig.focal_spread, 0.01);
  EXPECT_NE(s.marker_set.find("calibration_tools.yaml"), std::string::npos);
  // The true rig differs from the nominal one; the nominal one is the design.
  const recon::Rig truth = MakeTrueRig(s), nominal = MakeNominalRig(s);
  ASSERT_EQ(truth.cameras.size(), 6u);
  EXPECT_NE(truth.cameras[0].intrinsics.fx(), 750.0);
  EXPECT_EQ(nominal.cameras[0].intrinsics.fx(), 750.0);
  EXPECT_EQ(nominal.cameras[0].intrinsics.cx(), 255.5);
  const auto model = BuildModel(s);
  EXPECT_EQ(model->model()->nq, 14);  // two free tools
  EXPECT_EQ(model->markers().size(), 7);
  EXPECT_EQ(MakeMotion(s, *model)->duration_s(), 0.5 + sim::kCalibrationPhaseGapS + 10.0);
}

TEST(Scenario, CalibrationSessionErrors) {
  const std::string head = "name: c\nsubject: {kind: calibration_tools}\n";
  std::string msg = ScenarioErrorOf(head + "motion: [{type: walk}]\n");
  EXPECT_NE(msg.find("motion: the calibration tools follow calibration_session"), std::string::npos)
      << msg;
  msg = ScenarioErrorOf(head + "sim: {mode: physics}\n");
  EXPECT_NE(msg.find("sim.mode: the calibration tools are played kinematically"), std::string::npos)
      << msg;
  msg = ScenarioErrorOf(head + "calibration_session: {wand_s: 0}\n");
  EXPECT_NE(msg.find("calibration_session: wand_s must be"), std::string::npos) << msg;
  msg = ScenarioErrorOf("name: c\nsubject: {kind: robot}\n");
  EXPECT_NE(msg.find("subject.kind: expected humanoid or calibration_tools"), std::string::npos)
      << msg;
  msg = ScenarioErrorOf("name: c\nsubject: {}\nmotion: [{type: walk}]\ncalibration_session: {}\n");
  EXPECT_NE(msg.find("calibration_session: only for subject.kind: calibration_tools"),
            std::string::npos)
      << msg;
  msg = ScenarioErrorOf(
      "name: c\nsubject: {}\nmotion: [{type: walk}]\nstressors: {blob_dropout: 1.5}\n");
  EXPECT_NE(msg.find("stressors.blob_dropout: must be in [0, 1)"), std::string::npos) << msg;
  msg = ScenarioErrorOf(
      "name: c\nsubject: {}\nmotion: [{type: walk}]\nstressors: {blackouts: [{start_s: 1}]}\n");
  EXPECT_NE(msg.find("a blackout needs start_s and duration_s"), std::string::npos) << msg;
  EXPECT_NE(msg.find(":4:"), std::string::npos) << msg;
  msg = ScenarioErrorOf(
      "name: c\nsubject: {}\nmotion: [{type: walk}]\nstressors: {blackouts: [{start_s: 1, "
      "duration_s: -2}]}\n");
  EXPECT_NE(msg.find("duration_s: must be positive"), std::string::npos) << msg;
  msg = ScenarioErrorOf(
      "name: c\nsubject: {}\nmotion: [{type: walk}]\nthresholds: {labelling.accuracy_min: 0.9}\n");
  EXPECT_NE(msg.find(":4:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("thresholds.labelling.accuracy_min: expected <block>.<field>_min"),
            std::string::npos)
      << msg;
  msg = ScenarioErrorOf(
      "name: c\nrig: {cameras: 6}\nsubject: {}\nmotion: [{type: walk}]\n"
      "stressors: {camera_failures: [{camera: 6, start_s: 1}]}\n");
  EXPECT_NE(msg.find("camera 6 is not in the rig (0 .. 5)"), std::string::npos) << msg;
  msg = ScenarioErrorOf(
      "name: c\nsubject: {}\nmotion: [{type: walk}]\ncalibration: {source: guess}\n");
  EXPECT_NE(msg.find("calibration.source: expected wand, truth or file, got 'guess'"),
            std::string::npos)
      << msg;
  msg = ScenarioErrorOf(
      "name: c\nsubject: {}\nmotion: [{type: walk}]\ncalibration: {file: nowhere.yaml}\n");
  EXPECT_NE(msg.find("calibration.file: no such file"), std::string::npos) << msg;
  msg =
      ScenarioErrorOf("name: c\nsubject: {}\nmotion: [{type: walk}]\ncalibration: {wand_s: 0.2}\n");
  EXPECT_NE(msg.find("calibration.wand_s: must be in [1, 120] s"), std::string::npos) << msg;
  msg = ScenarioErrorOf(
      "name: c\nsubject: {}\nmotion: [{type: walk}]\nobservation: {path: painted}\n");
  EXPECT_NE(msg.find("observation.path: expected rendered or analytic, got 'painted'"),
            std::string::npos)
      << msg;
  msg = ScenarioErrorOf("name: c\nsubject: {}\nmotion: [{type: walk}]\nstressors: {ghosts: 0.1}\n");
  EXPECT_NE(msg.find("stressors.ghosts: unknown key"), std::string::npos) << msg;
  msg = ScenarioErrorOf("name: c\nrig: {focal_spread: 0.5}\nsubject: {}\nmotion: [{type: walk}]\n");
  EXPECT_NE(msg.find("rig.focal_spread: must be in [0, 0.1]"), std::string::npos) << msg;
}

TEST(Scenario, TrackerOptions) {
  const std::string head = "name: c\nsubject: {}\nmotion: [{type: walk}]\n";
  const std::string path = testing::TempDir() + "/tracker_scenario.yaml";
  std::ofstream(path) << head << "tracker: {gate_px: 3, max_fill_s: 0.5, relabel_after_s: 2}\n";
  const Scenario s = LoadScenario(path);
  EXPECT_EQ(s.tracker.gate_px, 3);
  EXPECT_EQ(s.tracker.max_fill_s, 0.5);
  EXPECT_EQ(s.tracker.relabel_after_s, 2);
  EXPECT_EQ(s.tracker.fill_window_s, recon::TrackerOptions{}.fill_window_s);
  std::string msg = ScenarioErrorOf(head + "tracker: {gate: 3}\n");
  EXPECT_NE(msg.find("bad_scenario.yaml:4: tracker.gate: unknown key"), std::string::npos) << msg;
  msg = ScenarioErrorOf(head + "tracker: {min_roundness: 1.5}\n");
  EXPECT_NE(msg.find("bad_scenario.yaml:4: tracker.min_roundness: must be in [0, 1]"),
            std::string::npos)
      << msg;
}

TEST(Scenario, IkSettings) {
  const std::string head = "name: c\nsubject: {}\nmotion: [{type: walk}]\n";
  const std::string path = testing::TempDir() + "/ik_scenario.yaml";
  std::ofstream(path)
      << head << "ik: {refine: true, filled_weight: 0.5, tpose_s: 0.5, subject_file: me.yaml}\n";
  const Scenario s = LoadScenario(path);
  EXPECT_TRUE(s.ik.options.refine);
  EXPECT_EQ(s.ik.options.filled_weight, 0.5);
  EXPECT_EQ(s.ik.tpose_s, 0.5);
  EXPECT_EQ(std::filesystem::path(s.ik.subject_file),
            std::filesystem::path(testing::TempDir()) / "me.yaml");
  std::string msg = ScenarioErrorOf(head + "ik: {solver: ceres}\n");
  EXPECT_NE(msg.find("bad_scenario.yaml:4: ik.solver: unknown key"), std::string::npos) << msg;
  msg = ScenarioErrorOf(head + "ik: {tpose_s: 0}\n");
  EXPECT_NE(msg.find("ik.tpose_s: must be in (0, 5] s"), std::string::npos) << msg;
  msg = ScenarioErrorOf(head + "ik: {filled_weight: 2}\n");
  EXPECT_NE(msg.find("ik.filled_weight: must be in [0, 1]"), std::string::npos) << msg;
}

}  // namespace
}  // namespace mocap::scenarios
