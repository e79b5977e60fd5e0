// `mocap plan` end to end: a room planned, its files read back (the plan's scenario and the
// ring's load as scenarios, rig.yaml as a rig block), and bad input refused by name.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "scenarios/scenario.h"
#include "tests/command.h"

namespace mocap {
namespace {

using test::CommandResult;
using test::Mocap;
namespace fs = std::filesystem;

std::string Root() {
  const char* root = std::getenv("MOCAP_ROOT");
  return root ? root : ".";
}

std::string Fresh(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("plan_cli_test_" + name);
  fs::remove_all(dir);
  return dir.string();
}

std::string ReadAll(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string Write(const std::string& name, const std::string& text) {
  const std::string path = (fs::temp_directory_path() / ("plan_cli_test_" + name)).string();
  std::ofstream(path) << text;
  return path;
}

TEST(CliPlan, PlansTheStudioAndWritesFilesTheTwinReads) {
  const std::string out = Fresh("studio");
  const CommandResult r =
      Mocap("plan " + Root() + "/scenarios/rooms/studio_6x5.yaml --cameras 8 --seed 3 --out " +
            out + " --models " + Root() + "/models");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("start 6/6"), std::string::npos) << "progress per start: " << r.output;
  EXPECT_NE(r.output.find("ring"), std::string::npos);
  const nlohmann::json plan = nlohmann::json::parse(ReadAll(out + "/plan.json"));
  EXPECT_EQ(plan["cameras"], 8);
  EXPECT_EQ(plan["predicted"]["coverage_share"].get<double>(), 1.0);
  EXPECT_GT(plan["predicted"]["mean_rmse_mm"].get<double>(), 0);
  ASSERT_EQ(plan["camera_list"].size(), 8u);
  ASSERT_TRUE(plan["ring"]["predicted"].contains("coverage_share"));
  EXPECT_EQ(plan["ring"]["cameras"].size(), 8u);
  // The plan's scenario is the planned rig, camera for camera.
  const scenarios::Scenario s = scenarios::LoadScenario(out + "/plan_scenario.yaml");
  ASSERT_EQ(s.camera_list.size(), 8u);
  for (size_t i = 0; i < 8; ++i) {
    const nlohmann::json& c = plan["camera_list"][i];
    EXPECT_EQ(s.camera_list[i].name, c["name"].get<std::string>());
    EXPECT_NEAR(s.camera_list[i].position_m.x(), c["position_m"][0].get<double>(), 1e-3);
    EXPECT_NEAR(s.camera_list[i].focal_px, c["focal_px"].get<double>(), 1e-3);
    EXPECT_EQ(s.camera_list[i].width, c["width"].get<int>());
  }
  EXPECT_EQ(scenarios::LoadScenario(out + "/ring_scenario.yaml").camera_list.size(), 8u);
  // rig.yaml is a rig block: a scenario made of it and the default's other keys loads.
  std::string text = ReadAll(Root() + "/scenarios/default.yaml");
  const size_t rig = text.find("rig:"), subject = text.find("subject:");
  ASSERT_NE(rig, std::string::npos);
  std::string models = Root() + "/models";
  text = text.substr(0, rig) + ReadAll(out + "/rig.yaml") + text.substr(subject);
  for (const std::string key : {"models_dir: ../models", "marker_set: ../models/markers.yaml"}) {
    const size_t at = text.find(key);
    ASSERT_NE(at, std::string::npos);
    text.replace(at, key.size(),
                 key.substr(0, key.find(':') + 2) + models + key.substr(key.find("../models") + 9));
  }
  EXPECT_EQ(scenarios::LoadScenario(Write("from_rig.yaml", text)).camera_list.size(), 8u);
  for (const char* png : {"coverage.png", "accuracy.png"}) {
    const std::string bytes = ReadAll(out + "/" + png);
    EXPECT_GT(bytes.size(), 10000u) << png;
    EXPECT_EQ(bytes.substr(1, 3), "PNG") << png;
  }
}

TEST(CliPlan, BadRoomsAndLensesAreRefusedByName) {
  const std::string out = Fresh("bad");
  const std::string models = " --models " + Root() + "/models --out " + out;
  const std::string no_mounts = Write(
      "no_mounts.yaml", "room: {size_m: [6, 5, 3]}\nvolume: {shape: box, size_m: [3, 3, 2]}\n");
  CommandResult r = Mocap("plan " + no_mounts + models);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("no mounting surface"), std::string::npos) << r.output;

  const std::string outside =
      Write("outside.yaml",
            "room: {size_m: [6, 5, 3]}\nmounts: [{type: ceiling}]\n"
            "volume: {shape: cylinder, centre_m: [2, 2, 1], radius_m: 1.5, height_m: 2}\n");
  r = Mocap("plan " + outside + models);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("outside the room"), std::string::npos) << r.output;

  const std::string lenses =
      Write("lenses.yaml", "lenses:\n  - {name: webcam, width: 64, height: 48, fov_deg: 60}\n");
  r = Mocap("plan " + Root() + "/scenarios/rooms/studio_6x5.yaml --lenses " + lenses + models);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("lens 'webcam'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("cannot see the volume from any mount"), std::string::npos) << r.output;

  r = Mocap("plan " + Root() + "/scenarios/rooms/nothing_here.yaml" + models);
  EXPECT_EQ(r.status, 2) << r.output;
  r = Mocap("plan " + Root() + "/scenarios/rooms/studio_6x5.yaml --cameras 1" + models);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--cameras"), std::string::npos) << r.output;
}

// Too few cameras for the volume: the plan is written and the shortfall named, exit 3.
TEST(CliPlan, APlanShortOfTheViewsNeededIsWrittenAndSaysSo) {
  const std::string out = Fresh("short");
  const CommandResult r =
      Mocap("plan " + Root() + "/scenarios/rooms/studio_6x5.yaml --cameras 2 --starts 1 --out " +
            out + " --models " + Root() + "/models");
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_NE(r.output.find("seen by fewer than 3 cameras"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(out + "/plan.json"));
  EXPECT_TRUE(fs::exists(out + "/coverage.png"));
}

}  // namespace
}  // namespace mocap
