// Marker files and `mocap solve`, one core:
//  - reading C3D: the largest file of the other systems' samples (io/testdata/c3d-samples), and
//    a file of our own at the twin's size (27 markers, 20,000 frames: 76 s at 262 Hz), MB/s;
//  - writing it (what `mocap export --format c3d` does), MB/s;
//  - `mocap solve`'s work per frame on the gait sample (Vicon Plug-in-Gait, 120 Hz): gap fill,
//    the subject (no still stretch: the reference scaled and its offsets fitted), the figure's
//    guide, the fill again and the figure;
//    and the gap fill alone on a twin-sized take with every fifth marker sample cut out in runs.
// Run: build/bin/marker_files_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <random>

#include "core/marker_set.h"
#include "core/random_draws.h"
#include "ik/figure.h"
#include "io/c3d.h"
#include "io/marker_recording_text.h"
#include "solve/gap_fill.h"
#include "solve/take.h"

namespace mocap {
namespace {

std::string Root() {
  const char* root = std::getenv("MOCAP_ROOT");
  return root ? root : ".";
}

const std::string& LargestSample() {
  static const std::string bytes =
      io::internal::ReadWholeFile(Root() + "/io/testdata/c3d-samples/sample03_gait-pig-nz.c3d");
  return bytes;
}

// Markers moving on smooth random paths, every sample measured.
io::MarkerRecording TwinSized(int frames, int markers) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  io::MarkerRecording rec;
  rec.rate_hz = 262;
  for (int m = 0; m < markers; ++m) rec.labels.push_back("M" + std::to_string(m));
  std::vector<Eigen::Vector3d> phase(markers);
  for (auto& p : phase) p = Draw3(u, rng) * 3;
  for (int f = 0; f < frames; ++f) {
    io::MarkerRecordingFrame frame;
    for (int m = 0; m < markers; ++m) {
      io::MarkerSample s;
      s.state = io::MarkerSampleState::kMeasured;
      s.residual_mm = 0.4;
      s.cameras = {0, 2, 3};
      s.camera_count = 3;
      const double t = f / 262.0;
      s.position_m = Eigen::Vector3d(std::sin(t + phase[m].x()), std::cos(0.7 * t + phase[m].y()),
                                     1 + 0.5 * std::sin(t + phase[m].z()));
      frame.markers.push_back(s);
    }
    rec.frames.push_back(std::move(frame));
  }
  return rec;
}

// Reading `bytes` as a C3D, MB/s.
void Read(benchmark::State& state, const std::string& bytes) {
  for (auto _ : state) benchmark::DoNotOptimize(io::ParseC3d(bytes, "bench.c3d"));
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * bytes.size()));
}

// Writing `rec` as a C3D (what `mocap export --format c3d` does before the file write), MB/s.
void Write(benchmark::State& state, const io::MarkerRecording& rec) {
  size_t bytes = 0;
  for (auto _ : state) {
    const std::string out = io::EncodeC3d(rec);
    bytes = out.size();
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * bytes));
}

void BM_ReadLargestSample(benchmark::State& state) { Read(state, LargestSample()); }
BENCHMARK(BM_ReadLargestSample)->Unit(benchmark::kMillisecond);
void BM_WriteLargestSample(benchmark::State& state) {
  Write(state, io::ParseC3d(LargestSample(), "sample03"));
}
BENCHMARK(BM_WriteLargestSample)->Unit(benchmark::kMillisecond);
void BM_ReadTwinSized(benchmark::State& state) { Read(state, io::EncodeC3d(TwinSized(20000, 27))); }
BENCHMARK(BM_ReadTwinSized)->Unit(benchmark::kMillisecond);
void BM_WriteTwinSized(benchmark::State& state) { Write(state, TwinSized(20000, 27)); }
BENCHMARK(BM_WriteTwinSized)->Unit(benchmark::kMillisecond);

// `mocap solve`'s work on the gait file, per frame (files read and written aside).
void BM_SolveGaitFilePerFrame(benchmark::State& state) {
  const io::MarkerRecording in = io::ParseC3d(LargestSample(), "sample03");
  const MarkerSet set = MarkerSet::Load(Root() + "/models/plug_in_gait_lower.yaml");
  const ik::Figure reference = ik::Figure::Reference(set);
  const std::vector<int> mapping = solve::MapMarkerSet(set, in, "sample03");
  for (auto _ : state) {
    io::MarkerRecording rec = in;
    benchmark::DoNotOptimize(solve::FillGaps(mapping, {}, {}, &rec));
    const solve::SubjectMeasurement subject =
        solve::MeasureSubject(reference, rec, mapping, 0.75, {});
    const solve::FillGuide guide = solve::GuideFromFigure(subject.subject.figure, in, mapping, {});
    rec = in;
    benchmark::DoNotOptimize(solve::FillGaps(mapping, {}, {}, &rec, &guide));
    ik::FigureSolver solver(subject.subject.figure, {});
    for (size_t k = 0; k < rec.frames.size(); ++k)
      benchmark::DoNotOptimize(solver.Solve(solve::MarkerFrameAt(rec, mapping, k, {})));
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * in.frames.size()));
}
BENCHMARK(BM_SolveGaitFilePerFrame)->Unit(benchmark::kMillisecond);

// The gap fill alone: 27 markers, 5240 frames (20 s), a fifth of every marker's samples cut out
// in runs of 10-100 frames.
void BM_FillGapsTwinSizedPerFrame(benchmark::State& state) {
  io::MarkerRecording in = TwinSized(5240, 27);
  std::mt19937 rng(5);
  for (int m = 0; m < 27; ++m) {
    for (int k = 0; k < 19; ++k) {
      const int length = std::uniform_int_distribution<int>(10, 100)(rng);
      const int first = std::uniform_int_distribution<int>(1, 5240 - length - 1)(rng);
      for (int f = first; f < first + length; ++f) in.frames[f].markers[m] = io::MarkerSample{};
    }
  }
  std::vector<int> all(27);
  for (int m = 0; m < 27; ++m) all[m] = m;
  for (auto _ : state) {
    io::MarkerRecording rec = in;
    benchmark::DoNotOptimize(solve::FillGaps(all, {}, {}, &rec));
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * in.frames.size()));
}
BENCHMARK(BM_FillGapsTwinSizedPerFrame)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mocap

BENCHMARK_MAIN();
