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
#include "recon/rigid_body_tracker.h"
#include "recon/subjects_tracker.h"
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
  // Subject k's (`on_pose`: called with its solved frames; may be empty).
  FigureStage(const IkSettings& ik, int k, const sim::HumanoidModel& model, double fps,
              std::function<void(int64_t, const ik::IkResult&)> on_pose, SubjectOutcome* r)
      : ik_(ik),
        model_(model),
        prefix_(model.subject_parts(k).prefix),
        on_pose_(std::move(on_pose)),
        r_(r),
        reference_(ik::Figure::Reference(model.markers())),
        measurer_(reference_, static_cast<size_t>(ik.tpose_s * fps),
                  static_cast<size_t>(ik.range_of_motion_s * fps)) {
    // A subject file is the first subject's.
    if (!ik.subject_file.empty() && k == 0)
      Start(ik::LoadSubject(ik.subject_file, model.markers()));
  }

  // `front_ms`: the frame set's detection and tracking time.
  void Add(const sim::GroundTruthFrame& truth, const recon::TrackedFrame& tracked,
           double front_ms) {
    ++frames_;
    if (tracked.labeled && r_->first_labeled_frame < 0) r_->first_labeled_frame = frames_ - 1;
    if (!tracked.labeled) {
      pipeline_ms_.Add(front_ms);
      return;
    }
    Waiting w{truth.frame_id, truth.qpos, live::ToMarkerFrame(tracked, ik_.options), front_ms};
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
    r_->subject_measured_frame = frames_ - 1;
    for (const Waiting& f : waiting_) Solve(f);
    waiting_.clear();
  }

  // Times of the frames it solved, and of detection to joints.
  double ik_ms_median() const { return Median(ik_ms_); }
  double pipeline_ms_median() const { return Median(pipeline_ms_); }
  double pipeline_ms_p99() const {
    return pipeline_ms_.count() > 0 ? pipeline_ms_.Quantile(0.99)
                                    : std::numeric_limits<double>::quiet_NaN();
  }

  void Finish() {
    Forget(waiting_.size());
    if (scorer_) r_->joints = scorer_->Metrics();
    if (!r_->subject) {
      char window[96];
      std::snprintf(window, sizeof window, "%.2f s", ik_.tpose_s + ik_.range_of_motion_s);
      if (r_->subject_first_failure.empty()) {
        r_->subject_error = std::string("the subject was never followed for the ") + window +
                            " the measurement takes (too few labeled frames)";
      } else {
        r_->subject_error = r_->subject_first_failure;
        if (r_->subject_attempts > 1) {
          r_->subject_error += " (and in the " + std::to_string(r_->subject_attempts - 1) +
                               " later " + window + " windows tried)";
        }
      }
    }
  }

 private:
  struct Waiting {
    int64_t frame_id;
    std::vector<double> qpos;
    ik::MarkerFrame frame;
    double front_ms;
  };
  void Start(ik::SubjectCalibration subject) {
    solver_.emplace(subject.figure, ik_.options);
    scorer_.emplace(model_.model(), subject.figure, prefix_);
    r_->subject = std::move(subject);
  }
  void Solve(const Waiting& w) {
    const auto t0 = std::chrono::steady_clock::now();
    const ik::IkResult result = solver_->Solve(w.frame);
    const double ms = MsSince(t0);
    ik_ms_.Add(ms);
    pipeline_ms_.Add(w.front_ms + ms);
    scorer_->Add(w.qpos.data(), result, w.frame);
    if (on_pose_) on_pose_(w.frame_id, result);
  }
  // The oldest `n` waiting frames will not be solved.
  void Forget(size_t n) {
    n = std::min(n, waiting_.size());
    for (size_t i = 0; i < n; ++i) pipeline_ms_.Add(waiting_[i].front_ms);
    waiting_.erase(waiting_.begin(), waiting_.begin() + static_cast<std::ptrdiff_t>(n));
  }

  const IkSettings& ik_;
  const sim::HumanoidModel& model_;
  std::string prefix_;  // the subject's in the model's names
  std::function<void(int64_t, const ik::IkResult&)> on_pose_;
  SubjectOutcome* r_;
  int64_t frames_ = 0;  // frames added
  ik::Figure reference_;
  ik::SubjectMeasurer measurer_;
  std::optional<ik::FigureSolver> solver_;
  std::optional<JointScorer> scorer_;
  std::deque<Waiting> waiting_;  // beside the measurer's frames: their truth and times
  QuantileSketch ik_ms_, pipeline_ms_;
};

