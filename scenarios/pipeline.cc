#include "scenarios/pipeline.h"

#include <algorithm>
#include <chrono>
#include <random>

#include "capture/blob_detector.h"
#include "capture/sim_source.h"
#include "core/error.h"
#include "recon/marker_tracker.h"

namespace mocap::scenarios {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The scenario's detection stressors: blackouts, blobs lost at random, bright spots added at
// random.
void Stress(const Stressors& s, const recon::Rig& rig, double time_s, std::mt19937_64* rng,
            recon::ObservationFrame* frame) {
  for (const TimeSpan& b : s.blackouts) {
    if (!b.Contains(time_s)) continue;
    for (auto& points : frame->cameras) points.clear();
    return;
  }
  if (s.blob_dropout <= 0 && s.ghost_blobs <= 0) return;
  std::uniform_real_distribution<double> u(0, 1);
  for (size_t c = 0; c < frame->cameras.size(); ++c) {
    std::vector<recon::ImagePoint>& pts = frame->cameras[c];
    const size_t original = pts.size();
    if (s.blob_dropout > 0) {
      pts.erase(std::remove_if(pts.begin(), pts.end(), [&](const recon::ImagePoint&) { return u(*rng) < s.blob_dropout; }),
                pts.end());
    }
    // Ghosts: on average ghost_blobs per real blob, anywhere in the image.
    const double expected = s.ghost_blobs * static_cast<double>(original);
    int count = static_cast<int>(expected);
    if (u(*rng) < expected - count) ++count;
    const recon::Camera& cam = rig.cameras[c].intrinsics;
    for (int k = 0; k < count; ++k) {
      pts.push_back({Eigen::Vector2d(u(*rng) * (cam.width - 1), u(*rng) * (cam.height - 1)), false});
    }
  }
}

ik::MarkerFrame ToMarkerFrame(const recon::TrackedFrame& tracked, const ik::IkOptions& options) {
  ik::MarkerFrame f;
  for (const recon::TrackedMarker& m : tracked.markers) {
    f.position.push_back(m.position);
    f.weight.push_back(ik::MarkerWeight(m.state == recon::MarkerState::kMeasured, m.state == recon::MarkerState::kFilled, options));
  }
  return f;
}

// The figure's side of the pipeline: waits for the start pose, measures the subject, then
// solves and scores every labeled frame.
class FigureStage {
 public:
  FigureStage(const Scenario& s, const sim::HumanoidModel& model, double fps, const PipelineOptions& options, PipelineResult* r)
      : s_(s), model_(model), fps_(fps), options_(options), r_(r), reference_(ik::Figure::Reference(model.markers())) {
    if (!s.ik.subject_file.empty()) Start(ik::LoadSubject(s.ik.subject_file, model.markers()));
  }

  void Add(const sim::GroundTruthFrame& truth, const recon::TrackedFrame& tracked) {
    if (!tracked.labeled || !r_->subject_error.empty()) return;
    Waiting w{truth.frame_id, truth.qpos, ToMarkerFrame(tracked, s_.ik.options)};
    if (solver_) {
      Solve(w);
      return;
    }
    waiting_.push_back(std::move(w));
    const size_t tpose_frames = static_cast<size_t>(s_.ik.tpose_s * fps_);
    if (waiting_.size() < tpose_frames + static_cast<size_t>(s_.ik.range_of_motion_s * fps_)) return;
    std::vector<ik::MarkerFrame> tpose, rom;
    for (size_t i = 0; i < waiting_.size(); ++i) (i < tpose_frames ? tpose : rom).push_back(waiting_[i].frame);
    try {
      Start(ik::CalibrateSubject(reference_, tpose, rom));
    } catch (const InputError& e) {
      r_->subject_error = e.what();
      waiting_.clear();
      return;
    }
    for (const Waiting& f : waiting_) Solve(f);
    waiting_.clear();
  }

  void Finish() {
    if (scorer_) r_->joints = scorer_->Metrics();
    r_->ik_ms_median = Median(ik_ms_);
  }

