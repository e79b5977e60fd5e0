// MuJoCo's handlers as the project installs them (sim/mujoco_util.h): an error throws a
// RuntimeFailure naming it instead of exiting, a warning is printed once per message.

#include "sim/mujoco_util.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <string>

#include "core/error.h"

namespace mocap::sim {
namespace {

TEST(MujocoHandlers, AnErrorThrowsNamingItAndTheProcessGoesOn) {
  InstallMujocoHandlers();
  InstallMujocoHandlers();  // idempotent
  try {
    mju_error("the model is broken");
    FAIL() << "mju_error returned";
  } catch (const RuntimeFailure& e) {
    EXPECT_EQ(std::string(e.what()), "MuJoCo: the model is broken");
  }
  // A model MuJoCo refuses is its loader's message, not an exit.
  char error[500] = "";
  mjModel* m = mj_loadXML("/nonexistent/model.xml", nullptr, error, sizeof error);
  EXPECT_EQ(m, nullptr);
  EXPECT_NE(std::string(error), "");
}

TEST(MujocoHandlers, EachWarningIsPrintedOnce) {
  InstallMujocoHandlers();
  testing::internal::CaptureStderr();
  mju_warning("contacts overflow (test)");
  mju_warning("contacts overflow (test)");
  mju_warning("another warning (test)");
  const std::string printed = testing::internal::GetCapturedStderr();
  const std::string first = "mocap: MuJoCo warning: contacts overflow (test)\n";
  ASSERT_NE(printed.find(first), std::string::npos) << printed;
  EXPECT_EQ(printed.find(first, printed.find(first) + 1), std::string::npos) << printed;
  EXPECT_NE(printed.find("mocap: MuJoCo warning: another warning (test)\n"), std::string::npos)
      << printed;
}

}  // namespace
}  // namespace mocap::sim
