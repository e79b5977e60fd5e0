#include "sim/mujoco_util.h"

#include <mujoco/mujoco.h>

#include <cstdio>
#include <mutex>
#include <set>
#include <string>

#include "core/error.h"

namespace mocap::sim {
namespace {

void ThrowOnError(const char* msg) { throw RuntimeFailure(std::string("MuJoCo: ") + msg); }

void WarnOnce(const char* msg) {
  static std::mutex mutex;
  static std::set<std::string> seen;
  std::lock_guard<std::mutex> lock(mutex);
  if (seen.insert(msg).second) std::fprintf(stderr, "mocap: MuJoCo warning: %s\n", msg);
}

}  // namespace

void InstallMujocoHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = ThrowOnError;
    mju_user_warning = WarnOnce;
  });
}

}  // namespace mocap::sim
