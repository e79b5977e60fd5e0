// Rendered camera frames per second at 512 x 512 output (GL pass + image formation with
// supersampling, PSF, blur and noise), for the humanoid scene, six cameras, both cores.
// Also the parts on their own: GL pass only, image formation only, ground-truth rays.

#include <benchmark/benchmark.h>

#include "capture/sim_source.h"
#include "sim/studio.h"
#include "sim/test_support.h"

namespace mocap {
namespace {

struct Scene {
  std::unique_ptr<sim::HumanoidModel> model = sim::StandardModel();
  recon::Rig rig = sim::MakeRingRig({});
};
Scene& GetScene() {
  static Scene scene;
  return scene;
}

// A twin about a quarter of a second into walking (past the start pose).
std::unique_ptr<sim::Twin> WalkingTwin(const Scene& s) {
  auto twin = std::make_unique<sim::Twin>(
      *s.model, sim::MakeMotionSequence(s.model->model(), {{"walk", 600.0, 1.0, 1}}, {}), s.rig,
      sim::TwinOptions{});
  for (int i = 0; i < 330; ++i) twin->Advance();
  return twin;
}

void BM_SimSourceFrameSets(benchmark::State& state) {
  Scene& s = GetScene();
  capture::SimSourceOptions o;
  o.ground_truth_views = state.range(0) != 0;
  o.start_time_s = 1.2;
  capture::SimSource source(
      *s.model, sim::MakeMotionSequence(s.model->model(), {{"walk", 600.0, 1.0, 1}}, {}), s.rig, o);
  for (auto _ : state) benchmark::DoNotOptimize(source.Next());
  state.counters["camera_frames_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations() * s.rig.cameras.size()), benchmark::Counter::kIsRate);
  state.SetLabel(source.gl_description());
}
BENCHMARK(BM_SimSourceFrameSets)
    ->Arg(0)
    ->Arg(1)
    ->ArgName("truth_views")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_GlPassOnly(benchmark::State& state) {
  Scene& s = GetScene();
  const std::unique_ptr<sim::Twin> twin = WalkingTwin(s);
  const double scale = static_cast<double>(state.range(0)) / 100;
  sim::SceneRenderer renderer(s.model->model(), sim::GlBackend::kAuto, s.rig, scale);
  std::vector<sim::GlView> views;
  for (auto _ : state) renderer.RenderAll(twin->data(), &views);
  state.counters["camera_frames_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations() * s.rig.cameras.size()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_GlPassOnly)
    ->Arg(40)
    ->Arg(100)
    ->ArgName("gl_scale_pct")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_ImageFormationOnly(benchmark::State& state) {
  Scene& s = GetScene();
  const std::unique_ptr<sim::Twin> twin_ptr = WalkingTwin(s);
  sim::Twin& twin = *twin_ptr;
  sim::ImageFormationOptions io;
  sim::SceneRenderer renderer(s.model->model(), sim::GlBackend::kAuto, s.rig, io.gl_scale);
  std::vector<sim::GlView> views;
  renderer.RenderAll(twin.data(), &views);
  const sim::GlView& view = views[0];
  io.supersampling = static_cast<int>(state.range(0));
  sim::ImageFormer former(s.rig.cameras[0], io);
  const sim::GroundTruthFrame t = twin.Truth(false);
  std::vector<sim::MarkerExposure> ex;
  for (size_t k = 0; k < t.marker_world.size(); ++k) {
    ex.push_back({t.marker_world[k] - t.marker_velocity[k] * 5e-4,
                  t.marker_world[k] + t.marker_velocity[k] * 5e-4, 0.0125});
  }
  Image img;
  uint64_t seed = 0;
  for (auto _ : state) former.Form(view, ex, ++seed, &img);
}
BENCHMARK(BM_ImageFormationOnly)
    ->Arg(4)
    ->Arg(6)
    ->Arg(8)
    ->ArgName("supersampling")
    ->Unit(benchmark::kMicrosecond);

void BM_GroundTruthRays(benchmark::State& state) {
  Scene& s = GetScene();
  const std::unique_ptr<sim::Twin> twin_ptr = WalkingTwin(s);
  sim::Twin& twin = *twin_ptr;
  const sim::GroundTruthFrame t = twin.Truth(false);
  for (auto _ : state)
    benchmark::DoNotOptimize(sim::ObserveMarkers(*s.model, twin.data(), s.rig, t.marker_world));
}
BENCHMARK(BM_GroundTruthRays)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace mocap

BENCHMARK_MAIN();
