#pragma once
// `mocap plan ROOM.yaml --cameras N --out DIR [--lenses LENSES.yaml] [--seed S] [--starts K]
// [--models DIR]`: where to put N cameras in a room (plan/planner.h), beside the ring the paper
// would use there. Prints progress per start and a summary; writes plan/plan_files.h's files.
// Exit 0 when the plan sees every volume point from the views needed; 3 when it cannot, or
// sees no marker on the subjects from two cameras (the files are written, the shortfall
// named); 2 bad input.

#include <cstdint>
#include <string>

namespace mocap::apps {

struct PlanArgs {
  std::string room;
  std::string lenses;  // a lens file replacing the room's lenses
  std::string out;
  std::string models = "models";  // the models folder the written scenarios film with
  int cameras = 8;
  int starts = 6;
  uint64_t seed = 1;
};

int Plan(const PlanArgs& args);

}  // namespace mocap::apps
