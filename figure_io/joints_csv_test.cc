// joints.csv and joint_centres.csv written frame by frame and read back: random poses' DOF and
// joint centres come back to the digits written, a row cut short by an interrupted session is
// dropped, and every malformed file is refused naming the file, the line and the field.

#include "figure_io/joints_csv.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "figure_io/test_figures.h"

namespace mocap::figure_io {
namespace {

class JointsCsv : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("joints_csv_test_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string File(const std::string& name) const { return (dir_ / name).string(); }
  void Write(const std::string& path, const std::string& text) const {
    std::ofstream(path, std::ios::binary) << text;
  }
  // The InputError's message ReadJointCentresCsv gives for a file of this text ("" when none).
  std::string ReadError(const std::string& text) const {
    const std::string path = File("bad.csv");
    Write(path, text);
    try {
      ReadJointCentresCsv(path);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }

  const ik::Figure figure_ = Subject();
  std::filesystem::path dir_;
};

// A random pose of the figure: the root anywhere in the studio, every joint turned.
ik::Pose JointsCsvRandomPose(const ik::Figure& figure, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> angle(-0.6, 0.6), place(-2, 2);
  std::vector<double> dofs(figure.num_dofs());
  for (size_t k = 0; k < dofs.size(); ++k) dofs[k] = k < 3 ? place(*rng) : angle(*rng);
  return ik::Pose::FromDofs(figure, dofs);
}

std::vector<std::string> JointsCsvFields(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream in(line);
  std::string f;
  while (std::getline(in, f, ',')) fields.push_back(f);
  return fields;
}

std::vector<std::string> JointsCsvLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

TEST_F(JointsCsv, WrittenFilesReadBackToTheSamePosesAndCentres) {
  std::mt19937_64 rng(71);
  std::vector<int64_t> ids;
  std::vector<ik::IkResult> results;
  {
    JointsCsvWriter writer(File("joints.csv"), File("joint_centres.csv"), figure_);
    int64_t id = 1000;
    for (int f = 0; f < 40; ++f) {
      id += std::uniform_int_distribution<int>(1, 5)(rng);  // frames skipped when not solved
      ik::IkResult r;
      r.pose = JointsCsvRandomPose(figure_, &rng);
      r.placed = figure_.Place(r.pose);
      r.marker_rms_m = std::uniform_real_distribution<double>(0, 0.01)(rng);
      writer.Append(id, r);
      ids.push_back(id);
      results.push_back(r);
    }
  }
  const JointCentresTrack track = ReadJointCentresCsv(File("joint_centres.csv"));
  ASSERT_EQ(track.segments.size(), figure_.segments.size());
  for (size_t s = 0; s < figure_.segments.size(); ++s)
    EXPECT_EQ(track.segments[s], figure_.segments[s].name);
  ASSERT_EQ(track.frames, ids);
  for (size_t f = 0; f < ids.size(); ++f) {
    ASSERT_EQ(track.centres[f].size(), figure_.segments.size());
    for (size_t s = 0; s < figure_.segments.size(); ++s) {
      EXPECT_LT((track.centres[f][s] - results[f].placed.joint_centre[s]).norm(), 1e-8)
          << f << " " << s;
    }
  }
  // joints.csv: the documented header, and each row's DOF give the pose back.
  const std::vector<std::string> lines = JointsCsvLines(File("joints.csv"));
  ASSERT_EQ(lines.size(), ids.size() + 1);
  std::vector<std::string> header = {"frame"};
  for (const std::string& name : figure_.DofNames()) header.push_back(name);
  header.push_back("residual_rms_mm");
  EXPECT_EQ(JointsCsvFields(lines[0]), header);
  for (size_t f = 0; f < ids.size(); ++f) {
    const std::vector<std::string> fields = JointsCsvFields(lines[f + 1]);
    ASSERT_EQ(fields.size(), header.size()) << lines[f + 1];
    EXPECT_EQ(std::stoll(fields[0]), ids[f]);
    std::vector<double> dofs;
    for (size_t k = 1; k + 1 < fields.size(); ++k) dofs.push_back(std::stod(fields[k]));
    const ik::PoseInWorld back = figure_.Place(ik::Pose::FromDofs(figure_, dofs));
    for (size_t m = 0; m < back.marker.size(); ++m) {
      EXPECT_LT((back.marker[m] - results[f].placed.marker[m]).norm(), 1e-7)
          << "frame " << f << " marker " << m;
    }
    EXPECT_NEAR(std::stod(fields.back()), 1000 * results[f].marker_rms_m, 1e-7);
  }
}

TEST_F(JointsCsv, NoCentresPathWritesNoCentresFile) {
  std::mt19937_64 rng(72);
  {
    JointsCsvWriter writer(File("joints.csv"), "", figure_);
    ik::IkResult r;
    r.pose = JointsCsvRandomPose(figure_, &rng);
    r.placed = figure_.Place(r.pose);
    writer.Append(7, r);
  }
  EXPECT_EQ(JointsCsvLines(File("joints.csv")).size(), 2u);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir_),
                          std::filesystem::directory_iterator()),
            1);
}