// The rig the tracker is given: the truth, a calibration file (checked against the rig's
// cameras) or the scenario's own wand session; then the calibration_error stressor. False when
// the wand session was interrupted.
bool ChooseTrackerRig(const Scenario& s, const recon::Rig& rig, const PipelineOptions& options,
                      PipelineResult* r) {
  switch (s.calibration.source) {
    case CalibrationSettings::Source::kTruth:
      r->calibration_source = "truth";
      r->tracker_rig = rig;
      break;
    case CalibrationSettings::Source::kFile: {
      r->calibration_source = "file";
      r->tracker_rig = io::ReadCalibration(s.calibration.file);
      if (r->tracker_rig.cameras.size() != rig.cameras.size()) {
        throw InputError(s.calibration.file + ": " + std::to_string(r->tracker_rig.cameras.size()) +
                         " cameras, the rig has " + std::to_string(rig.cameras.size()));
      }
      for (size_t c = 0; c < rig.cameras.size(); ++c) {
        if (r->tracker_rig.cameras[c].name != rig.cameras[c].name) {
          throw InputError(s.calibration.file + ": camera " + std::to_string(c) + " is '" +
                           r->tracker_rig.cameras[c].name + "', the rig's is '" +
                           rig.cameras[c].name + "'");
        }
      }
      r->tracker_rig.fps = rig.fps;
      break;
    }
    case CalibrationSettings::Source::kWand:
      r->calibration_source = "wand";
      r->calibration = CalibrateFromWandSession(s, options.stop, options.calibration_progress);
      if (r->calibration->interrupted) {
        r->interrupted = true;
        r->calibration.reset();
        return false;
      }
      r->tracker_rig = r->calibration->rig;
      r->tracker_rig.fps = rig.fps;
      break;
  }
  r->tracker_rig = WithCalibrationError(r->tracker_rig, s.stressors.calibration_error, s.seed);
  return true;
}

// One frame set of the scenario's source with the twin's truth of it.
struct FilmedFrame {
  recon::ObservationFrame detections;
  std::optional<capture::FrameSet> images;  // none where observed analytically
  const sim::GroundTruthFrame* truth = nullptr;
  double detect_ms = 0;  // detecting the blobs (or observing them analytically)
};

// The scenario's frame sets, from one of three sources: rendered by the twin and detected,
// observed analytically from the twin, or filmed by external cameras (PipelineOptions::frames)
// and detected, the twin stepped beside them to the frame each set names.
class ScenarioFrames {
 public:
  // The twin follows `motion` (the scenario's, read from `scenario_file`) and films or observes
  // it with `source` and `observation`; images are detected with `detection`.
  ScenarioFrames(const capture::SimSourceOptions& source, const ObservationSettings& observation,
                 const capture::DetectionSettings& detection, std::unique_ptr<sim::Motion> motion,
                 const sim::HumanoidModel& model, const recon::Rig& rig,
                 capture::FrameSource* external, const std::string& scenario_file)
      : options_(source),
        analytic_detector_(observation.analytic.detector),
        external_(external),
        analytic_(!external_ && observation.path == ObservationPath::kAnalytic),
        detector_(static_cast<int>(rig.cameras.size()), detection) {
    if (analytic_ || external_) {
      twin_.emplace(model, std::move(motion), rig, source.twin);
      if (analytic_) observer_.emplace(model, rig, observation.analytic);
      if (external_ && external_->num_cameras() != static_cast<int>(rig.cameras.size())) {
        throw InputError(scenario_file + ": the cameras film with " +
                         std::to_string(external_->num_cameras()) +
                         " cameras, the scenario's rig has " + std::to_string(rig.cameras.size()));
      }
    } else {
      source_.emplace(model, std::move(motion), rig, source);
    }
  }

