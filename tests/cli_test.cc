// End-to-end tests of the `mocap` command line, run as a user would run it.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "capture/frame_file.h"
#include "io/c3d.h"
#include "io/markers_csv.h"
#include "io/trc.h"
#include "sim/test_support.h"
#include "tests/command.h"

namespace mocap {
namespace {

using Result = test::CommandResult;
using test::Mocap;

const std::string kDefault = sim::RepoRoot() + "/scenarios/default.yaml";

std::string ReadAll(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// A copy of the default scenario with absolute model paths and `extra` keys after it.
std::string DefaultWith(const std::string& dir, const std::string& name, const std::string& extra,
                        const std::string& motion = "") {
  const std::string root = sim::RepoRoot();
  std::string text = ReadAll(kDefault);
  text.replace(text.find("../models,"), 10, root + "/models,");
  text.replace(text.find("../models/markers.yaml"), 22, root + "/models/markers.yaml");
  if (!motion.empty()) {
    const std::string walk = "  - {type: walk, duration_s: 2.0, speed: 1.0}\n";
    text.replace(text.find(walk), walk.size(), motion);
  }
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/" + name + ".yaml";
  std::ofstream(path) << text << extra;
  return path;
}

TEST(Cli, InfoPrintsTheModel) {
  const Result r = Mocap("info --scenario " + kDefault);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("15 links, nv = 34 DOF"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("27 markers"), std::string::npos);
  EXPECT_NE(r.output.find("cam5"), std::string::npos);
}

// EGL and OSMesa (separate processes: MuJoCo takes one GL per process) give the same frames.
TEST(Cli, EglAndOsmesaFramesAgree) {
  const std::string dir = testing::TempDir() + "/gl_compare";
  const Result egl = Mocap("simulate " + kDefault + " --out " + dir + "/egl --gl egl --frames 8");
  ASSERT_EQ(egl.status, 0) << egl.output;
  const Result osm =
      Mocap("simulate " + kDefault + " --out " + dir + "/osmesa --gl osmesa --frames 8");
  ASSERT_EQ(osm.status, 0) << osm.output;
  EXPECT_NE(osm.output.find("OSMesa"), std::string::npos) << osm.output;
  EXPECT_NE(egl.output.find("EGL"), std::string::npos) << egl.output;
  capture::FileSource a(dir + "/egl/frames.bin"), b(dir + "/osmesa/frames.bin");
  int sets = 0;
  int64_t differing = 0, pixels = 0;
  while (auto sa = a.Next()) {
    auto sb = b.Next();
    ASSERT_TRUE(sb);
    for (size_t c = 0; c < sa->frames.size(); ++c) {
      const auto& pa = sa->frames[c].image.pixels;
      const auto& pb = sb->frames[c].image.pixels;
      for (size_t i = 0; i < pa.size(); ++i) differing += pa[i] != pb[i];
      pixels += pa.size();
    }
    ++sets;
  }
  EXPECT_EQ(sets, 8);
  EXPECT_EQ(differing, 0) << "of " << pixels << " pixels";
}

TEST(Cli, RunWritesMetricsAndSummary) {
  const std::string dir = testing::TempDir() + "/run_default";
  // By default the rig is calibrated first from the scenario's own wand session (2 s of wand
  // here, to keep the test short).
  const std::string scenario = DefaultWith(dir, "short_wand", "calibration: {wand_s: 2}\n");
  const Result r = Mocap("run " + scenario + " --out " + dir + " --frames 30");
  // 30 frames are too few to measure the subject (its start pose is taken over 0.75 s): the
  // joints are named as not computed and the run exits 3, every other figure written.
  ASSERT_EQ(r.status, 3) << r.output;
  EXPECT_NE(r.output.find("mocap: not computed: joints: the subject could not be measured"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("timing.render_fps"), std::string::npos);
  std::ifstream f(dir + "/metrics.json");
  const nlohmann::json m = nlohmann::json::parse(f);
  EXPECT_EQ(m["frames"], 30);
  EXPECT_EQ(m["cameras"], 6);
  EXPECT_EQ(m["markers"], 27);
  EXPECT_GT(m["timing"]["render_fps"].get<double>(), 0);
  // The contract's reconstruction blocks, scored: the start pose is labeled at once.
  EXPECT_EQ(m["calibration"]["source"], "wand");
  EXPECT_LT(m["calibration"]["center_error_mm_max"].get<double>(), 2.0);
  EXPECT_LT(m["calibration"]["rotation_error_deg_max"].get<double>(), 0.05);
  EXPECT_LT(m["calibration"]["reproj_rms_px"].get<double>(), 0.05);
  // The rig's place in the world (the L-frame's) apart from its shape (the wand's).
  const nlohmann::json& placement = m["calibration"]["world_placement"];
  EXPECT_LT(placement["rotation_deg"].get<double>(), 0.05);
  EXPECT_LT(placement["shape_error_mm_max"].get<double>(), 2.0);
  EXPECT_LT(placement["scale_error_pct"].get<double>(), 0.1);
  EXPECT_GT(std::filesystem::file_size(dir + "/calibration.yaml"), 100u);
  EXPECT_GE(m["marker3d"]["recall"].get<double>(), 0.99);
  EXPECT_LT(m["marker3d"]["rmse_mm"].get<double>(), 1.0);
  EXPECT_GE(m["labeling"]["accuracy"].get<double>(), 0.999);
  EXPECT_EQ(m["labeling"]["swaps"], 0);
  EXPECT_EQ(m["labeling"]["first_labeled_frame"], 0);
  EXPECT_GT(m["timing"]["recon_ms_median"].get<double>(), 0);
  EXPECT_NE(r.output.find("labeling.accuracy"), std::string::npos);
  // The rest of the contract: the centroids against the true images, detection-to-joints time,
  // and the bound that the 3-D error is read against.
  EXPECT_EQ(m["centroid"]["path"], "rendered");
  EXPECT_LT(m["centroid"]["rmse_px"].get<double>(), 0.1);
  EXPECT_LT(m["centroid"]["bias_px"].get<double>(), 0.02);
  EXPECT_GT(m["centroid"]["recall"].get<double>(), 0.99);
  EXPECT_GT(m["timing"]["pipeline_ms_median"].get<double>(), 0);
  EXPECT_GE(m["timing"]["pipeline_ms_p99"].get<double>(),
            m["timing"]["pipeline_ms_median"].get<double>());
  EXPECT_GT(m["marker3d"]["crlb_rmse_mm"].get<double>(), 0);
  EXPECT_TRUE(m["joints"]["rmse_deg_mean"].is_null());
  EXPECT_FALSE(m["subject"]["measured"].get<bool>());
  // markers.csv: a header and one row per frame and marker.
  std::ifstream csv(dir + "/markers.csv");
  std::string line;
  int rows = -1;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 30 * 27);
}

// The figure: measured from the start pose, solved every frame, written; the subject file
// reused by a later run, and refused when it is another marker set's.
TEST(Cli, RunSolvesJointsAndReusesTheSubjectFile) {
  const std::string dir = testing::TempDir() + "/run_joints";
  Result r = Mocap("run " + kDefault + " --out " + dir + " --frames 240 --calibration truth");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("joints.rmse_deg_mean"), std::string::npos) << r.output;
  nlohmann::json m = nlohmann::json::parse(std::ifstream(dir + "/metrics.json"));
  EXPECT_EQ(m["joints"]["frames"], 240);
  EXPECT_LT(m["joints"]["rmse_deg_mean"].get<double>(), 1.0);
  EXPECT_LT(m["joints"]["root_position_rmse_mm"].get<double>(), 5.0);
  EXPECT_EQ(m["joints"]["per_dof"].size(), 34u);
  EXPECT_EQ(m["joints"]["per_joint_deg"].size(), 15u);
  EXPECT_GT(m["timing"]["ik_ms_median"].get<double>(), 0);
  std::ifstream csv(dir + "/joints.csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(std::count(line.begin(), line.end(), ','), 35) << line;  // frame, 34 DOF, residual
  EXPECT_EQ(line.rfind("frame,root_x,root_y,root_z,root_rx,", 0), 0u) << line;
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 240);
  ASSERT_TRUE(std::filesystem::exists(dir + "/subject.yaml"));
  std::ifstream centres(dir + "/joint_centres.csv");
  std::getline(centres, line);
  EXPECT_EQ(std::count(line.begin(), line.end(), ','), 45) << line;  // frame, 15 x (x, y, z)

  // The same markers in C3D and TRC; the figure as BVH and glTF binary (the Khronos validator
  // finds no error); the pictures.
  const io::MarkerRecording csv_markers = io::ReadMarkersCsv(dir + "/markers.csv", 262);
  const io::MarkerRecording c3d = io::ReadC3d(dir + "/markers.c3d");
  const io::MarkerRecording trc = io::ReadTrc(dir + "/markers.trc");
  ASSERT_EQ(csv_markers.frames.size(), 240u);
  ASSERT_EQ(c3d.frames.size(), 240u);
  ASSERT_EQ(trc.frames.size(), 240u);
  EXPECT_EQ(c3d.labels, csv_markers.labels);
  EXPECT_DOUBLE_EQ(c3d.rate_hz, 262);
  double worst = 0;
  for (size_t f = 0; f < 240; ++f) {
    for (size_t k = 0; k < csv_markers.labels.size(); ++k) {
      const io::MarkerSample& a = csv_markers.frames[f].markers[k];
      EXPECT_EQ(a.state == io::MarkerSampleState::kMissing,
                c3d.frames[f].markers[k].state == io::MarkerSampleState::kMissing);
      if (a.state == io::MarkerSampleState::kMissing) continue;
      worst = std::max(worst, (a.position_m - c3d.frames[f].markers[k].position_m).norm());
      worst = std::max(worst, (a.position_m - trc.frames[f].markers[k].position_m).norm());
    }
  }
  EXPECT_LT(worst, 1e-5);  // float mm in C3D, printed mm in TRC
  for (const char* file : {"figure.bvh", "figure.glb", "marker_error.png", "joint_error.png",
                           "visibility.png", "camera_frame.png"}) {
    EXPECT_GT(std::filesystem::file_size(dir + "/" + file), 1000u) << file;
  }
  const std::string validate =
      "node " + sim::RepoRoot() + "/tools/gltf-validator/validate.mjs " + dir + "/figure.glb";
  EXPECT_EQ(std::system(validate.c_str()), 0) << validate;

  // `mocap export`: the figure and the markers again, from the run's files.
  r = Mocap("export " + dir + " --format glb --out " + dir + "/exported.glb --marker-set " +
            sim::RepoRoot() + "/models/markers.yaml");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(std::system(("node " + sim::RepoRoot() + "/tools/gltf-validator/validate.mjs " + dir +
                         "/exported.glb")
                            .c_str()),
            0);
  r = Mocap("export " + dir + "/markers.c3d --format trc --out " + dir + "/exported.trc");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(io::ReadTrc(dir + "/exported.trc").frames.size(), 240u);
  r = Mocap("export " + dir + " --format fbx --out " + dir + "/x.fbx");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--format: expected c3d, trc, csv, bvh or glb, got 'fbx'"),
            std::string::npos)
      << r.output;
  r = Mocap("export " + dir + "/joints.csv --format bvh --out " + dir + "/x.bvh");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("needs a run folder"), std::string::npos) << r.output;

