#include "scenarios/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <deque>
#include <limits>
#include <random>

#include "capture/analytic_observer.h"
#include "capture/frame_set_detector.h"
#include "capture/sim_source.h"
#include "core/error.h"
#include "core/quantile_sketch.h"
#include "ik/subject_measurer.h"
#include "io/calibration_file.h"
#include "live/live_pipeline.h"
#include "recon/marker_tracker.h"
#include "scenarios/stressors.h"

namespace mocap::scenarios {
namespace {

// The median of a stage's per-frame times (NaN when it never ran: metrics.json's null).
double Median(const QuantileSketch& times) {
  return times.count() > 0 ? times.Quantile(0.5) : std::numeric_limits<double>::quiet_NaN();
}

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Steps the twin to its first frame at or after start_s, as SimSource starts; false past the end.
bool SkipTo(sim::Twin* twin, double start_s) {
  while (twin->time_s() + 1e-9 < start_s) {
    if (!twin->Advance()) return false;
  }
  return true;
}

// The figure's side of the pipeline: waits for the start pose, measures the subject (again a
// quarter window later while it cannot be: ik::SubjectMeasurer, as the live rig's), then solves
// and scores every labeled frame. Every
// frame set's time from detection to joints goes into `pipeline_ms` once: when it is solved, or
// when it is known that it will not be.
class FigureStage {
 public:
  FigureStage(const Scenario& s, const sim::HumanoidModel& model, double fps, const PipelineOptions& options, PipelineResult* r)
      : s_(s), model_(model), fps_(fps), options_(options), r_(r), reference_(ik::Figure::Reference(model.markers())),
        measurer_(reference_, static_cast<size_t>(s.ik.tpose_s * fps), static_cast<size_t>(s.ik.range_of_motion_s * fps)) {
    if (!s.ik.subject_file.empty()) Start(ik::LoadSubject(s.ik.subject_file, model.markers()));
  }

  // `front_ms`: the frame set's detection and tracking time.
  void Add(const sim::GroundTruthFrame& truth, const recon::TrackedFrame& tracked, double front_ms) {
    if (!tracked.labeled) {
      pipeline_ms_.Add(front_ms);
      return;
    }
    Waiting w{truth.frame_id, truth.qpos, live::ToMarkerFrame(tracked, s_.ik.options), front_ms};
    if (solver_) {
      Solve(w);
      return;
    }
    const ik::SubjectMeasurer::Outcome outcome = measurer_.Add(w.frame);
    waiting_.push_back(std::move(w));
    r_->subject_attempts = measurer_.attempts();
    r_->subject_first_failure = measurer_.first_failure();
    if (outcome == ik::SubjectMeasurer::Outcome::kWaiting) return;
    if (outcome == ik::SubjectMeasurer::Outcome::kFailed) {
      Forget(measurer_.forgotten());
      return;
    }
    Start(*measurer_.subject());
    r_->subject_measured_frame = r_->frames;
    for (const Waiting& f : waiting_) Solve(f);
    waiting_.clear();
  }

  void Finish() {
    Forget(waiting_.size());
    if (scorer_) r_->joints = scorer_->Metrics();
    if (!r_->subject) {
      char window[96];
      std::snprintf(window, sizeof window, "%.2f s", s_.ik.tpose_s + s_.ik.range_of_motion_s);
      if (r_->subject_first_failure.empty()) {
        r_->subject_error = std::string("the subject was never followed for the ") + window +
                            " the measurement takes (too few labeled frames)";
      } else {
        r_->subject_error = r_->subject_first_failure;
        if (r_->subject_attempts > 1) {
          r_->subject_error += " (and in the " + std::to_string(r_->subject_attempts - 1) + " later " + window +
                               " windows tried)";
        }
      }
    }
    r_->ik_ms_median = Median(ik_ms_);
    r_->pipeline_ms_median = Median(pipeline_ms_);
    r_->pipeline_ms_p99 = pipeline_ms_.count() > 0 ? pipeline_ms_.Quantile(0.99) : std::numeric_limits<double>::quiet_NaN();
  }

