#include "live/live_pipeline.h"

#include <algorithm>
#include <chrono>

#include "core/error.h"

namespace mocap::live {
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

recon::TrackerOptions WithFps(recon::TrackerOptions o, double fps) {
  o.fps = fps;
  return o;
}

}  // namespace

ik::MarkerFrame ToMarkerFrame(const recon::TrackedFrame& tracked, const ik::IkOptions& options) {
  ik::MarkerFrame f;
  for (const recon::TrackedMarker& m : tracked.markers) {
    f.position.push_back(m.position);
    f.weight.push_back(ik::MarkerWeight(m.state == recon::MarkerState::kMeasured, m.state == recon::MarkerState::kFilled, options));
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

LivePipeline::LivePipeline(const recon::Rig& calibrated, const MarkerSet& markers, std::vector<Eigen::Vector3d> start_pose,
                           const LivePipelineOptions& options)
    : options_(options),
      reference_(ik::Figure::Reference(markers)),
      tracker_(calibrated, markers, std::move(start_pose), WithFps(options.tracker, calibrated.fps)),
      measurer_(reference_, static_cast<size_t>(options.tpose_s * calibrated.fps),
                static_cast<size_t>(options.range_of_motion_s * calibrated.fps)) {
  if (options.subject) {
    subject_ = options.subject;
    solver_.emplace(subject_->figure, options.ik);
  }
  if (!options.rigid_bodies.empty()) {
    recon::RigidBodyOptions o = options.rigid_body;
    o.fps = calibrated.fps;
    bodies_.emplace(options.rigid_bodies, o);
  }
}

LiveResult LivePipeline::Process(const recon::ObservationFrame& blobs) {
  LiveResult r;
  auto t0 = std::chrono::steady_clock::now();
  r.tracked = tracker_.Track(blobs);
  r.recon_ms = MsSince(t0);
  if (bodies_) {
    t0 = std::chrono::steady_clock::now();
    r.bodies = recon::TrackBesideSubject(&*bodies_, tracker_.rig(), blobs, r.tracked);
    r.bodies_ms = MsSince(t0);
  }
  if (!r.tracked.labeled) return r;
  t0 = std::chrono::steady_clock::now();
  const ik::MarkerFrame frame = ToMarkerFrame(r.tracked, options_.ik);
  if (!solver_) {
    const ik::SubjectMeasurer::Outcome outcome = measurer_.Add(frame);
    subject_error_ = measurer_.last_failure();
    if (outcome != ik::SubjectMeasurer::Outcome::kMeasured) return r;
    subject_ = measurer_.subject();
    solver_.emplace(subject_->figure, options_.ik);
  }
  r.figure = solver_->Solve(frame);
  r.ik_ms = MsSince(t0);
  return r;
}

}  // namespace mocap::live