  // A scenario that names the subject file: joints from the first frame.
  DefaultWith(dir, "reuse", "ik: {subject_file: " + dir + "/subject.yaml}\n");
  r = Mocap("run " + dir + "/reuse.yaml --out " + dir + "/reuse --frames 20 --calibration truth");
  ASSERT_EQ(r.status, 0) << r.output;
  m = nlohmann::json::parse(std::ifstream(dir + "/reuse/metrics.json"));
  EXPECT_EQ(m["joints"]["frames"], 20);

  // Another marker set's subject: a clear error naming the file and what differs.
  std::string subject;
  {
    std::ifstream in(dir + "/subject.yaml");
    std::stringstream ss;
    ss << in.rdbuf();
    subject = ss.str();
  }
  subject.replace(subject.find("marker_set: mocap27"), 19, "marker_set: plugin_gait");
  std::ofstream(dir + "/other_subject.yaml") << subject;
  DefaultWith(dir, "other", "ik: {subject_file: " + dir + "/other_subject.yaml}\n");
  r = Mocap("run " + dir + "/other.yaml --out " + dir + "/other --frames 5 --calibration truth");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("other_subject.yaml:3: marker_set: the subject was measured with marker "
                          "set 'plugin_gait', not 'mocap27'"),
            std::string::npos)
      << r.output;
}