 private:
  struct Waiting {
    int64_t frame_id;
    std::vector<double> qpos;
    ik::MarkerFrame frame;
    double front_ms;
  };
  void Start(ik::SubjectCalibration subject) {
    solver_.emplace(subject.figure, s_.ik.options);
    scorer_.emplace(model_.model(), subject.figure);
    r_->subject = std::move(subject);
  }
  void Solve(const Waiting& w) {
    const auto t0 = std::chrono::steady_clock::now();
    const ik::IkResult result = solver_->Solve(w.frame);
    const double ms = MsSince(t0);
    ik_ms_.Add(ms);
    pipeline_ms_.Add(w.front_ms + ms);
    scorer_->Add(w.qpos.data(), result, w.frame);
    if (options_.on_pose) options_.on_pose(w.frame_id, result);
  }
  // The oldest `n` waiting frames will not be solved.
  void Forget(size_t n) {
    n = std::min(n, waiting_.size());
    for (size_t i = 0; i < n; ++i) pipeline_ms_.Add(waiting_[i].front_ms);
    waiting_.erase(waiting_.begin(), waiting_.begin() + static_cast<std::ptrdiff_t>(n));
  }

  const Scenario& s_;
  const sim::HumanoidModel& model_;
  double fps_;
  const PipelineOptions& options_;
  PipelineResult* r_;
  ik::Figure reference_;
  ik::SubjectMeasurer measurer_;
  std::optional<ik::FigureSolver> solver_;
  std::optional<JointScorer> scorer_;
  std::deque<Waiting> waiting_;  // beside the measurer's frames: their truth and times
  QuantileSketch ik_ms_, pipeline_ms_;
};

}  // namespace

PipelineResult RunPipeline(const Scenario& s, const PipelineOptions& options) {
  if (s.subject != sim::Subject::kHumanoid) {
    throw InputError(s.file + ": the pipeline films a humanoid; this scenario has the calibration tools "
                     "(use mocap calibrate)");
  }
  PipelineResult r;
  const auto model = BuildModel(s);
  const recon::Rig rig = MakeTrueRig(s);
  switch (s.calibration.source) {
    case CalibrationSettings::Source::kTruth:
      r.calibration_source = "truth";
      r.tracker_rig = rig;
      break;
    case CalibrationSettings::Source::kFile: {
      r.calibration_source = "file";
      r.tracker_rig = io::ReadCalibration(s.calibration.file);
      if (r.tracker_rig.cameras.size() != rig.cameras.size()) {
        throw InputError(s.calibration.file + ": " + std::to_string(r.tracker_rig.cameras.size()) + " cameras, the rig has " +
                         std::to_string(rig.cameras.size()));
      }
      for (size_t c = 0; c < rig.cameras.size(); ++c) {
        if (r.tracker_rig.cameras[c].name != rig.cameras[c].name) {
          throw InputError(s.calibration.file + ": camera " + std::to_string(c) + " is '" + r.tracker_rig.cameras[c].name +
                           "', the rig's is '" + rig.cameras[c].name + "'");
        }
      }
      r.tracker_rig.fps = rig.fps;
      break;
    }
    case CalibrationSettings::Source::kWand:
      r.calibration_source = "wand";
      r.calibration = CalibrateFromWandSession(s, options.stop, options.calibration_progress);
      if (r.calibration->interrupted) {
        r.interrupted = true;
        r.calibration.reset();
        return r;
      }
      r.tracker_rig = r.calibration->rig;
      r.tracker_rig.fps = rig.fps;
      break;
  }
  r.tracker_rig = WithCalibrationError(r.tracker_rig, s.stressors.calibration_error, s.seed);
  const bool external = options.frames != nullptr;
  const bool analytic = !external && s.observation.path == ObservationPath::kAnalytic;
  std::optional<capture::SimSource> source;
  std::optional<sim::Twin> twin;  // the twin SimSource would step: the truth is the same
  std::optional<capture::AnalyticObserver> observer;
  if (analytic || external) {
    twin.emplace(*model, MakeMotion(s, *model), rig, s.source.twin);
    if (analytic) observer.emplace(*model, rig, s.observation.analytic);
    if (external && options.frames->num_cameras() != static_cast<int>(rig.cameras.size())) {
      throw InputError(s.file + ": the cameras film with " + std::to_string(options.frames->num_cameras()) +
                       " cameras, the scenario's rig has " + std::to_string(rig.cameras.size()));
    }
  } else {
    source.emplace(*model, MakeMotion(s, *model), rig, s.source);
  }
  sim::GroundTruthFrame analytic_truth;
  bool twin_at_first = false;  // external cameras: the twin has been stepped to the start
  const std::vector<Eigen::Vector3d> tmpl = sim::StartPoseMarkerTemplate(s.models_dir, model->markers());
  recon::TrackerOptions to = s.tracker;
  to.fps = rig.fps;
  recon::MarkerTracker tracker(r.tracker_rig, model->markers(), tmpl, to);
  ReconstructionScorer scorer(rig, model->markers().size(), rig.fps);
  CentroidScorer centroids;
  capture::FrameSetDetector detector(static_cast<int>(rig.cameras.size()), s.detection);
  std::mt19937_64 rng(s.seed * 7919 + 17);

  FigureStage figure(s, *model, rig.fps, options, &r);
  r.cameras = static_cast<int>(rig.cameras.size());
  r.markers = model->markers().size();
  r.gl = external ? "none (external cameras)" : analytic ? "none (analytic observation)" : source->gl_description();
  const int64_t frames = source ? source->num_frames() : twin->num_frames();
  const int64_t total = options.max_frames > 0 ? std::min(options.max_frames, frames) : frames;
  QuantileSketch detect_ms, recon_ms;  // bounded memory, however long the session
  double detect_time_ms = 0;
  double render_s = 0;
  FrameDropper dropper(s.stressors, s.seed);
  int64_t filmed = 0;
  while (filmed < total) {
    if (options.stop && options.stop->load()) {
      r.interrupted = true;
      break;
    }
    recon::ObservationFrame obs;
    std::optional<capture::FrameSet> set;
    auto t0 = std::chrono::steady_clock::now();
    if (external) {
      set = options.frames->Next();
      render_s += MsSince(t0) / 1000;
      if (!set) break;
      // The twin steps to the set's frame: the truth of what the cameras filmed.
      const bool first = !twin_at_first;
      if (first) {
        if (!SkipTo(&*twin, s.source.start_time_s)) break;
        twin_at_first = true;
      }
      const int64_t ahead = set->frame_id - twin->frame_id();
      if (ahead < 0 || (ahead == 0 && !first)) continue;  // a frame already scored
      r.skipped_frames += first ? ahead : ahead - 1;
      bool past_end = false;
      for (int64_t i = 0; i < ahead && !past_end; ++i) past_end = !twin->Advance();
      if (past_end) break;
      analytic_truth = twin->Truth(s.source.ground_truth_views);
      t0 = std::chrono::steady_clock::now();
      obs = detector.Detect(*set);
      detect_time_ms = MsSince(t0);
    } else if (analytic) {
      if (filmed == 0 ? !SkipTo(&*twin, s.source.start_time_s) : !twin->Advance()) break;
      analytic_truth = twin->Truth(s.source.ground_truth_views);
      obs = observer->Observe(twin->data(), analytic_truth);
      detect_time_ms = MsSince(t0);  // the analytic observation stands for detection
    } else {
      set = source->Next();
      render_s += MsSince(t0) / 1000;
      if (!set) break;
      t0 = std::chrono::steady_clock::now();
      obs = detector.Detect(*set);
      detect_time_ms = MsSince(t0);
    }
    const sim::GroundTruthFrame& truth = source ? source->truth() : analytic_truth;
    ++filmed;
    if (dropper.Drop()) {  // lost on the way: never tracked, not scored
      ++r.dropped_frames;
      if (options.progress) options.progress(filmed, total);
      continue;
    }
    detect_ms.Add(detect_time_ms);
    ApplyDetectionStressors(s.stressors, rig, truth, &rng, &obs);
    if (options.on_images && set) options.on_images(*set, obs);
    if (options.on_blobs) options.on_blobs(obs, truth.time_s);
    t0 = std::chrono::steady_clock::now();
    const recon::TrackedFrame tracked = tracker.Track(obs);
    const double track_ms = MsSince(t0);
    recon_ms.Add(track_ms);
    centroids.Add(truth, obs);
    scorer.Add(truth, obs, tracked);
    if (tracked.labeled && r.first_labeled_frame < 0) r.first_labeled_frame = r.frames;
    if (options.on_frame) options.on_frame(truth, tracked);
    figure.Add(truth, tracked, detect_time_ms + track_ms);
    ++r.frames;
    if (options.progress) options.progress(filmed, total);
  }
  r.render_fps = render_s > 0 ? filmed * r.cameras / render_s : 0;
  r.detect_ms_median = Median(detect_ms);
  r.recon_ms_median = Median(recon_ms);
  r.camera_states = tracker.camera_states();
  r.detection = detector.cameras();
  if (analytic) r.detection.assign(r.cameras, capture::CameraThresholds{false, {}, s.observation.analytic.detector});
  r.centroid = centroids.Metrics();
  r.recon = scorer.Metrics();
  figure.Finish();
  return r;
}

}  // namespace mocap::scenarios
