// `mocap calibrate` end to end, run as a user would run it: the twin's calibration session, its
// detections calibrated again, L-frames that cannot be fitted or are seen by one camera, bad input.
// One process: the tests share one filmed session (12 s to make).

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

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

// One calibration run of the twin's session, cut to 900 frame sets (the L-frame and 3 s of
// wand), shared by the tests (one folder per process: two test runs may overlap).
const std::string& CalibrationDir() {
  static const std::string dir = [] {
    const std::string d = testing::TempDir() + "/calibrate_scenario_" + std::to_string(getpid());
    std::filesystem::remove_all(d);
    const Result r = Mocap("calibrate " + sim::RepoRoot() + "/scenarios/calibration.yaml --out " +
                           d + " --frames 900");
    EXPECT_EQ(r.status, 0) << r.output;
    return d;
  }();
  return dir;
}

TEST(CliCalibrate, ScenarioGivesCalibrationAndReport) {
  const std::string& dir = CalibrationDir();
  const nlohmann::json report = nlohmann::json::parse(ReadAll(dir + "/calibration_report.json"));
  EXPECT_EQ(report["world_frame"], "lframe");
  EXPECT_GT(report["wand_frames_used"].get<int>(), 700);
  EXPECT_LT(report["reprojection_rms_px"].get<double>(),
            1.2 * report["detector_rms_px"].get<double>());
  EXPECT_NEAR(report["wand_length_mm"]["mean"].get<double>(), 500.0, 0.3);
  EXPECT_LT(report["wand_length_mm"]["std"].get<double>(), 0.3);
  // What each camera's detector chose: the default sensor's thresholds, from its background.
  ASSERT_EQ(report["detection"]["cameras"].size(), 6u);
  for (const auto& c : report["detection"]["cameras"]) {
    EXPECT_TRUE(c["estimated"].get<bool>());
    EXPECT_EQ(c["seed_threshold"], 40);
    EXPECT_EQ(c["grow_threshold"], 14);
    EXPECT_NEAR(c["background"]["black_dn"].get<double>(), 6, 0.5);
    EXPECT_NEAR(c["background"]["noise_dn"].get<double>(), 1.04, 0.1);
  }
  EXPECT_LT(report["lframe"]["residual_mm"].get<double>(), 1.0);
  EXPECT_FALSE(report["lframe"].contains("problem"));
  ASSERT_EQ(report["cameras"].size(), 6u);
  for (const auto& c : report["cameras"]) {
    EXPECT_TRUE(c["calibrated"].get<bool>()) << c.dump();
    EXPECT_GT(c["world_residual_mm"].get<double>(), 0.0);
    EXPECT_LT(c["truth"]["center_error_mm"].get<double>(), 2.0) << c.dump();
    EXPECT_LT(c["truth"]["rotation_error_deg"].get<double>(), 0.05) << c.dump();
  }
  // The calibration file is a YAML document any reader takes: six cameras, each with its model.
  const std::string yaml = ReadAll(dir + "/calibration.yaml");
  EXPECT_NE(yaml.find("format: mocap-calibration"), std::string::npos);
  size_t cameras = 0;
  for (size_t at = yaml.find("model: PIXEL_RADIAL"); at != std::string::npos;
       at = yaml.find("model: PIXEL_RADIAL", at + 1))
    ++cameras;
  EXPECT_EQ(cameras, 6u);
}

TEST(CliCalibrate, DetectionsCsvCalibratesAgainAndNamesACameraThatNeverSeesTheWand) {
  const std::string& dir = CalibrationDir();
  const std::string again = testing::TempDir() + "/calibrate_csv_" + std::to_string(getpid());
  // The whole file: same result from the detections alone, starting from the nominal lens.
  Result r = Mocap("calibrate " + dir + "/detections.csv --out " + again + " --initial " + dir +
                   "/calibration_true.yaml --truth " + dir + "/calibration_true.yaml --tools " +
                   sim::RepoRoot() + "/models/calibration_tools.yaml");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("centre_mm"), std::string::npos) << r.output;
  // Without cam2's rows: cam2 is named, the other five are written; exit 3.
  std::ifstream in(dir + "/detections.csv");
  std::ofstream out(again + "/no_cam2.csv");
  std::string line;
  while (std::getline(in, line)) {
    if (line.find(",cam2,") == std::string::npos) out << line << "\n";
  }
  out.close();
  r = Mocap("calibrate " + again + "/no_cam2.csv --out " + again + "/no_cam2 --initial " + dir +
            "/calibration_true.yaml --tools " + sim::RepoRoot() + "/models/calibration_tools.yaml");
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_NE(r.output.find("cam2        0  not calibrated: never sees the wand"), std::string::npos)
      << r.output;
  const std::string yaml = ReadAll(again + "/no_cam2/calibration.yaml");
  EXPECT_EQ(yaml.find("name: cam2"), std::string::npos);
  EXPECT_NE(yaml.find("name: cam5"), std::string::npos);
}