// Every camera dark all capture: nothing to score is named block by block (null figures, each
// with its cause), the run exits 3, and the marker files are still written (every marker missing).
TEST(Cli, NothingFoundIsNamedNotScoredPerfect) {
  const std::string dir = testing::TempDir() + "/run_dark";
  const std::string scenario = DefaultWith(
      dir, "dark",
      "stressors: {blackouts: [{start_s: 0, duration_s: 10}]}\nobservation: {path: analytic}\n");
  const Result r =
      Mocap("run " + scenario + " --out " + dir + "/out --frames 60 --calibration truth");
  ASSERT_EQ(r.status, 3) << r.output;
  const nlohmann::json m = nlohmann::json::parse(std::ifstream(dir + "/out/metrics.json"));
  for (const char* block : {"centroid", "marker3d", "labeling", "joints"}) {
    EXPECT_TRUE(m[block].contains("reason")) << block << ": " << m[block].dump();
    EXPECT_NE(r.output.find(std::string("mocap: not computed: ") + block + ": "), std::string::npos)
        << block << r.output;
  }
  EXPECT_NE(m["labeling"]["reason"].get<std::string>().find(
                "the detector found no blob in 60 frame sets"),
            std::string::npos)
      << m["labeling"].dump();
  for (const char* figure :
       {"/centroid/rmse_px", "/marker3d/rmse_mm", "/labeling/accuracy", "/labeling/macro_f1",
        "/joints/rmse_deg_mean", "/joints/rmse_deg_max"}) {
    EXPECT_TRUE(m[nlohmann::json::json_pointer(figure)].is_null())
        << figure << " = " << m[nlohmann::json::json_pointer(figure)];
  }
  // The markers were in sight and none was found: the recalls are measured, and nothing.
  EXPECT_EQ(m["centroid"]["recall"].get<double>(), 0.0);
  EXPECT_EQ(m["marker3d"]["recall"].get<double>(), 0.0);
  std::ifstream csv(dir + "/out/markers.csv");
  std::string line;
  int rows = -1;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 60 * 27);
}

