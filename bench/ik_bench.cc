// The figure's joints per frame, one core: the closed form (the live rig's default) and the
// least-squares refinement started from it. Frames: the library motions played on the twin's
// figure (MuJoCo kinematics, no rendering), 27 markers with 0.3 mm of noise, every marker
// measured; BM_*WithGaps hides 4 limb markers in every frame (the refinement's use case).

#include <benchmark/benchmark.h>

#include <random>

#include "core/random_draws.h"
#include "ik/figure_solver.h"
#include "sim/motion.h"
#include "sim/test_support.h"

namespace mocap {
namespace {

std::vector<ik::MarkerFrame> Frames(bool gaps) {
  const auto model = sim::StandardModel();
  const mjModel* m = model->model();
  mjData* d = mj_makeData(m);
  const auto motion = sim::MakeMotionSequence(m,
                                              {{"walk", 2.0, 1.2, 3},
                                               {"reach_across", 2.0, 1.0, 5},
                                               {"squat", 2.0, 1.0, 6},
                                               {"jumping_jacks", 2.0, 1.0, 8}},
                                              {});
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(0, 0.0003);
  std::vector<ik::MarkerFrame> frames;
  const std::vector<int> hidden = {model->markers().Find("LWRA"), model->markers().Find("RKNE"),
                                   model->markers().Find("LHEE"), model->markers().Find("RFIN")};
  for (double t = 0; t < motion->duration_s(); t += 1.0 / 262) {
    motion->Sample(t, d->qpos);
    mj_kinematics(m, d);
    ik::MarkerFrame f;
    for (int i = 0; i < model->markers().size(); ++i) {
      const mjtNum* p = d->geom_xpos + 3 * model->marker_geom(i);
      f.position.push_back(Eigen::Vector3d(p[0], p[1], p[2]) + Draw3(noise, rng));
      f.weight.push_back(1.0);
    }
    if (gaps) {
      for (int h : hidden) f.weight[h] = 0;
    }
    frames.push_back(std::move(f));
  }
  mj_deleteData(d);
  return frames;
}

void Run(benchmark::State& state, bool refine, bool gaps) {
  static const std::vector<ik::MarkerFrame> full = Frames(false), with_gaps = Frames(true);
  const std::vector<ik::MarkerFrame>& frames = gaps ? with_gaps : full;
  ik::IkOptions options;
  options.refine = refine;
  ik::FigureSolver solver(
      ik::Figure::Reference(MarkerSet::Load(sim::RepoRoot() + "/models/markers.yaml")), options);
  size_t i = 0;
  int iterations = 0;
  for (auto _ : state) {
    const ik::IkResult r = solver.Solve(frames[i]);
    iterations += r.iterations;
    benchmark::DoNotOptimize(r.pose.root_position);
    if (++i == frames.size()) {
      i = 0;
      solver.Reset();
    }
  }
  state.counters["iterations"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
}

void BM_ClosedForm(benchmark::State& state) { Run(state, false, false); }
void BM_ClosedFormThenRefinement(benchmark::State& state) { Run(state, true, false); }
void BM_ClosedFormWithGaps(benchmark::State& state) { Run(state, false, true); }
void BM_ClosedFormThenRefinementWithGaps(benchmark::State& state) { Run(state, true, true); }
BENCHMARK(BM_ClosedForm)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ClosedFormThenRefinement)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ClosedFormWithGaps)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ClosedFormThenRefinementWithGaps)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace mocap

BENCHMARK_MAIN();
