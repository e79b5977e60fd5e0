// Correspondence + triangulation + labeling per frame set (MarkerTracker::Track), one core.
//
// Synthetic frames, so that camera and marker counts can be scaled: K copies of the 27-marker
// start pose side by side in the volume (K = 1, 3, 10: 27, 81, 270 markers), each swaying
// periodically (the period keeps the loop seamless), seen by a ring of 6, 12 or 24 cameras,
// projected with the PIXEL_RADIAL lens and 0.02 px of noise, every marker in every camera that
// frames it. The tracker starts from the true labels and then runs steady-state tracking (the
// live rig's case); BM_StartPoseLabeling times the one-off labeling from the start pose.
// BM_TrackRendered times the same on the default scenario's rendered, detected frames.
// BM_AnyPoseLabeling times the re-acquisition in any pose (recon/any_pose_labeler.h), per frame,
// of a subject learned from its twin's walk: other motions' frames, turned and moved, with
// markers hidden and ghosts added.

#include <benchmark/benchmark.h>

#include <random>

#include "capture/analytic_observer.h"
#include "capture/frame_set_detector.h"
#include "capture/sim_source.h"
#include "core/random_draws.h"
#include "recon/any_pose_labeler.h"
#include "recon/marker_tracker.h"
#include "recon/rigid_body_tracker.h"
#include "recon/subjects_tracker.h"
#include "scenarios/scenario.h"
#include "sim/humanoid_model.h"
#include "sim/motion.h"
#include "sim/studio.h"
#include "sim/test_support.h"
#include "sim/twin.h"