// A subject that never holds the start pose still (its measurement would take 2 s of a walk):
// every window of the capture is tried, the joints are null with the first window's reason, the
// run exits 3, and the markers are kept.
TEST(Cli, SubjectThatCannotBeMeasuredIsNamed) {
  const std::string dir = testing::TempDir() + "/run_no_subject";
  const std::string scenario =
      DefaultWith(dir, "walk", "ik: {tpose_s: 2.0}\nobservation: {path: analytic}\n");
  const Result r = Mocap("run " + scenario + " --out " + dir + "/out --calibration truth");
  ASSERT_EQ(r.status, 3) << r.output;
  EXPECT_NE(r.output.find("mocap: not computed: joints: the subject could not be measured: subject "
                          "calibration: the subject "
                          "does not hold the start pose still"),
            std::string::npos)
      << r.output;
  const nlohmann::json m = nlohmann::json::parse(std::ifstream(dir + "/out/metrics.json"));
  EXPECT_TRUE(m["joints"]["rmse_deg_mean"].is_null());
  EXPECT_FALSE(m["subject"]["measured"].get<bool>());
  EXPECT_GE(m["subject"]["attempts"].get<int>(), 2);
  EXPECT_GE(m["labeling"]["accuracy"].get<double>(), 0.999);  // the markers were fine
  EXPECT_EQ(io::ReadC3d(dir + "/out/markers.c3d").frames.size(), m["frames"].get<size_t>());
  EXPECT_FALSE(std::filesystem::exists(dir + "/out/subject.yaml"));
}

