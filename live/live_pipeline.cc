#include "live/live_pipeline.h"

#include <algorithm>
#include <chrono>

#include "core/error.h"

namespace mocap::live {
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Each subject's tracker options: the live rig's, at its rate; several subjects each at its mark.
std::vector<recon::TrackerOptions> SubjectTrackers(const LivePipelineOptions& options, double fps) {
  recon::TrackerOptions o = options.tracker;
  o.fps = fps;
  if (options.subjects.empty()) return {o};
  std::vector<recon::TrackerOptions> out;
  o.start_mark_m.reset();  // each subject's own mark, or none
  for (const io::SubjectMark& subject : options.subjects) {
    out.push_back(o);
    if (subject.start_xy_m) out.back().start_mark_m = *subject.start_xy_m;
  }
  return out;
}

}  // namespace

ik::MarkerFrame ToMarkerFrame(const recon::TrackedFrame& tracked, const ik::IkOptions& options) {
  ik::MarkerFrame f;
  for (const recon::TrackedMarker& m : tracked.markers) {
    f.position.push_back(m.position);
    f.weight.push_back(ik::MarkerWeight(m.state == recon::MarkerState::kMeasured,
                                        m.state == recon::MarkerState::kFilled, options));
  }
  return f;
}

io::MarkerRecordingFrame ToRecordingFrame(const recon::TrackedFrame& tracked) {
  io::MarkerRecordingFrame frame;
  for (const recon::TrackedMarker& tm : tracked.markers) {
    io::MarkerSample s;
    s.state = tm.state == recon::MarkerState::kMeasured ? io::MarkerSampleState::kMeasured
              : tm.state == recon::MarkerState::kFilled ? io::MarkerSampleState::kFilled
                                                        : io::MarkerSampleState::kMissing;
    s.position_m = tm.position;
    s.residual_mm = tm.residual_mm;
    s.cameras = tm.cameras;
    std::sort(s.cameras.begin(), s.cameras.end());
    s.cameras.erase(std::unique(s.cameras.begin(), s.cameras.end()), s.cameras.end());
    s.camera_count = static_cast<int>(s.cameras.size());
    frame.markers.push_back(std::move(s));
  }
  return frame;
}

LivePipeline::LivePipeline(const recon::Rig& calibrated, const MarkerSet& markers,
                           std::vector<Eigen::Vector3d> start_pose,
                           const LivePipelineOptions& options)
    : options_(options),
      reference_(ik::Figure::Reference(markers)),
      tracker_(calibrated, markers, start_pose, SubjectTrackers(options, calibrated.fps)) {
  for (int k = 0; k < tracker_.num_subjects(); ++k) {
    figures_.push_back(
        {ik::SubjectMeasurer(reference_, static_cast<size_t>(options.tpose_s * calibrated.fps),
                             static_cast<size_t>(options.range_of_motion_s * calibrated.fps)),
         std::nullopt, std::nullopt, ""});
  }
  if (options.subject) {
    figures_[0].subject = options.subject;
    figures_[0].solver.emplace(options.subject->figure, options.ik);
  }
  if (!options.rigid_bodies.empty()) {
    recon::RigidBodyOptions o = options.rigid_body;
    o.fps = calibrated.fps;
    bodies_.emplace(options.rigid_bodies, o);
  }
}

SolvedFrame LivePipeline::SolveOne(SubjectFigure* s, int64_t frame_id,
                                   ik::MarkerFrame frame) const {
  const auto t0 = std::chrono::steady_clock::now();
  SolvedFrame solved{frame_id, s->solver->Solve(frame), 0, {}};
  solved.ik_ms = MsSince(t0);
  solved.frame = std::move(frame);
  return solved;
}

void LivePipeline::Solve(int k, const recon::TrackedFrame& tracked,
                         std::vector<SolvedFrame>* solved, std::vector<int64_t>* given_up) {
  if (!tracked.labeled) return;
  SubjectFigure& s = figures_[k];
  ik::MarkerFrame frame = ToMarkerFrame(tracked, options_.ik);
  if (s.solver) {
    solved->push_back(SolveOne(&s, tracked.frame_id, std::move(frame)));
    return;
  }
  const ik::SubjectMeasurer::Outcome outcome = s.measurer.Add(frame);
  s.error = s.measurer.last_failure();
  if (options_.solve_waiting_frames) s.waiting.emplace_back(tracked.frame_id, std::move(frame));
  if (outcome == ik::SubjectMeasurer::Outcome::kFailed) {
    const size_t n = std::min(s.measurer.forgotten(), s.waiting.size());
    for (size_t i = 0; i < n; ++i) given_up->push_back(s.waiting[i].first);
    s.waiting.erase(s.waiting.begin(), s.waiting.begin() + static_cast<std::ptrdiff_t>(n));
  }
  if (outcome != ik::SubjectMeasurer::Outcome::kMeasured) return;
  s.subject = s.measurer.subject();
  s.solver.emplace(s.subject->figure, options_.ik);
  if (!options_.solve_waiting_frames) {
    solved->push_back(SolveOne(&s, tracked.frame_id, std::move(frame)));
    return;
  }
  for (auto& [id, waiting] : s.waiting) solved->push_back(SolveOne(&s, id, std::move(waiting)));
  s.waiting.clear();
}

LiveResult LivePipeline::Process(const recon::ObservationFrame& blobs) {
  LiveResult r;
  auto t0 = std::chrono::steady_clock::now();
  recon::SubjectsFrame tracked = tracker_.Track(blobs);
  r.tracked = tracked.all;
  r.recon_ms = MsSince(t0);
  if (bodies_) {
    t0 = std::chrono::steady_clock::now();
    r.bodies = recon::TrackBodiesBeside(&*bodies_, tracker_, blobs, tracked);
    r.bodies_ms = MsSince(t0);
  }
  t0 = std::chrono::steady_clock::now();
  r.solved.resize(num_subjects());
  r.given_up.resize(num_subjects());
  for (int k = 0; k < num_subjects(); ++k) {
    Solve(k, tracked.subjects[k], &r.solved[k], &r.given_up[k]);
    // What is solved at a frame set ends with its own frame's joints.
    r.figures.push_back(r.solved[k].empty()
                            ? std::nullopt
                            : std::optional<ik::IkResult>(r.solved[k].back().figure));
  }
  r.figure = r.figures[0];
  if (std::any_of(r.figures.begin(), r.figures.end(), [](const auto& f) { return f.has_value(); }))
    r.ik_ms = MsSince(t0);
  r.subjects = std::move(tracked.subjects);
  return r;
}

}  // namespace mocap::live
