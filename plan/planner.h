#pragma once
// The studio planner: where N cameras go, aimed where and with which lens, so that the volume
// is covered and the predicted 3D error is small (plan/prediction.h ranks layouts). Several
// seeded starts spread the cameras evenly over the mounts; each is refined by moving one
// camera at a time (its mount position, height, aim and lens) and keeping what ranks better,
// with steps that shrink as moves stop paying.
//
// Beside it, the ring the paper would use in the same room: N identical cameras on the largest
// circle round the volume's axis that the room holds, at the best height the mounts allow,
// aimed at the volume's centre.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "plan/prediction.h"
#include "plan/room.h"

namespace mocap::plan {

struct PlanOptions {
  int cameras = 8;
  uint64_t seed = 1;
  int starts = 6;
  std::function<void(const std::string&)> progress;  // one line per start (may be empty)
};

struct RingLayout {
  double radius_m = 0, height_m = 0;
  int lens = 0;
};

struct StudioPlan {
  Samples samples;  // where both layouts were judged
  std::vector<PlannedCamera> cameras;
  Prediction predicted;  // with detail
  std::vector<PlannedCamera> ring;
  RingLayout ring_layout;
  Prediction ring_predicted;  // with detail
  int64_t layouts_tried = 0;
  double wall_s = 0;
};

// InputError when the options are out of range (cameras 2 to 64, starts 1 to 100).
StudioPlan PlanStudio(const Room& room, const PlanOptions& options);

// The ring baseline alone.
std::vector<PlannedCamera> RingBaseline(const Room& room, const Samples& samples, int cameras,
                                        RingLayout* layout);

}  // namespace mocap::plan
