// The live rig's file (capture/live_rig.h): read back as written, bad files named by line and
// key. The cameras it names, through Aravis: aravis_source_test.cc.

#include "capture/live_rig.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "core/error.h"

namespace mocap::capture {
namespace {

std::string WriteTemp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("live_rig_test_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(path) << text;
  return path.string();
}

std::string LoadError(const std::string& text) {
  try {
    LoadLiveRig(WriteTemp("bad.yaml", text));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(LiveRig, RoundTrips) {
  LiveRig rig;
  rig.fps = 262;
  rig.acquisition_fps = 30;
  rig.trigger = TriggerMode::kSoftware;
  rig.exposure_us = 800;
  rig.cameras = {{"cam0", "127.0.0.2", "", 512, 512}, {"cam1", "", "GV0123", 640, 480}};
  const std::string path = WriteTemp("rig.yaml", "");
  SaveLiveRig(rig, path);
  const LiveRig back = LoadLiveRig(path);
  EXPECT_EQ(back.fps, 262);
  EXPECT_EQ(back.AcquisitionFps(), 30);
  EXPECT_EQ(back.trigger, TriggerMode::kSoftware);
  EXPECT_EQ(back.exposure_us, 800);
  EXPECT_LT(back.gain_db, 0);
  ASSERT_EQ(back.cameras.size(), 2u);
  EXPECT_EQ(back.cameras[0].address, "127.0.0.2");
  EXPECT_EQ(back.cameras[1].serial, "GV0123");
  EXPECT_EQ(back.cameras[1].width, 640);
}

TEST(LiveRig, BadFilesNameLineAndKey) {
  EXPECT_NE(
      LoadError("live_rig: {fps: 262, shutter: 3}\ncameras: [{name: a, address: 127.0.0.2}]\n")
          .find("shutter"),
      std::string::npos);
  EXPECT_NE(LoadError("live_rig: {trigger: sometimes}\ncameras: [{name: a, address: 127.0.0.2}]\n")
                .find("sometimes"),
            std::string::npos);
  EXPECT_NE(LoadError("cameras: [{name: a, address: 127.0.0.2}, {name: a, address: 127.0.0.3}]\n")
                .find("listed twice"),
            std::string::npos);
  EXPECT_NE(LoadError("cameras: [{name: a}]\n").find("exactly one of address and serial"),
            std::string::npos);
  EXPECT_NE(LoadError("cameras: []\n").find("no cameras"), std::string::npos);
  const std::string e =
      LoadError("live_rig:\n  fps: -3\ncameras: [{name: a, address: 127.0.0.2}]\n");
  EXPECT_NE(e.find(":2"), std::string::npos) << e;
  EXPECT_NE(e.find("fps"), std::string::npos) << e;
}

}  // namespace
}  // namespace mocap::capture
