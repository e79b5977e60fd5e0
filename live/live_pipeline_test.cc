// The real-time pipeline (live/live_pipeline.h) on frames the ring rig sees of the twin's walk
// (forward kinematics, exact images): the subject measured from the start pose, then every
// labeled frame solved at once; and the conversions to the figure's and the recordings' frames.

#include "live/live_pipeline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "sim/humanoid_model.h"
#include "sim/studio.h"
#include "sim/test_support.h"

namespace mocap::live {
namespace {

// Every marker's image in every camera that frames it (no noise, no ghosts).
recon::ObservationFrame SeenByRig(const recon::Rig& rig,
                                  const std::vector<Eigen::Vector3d>& markers, int64_t frame_id) {
  recon::ObservationFrame f;
  f.frame_id = frame_id;
  f.cameras.resize(rig.cameras.size());
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const recon::Camera& k = rig.cameras[c].intrinsics;
    for (const Eigen::Vector3d& p : markers) {
      const auto px = rig.cameras[c].Project(p);
      if (!px || px->x() < 0 || px->y() < 0 || px->x() > k.width - 1 || px->y() > k.height - 1)
        continue;
      f.cameras[c].push_back({*px, false, 1.0f});
    }
  }
  return f;
}

TEST(LivePipeline, TheSubjectIsMeasuredFromTheStartPoseThenEveryLabeledFrameIsSolved) {
  const auto model = sim::StandardModel(1.72);
  const recon::Rig rig = sim::MakeRingRig(sim::RingRigOptions());
  const auto motion = sim::MakeMotionSequence(model->model(), {{"walk", 2.0, 1.0, 5}}, {});
  sim::MarkerKinematics fk(*model);
  LivePipelineOptions options;
  LivePipeline pipeline(rig, model->markers(),
                        sim::StartPoseMarkerTemplate(sim::RepoRoot() + "/models", model->markers()),
                        options);
  ASSERT_EQ(pipeline.num_subjects(), 1);
  const int window = static_cast<int>(options.tpose_s * rig.fps);
  int first_figure = -1, labeled = 0, solved_after = 0, frames_after = 0;
  for (int f = 0; f < 2 * window; ++f) {
    const LiveResult r = pipeline.Process(SeenByRig(rig, fk.Markers(*motion, f / rig.fps), f));
    ASSERT_EQ(r.figures.size(), 1u);
    EXPECT_EQ(r.figure.has_value(), r.figures[0].has_value());
    if (r.tracked.labeled) ++labeled;
    if (r.figure && first_figure < 0) first_figure = f;
    if (first_figure >= 0) {
      ++frames_after;
      solved_after += r.figure.has_value();
      // Exact images: the figure fits the markers to millimetres.
      if (r.figure) {
        EXPECT_LT(r.figure->marker_rms_m, 0.01) << "frame " << f;
      }
    }
    EXPECT_TRUE(r.bodies.empty());
  }
  EXPECT_GE(labeled, 2 * window - 2);
  // Measured once the start pose has been held for the window, not before; nothing waits.
  ASSERT_GE(first_figure, window - 2);
  EXPECT_LE(first_figure, window + 2);
  EXPECT_EQ(solved_after, frames_after);
  ASSERT_TRUE(pipeline.subject().has_value());
  EXPECT_TRUE(pipeline.subject_error().empty()) << pipeline.subject_error();
}

// An offline run keeps the frames labeled while the subject is measured and solves them once it
// is: every labeled frame's joints come exactly once, in order, the waiting ones at the frame
// that completes the measurement; live (the default) those frames get none.
TEST(LivePipeline, WaitingFramesAreSolvedOnceMeasuredWhenAsked) {
  const auto model = sim::StandardModel(1.72);
  const recon::Rig rig = sim::MakeRingRig(sim::RingRigOptions());
  const auto motion = sim::MakeMotionSequence(model->model(), {{"walk", 2.0, 1.0, 9}}, {});
  sim::MarkerKinematics fk(*model);
  const auto start = sim::StartPoseMarkerTemplate(sim::RepoRoot() + "/models", model->markers());
  LivePipelineOptions offline;
  offline.solve_waiting_frames = true;
  LivePipeline waiting(rig, model->markers(), start, offline);
  LivePipeline live(rig, model->markers(), start, LivePipelineOptions());
  const int window = static_cast<int>(offline.tpose_s * rig.fps);
  std::vector<int64_t> labeled, solved;
  int measured_at = -1, live_figures = 0;
  for (int f = 0; f < 2 * window; ++f) {
    const recon::ObservationFrame blobs = SeenByRig(rig, fk.Markers(*motion, f / rig.fps), f);
    const LiveResult r = waiting.Process(blobs);
    const LiveResult l = live.Process(blobs);
    live_figures += l.figure.has_value();
    ASSERT_EQ(r.solved.size(), 1u);
    ASSERT_EQ(r.given_up.size(), 1u);
    EXPECT_TRUE(r.given_up[0].empty());  // exact images: measured at the first try
    if (r.subjects[0].labeled) labeled.push_back(f);
    if (r.solved[0].size() > 1) {
      EXPECT_EQ(measured_at, -1) << "the waiting frames come once";
      measured_at = f;
    }
    for (const SolvedFrame& s : r.solved[0]) {
      solved.push_back(s.frame_id);
      EXPECT_LT(s.figure.marker_rms_m, 0.01) << "frame " << s.frame_id;
      EXPECT_GE(s.ik_ms, 0);
    }
    // The frame's own joints are the last solved, and only a labeled frame has them.
    EXPECT_EQ(r.figure.has_value(), !r.solved[0].empty());
    if (r.figure) {
      EXPECT_EQ(r.solved[0].back().frame_id, f);
    }
  }
  ASSERT_GE(measured_at, window - 2);
  EXPECT_EQ(solved, labeled);
  // Live, the frames of the measurement's window have no joints.
  EXPECT_LT(live_figures, static_cast<int>(labeled.size()) - window / 2);
}

TEST(LivePipeline, MarkerStatesBecomeWeightsAndRecordingStates) {
  std::mt19937_64 rng(51);
  const ik::IkOptions ik;
  for (int trial = 0; trial < 50; ++trial) {
    recon::TrackedFrame tracked;
    tracked.markers.resize(27);
    for (recon::TrackedMarker& m : tracked.markers) {
      m.state = static_cast<recon::MarkerState>(rng() % 3);
      m.position = Eigen::Vector3d::Random();
      m.residual_mm = static_cast<double>(rng() % 100) / 10;
      for (int k = static_cast<int>(rng() % 5); k > 0; --k)
        m.cameras.push_back(static_cast<int>(rng() % 4));
    }
    const ik::MarkerFrame frame = ToMarkerFrame(tracked, ik);
    const io::MarkerRecordingFrame rec = ToRecordingFrame(tracked);
    ASSERT_EQ(frame.position.size(), 27u);
    ASSERT_EQ(rec.markers.size(), 27u);
    for (size_t i = 0; i < 27; ++i) {
      const recon::TrackedMarker& m = tracked.markers[i];
      const bool measured = m.state == recon::MarkerState::kMeasured,
                 filled = m.state == recon::MarkerState::kFilled;
      EXPECT_EQ(frame.position[i], m.position);
      EXPECT_EQ(frame.weight[i], ik::MarkerWeight(measured, filled, ik));
      EXPECT_EQ(rec.markers[i].state, measured ? io::MarkerSampleState::kMeasured
                                      : filled ? io::MarkerSampleState::kFilled
                                               : io::MarkerSampleState::kMissing);
      EXPECT_EQ(rec.markers[i].position_m, m.position);
      EXPECT_EQ(rec.markers[i].residual_mm, m.residual_mm);
      // Each camera once, in order, however often the tracker listed it.
      std::vector<int> cameras = m.cameras;
      std::sort(cameras.begin(), cameras.end());
      cameras.erase(std::unique(cameras.begin(), cameras.end()), cameras.end());
      EXPECT_EQ(rec.markers[i].cameras, cameras);
      EXPECT_EQ(rec.markers[i].camera_count, static_cast<int>(cameras.size()));
    }
  }
}

}  // namespace
}  // namespace mocap::live