// Two subjects, S2 behind a wall no camera sees past the whole capture (late_entry.yaml's room,
// S2 walking away): S1 is labeled, measured and solved; S2 is named as never followed, nothing of
// it is scored as right (its labeling and joints are null), the pooled joints are null, and the
// run exits 3 with S1's files written.
TEST(Cli, ASubjectNoCameraSeesIsNamedAndNothingOfItIsScored) {
  const std::string dir = testing::TempDir() + "/run_unseen_subject";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::string text = ReadAll(sim::RepoRoot() + "/scenarios/late_entry.yaml");
  auto replace = [&](const std::string& from, const std::string& to) {
    const size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  replace("models_dir: ../models, marker_set: ../models/markers.yaml",
          "models_dir: " + sim::RepoRoot() + "/models, marker_set: " + sim::RepoRoot() +
              "/models/markers.yaml");
  replace("{type: walk, duration_s: 5.0, speed: 0.8}", "{type: walk, duration_s: 1.0, speed: 0.8}");
  replace("heading_deg: 270, mark_xy_m: none", "heading_deg: 90");
  replace(
      "motion: [{type: walk_line, duration_s: 2.5, speed: 1.5}, {type: tpose, duration_s: 1.5},\n"
      "              {type: turn, duration_s: 1.0}]}",
      "motion: [{type: walk_line, duration_s: 1.0, speed: 1.0}]}");
  std::ofstream(dir + "/unseen.yaml") << text;
  const Result r = Mocap("run " + dir + "/unseen.yaml --calibration truth --out " + dir + "/out");
  ASSERT_EQ(r.status, 3) << r.output;
  EXPECT_NE(r.output.find("S2: the subject was never followed"), std::string::npos) << r.output;
  const nlohmann::json m = nlohmann::json::parse(std::ifstream(dir + "/out/metrics.json"));
  const nlohmann::json& s1 = m["subjects"]["S1"];
  const nlohmann::json& s2 = m["subjects"]["S2"];
  EXPECT_TRUE(s1["subject"]["measured"].get<bool>()) << s1.dump();
  EXPECT_GE(s1["labeling"]["accuracy"].get<double>(), 0.999) << s1.dump();
  EXPECT_LE(s1["joints"]["rmse_deg_mean"].get<double>(), 1.0) << s1.dump();
  EXPECT_FALSE(s2["subject"]["measured"].get<bool>()) << s2.dump();
  EXPECT_TRUE(s2["joints"]["rmse_deg_mean"].is_null()) << s2.dump();
  EXPECT_TRUE(s2["labeling"]["accuracy"].is_null()) << s2.dump();
  EXPECT_TRUE(s2["labeling"]["macro_f1"].is_null()) << s2.dump();
  EXPECT_TRUE(m["joints"]["rmse_deg_mean"].is_null()) << m["joints"].dump();
  EXPECT_TRUE(std::filesystem::exists(dir + "/out/subjects/S1/joints.csv"));
  EXPECT_EQ(io::ReadC3d(dir + "/out/markers.c3d").frames.size(), m["frames"].get<size_t>());
}

// A subject that squats from the start and holds the start pose only later: measured from the
// first still window (not from the squat), and the figure solved from there.
TEST(Cli, SubjectIsMeasuredLaterWhenTheStartIsNotStill) {
  const std::string dir = testing::TempDir() + "/run_late_subject";
  const std::string scenario =
      DefaultWith(dir, "late", "ik: {tpose_s: 2.0}\nobservation: {path: analytic}\n",
                  "  - {type: squat, duration_s: 1.5}\n  - {type: tpose, duration_s: 3.0}\n");
  const Result r = Mocap("run " + scenario + " --out " + dir + "/out --calibration truth");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json m = nlohmann::json::parse(std::ifstream(dir + "/out/metrics.json"));
  EXPECT_TRUE(m["subject"]["measured"].get<bool>());
  EXPECT_GE(m["subject"]["attempts"].get<int>(), 2);
  EXPECT_NE(
      m["subject"]["first_failure"].get<std::string>().find("does not hold the start pose still"),
      std::string::npos);
  // The still stretch starts after the 1 s hold and the 1.5 s squat; its 2 s end no earlier.
  EXPECT_GE(m["subject"]["measured_at_frame"].get<int>(), static_cast<int>(4.5 * 262) - 1);
  EXPECT_LT(m["joints"]["rmse_deg_mean"].get<double>(), 1.0);
}

// The sweep's bad input is one line and exit 2, before any case runs.
TEST(CliSweep, BadInputIsOneLineAndExitTwo) {
  const std::string out = testing::TempDir() + "/sweep_bad";
  std::filesystem::remove_all(out);
  Result r = Mocap("sweep --cases 2 --rendered 3 --out " + out);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--rendered: must be 0 .. --cases"), std::string::npos) << r.output;
  r = Mocap("sweep --cases 0 --out " + out);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--cases: must be at least 1"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));
  r = Mocap("sweep --cases 1 --base " + out + "/nowhere.yaml --out " + out);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("nowhere.yaml"), std::string::npos) << r.output;
}

