#pragma once
// The message LoadScenario gives for a scenario file's text, for the tests of its keys: the text
// written as `file_name` in a folder of this process's own (ctest runs the tests side by side,
// each in a process); empty when it loads.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"
#include "scenarios/scenario.h"

namespace mocap::scenarios {

inline std::string LoadErrorOf(const std::string& text, const std::string& file_name) {
  const std::string dir = testing::TempDir() + "/scenario_files_" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/" + file_name;
  std::ofstream(path) << text;
  try {
    LoadScenario(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace mocap::scenarios