  int64_t num_frames() const { return source_ ? source_->num_frames() : twin_->num_frames(); }
  // The next frame set; false at the end of the motion or of the cameras' frames.
  bool Next(FilmedFrame* out) {
    const bool ok = external_   ? NextExternal(out)
                    : analytic_ ? NextAnalytic(out)
                                : NextRendered(out);
    out->truth = source_ ? &source_->truth() : &analytic_truth_;
    return ok;
  }
  std::string gl() const {
    return external_   ? "none (external cameras)"
           : analytic_ ? "none (analytic observation)"
                       : source_->gl_description();
  }
  double render_s() const { return render_s_; }        // filming (rendering or waiting on cameras)
  int64_t skipped_frames() const { return skipped_; }  // frame ids the external cameras skipped
  // Each camera's detection thresholds (the analytic observer's detector for every camera).
  std::vector<std::optional<capture::CameraThresholds>> detection(int cameras) const {
    if (analytic_) {
      return std::vector<std::optional<capture::CameraThresholds>>(
          cameras, capture::CameraThresholds{false, {}, analytic_detector_});
    }
    return detector_.cameras();
  }

 private:
  bool NextExternal(FilmedFrame* out) {
    for (;;) {
      auto t0 = std::chrono::steady_clock::now();
      out->images = external_->Next();
      render_s_ += MsSince(t0) / 1000;
      if (!out->images) return false;
      // The twin steps to the set's frame: the truth of what the cameras filmed.
      const bool first = !twin_at_first_;
      if (first) {
        if (!SkipTo(&*twin_, options_.start_time_s)) return false;
        twin_at_first_ = true;
      }
      const int64_t ahead = out->images->frame_id - twin_->frame_id();
      if (ahead < 0 || (ahead == 0 && !first)) continue;  // a frame already scored
      skipped_ += first ? ahead : ahead - 1;
      for (int64_t i = 0; i < ahead; ++i) {
        if (!twin_->Advance()) return false;
      }
      analytic_truth_ = twin_->Truth(options_.ground_truth_views);
      t0 = std::chrono::steady_clock::now();
      out->detections = detector_.Detect(*out->images);
      out->detect_ms = MsSince(t0);
      return true;
    }
  }
  bool NextAnalytic(FilmedFrame* out) {
    const auto t0 = std::chrono::steady_clock::now();
    if (!started_ ? !SkipTo(&*twin_, options_.start_time_s) : !twin_->Advance()) return false;
    started_ = true;
    analytic_truth_ = twin_->Truth(options_.ground_truth_views);
    out->detections = observer_->Observe(twin_->data(), analytic_truth_);
    out->detect_ms = MsSince(t0);  // the analytic observation stands for detection
    return true;
  }
  bool NextRendered(FilmedFrame* out) {
    auto t0 = std::chrono::steady_clock::now();
    out->images = source_->Next();
    render_s_ += MsSince(t0) / 1000;
    if (!out->images) return false;
    t0 = std::chrono::steady_clock::now();
    out->detections = detector_.Detect(*out->images);
    out->detect_ms = MsSince(t0);
    return true;
  }

  capture::SimSourceOptions options_;
  capture::DetectorOptions analytic_detector_;  // the analytic observer's, every camera's
  capture::FrameSource* external_;
  bool analytic_;
  std::optional<capture::SimSource> source_;
  std::optional<sim::Twin> twin_;  // the twin SimSource would step: the truth is the same
  std::optional<capture::AnalyticObserver> observer_;
  capture::FrameSetDetector detector_;
  sim::GroundTruthFrame analytic_truth_;
  bool twin_at_first_ = false;  // external cameras: the twin has been stepped to the start
  bool started_ = false;        // analytic: the twin has been stepped to the start
  double render_s_ = 0;
  int64_t skipped_ = 0;
};

// Reconstruction and labeling scored over every subject's markers, and (several subjects) over
// each one's: its markers, and the points no subject took.
struct SubjectsScorer {
  SubjectsScorer(const recon::Rig& rig, int subjects, int per_subject)
      : all(rig, subjects * per_subject, rig.fps, 0, per_subject) {
    for (int k = 0; subjects > 1 && k < subjects; ++k)
      each.emplace_back(rig, per_subject, rig.fps, k * per_subject);
  }
  void Add(const sim::GroundTruthFrame& truth, const recon::ObservationFrame& detections,
           const recon::SubjectsFrame& tracked) {
    all.Add(truth, detections, tracked.all);
    for (size_t k = 0; k < each.size(); ++k) {
      recon::TrackedFrame own = tracked.subjects[k];
      own.unlabeled = tracked.all.unlabeled;
      each[k].Add(truth, detections, own);
    }
  }
  ReconstructionScorer all;
  std::vector<ReconstructionScorer> each;
};

