#include "io/subjects_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "core/error.h"

namespace mocap::io {
namespace {

std::string SubjectsTemp(const std::string& name) {
  const std::string dir = testing::TempDir() + "/subjects_file_" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  return dir + "/" + name;
}

std::string SubjectsFileErrorOf(const std::string& text) {
  const std::string path = SubjectsTemp("bad.yaml");
  std::ofstream(path) << text;
  try {
    ReadSubjects(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// Marks drawn at random, one in three none (a subject labeled wherever it stands).
TEST(SubjectsFile, RandomMarksReadBackAsWritten) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> at(-3, 3);
  std::vector<SubjectMark> written;
  for (int k = 0; k < 9; ++k) {
    SubjectMark m{"S" + std::to_string(k + 1), std::nullopt};
    if (rng() % 3 != 0) m.start_xy_m = Eigen::Vector2d(at(rng), at(rng));
    written.push_back(m);
  }
  const std::string path = SubjectsTemp("subjects.yaml");
  WriteSubjects(written, path);
  const std::vector<SubjectMark> read = ReadSubjects(path);
  ASSERT_EQ(read.size(), written.size());
  for (size_t k = 0; k < read.size(); ++k) {
    EXPECT_EQ(read[k].name, written[k].name);
    ASSERT_EQ(read[k].start_xy_m.has_value(), written[k].start_xy_m.has_value()) << written[k].name;
    if (read[k].start_xy_m) {
      EXPECT_LT((*read[k].start_xy_m - *written[k].start_xy_m).norm(), 1e-9);
    }
  }
}

// One subject keeps the marker set's labels and the output folder; several are NAME:MARKER
// and subjects/NAME/.
TEST(SubjectsFile, NamesOfOneSubjectAndOfSeveral) {
  MarkerSet set;
  set.markers = {MarkerSpec{}, MarkerSpec{}};
  set.markers[0].name = "LASI";
  set.markers[1].name = "RASI";
  EXPECT_EQ(SubjectMarkerLabels(set, {}), (std::vector<std::string>{"LASI", "RASI"}));
  EXPECT_EQ(SubjectMarkerLabels(set, {"S1"}), (std::vector<std::string>{"LASI", "RASI"}));
  EXPECT_EQ(SubjectMarkerLabels(set, {"a", "b"}),
            (std::vector<std::string>{"a:LASI", "a:RASI", "b:LASI", "b:RASI"}));
  EXPECT_EQ(SubjectDir("out", ""), "out");
  EXPECT_EQ(SubjectDir("out", "S2"), "out/subjects/S2");
  EXPECT_TRUE(IsPlainName("dancer_2-b"));
  for (const char* bad : {"", "a b", "S1:x", "../up", "é"}) EXPECT_FALSE(IsPlainName(bad)) << bad;
}

TEST(SubjectsFile, BadFilesAreNamed) {
  const std::string head = "format: mocap-subjects\nversion: 1\n";
  EXPECT_NE(SubjectsFileErrorOf(head + "subjects: []\n").find("subjects: no subjects"),
            std::string::npos);
  std::string msg = SubjectsFileErrorOf(
      head + "subjects:\n  - {name: a, start_xy_m: [0, 0]}\n  - {name: a, start_xy_m: [1, 0]}\n");
  EXPECT_NE(msg.find("bad.yaml:5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("a second subject named 'a'"), std::string::npos) << msg;
  msg = SubjectsFileErrorOf(head + "subjects:\n  - {name: a, start_xy_m: [0, 0, 1]}\n");
  EXPECT_NE(msg.find("start_xy_m: expected [x, y] in metres, or none"), std::string::npos) << msg;
  msg = SubjectsFileErrorOf(head + "subjects:\n  - {name: a, start_xy_m: nowhere}\n");
  EXPECT_NE(msg.find("start_xy_m:"), std::string::npos) << msg;
  msg = SubjectsFileErrorOf(head + "subjects:\n  - {name: \"a b\", start_xy_m: [0, 0]}\n");
  EXPECT_NE(msg.find("a subject's name is letters"), std::string::npos) << msg;
  msg = SubjectsFileErrorOf(head + "subjects:\n  - {name: a, start: [0, 0]}\n");
  EXPECT_NE(msg.find("start"), std::string::npos) << msg;
  msg = SubjectsFileErrorOf("format: mocap-rigid-bodies\nversion: 1\nsubjects: []\n");
  EXPECT_NE(msg.find("expected 'mocap-subjects'"), std::string::npos) << msg;
}

}  // namespace
}  // namespace mocap::io