namespace mocap {
namespace {

constexpr int kPeriod = 262;  // frames

struct Session {
  recon::Rig rig;
  MarkerSet set;
  std::vector<Eigen::Vector3d> tmpl;                // the whole set's start pose
  std::vector<std::vector<Eigen::Vector3d>> truth;  // per frame
  std::vector<recon::ObservationFrame> frames;
};

Session Make(int cameras, int copies) {
  Session s;
  sim::RingRigOptions ro;
  ro.cameras = cameras;
  s.rig = sim::MakeRingRig(ro);
  const MarkerSet one = MarkerSet::Load(sim::RepoRoot() + "/models/markers.yaml");
  const std::vector<Eigen::Vector3d> base =
      sim::StartPoseMarkerTemplate(sim::RepoRoot() + "/models", one);
  s.set.name = one.name;
  s.set.diameter_m = one.diameter_m;
  for (int k = 0; k < copies; ++k) {
    // Copies on a grid 0.6 m apart (arms of neighbours interleave in depth, not in place).
    const Eigen::Vector3d offset(0.6 * (k % 4) - 0.9, 0.45 * (k / 4) - 0.45, 0);
    for (int m = 0; m < one.size(); ++m) {
      MarkerSpec spec = one.markers[m];
      spec.name += "_" + std::to_string(k);
      s.set.markers.push_back(spec);
      s.tmpl.push_back(base[m] + offset);
    }
  }
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0, 0.02);
  std::uniform_real_distribution<double> phase(0, 2 * M_PI);
  std::vector<double> ph(s.tmpl.size());
  for (double& p : ph) p = phase(rng);
  for (int f = 0; f < kPeriod; ++f) {
    std::vector<Eigen::Vector3d> pos(s.tmpl.size());
    recon::ObservationFrame frame;
    frame.frame_id = f;
    frame.cameras.resize(cameras);
    for (size_t m = 0; m < pos.size(); ++m) {
      const double a = 2 * M_PI * f / kPeriod;
      // Frame 0 is the start pose itself (for the labeling benchmark).
      pos[m] = s.tmpl[m] +
               std::sin(a) * Eigen::Vector3d(0.15, 0.05 * std::cos(ph[m]), 0.03 * std::sin(ph[m]));
      for (int c = 0; c < cameras; ++c) {
        const auto px = s.rig.cameras[c].Project(pos[m]);
        if (!px || px->x() < 0 || px->y() < 0 || px->x() > 511 || px->y() > 511) continue;
        frame.cameras[c].push_back({*px + Draw2(noise, rng), false, 1.0f});
      }
    }
    s.truth.push_back(pos);
    s.frames.push_back(std::move(frame));
  }
  return s;
}

void BM_Track(benchmark::State& state) {
  const Session s = Make(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  recon::TrackerOptions o;
  o.watch_cameras = state.range(2) != 0;  // the camera watch's own cost: on against off
  recon::MarkerTracker tracker(s.rig, s.set, s.tmpl, o);
  tracker.StartFrom(s.truth[0]);
  int f = 1;
  int64_t measured = 0, total = 0;
  for (auto _ : state) {
    const recon::TrackedFrame out = tracker.Track(s.frames[f]);
    benchmark::DoNotOptimize(out.markers.data());
    for (const auto& m : out.markers) measured += m.state == recon::MarkerState::kMeasured;
    total += static_cast<int64_t>(out.markers.size());
    f = (f + 1) % kPeriod;
  }
  state.counters["cameras"] = static_cast<double>(state.range(0));
  state.counters["markers"] = static_cast<double>(s.set.size());
  state.counters["watch"] = static_cast<double>(state.range(2));
  state.counters["measured"] = total > 0 ? static_cast<double>(measured) / total : 0;
}
BENCHMARK(BM_Track)
    ->ArgsProduct({{6, 12, 24}, {1, 3, 10}, {1}})
    ->Args({6, 1, 0})
    ->Args({24, 10, 0})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime()
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

// The same on rendered frames of the main job's scenario (walking at the default noise, with
// its partial views, self-occlusion and fills), detected beforehand so only tracking is timed.
// Each pass replays the frames from the start pose; the labeling frame is not timed.
void BM_TrackRendered(benchmark::State& state) {
  static const auto* frames = [] {
    auto* f = new std::vector<recon::ObservationFrame>;
    const scenarios::Scenario sc =
        scenarios::LoadScenario(sim::RepoRoot() + "/scenarios/default.yaml");
    const auto model = scenarios::BuildModel(sc);
    const recon::Rig rig = scenarios::MakeTrueRig(sc);
    capture::SimSource source(*model, scenarios::MakeMotion(sc, *model), rig, sc.source);
    capture::FrameSetDetector detector(6);
    while (auto set = source.Next()) f->push_back(detector.Detect(*set));
    return f;
  }();
  static const recon::Rig rig =
      scenarios::MakeTrueRig(scenarios::LoadScenario(sim::RepoRoot() + "/scenarios/default.yaml"));
  const MarkerSet set = MarkerSet::Load(sim::RepoRoot() + "/models/markers.yaml");
  const std::vector<Eigen::Vector3d> tmpl =
      sim::StartPoseMarkerTemplate(sim::RepoRoot() + "/models", set);
  std::unique_ptr<recon::MarkerTracker> tracker;
  size_t f = frames->size();
  for (auto _ : state) {
    if (f == frames->size()) {
      state.PauseTiming();
      tracker = std::make_unique<recon::MarkerTracker>(rig, set, tmpl, recon::TrackerOptions{});
      tracker->Track((*frames)[0]);
      f = 1;
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(tracker->Track((*frames)[f++]).markers.data());
  }
  state.counters["frames"] = static_cast<double>(frames->size());
}
BENCHMARK(BM_TrackRendered)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

// Several subjects (recon/subjects_tracker.h): the synthetic copies as that many subjects, one
// tracker each, started from the true labels.
void BM_TrackSubjects(benchmark::State& state) {
  const int copies = static_cast<int>(state.range(1));
  const Session s = Make(static_cast<int>(state.range(0)), copies);
  const int n = s.set.size() / copies;
  MarkerSet one = s.set;
  one.markers.resize(static_cast<size_t>(n));
  const std::vector<Eigen::Vector3d> tmpl(s.tmpl.begin(), s.tmpl.begin() + n);
  std::vector<recon::TrackerOptions> options(static_cast<size_t>(copies));
  recon::SubjectsTracker tracker(s.rig, one, tmpl, options);
  for (int k = 0; k < copies; ++k)
    tracker.StartFrom(k, std::vector<Eigen::Vector3d>(s.truth[0].begin() + k * n,
                                                      s.truth[0].begin() + (k + 1) * n));
  int f = 1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tracker.Track(s.frames[f]).all.markers.data());
    f = (f + 1) % kPeriod;
  }
  state.counters["cameras"] = static_cast<double>(state.range(0));
  state.counters["subjects"] = copies;
}
BENCHMARK(BM_TrackSubjects)
    ->Args({24, 10})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime()
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

// Four subjects and two rigid bodies against twelve cameras: scenarios/four_subjects.yaml (four
// people walking round a square, S2 carrying a box, a drone flying a figure eight over them),
// observed analytically beforehand; each pass replays the whole capture from the start pose,
// subjects then bodies (the pipeline's tracking stages, recon::SubjectsTracker and
// recon::TrackBodiesBeside).
void BM_TrackFourSubjectsAndTwoBodies(benchmark::State& state) {
  static const auto* scene = new scenarios::Scenario(
      scenarios::LoadScenario(sim::RepoRoot() + "/scenarios/four_subjects.yaml"));
  static const auto* frames = [] {
    auto* f = new std::vector<recon::ObservationFrame>;
    const auto model = scenarios::BuildModel(*scene);
    const recon::Rig rig = scenarios::MakeTrueRig(*scene);
    sim::Twin twin(*model, scenarios::MakeMotion(*scene, *model), rig, scene->source.twin);
    const capture::AnalyticObserver observer(*model, rig, scene->observation.analytic);
    do {
      f->push_back(observer.Observe(twin.data(), twin.Truth(true)));
    } while (twin.Advance());
    return f;
  }();
  static const recon::Rig rig = scenarios::MakeTrueRig(*scene);
  const MarkerSet set = MarkerSet::Load(scene->marker_set);
  const std::vector<Eigen::Vector3d> tmpl = sim::StartPoseMarkerTemplate(scene->models_dir, set);
  std::vector<recon::TrackerOptions> options;
  for (const scenarios::ScenarioSubject& subject : scene->subjects) {
    recon::TrackerOptions o;
    o.fps = rig.fps;
    o.start_mark_m = subject.start.position;
    options.push_back(o);
  }
  std::vector<recon::RigidBodyDefinition> definitions;
  for (const scenarios::ScenarioRigidBody& b : scene->rigid_bodies)
    definitions.push_back(b.definition);
  recon::RigidBodyOptions body_options;
  body_options.fps = rig.fps;
  std::unique_ptr<recon::SubjectsTracker> tracker;
  std::unique_ptr<recon::RigidBodyTracker> bodies;
  size_t f = frames->size();
  int64_t placed = 0, body_frames = 0;
  for (auto _ : state) {
    if (f == frames->size()) {
      state.PauseTiming();
      tracker = std::make_unique<recon::SubjectsTracker>(rig, set, tmpl, options);
      bodies = std::make_unique<recon::RigidBodyTracker>(definitions, body_options);
      f = 0;
      state.ResumeTiming();
    }
    const recon::ObservationFrame& frame = (*frames)[f++];
    const recon::SubjectsFrame tracked = tracker->Track(frame);
    const std::vector<recon::BodyPose> poses =
        recon::TrackBodiesBeside(bodies.get(), *tracker, frame, tracked);
    for (const recon::BodyPose& p : poses) placed += p.state == recon::BodyState::kTracked;
    body_frames += static_cast<int64_t>(poses.size());
  }
  state.counters["frames"] = static_cast<double>(frames->size());
  state.counters["bodies_tracked"] =
      body_frames > 0 ? static_cast<double>(placed) / body_frames : 0;
}
BENCHMARK(BM_TrackFourSubjectsAndTwoBodies)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

void BM_StartPoseLabeling(benchmark::State& state) {
  const Session s = Make(6, 1);
  recon::TrackerOptions o;
  int64_t labeled = 0, runs = 0;
  for (auto _ : state) {
    recon::MarkerTracker tracker(s.rig, s.set, s.tmpl, o);
    labeled += tracker.Track(s.frames[0]).labeled;
    ++runs;
  }
  state.counters["labeled"] = static_cast<double>(labeled) / runs;
}
BENCHMARK(BM_StartPoseLabeling)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);

