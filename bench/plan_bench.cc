// `mocap plan`'s search: the studio_6x5 room (docs/planning.md) planned for 8 and 16 cameras,
// six starts each, one core; and one layout's evaluation after moving one camera (the search's
// step). The room is read from $MOCAP_ROOT/scenarios/rooms (default: the working directory).

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include "plan/planner.h"
#include "plan/prediction.h"
#include "plan/room.h"

namespace mocap::plan {
namespace {

const Room& StudioRoom() {
  static const Room room = [] {
    const char* root = std::getenv("MOCAP_ROOT");
    return LoadRoom(std::string(root ? root : ".") + "/scenarios/rooms/studio_6x5.yaml");
  }();
  return room;
}

void BM_PlanStudio(benchmark::State& state) {
  PlanOptions o;
  o.cameras = static_cast<int>(state.range(0));
  StudioPlan plan;
  for (auto _ : state) {
    plan = PlanStudio(StudioRoom(), o);
    benchmark::DoNotOptimize(plan.predicted.mean_rmse_mm);
  }
  state.counters["layouts"] = static_cast<double>(plan.layouts_tried);
  state.counters["p99_mm"] = plan.predicted.worst_rmse_mm;
  state.counters["rms_mm"] = plan.predicted.mean_rmse_mm;
  state.counters["coverage"] = plan.predicted.coverage_share;
}
BENCHMARK(BM_PlanStudio)->Arg(8)->Arg(16)->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(3);

// One move of the search: a camera set anew and the layout evaluated.
void BM_MoveOneCamera(benchmark::State& state) {
  const Room& room = StudioRoom();
  const Samples samples = SampleRoom(room);
  const int n = static_cast<int>(state.range(0));
  LayoutEvaluator evaluator(room, samples, n);
  for (int i = 0; i < n; ++i) {
    const double u = (i + 0.5) / n;
    evaluator.Set(i, {"c", 0, MountPoint(room, room.mounts[0], Eigen::Vector3d(u, 0.8, 0)),
                      room.volume.centre});
  }
  int i = 0;
  for (auto _ : state) {
    const double u = (i % n + 0.55) / n;
    evaluator.Set(i % n, {"c", 0, MountPoint(room, room.mounts[0], Eigen::Vector3d(u, 0.7, 0)),
                          room.volume.centre});
    benchmark::DoNotOptimize(evaluator.Evaluate().mean_rmse_mm);
    ++i;
  }
  state.counters["samples"] = static_cast<double>(samples.volume.size() + samples.markers.size());
}
BENCHMARK(BM_MoveOneCamera)->Arg(8)->Arg(16)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace mocap::plan

BENCHMARK_MAIN();
