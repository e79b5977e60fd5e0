#include "io/detections_file.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"

namespace mocap::io {
namespace {

recon::Rig TwoSmallCameras() {
  recon::Rig rig;
  for (const char* name : {"left", "right"}) {
    recon::RigCamera c;
    c.name = name;
    c.intrinsics = {recon::PixelRadialModel::kId, 64, 48, {50, 50, 31.5, 23.5, 0}};
    rig.cameras.push_back(c);
  }
  return rig;
}

TEST(DetectionsFile, RoundTripKeepsFramesCamerasAndFlags) {
  const recon::Rig rig = TwoSmallCameras();
  std::vector<recon::ObservationFrame> frames(2);
  frames[0] = {7, {{{{1.25, 2.5}, false}, {{10.0625, 3.0}, true}}, {}}};
  frames[1] = {9, {{}, {{{0.1234567891, 47.5}, false}}}};
  const std::string path = testing::TempDir() + "/detections.csv";
  WriteDetections(frames, rig, path);
  const auto back = ReadDetections(path, rig);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].frame_id, 7);
  ASSERT_EQ(back[0].cameras[0].size(), 2u);
  EXPECT_EQ(back[0].cameras[0][1].pixel, Eigen::Vector2d(10.0625, 3.0));
  EXPECT_TRUE(back[0].cameras[0][1].merged);
  EXPECT_TRUE(back[0].cameras[1].empty());
  EXPECT_EQ(back[1].frame_id, 9);
  EXPECT_NEAR(back[1].cameras[1][0].pixel.x(), 0.1234567891, 1e-10);
}

std::string DetectionsErrorOf(const std::string& text) {
  const std::string path = testing::TempDir() + "/bad_detections.csv";
  std::ofstream(path) << text;
  try {
    ReadDetections(path, TwoSmallCameras());
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(DetectionsFile, BadRowsNameFileAndLine) {
  const std::string head = "frame,camera,u_px,v_px,merged\n";
  EXPECT_NE(DetectionsErrorOf("x,y\n").find("bad_detections.csv:1: not a detections file"),
            std::string::npos);
  EXPECT_NE(DetectionsErrorOf(head + "1,left,2,3,0\n1,middle,2,3,0\n")
                .find(":3: camera 'middle' is not in the rig"),
            std::string::npos);
  EXPECT_NE(DetectionsErrorOf(head + "1,left,2.5x,3,0\n").find(":2: u_px: not a number: '2.5x'"),
            std::string::npos);
  EXPECT_NE(DetectionsErrorOf(head + "1,left,2,3\n").find(":2: expected 5 columns"),
            std::string::npos);
  EXPECT_NE(DetectionsErrorOf(head + "5,left,2,3,0\n4,left,2,3,0\n")
                .find(":3: frame 4 comes after frame 5"),
            std::string::npos);
  EXPECT_NE(DetectionsErrorOf(head + "1,left,2,3,2\n").find("merged: expected 0 or 1"),
            std::string::npos);
  EXPECT_NE(DetectionsErrorOf(head + "1,left,nan,3,0\n").find("u_px: not a number"),
            std::string::npos);
  try {
    ReadDetections(testing::TempDir() + "/no_such.csv", TwoSmallCameras());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such.csv: cannot open"), std::string::npos);
  }
}

}  // namespace
}  // namespace mocap::io