// Each subject's tracker options: the scenario's; where several share the volume, each is
// looked for at its start mark.
std::vector<recon::TrackerOptions> SubjectTrackerOptions(
    const recon::TrackerOptions& tracker, const std::vector<ScenarioSubject>& subjects,
    double fps) {
  std::vector<recon::TrackerOptions> out;
  for (const ScenarioSubject& subject : subjects) {
    recon::TrackerOptions o = tracker;
    o.fps = fps;
    if (subjects.size() > 1) o.start_mark_m = subject.mark;
    out.push_back(o);
  }
  return out;
}

// One figure stage per subject of the model, each handing its solved frames to
// `options.on_pose`; `r->subjects` sized and named to match.
std::vector<std::unique_ptr<FigureStage>> MakeFigureStages(
    const IkSettings& ik, const std::vector<ScenarioSubject>& names,
    const sim::HumanoidModel& model, double fps, const PipelineOptions& options,
    PipelineResult* r) {
  const int subjects = model.num_subjects();
  r->subjects.resize(subjects);
  std::vector<std::unique_ptr<FigureStage>> figures;
  for (int k = 0; k < subjects; ++k) {
    r->subjects[k].name = names.at(k).name;
    std::function<void(int64_t, const ik::IkResult&)> on_pose;
    if (options.on_pose)
      on_pose = [&options, k](int64_t frame, const ik::IkResult& result) {
        options.on_pose(k, frame, result);
      };
    figures.push_back(std::make_unique<FigureStage>(ik, k, model, fps, on_pose, &r->subjects[k]));
  }
  return figures;
}

// The result's first-subject fields: the one subject's; with several, the joints over all of
// them, and every subject that could not be measured named. Joints "over all" of subjects of
// whom one has none are not computed (NaN, metrics.json's null with the reason): the others'
// alone would read as everyone's.
void SummarizeSubjects(PipelineResult* r) {
  const SubjectOutcome& first = r->subjects[0];
  r->subject = first.subject;
  r->subject_attempts = first.subject_attempts;
  r->subject_first_failure = first.subject_first_failure;
  r->subject_measured_frame = first.subject_measured_frame;
  if (r->subjects.size() == 1) {
    r->joints = first.joints;
    r->subject_error = first.subject_error;
    return;
  }
  std::vector<JointMetrics> joints;
  r->subject_error.clear();
  for (const SubjectOutcome& o : r->subjects) {
    joints.push_back(o.joints);
    if (!o.subject)
      r->subject_error += (r->subject_error.empty() ? "" : "; ") + o.name + ": " + o.subject_error;
  }
  r->joints = r->subject_error.empty() ? JointScorer::Combine(joints) : JointMetrics{};
}

}  // namespace

