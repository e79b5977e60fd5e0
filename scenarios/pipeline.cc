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
#include "ik/subject.h"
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

// Subject k's figure, scored: live::LivePipeline measures the subject and solves its frames
// (those labeled while it was measured kept and solved once it is: solve_waiting_frames); this
// holds each waiting frame's truth until its joints come, and scores them. Every frame set's time
// from detection to joints goes into `pipeline_ms` once: when it is solved, or when it is known
// that it will not be.
class FigureStage {
 public:
  // Subject k's (`on_pose`: called with its solved frames; may be empty).
  FigureStage(const live::LivePipeline& pipeline, const IkSettings& ik, int k,
              const sim::HumanoidModel& model,
              std::function<void(int64_t, const ik::IkResult&)> on_pose, SubjectOutcome* r)
      : pipeline_(pipeline),
        ik_(ik),
        k_(k),
        model_(model),
        prefix_(model.subject_parts(k).prefix),
        on_pose_(std::move(on_pose)),
        r_(r) {
    if (pipeline.subject(k)) Start(*pipeline.subject(k));  // from a subject file
  }

  // `front_ms`: the frame set's detection and tracking time; `solved` and `given_up`: the
  // pipeline's for this subject at this frame set.
  void Add(const sim::GroundTruthFrame& truth, const recon::TrackedFrame& tracked, double front_ms,
           const std::vector<live::SolvedFrame>& solved, const std::vector<int64_t>& given_up) {
    ++frames_;
    if (tracked.labeled && r_->first_labeled_frame < 0) r_->first_labeled_frame = frames_ - 1;
    if (!tracked.labeled) {
      pipeline_ms_.Add(front_ms);
      return;
    }
    waiting_.push_back({tracked.frame_id, truth.frame_id, truth.qpos, front_ms});
    if (!scorer_) {
      r_->subject_attempts = pipeline_.measurer(k_).attempts();
      r_->subject_first_failure = pipeline_.measurer(k_).first_failure();
    }
    for (int64_t id : given_up) {
      MOCAP_CHECK(!waiting_.empty() && waiting_.front().tracked_id == id);
      Forget(1);
    }
    if (!solved.empty() && !scorer_) {
      Start(*pipeline_.subject(k_));
      r_->subject_measured_frame = frames_ - 1;
    }
    for (const live::SolvedFrame& f : solved) {
      MOCAP_CHECK(!waiting_.empty() && waiting_.front().tracked_id == f.frame_id);
      Score(waiting_.front(), f);
      waiting_.pop_front();
    }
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
    int64_t tracked_id;  // the pipeline's frame id
    int64_t frame_id;    // the twin's
    std::vector<double> qpos;
    double front_ms;
  };
  void Start(const ik::SubjectCalibration& subject) {
    scorer_.emplace(model_.model(), subject.figure, prefix_);
    r_->subject = subject;
  }
  void Score(const Waiting& w, const live::SolvedFrame& solved) {
    ik_ms_.Add(solved.ik_ms);
    pipeline_ms_.Add(w.front_ms + solved.ik_ms);
    scorer_->Add(w.qpos.data(), solved.figure, solved.frame);
    if (on_pose_) on_pose_(w.frame_id, solved.figure);
  }
  // The oldest `n` waiting frames will not be solved.
  void Forget(size_t n) {
    n = std::min(n, waiting_.size());
    for (size_t i = 0; i < n; ++i) pipeline_ms_.Add(waiting_[i].front_ms);
    waiting_.erase(waiting_.begin(), waiting_.begin() + static_cast<std::ptrdiff_t>(n));
  }

  const live::LivePipeline& pipeline_;
  const IkSettings& ik_;
  int k_;
  const sim::HumanoidModel& model_;
  std::string prefix_;  // the subject's in the model's names
  std::function<void(int64_t, const ik::IkResult&)> on_pose_;
  SubjectOutcome* r_;
  int64_t frames_ = 0;  // frames added
  std::optional<JointScorer> scorer_;
  std::deque<Waiting> waiting_;  // labeled frames whose joints have not come yet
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
           const recon::TrackedFrame& every_subject,
           const std::vector<recon::TrackedFrame>& subjects) {
    all.Add(truth, detections, every_subject);
    for (size_t k = 0; k < each.size(); ++k) {
      recon::TrackedFrame own = subjects[k];
      own.unlabeled = every_subject.unlabeled;
      each[k].Add(truth, detections, own);
    }
  }
  ReconstructionScorer all;
  std::vector<ReconstructionScorer> each;
};