// Bad input stops before any work: no output folder is made (no timing assertion here: the
// machines are shared; ctest's timeout catches a hang).
TEST(Cli, BadInputIsOneLineAndNonZeroBeforeAnyWork) {
  const std::string dir = testing::TempDir();
  std::filesystem::remove_all(dir + "/typo_out");
  std::ofstream(dir + "/typo.yaml") << "name: t\nsubject: {}\nmotion:\n  - {type: walk, sped: 1}\n";
  Result r = Mocap("run " + dir + "/typo.yaml --out " + dir + "/typo_out");
  EXPECT_FALSE(std::filesystem::exists(dir + "/typo_out"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("typo.yaml:4: motion[0].sped: unknown key"), std::string::npos)
      << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;

  r = Mocap("run /nonexistent/s.yaml --out " + dir + "/x");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("/nonexistent/s.yaml: cannot open"), std::string::npos) << r.output;

  // A broken model file and a broken BVH clip.
  std::filesystem::create_directories(dir + "/badmodels");
  std::filesystem::copy_file(sim::RepoRoot() + "/models/studio.xml", dir + "/badmodels/studio.xml",
                             std::filesystem::copy_options::overwrite_existing);
  std::ofstream(dir + "/badmodels/humanoid.xml")
      << "<mujoco><default/><worldbody><body name=\"pelvis\"><geom size=\"1\" "
         "type=\"nope\"/></body></worldbody></mujoco>";
  std::ofstream(dir + "/badmodel.yaml")
      << "name: t\nsubject: {models_dir: badmodels, marker_set: " << sim::RepoRoot()
      << "/models/markers.yaml}\nmotion: [{type: walk}]\n";
  r = Mocap("run " + dir + "/badmodel.yaml --out " + dir + "/y");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("humanoid.xml"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;

  std::ofstream(dir + "/broken.bvh") << "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n";
  std::ofstream(dir + "/badbvh.yaml")
      << "name: t\nsubject: {models_dir: " << sim::RepoRoot()
      << "/models, marker_set: " << sim::RepoRoot()
      << "/models/markers.yaml}\nmotion: [{type: bvh, file: broken.bvh}]\n";
  r = Mocap("run " + dir + "/badbvh.yaml --out " + dir + "/z");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("broken.bvh:"), std::string::npos) << r.output;

  r = Mocap("simulate");
  EXPECT_EQ(r.status, 2);

  std::filesystem::remove_all(dir + "/observation_out");
  r = Mocap("run " + sim::RepoRoot() + "/scenarios/default.yaml --observation drawn --out " + dir +
            "/observation_out");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--observation: expected rendered or analytic, got 'drawn'"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/observation_out"));
}

}  // namespace
}  // namespace mocap

namespace mocap {
namespace {

// Ctrl-C stops a run cleanly: a non-zero exit, and what it wrote is valid (metrics for the frames
// done, CSVs with whole rows for exactly those frames).
TEST(Cli, InterruptedRunKeepsValidOutput) {
  const std::string dir = testing::TempDir() + "/interrupted";
  std::filesystem::remove_all(dir);
  const char* bin = std::getenv("MOCAP_BIN");
  const std::string cmd = "timeout --preserve-status -s INT 3 " +
                          std::string(bin ? bin : "build/bin") + "/mocap run " + sim::RepoRoot() +
                          "/scenarios/default.yaml --calibration truth --out " + dir +
                          " > /dev/null 2>&1 < /dev/null";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  std::ifstream f(dir + "/metrics.json");
  const nlohmann::json m = nlohmann::json::parse(f);
  EXPECT_TRUE(m["interrupted"].get<bool>());
  const int64_t frames = m["frames"].get<int64_t>();
  EXPECT_GT(frames, 0);
  EXPECT_LT(frames, 787);
  std::ifstream qpos(dir + "/truth_qpos.csv");
  std::string line;
  int64_t rows = -1;  // header
  size_t columns = 0;
  while (std::getline(qpos, line)) {
    const size_t c = std::count(line.begin(), line.end(), ',');
    if (rows >= 0) {
      EXPECT_EQ(c, columns) << "a partial row";
    }
    columns = c;
    ++rows;
  }
  EXPECT_EQ(rows, frames);
  // The markers, read back by their readers: every frame done, in the CSV and the C3D.
  EXPECT_EQ(static_cast<int64_t>(io::ReadMarkersCsv(dir + "/markers.csv", 262).frames.size()),
            frames);
  EXPECT_EQ(static_cast<int64_t>(io::ReadC3d(dir + "/markers.c3d").frames.size()), frames);

  // Interrupted while calibrating from the wand session (the default): metrics for no frames.
  const std::string early = dir + "_calibrating";
  const std::string cmd2 =
      "timeout --preserve-status -s INT 2 " + std::string(bin ? bin : "build/bin") + "/mocap run " +
      sim::RepoRoot() + "/scenarios/default.yaml --out " + early + " > /dev/null 2>&1 < /dev/null";
  const int status2 = std::system(cmd2.c_str());
  ASSERT_TRUE(WIFEXITED(status2));
  EXPECT_EQ(WEXITSTATUS(status2), 1);
  const nlohmann::json m2 = nlohmann::json::parse(std::ifstream(early + "/metrics.json"));
  EXPECT_TRUE(m2["interrupted"].get<bool>());
  EXPECT_EQ(m2["frames"], 0);
}

}  // namespace
}  // namespace mocap
