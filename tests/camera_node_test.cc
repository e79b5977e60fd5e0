// mocap-camera, the binary a camera computer runs: its shared libraries, as the dynamic linker
// resolves them (ldd), hold neither MuJoCo nor any GL library, while `mocap`'s do (the check
// sees them where they are).

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/command.h"

namespace mocap::test {
namespace {

std::string Bin(const std::string& name) {
  const char* bin = std::getenv("MOCAP_BIN");
  return std::string(bin ? bin : "build/bin") + "/" + name;
}

// The libraries of the twin's rendering and physics.
const std::vector<std::string> kTwinLibraries = {"libmujoco", "libGL.",    "libEGL", "libOSMesa",
                                                 "libGLX",    "libOpenGL", "libgbm"};

std::vector<std::string> TwinLibrariesOf(const std::string& ldd_output) {
  std::vector<std::string> found;
  for (const std::string& lib : kTwinLibraries) {
    if (ldd_output.find(lib) != std::string::npos) found.push_back(lib);
  }
  return found;
}

TEST(CameraNode, LinksNeitherMujocoNorGl) {
  const CommandResult camera = RunCommand("ldd " + Bin("mocap-camera"));
  ASSERT_EQ(camera.status, 0) << camera.output;
  // The right binary, resolved: it talks to cameras (Aravis) and to the server (MPI).
  EXPECT_NE(camera.output.find("libaravis"), std::string::npos) << camera.output;
  EXPECT_NE(camera.output.find("libmpi"), std::string::npos) << camera.output;
  EXPECT_EQ(TwinLibrariesOf(camera.output), std::vector<std::string>{}) << camera.output;
  const CommandResult mocap = RunCommand("ldd " + Bin("mocap"));
  ASSERT_EQ(mocap.status, 0) << mocap.output;
  EXPECT_NE(TwinLibrariesOf(mocap.output), std::vector<std::string>{})
      << "the check finds nothing in mocap itself";
}

TEST(CameraNode, NeedsARigOrARecordingAndIsNotTheServer) {
  const CommandResult neither = RunCommand(Bin("mocap-camera"));
  EXPECT_NE(neither.status, 0) << neither.output;
  EXPECT_NE(neither.output.find("give one of --rig (cameras) and --replay (a recording)"),
            std::string::npos)
      << neither.output;
}

}  // namespace
}  // namespace mocap::test