TEST_F(JointsCsv, EveryRowIsOnDiskAsSoonAsItIsAppended) {
  std::mt19937_64 rng(73);
  JointsCsvWriter writer(File("joints.csv"), File("joint_centres.csv"), figure_);
  for (int f = 0; f < 5; ++f) {
    ik::IkResult r;
    r.pose = JointsCsvRandomPose(figure_, &rng);
    r.placed = figure_.Place(r.pose);
    writer.Append(f, r);
    // Read while the writer is open: a session killed now keeps these rows.
    EXPECT_EQ(ReadJointCentresCsv(File("joint_centres.csv")).frames.size(),
              static_cast<size_t>(f + 1));
    EXPECT_EQ(JointsCsvLines(File("joints.csv")).size(), static_cast<size_t>(f + 2));
  }
}

TEST_F(JointsCsv, FileThatCannotBeMadeIsNamed) {
  const std::string nowhere = File("no_such_folder/joints.csv");
  for (const auto& [joints, centres] :
       std::vector<std::pair<std::string, std::string>>{{nowhere, ""}, {File("j.csv"), nowhere}}) {
    try {
      JointsCsvWriter writer(joints, centres, figure_);
      FAIL() << "made " << nowhere;
    } catch (const RuntimeFailure& e) {
      EXPECT_EQ(std::string(e.what()), nowhere + ": cannot write");
    }
  }
}