// An L-frame that is not the one the tools file describes (its long arm 5 cm longer in the file):
// the fit is refused by name, exit 3, and the calibration and its report are still written.
TEST(CliCalibrate, LFrameThatCannotBeFittedIsNamedAndExitsThree) {
  const std::string& dir = CalibrationDir();
  const std::string out = testing::TempDir() + "/calibrate_bad_lframe_" + std::to_string(getpid());
  std::filesystem::create_directories(out);
  std::string tools = ReadAll(sim::RepoRoot() + "/models/calibration_tools.yaml");
  const std::string l2 = "{name: L2, body: lframe, offset: [0.800,";
  ASSERT_NE(tools.find(l2), std::string::npos);
  tools.replace(tools.find(l2), l2.size(), "{name: L2, body: lframe, offset: [0.850,");
  std::ofstream(out + "/tools.yaml") << tools;
  const Result r = Mocap("calibrate " + dir + "/detections.csv --out " + out + " --initial " + dir +
                         "/calibration_true.yaml --tools " + out + "/tools.yaml");
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_NE(r.output.find("mocap: the calibration's world cannot be trusted: L-frame residual"),
            std::string::npos)
      << r.output;
  const nlohmann::json report =
      nlohmann::json::parse(std::ifstream(out + "/calibration_report.json"));
  EXPECT_GT(report["lframe"]["residual_mm"].get<double>(), 2.0);
  EXPECT_NE(report["lframe"]["problem"].get<std::string>().find("L-frame residual"),
            std::string::npos);
  EXPECT_TRUE(report["lframe"]["left_out"].empty());  // no set of cameras fits it: none is blamed
  EXPECT_GT(std::filesystem::file_size(out + "/calibration.yaml"), 100u);
}

// The L-frame (the session's first 0.5 s, 131 frames) seen by one camera only: the world is
// that camera's frame, not the floor's: named, exit 3, the calibration still written.
TEST(CliCalibrate, AnLFrameSeenByOneCameraLeavesNoFloorAndExitsThree) {
  const std::string& dir = CalibrationDir();
  const std::string out =
      testing::TempDir() + "/calibrate_one_lframe_view_" + std::to_string(getpid());
  std::filesystem::create_directories(out);
  std::ifstream in(dir + "/detections.csv");
  std::ofstream filtered(out + "/detections.csv");
  std::string line;
  std::getline(in, line);
  filtered << line << "\n";
  while (std::getline(in, line)) {
    const int frame = std::stoi(line.substr(0, line.find(',')));
    if (frame >= 131 || line.find(",cam0,") != std::string::npos) filtered << line << "\n";
  }
  filtered.close();
  const Result r =
      Mocap("calibrate " + out + "/detections.csv --out " + out + "/cal --initial " + dir +
            "/calibration_true.yaml --tools " + sim::RepoRoot() + "/models/calibration_tools.yaml");
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_NE(r.output.find("mocap: no L-frame was fitted (seen by fewer than two cameras): "
                          "calibration.yaml is in camera "),
            std::string::npos)
      << r.output;
  EXPECT_GT(std::filesystem::file_size(out + "/cal/calibration.yaml"), 100u);
}

TEST(CliCalibrate, BadInputIsOneClearLineAndExitTwo) {
  const std::string dir = testing::TempDir() + "/calibrate_bad";
  std::filesystem::create_directories(dir);
  const std::string scenario = sim::RepoRoot() + "/scenarios/calibration.yaml";
  const std::string tools = " --tools " + sim::RepoRoot() + "/models/calibration_tools.yaml";
  // Too few wand frames: the L-frame and 100 frames of wand.
  Result r = Mocap("calibrate " + scenario + " --out " + dir + "/short --frames 250");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("too few wand frames: the wand was seen by two or more cameras in"),
            std::string::npos)
      << r.output;
  // A corrupt calibration file as the first guess.
  std::ofstream(dir + "/corrupt.yaml")
      << "format: mocap-calibration\nversion: 1\nfps: 262\ncameras: [\n";
  r = Mocap("calibrate " + CalibrationDir() + "/detections.csv --out " + dir + "/x --initial " +
            dir + "/corrupt.yaml" + tools);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("corrupt.yaml"), std::string::npos) << r.output;
  // An unknown camera model in it.
  std::string good = ReadAll(CalibrationDir() + "/calibration_true.yaml");
  good.replace(good.find("PIXEL_RADIAL"), 12, "FISHEYE_XYZ");
  std::ofstream(dir + "/unknown_model.yaml") << good;
  r = Mocap("calibrate " + CalibrationDir() + "/detections.csv --out " + dir + "/x --initial " +
            dir + "/unknown_model.yaml" + tools);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("unknown camera model 'FISHEYE_XYZ'"), std::string::npos) << r.output;
  // A bad row in the detections.
  std::ofstream(dir + "/bad.csv")
      << "frame,camera,u_px,v_px,merged\n1,cam0,10.5,20.25,0\n1,cam9,1,2,0\n";
  r = Mocap("calibrate " + dir + "/bad.csv --out " + dir + "/x --initial " + CalibrationDir() +
            "/calibration_true.yaml" + tools);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("bad.csv:3: camera 'cam9' is not in the rig"), std::string::npos)
      << r.output;
  // A recording without --initial; a humanoid scenario.
  r = Mocap("calibrate " + dir + "/bad.csv --out " + dir + "/x");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--initial FILE is needed"), std::string::npos) << r.output;
  r = Mocap("calibrate " + kDefault + " --out " + dir + "/x");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("calibration needs subject.kind: calibration_tools"), std::string::npos)
      << r.output;
}

}  // namespace
}  // namespace mocap