// The live pipeline's options from the scenario's: its tracker, figure and subject measurement,
// each subject's start mark where several share the volume, the rigid bodies; every labeled
// frame solved (the twin's run is scored offline).
live::LivePipelineOptions LiveOptions(const Scenario& s, const MarkerSet& markers,
                                      std::vector<recon::RigidBodyDefinition> bodies) {
  live::LivePipelineOptions o;
  o.tracker = s.tracker;
  o.ik = s.ik.options;
  o.tpose_s = s.ik.tpose_s;
  o.range_of_motion_s = s.ik.range_of_motion_s;
  // A subject file is the first subject's.
  if (!s.ik.subject_file.empty()) o.subject = ik::LoadSubject(s.ik.subject_file, markers);
  if (s.subjects.size() > 1) {
    for (const ScenarioSubject& subject : s.subjects)
      o.subjects.push_back({subject.name, subject.mark});
  }
  o.rigid_bodies = std::move(bodies);
  o.solve_waiting_frames = true;
  return o;
}

// One figure stage per subject of the model, each handing its solved frames to
// `options.on_pose`; `r->subjects` sized and named to match.
std::vector<std::unique_ptr<FigureStage>> MakeFigureStages(
    const live::LivePipeline& pipeline, const IkSettings& ik,
    const std::vector<ScenarioSubject>& names, const sim::HumanoidModel& model,
    const PipelineOptions& options, PipelineResult* r) {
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
    figures.push_back(
        std::make_unique<FigureStage>(pipeline, ik, k, model, on_pose, &r->subjects[k]));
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
  std::vector<recon::RigidBodyDefinition> body_definitions;
  for (const ScenarioRigidBody& b : s.rigid_bodies) body_definitions.push_back(b.definition);
  live::LivePipeline pipeline(r.tracker_rig, model->markers(), tmpl,
                              LiveOptions(s, model->markers(), body_definitions));
  MOCAP_CHECK(pipeline.num_subjects() == subjects);
  SubjectsScorer scorer(rig, subjects, per_subject);
  CentroidScorer centroids;
  std::mt19937_64 rng(s.seed * 7919 + 17);
  RigidBodyScorer body_scorer(*model, body_definitions);
  QuantileSketch bodies_ms;

  std::vector<std::unique_ptr<FigureStage>> figures =
      MakeFigureStages(pipeline, s.ik, s.subjects, *model, options, &r);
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
    const live::LiveResult out = pipeline.Process(f.detections);
    recon_ms.Add(out.recon_ms);
    centroids.Add(truth, f.detections);
    scorer.Add(truth, f.detections, out.tracked, out.subjects);
    if (out.tracked.labeled && r.first_labeled_frame < 0) r.first_labeled_frame = r.frames;
    if (options.on_frame) options.on_frame(truth, out.tracked);
    if (!body_definitions.empty()) {
      bodies_ms.Add(out.bodies_ms);
      body_scorer.Add(truth, out.bodies);
      if (options.on_bodies) options.on_bodies(truth, out.bodies);
    }
    for (int k = 0; k < subjects; ++k) {
      figures[k]->Add(truth, out.subjects[k], f.detect_ms + out.recon_ms, out.solved[k],
                      out.given_up[k]);
    }
    ++r.frames;
    if (options.progress) options.progress(filmed, total);
  }
  r.skipped_frames = source.skipped_frames();
  r.render_fps = source.render_s() > 0 ? filmed * r.cameras / source.render_s() : 0;
  r.detect_ms_median = Median(detect_ms);
  r.recon_ms_median = Median(recon_ms);
  r.rigid_bodies_ms_median = Median(bodies_ms);
  r.rigid_bodies = body_scorer.Metrics();
  r.camera_states = pipeline.camera_states();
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