TEST_F(JointsCsv, RowCutShortAtAnyPlaceIsDropped) {
  const std::string whole =
      "frame,a_x,a_y,a_z,b_x,b_y,b_z\n1,0.1,0.2,0.3,0.4,0.5,0.6\n2,1.5,-2.25,3e-3,4,5,6\n";
  const size_t last_row = whole.find("\n2,") + 1;
  const size_t last_field = whole.rfind(',') + 1;
  for (size_t n = last_row; n < last_field; ++n) {
    Write(File("cut.csv"), whole.substr(0, n));
    const JointCentresTrack track = ReadJointCentresCsv(File("cut.csv"));
    ASSERT_EQ(track.frames, std::vector<int64_t>{1})
        << "cut at " << n << ": " << whole.substr(last_row, n - last_row);
    EXPECT_EQ(track.centres[0][1], Eigen::Vector3d(0.4, 0.5, 0.6));
  }
  Write(File("whole.csv"), whole);
  const JointCentresTrack track = ReadJointCentresCsv(File("whole.csv"));
  ASSERT_EQ(track.frames, (std::vector<int64_t>{1, 2}));
  EXPECT_EQ(track.segments, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(track.centres[1][0], Eigen::Vector3d(1.5, -2.25, 0.003));
  // Blank lines are no rows.
  Write(File("blank.csv"), "frame,a_x,a_y,a_z\n\n5,1,2,3\n\n");
  EXPECT_EQ(ReadJointCentresCsv(File("blank.csv")).frames, std::vector<int64_t>{5});
}

TEST_F(JointsCsv, MalformedFilesNameTheFileLineAndField) {
  const std::string path = File("bad.csv");
  const std::string header = "frame,a_x,a_y,a_z\n";
  EXPECT_EQ(ReadError(""), path + ": empty (expected a header frame,<segment>_x,...)");
  EXPECT_EQ(ReadError("time,a_x,a_y,a_z\n1,0,0,0\n"),
            path + ":1: expected a header frame,<segment>_x,<segment>_y,<segment>_z,...");
  EXPECT_EQ(ReadError("frame,a_x,a_y\n1,0,0\n"),
            path + ":1: expected a header frame,<segment>_x,<segment>_y,<segment>_z,...");
  EXPECT_EQ(ReadError("frame,a_x,a_y,a_z,b_x,c_y,b_z\n"),
            path + ":1: column 5 ('b_x') does not start a segment's _x,_y,_z");
  EXPECT_EQ(ReadError("frame,a_y,a_x,a_z\n"),
            path + ":1: column 2 ('a_y') does not start a segment's _x,_y,_z");
  EXPECT_EQ(ReadError(header + "1,0,0,0\n2,0,0\n3,0,0,0\n"),
            path + ":3: 3 columns, the header has 4");
  EXPECT_EQ(ReadError(header + "1,0,0,0,9\n2,0,0,0\n"), path + ":2: 5 columns, the header has 4");
  EXPECT_EQ(ReadError(header + "1,0,abc,0\n"), path + ":2: a_y 'abc' is not a finite number");
  EXPECT_EQ(ReadError(header + "1,0,0,nan\n"), path + ":2: a_z 'nan' is not a finite number");
  EXPECT_EQ(ReadError(header + "1,inf,0,0\n"), path + ":2: a_x 'inf' is not a finite number");
  EXPECT_EQ(ReadError(header + "1,0,,0\n"), path + ":2: a_y '' is not a finite number");
  EXPECT_EQ(ReadError(header + "1.5,0,0,0\n"), path + ":2: frame '1.5' is not an integer");
  EXPECT_EQ(ReadError(header + "x,0,0,0\n"), path + ":2: frame 'x' is not an integer");
  EXPECT_EQ(ReadError(header + "7,0,0,0\n7,0,0,0\n"),
            path + ":3: frame 7 does not come after frame 7");
  EXPECT_EQ(ReadError(header + "7,0,0,0\n\n5,0,0,0\n"),
            path + ":4: frame 5 does not come after frame 7");
  const std::string absent = File("absent.csv");
  try {
    ReadJointCentresCsv(absent);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), absent + ": cannot open");
  }
}

// Windows line ends (CRLF) in the header as in every row.
TEST_F(JointsCsv, FileWithWindowsLineEndsReadsAsTheSameFileWithUnixOnes) {
  const std::string unix_text =
      "frame,a_x,a_y,a_z,b_x,b_y,b_z\n1,0.1,0.2,0.3,0.4,0.5,0.6\n2,1,2,3,4,5,6\n";
  std::string crlf_text;
  for (const char c : unix_text) crlf_text += c == '\n' ? std::string("\r\n") : std::string(1, c);
  std::ofstream(File("unix.csv"), std::ios::binary) << unix_text;
  std::ofstream(File("crlf.csv"), std::ios::binary) << crlf_text;
  const JointCentresTrack expected = ReadJointCentresCsv(File("unix.csv"));
  try {
    const JointCentresTrack track = ReadJointCentresCsv(File("crlf.csv"));
    EXPECT_EQ(track.segments, expected.segments);
    EXPECT_EQ(track.frames, expected.frames);
    EXPECT_EQ(track.centres, expected.centres);
  } catch (const std::exception& e) {
    ADD_FAILURE() << "CRLF file refused: " << e.what();
  }
}

}  // namespace
}  // namespace mocap::figure_io
