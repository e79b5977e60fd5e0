// MarkerSet: the repository's set read whole; every broken file refused naming file, line and
// what is wrong.

#include "core/marker_set.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <set>
#include <string>

#include "core/error.h"

namespace mocap {
namespace {

std::string RepoFile(const std::string& relative) {
  const char* root = std::getenv("MOCAP_ROOT");
  return std::string(root != nullptr ? root : ".") + "/" + relative;
}

std::string Write(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + "/marker_set_" + name;
  std::ofstream(path) << text;
  return path;
}

// The error a file gives, or "" when it loads.
std::string ErrorOf(const std::string& path) {
  try {
    MarkerSet::Load(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(MarkerSet, TheRepositorysSetLoadsWhole) {
  const MarkerSet set = MarkerSet::Load(RepoFile("models/markers.yaml"));
  EXPECT_EQ(set.size(), 27);
  std::set<std::string> names;
  for (int i = 0; i < set.size(); ++i) {
    names.insert(set.markers[i].name);
    EXPECT_EQ(set.Find(set.markers[i].name), i);
    EXPECT_FALSE(set.markers[i].body.empty());
    EXPECT_LE(set.markers[i].offset.norm(), 1.0);
  }
  EXPECT_EQ(names.size(), 27u);
  EXPECT_EQ(set.Find("no such marker"), -1);
  EXPECT_GE(set.diameter_m, 0.003);
}

TEST(MarkerSet, BrokenFilesNameFileLineAndWhat) {
  const std::string head = "version: 1\nset: s\ndiameter_m: 0.02\n";
  const struct {
    std::string name, text, words;
  } cases[] = {
      {"version.yaml",
       "version: 2\nset: s\ndiameter_m: 0.02\nmarkers: [{name: A, body: b, offset: [0, 0, 0]}]\n",
       "marker_set_version.yaml:1: version: unsupported version (expected 1)"},
      {"diameter.yaml",
       "version: 1\nset: s\ndiameter_m: 0.2\nmarkers: [{name: A, body: b, offset: [0, 0, 0]}]\n",
       "marker_set_diameter.yaml:3: diameter_m: marker diameter must be within 3 mm .. 50 mm"},
      {"twice.yaml",
       head + "markers:\n  - {name: A, body: b, offset: [0, 0, 0]}\n  - {name: A, body: c, offset: "
              "[0, 0, 0]}\n",
       "duplicate marker name 'A'"},
      {"far.yaml", head + "markers:\n  - {name: A, body: b, offset: [2, 0, 0]}\n",
       "offset further than 1 m from its body"},
      {"empty_name.yaml", head + "markers:\n  - {name: '', body: b, offset: [0, 0, 0]}\n",
       "empty marker name"},
      {"none.yaml", head + "markers: []\n", "no markers"},
      {"unknown_key.yaml",
       head + "markers:\n  - {name: A, body: b, offset: [0, 0, 0], colour: red}\n", "colour"},
  };
  for (const auto& c : cases) {
    const std::string message = ErrorOf(Write(c.name, c.text));
    EXPECT_NE(message.find(c.words), std::string::npos) << c.name << ": " << message;
    EXPECT_NE(message.find("marker_set_" + c.name), std::string::npos) << c.name << ": " << message;
  }
  EXPECT_NE(ErrorOf(testing::TempDir() + "/marker_set_missing.yaml"), "");
}

}  // namespace
}  // namespace mocap
