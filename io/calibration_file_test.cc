#include "io/calibration_file.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"

namespace mocap::io {
namespace {

recon::Rig TwoCalibratedCameras() {
  recon::Rig rig;
  rig.fps = 262;
  recon::RigCamera a{
      "cam0", {recon::PixelRadialModel::kId, 512, 512, {750, 751, 255.5, 255.25, 3.9e-8}}, {}};
  a.cam_from_world.rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  a.cam_from_world.translation = {0.1, -0.2, 4.5};
  recon::RigCamera b{
      "cam1",
      {recon::BrownConradyModel::kId, 640, 480, {600, 600, 320, 240, -0.1, 0.01, 0, 0, 0}},
      {}};
  rig.cameras = {a, b};
  return rig;
}

TEST(CalibrationFile, RoundTripIsExact) {
  const std::string path = testing::TempDir() + "/calib.yaml";
  const recon::Rig rig = TwoCalibratedCameras();
  WriteCalibration(rig, path);
  const recon::Rig back = ReadCalibration(path);
  ASSERT_EQ(back.cameras.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.cameras[i].name, rig.cameras[i].name);
    EXPECT_EQ(back.cameras[i].intrinsics.model_id, rig.cameras[i].intrinsics.model_id);
    EXPECT_EQ(back.cameras[i].intrinsics.params, rig.cameras[i].intrinsics.params);
    EXPECT_TRUE(back.cameras[i].cam_from_world.rotation.isApprox(
        rig.cameras[i].cam_from_world.rotation, 1e-15));
    EXPECT_EQ(back.cameras[i].cam_from_world.translation,
              rig.cameras[i].cam_from_world.translation);
  }
}

std::string CalibrationErrorOf(const std::string& text) {
  const std::string path = testing::TempDir() + "/bad_calib.yaml";
  std::ofstream(path) << text;
  try {
    ReadCalibration(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CalibrationFile, BadFilesNameLineAndKey) {
  const std::string head = "format: mocap-calibration\nversion: 1\nfps: 262\ncameras:\n";
  const std::string pose =
      "    cam_from_world: {rotation_wxyz: [1, 0, 0, 0], translation_m: [0, 0, 0]}\n";
  std::string msg = CalibrationErrorOf(
      head + "  - name: c\n    model: FISHEYE\n    width: 2\n    height: 2\n    params: [1]\n" +
      pose);
  EXPECT_NE(msg.find("bad_calib.yaml:6"), std::string::npos) << msg;
  EXPECT_NE(msg.find("unknown camera model 'FISHEYE'"), std::string::npos) << msg;
  msg = CalibrationErrorOf(
      head +
      "  - name: c\n    model: PIXEL_RADIAL\n    width: 2\n    height: 2\n    params: [1, 2]\n" +
      pose);
  EXPECT_NE(msg.find("takes 5 parameters"), std::string::npos) << msg;
  msg = CalibrationErrorOf("format: mocap-calibration\nversion: [\n");
  EXPECT_NE(msg.find("YAML syntax error"), std::string::npos) << msg;
  msg = CalibrationErrorOf(head + "  - name: c\n    modle: PIXEL_RADIAL\n");
  EXPECT_NE(msg.find("cameras[0].modle: unknown key"), std::string::npos) << msg;
}

}  // namespace
}  // namespace mocap::io
