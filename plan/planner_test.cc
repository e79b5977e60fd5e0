#include "plan/planner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "core/error.h"

namespace mocap::plan {
namespace {

Room LibraryRoom(const std::string& name) {
  const char* root = std::getenv("MOCAP_ROOT");
  return LoadRoom(std::string(root ? root : ".") + "/scenarios/rooms/" + name);
}

// Seeded: the same seed plans the same studio; other seeds plan others that also cover it.
TEST(Planner, TheSameSeedPlansTheSameStudio) {
  const Room room = LibraryRoom("studio_6x5.yaml");
  PlanOptions o;
  o.cameras = 4;
  o.starts = 1;
  o.seed = 5;
  const StudioPlan a = PlanStudio(room, o), b = PlanStudio(room, o);
  ASSERT_EQ(a.cameras.size(), b.cameras.size());
  for (size_t i = 0; i < a.cameras.size(); ++i) {
    EXPECT_EQ(a.cameras[i].position, b.cameras[i].position);
    EXPECT_EQ(a.cameras[i].look_at, b.cameras[i].look_at);
    EXPECT_EQ(a.cameras[i].lens, b.cameras[i].lens);
  }
  o.seed = 6;
  const StudioPlan c = PlanStudio(room, o);
  bool differs = false;
  for (size_t i = 0; i < a.cameras.size(); ++i)
    differs |= a.cameras[i].position != c.cameras[i].position;
  EXPECT_TRUE(differs);
}

TEST(Planner, OptionsOutOfRangeAreRefused) {
  const Room room = LibraryRoom("studio_6x5.yaml");
  PlanOptions o;
  o.cameras = 1;
  EXPECT_THROW(PlanStudio(room, o), InputError);
  o.cameras = 8;
  o.starts = 0;
  EXPECT_THROW(PlanStudio(room, o), InputError);
}

}  // namespace
}  // namespace mocap::plan