 private:
  struct Waiting {
    int64_t frame_id;
    std::vector<double> qpos;
    ik::MarkerFrame frame;
  };
  void Start(ik::SubjectCalibration subject) {
    solver_.emplace(subject.figure, s_.ik.options);
    scorer_.emplace(model_.model(), subject.figure);
    r_->subject = std::move(subject);
  }
  void Solve(const Waiting& w) {
    const auto t0 = std::chrono::steady_clock::now();
    const ik::IkResult result = solver_->Solve(w.frame);
    ik_ms_.push_back(MsSince(t0));
    scorer_->Add(w.qpos.data(), result, w.frame);
    if (options_.on_pose) options_.on_pose(w.frame_id, result);
  }

  const Scenario& s_;
  const sim::HumanoidModel& model_;
  double fps_;
  const PipelineOptions& options_;
  PipelineResult* r_;
  ik::Figure reference_;
  std::optional<ik::FigureSolver> solver_;
  std::optional<JointScorer> scorer_;
  std::vector<Waiting> waiting_;
  std::vector<double> ik_ms_;
};

}  // namespace

PipelineResult RunPipeline(const Scenario& s, const PipelineOptions& options) {
  if (s.subject != sim::Subject::kHumanoid) {
    throw InputError(s.file + ": the pipeline films a humanoid; this scenario has the calibration tools "
                     "(use mocap calibrate)");
  }
  const auto model = BuildModel(s);
  const recon::Rig rig = MakeTrueRig(s);
  capture::SimSource source(*model, MakeMotion(s, *model), rig, s.source);
  const std::vector<Eigen::Vector3d> tmpl = sim::StartPoseMarkerTemplate(s.models_dir, model->markers());
  recon::TrackerOptions to = s.tracker;
  to.fps = rig.fps;
  recon::MarkerTracker tracker(rig, model->markers(), tmpl, to);
  ReconstructionScorer scorer(rig, model->markers().size(), rig.fps);
  std::vector<capture::BlobDetector> detectors;
  std::mt19937_64 rng(s.seed * 7919 + 17);

  PipelineResult r;
  FigureStage figure(s, *model, rig.fps, options, &r);
  r.cameras = static_cast<int>(rig.cameras.size());
  r.markers = model->markers().size();
  r.gl = source.gl_description();
  const int64_t total = options.max_frames > 0 ? std::min(options.max_frames, source.num_frames()) : source.num_frames();
  std::vector<double> detect_ms, recon_ms;
  double render_s = 0;
  while (r.frames < total) {
    if (options.stop && options.stop->load()) {
      r.interrupted = true;
      break;
    }
    auto t0 = std::chrono::steady_clock::now();
    std::optional<capture::FrameSet> set = source.Next();
    render_s += MsSince(t0) / 1000;
    if (!set) break;
    t0 = std::chrono::steady_clock::now();
    recon::ObservationFrame obs = capture::DetectFrameSet(*set, r.cameras, &detectors);
    detect_ms.push_back(MsSince(t0));
    Stress(s.stressors, rig, source.truth().time_s, &rng, &obs);
    if (options.on_images) options.on_images(*set, obs);
    t0 = std::chrono::steady_clock::now();
    const recon::TrackedFrame tracked = tracker.Track(obs);
    recon_ms.push_back(MsSince(t0));
    scorer.Add(source.truth(), obs, tracked);
    if (tracked.labeled && r.first_labeled_frame < 0) r.first_labeled_frame = r.frames;
    if (options.on_frame) options.on_frame(source.truth(), tracked);
    figure.Add(source.truth(), tracked);
    ++r.frames;
    if (options.progress) options.progress(r.frames, total);
  }
  r.render_fps = render_s > 0 ? r.frames * r.cameras / render_s : 0;
  r.detect_ms_median = Median(detect_ms);
  r.recon_ms_median = Median(recon_ms);
  r.recon = scorer.Metrics();
  figure.Finish();
  return r;
}

}  // namespace mocap::scenarios