PipelineResult RunPipeline(const Scenario& s, const PipelineOptions& options) {
  if (s.subject != sim::Subject::kHumanoid) {
    throw InputError(s.file +
                     ": the pipeline films a humanoid; this scenario has the calibration tools "
                     "(use mocap calibrate)");
  }
  PipelineResult r;
  const auto model = BuildModel(s);
  const recon::Rig rig = MakeTrueRig(s);
  if (!ChooseTrackerRig(s, rig, options, &r)) return r;
  ScenarioFrames source(s.source, s.observation, s.detection, MakeMotion(s, *model), *model, rig,
                        options.frames, s.file);
  const std::vector<Eigen::Vector3d> tmpl =
      sim::StartPoseMarkerTemplate(s.models_dir, model->markers());
  const int subjects = model->num_subjects();
  const int per_subject = model->markers().size();
  recon::SubjectsTracker tracker(r.tracker_rig, model->markers(), tmpl,
                                 SubjectTrackerOptions(s.tracker, s.subjects, rig.fps));
  SubjectsScorer scorer(rig, subjects, per_subject);
  CentroidScorer centroids;
  std::mt19937_64 rng(s.seed * 7919 + 17);

  std::vector<recon::RigidBodyDefinition> body_definitions;
  for (const ScenarioRigidBody& b : s.rigid_bodies) body_definitions.push_back(b.definition);
  recon::RigidBodyOptions body_options;
  body_options.fps = rig.fps;
  recon::RigidBodyTracker bodies(body_definitions, body_options);
  RigidBodyScorer body_scorer(*model, body_definitions);
  QuantileSketch bodies_ms;

  std::vector<std::unique_ptr<FigureStage>> figures =
      MakeFigureStages(s.ik, s.subjects, *model, rig.fps, options, &r);
  r.cameras = static_cast<int>(rig.cameras.size());
  r.markers = subjects * per_subject;
  r.gl = source.gl();
  const int64_t total = options.max_frames > 0 ? std::min(options.max_frames, source.num_frames())
                                               : source.num_frames();
  QuantileSketch detect_ms, recon_ms;  // bounded memory, however long the session
  FrameDropper dropper(s.stressors, s.seed);
  int64_t filmed = 0;
  FilmedFrame f;
  while (filmed < total) {
    if (options.stop && options.stop->load()) {
      r.interrupted = true;
      break;
    }
    if (!source.Next(&f)) break;
    const sim::GroundTruthFrame& truth = *f.truth;
    ++filmed;
    if (dropper.Drop()) {  // lost on the way: never tracked, not scored
      ++r.dropped_frames;
      if (options.progress) options.progress(filmed, total);
      continue;
    }
    detect_ms.Add(f.detect_ms);
    ApplyDetectionStressors(s.stressors, rig, truth, &rng, &f.detections);
    if (options.on_images && f.images) options.on_images(*f.images, f.detections);
    if (options.on_blobs) options.on_blobs(f.detections, truth.time_s);
    const auto t0 = std::chrono::steady_clock::now();
    const recon::SubjectsFrame tracked = tracker.Track(f.detections);
    const double track_ms = MsSince(t0);
    recon_ms.Add(track_ms);
    centroids.Add(truth, f.detections);
    scorer.Add(truth, f.detections, tracked);
    if (tracked.all.labeled && r.first_labeled_frame < 0) r.first_labeled_frame = r.frames;
    if (options.on_frame) options.on_frame(truth, tracked.all);
    if (!body_definitions.empty()) {
      const auto b0 = std::chrono::steady_clock::now();
      const std::vector<recon::BodyPose> poses =
          recon::TrackBodiesBeside(&bodies, tracker, f.detections, tracked);
      bodies_ms.Add(MsSince(b0));
      body_scorer.Add(truth, poses);
      if (options.on_bodies) options.on_bodies(truth, poses);
    }
    for (int k = 0; k < subjects; ++k)
      figures[k]->Add(truth, tracked.subjects[k], f.detect_ms + track_ms);
    ++r.frames;
    if (options.progress) options.progress(filmed, total);
  }
  r.skipped_frames = source.skipped_frames();
  r.render_fps = source.render_s() > 0 ? filmed * r.cameras / source.render_s() : 0;
  r.detect_ms_median = Median(detect_ms);
  r.recon_ms_median = Median(recon_ms);
  r.rigid_bodies_ms_median = Median(bodies_ms);
  r.rigid_bodies = body_scorer.Metrics();
  r.camera_states = tracker.camera_states();
  r.detection = source.detection(r.cameras);
  r.centroid = centroids.Metrics();
  r.recon = scorer.all.Metrics();
  r.cross_subject_swaps = r.recon.cross_subject_swaps;
  for (int k = 0; k < subjects; ++k) {
    figures[k]->Finish();
    r.subjects[k].recon = subjects == 1 ? r.recon : scorer.each[k].Metrics();
  }
  r.ik_ms_median = figures[0]->ik_ms_median();
  r.pipeline_ms_median = figures[0]->pipeline_ms_median();
  r.pipeline_ms_p99 = figures[0]->pipeline_ms_p99();
  SummarizeSubjects(&r);
  return r;
}

}  // namespace mocap::scenarios