// Args: markers hidden per frame (at random), ghosts added (within 0.3 m of the body).
void BM_AnyPoseLabeling(benchmark::State& state) {
  const int hidden = static_cast<int>(state.range(0)), ghosts = static_cast<int>(state.range(1));
  const auto model = sim::StandardModel();
  sim::MarkerKinematics fk(*model);
  const auto learned = sim::MakeMotionSequence(
      model->model(), {{"walk", 1.5, 1.0, 3}, {"arm_circles", 1.5, 1.0, 3}}, {});
  recon::SubjectShapeLearner learner(model->markers());
  const std::vector<uint8_t> all(model->markers().size(), 1);
  for (double t = sim::kStartPoseHoldS; t <= learned->duration_s(); t += 4.0 / 262) {
    learner.Add(fk.Markers(*learned, t), all);
  }
  const recon::SubjectShape shape = learner.Result();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<std::vector<Eigen::Vector3d>> frames;
  for (const char* clip : {"crouch", "turn", "reach_across", "jumping_jacks"}) {
    const auto motion = sim::MakeMotionSequence(model->model(), {{clip, 3.0, 1.0, 3}}, {});
    for (int k = 0; k < 25; ++k) {
      std::vector<Eigen::Vector3d> pose = fk.Markers(*motion, sim::kStartPoseHoldS + 3.0 * u(rng));
      const Eigen::Matrix3d turn =
          Eigen::AngleAxisd(2 * M_PI * u(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const Eigen::Vector2d draw = Draw2(u, rng);
      const Eigen::Vector3d place(draw.x() - 0.5, draw.y() - 0.5, 0);
      for (Eigen::Vector3d& p : pose) p = turn * p + place;
      std::shuffle(pose.begin(), pose.end(), rng);
      pose.resize(pose.size() - hidden);
      for (int g = 0; g < ghosts; ++g) pose.push_back(pose[g] + Draw3(u, rng) * 0.3);
      frames.push_back(std::move(pose));
    }
  }
  int64_t labeled = 0, calls = 0;
  for (auto _ : state) {
    const auto match = recon::LabelAnyPose(frames[calls % frames.size()], shape);
    labeled += match ? match->matched : 0;
    ++calls;
  }
  state.counters["labeled"] = static_cast<double>(labeled) / calls;
}
BENCHMARK(BM_AnyPoseLabeling)
    ->Args({0, 0})
    ->Args({3, 4})
    ->ArgNames({"hidden", "ghosts"})
    ->Unit(benchmark::kMicrosecond)
    ->Iterations(400)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);

}  // namespace
}  // namespace mocap

BENCHMARK_MAIN();
