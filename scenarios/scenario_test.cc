#include "scenarios/scenario.h"

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>

#include "core/error.h"
#include "sim/test_support.h"

namespace mocap::scenarios {
namespace {

TEST(Scenario, DefaultLoads) {
  const Scenario s = LoadScenario(sim::RepoRoot() + "/scenarios/default.yaml");
  EXPECT_EQ(s.name, "default");
  EXPECT_EQ(s.rig.cameras, 6);
  EXPECT_EQ(s.motion.size(), 1u);
  EXPECT_EQ(s.motion[0].type, "walk");
}

std::string ErrorOf(const std::string& text) {
  const std::string path = testing::TempDir() + "/bad_scenario.yaml";
  std::ofstream(path) << text;
  try {
    LoadScenario(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Scenario, ErrorsNameFileLineAndKeyFast) {
  const auto start = std::chrono::steady_clock::now();
  std::string msg = ErrorOf("name: x\nsubject: {}\nmotion:\n  - {type: walk, durration_s: 2}\n");
  EXPECT_NE(msg.find("bad_scenario.yaml:4"), std::string::npos) << msg;
  EXPECT_NE(msg.find("motion[0].durration_s: unknown key"), std::string::npos) << msg;
  msg = ErrorOf("name: x\nsubject: {}\nmotion:\n  - {type: moonwalk}\n");
  EXPECT_NE(msg.find("motion[0].type: unknown motion type 'moonwalk'"), std::string::npos) << msg;
  msg = ErrorOf("name: x\nsubject: {height_m: 3.5}\nmotion: [{type: walk}]\n");
  EXPECT_NE(msg.find("subject.height_m"), std::string::npos) << msg;
  msg = ErrorOf("name: x\nrig: {cameras: 0}\nsubject: {}\nmotion: [{type: walk}]\n");
  EXPECT_NE(msg.find(":2: rig: cameras must be"), std::string::npos) << msg;
  msg = ErrorOf("name: x\nsubject: {}\nmotion: [{type: walk}]\nrender: {backend: vulkan}\n");
  EXPECT_NE(msg.find("render.backend"), std::string::npos) << msg;
  msg = ErrorOf("name: x\nsubject: {}\nmotion: [{type: walk}]\nprops:\n  - {name: p, shape: cone, position_m: [0, 0, 1], size_m: [1, 1]}\n");
  EXPECT_NE(msg.find("bad_scenario.yaml:5: props[0].shape"), std::string::npos) << msg;
  msg = ErrorOf("name: x\nsubject: {}\nmotion: [{type: walk}]\nprops:\n  - {name: p, shape: cylinder, position_m: [0, 0, 1], size_m: [1, 1, 1]}\n");
  EXPECT_NE(msg.find("props[0].size_m: expected [radius, half height]"), std::string::npos) << msg;
  EXPECT_NE(ErrorOf("name: [x\n").find("YAML syntax error"), std::string::npos);
  EXPECT_NE(ErrorOf("").find("empty document"), std::string::npos);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
}

}  // namespace
}  // namespace mocap::scenarios
