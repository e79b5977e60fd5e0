#include "scenarios/calibration_session.h"

#include <cmath>
#include <optional>

#include "capture/analytic_observer.h"
#include "capture/frame_set_detector.h"
#include "capture/sim_source.h"
#include "core/error.h"
#include "core/marker_set.h"

namespace mocap::scenarios {
namespace {

// Squared error of each blob against the true pixel of a whole, unmerged marker image well
// inside the frame that it lies near.
void AddDetectorError(const recon::Rig& rig, const sim::GroundTruthFrame& truth,
                      const recon::ObservationFrame& frame, double* sum, int64_t* count) {
  for (size_t c = 0; c < frame.cameras.size() && c < truth.views.size(); ++c) {
    const recon::Camera& cam = rig.cameras[c].intrinsics;
    for (const recon::ImagePoint& p : frame.cameras[c]) {
      if (p.merged) continue;
      for (const sim::MarkerView& v : truth.views[c]) {
        const bool inside = v.pixel.x() > 4 && v.pixel.y() > 4 && v.pixel.x() < cam.width - 5 &&
                            v.pixel.y() < cam.height - 5;
        if (v.visible_fraction >= 1.0f && !v.merged && inside && (v.pixel - p.pixel).norm() < 2.0) {
          *sum += (v.pixel - p.pixel).squaredNorm();
          ++*count;
        }
      }
    }
  }
}

}  // namespace

FilmedSession FilmAndDetect(const Scenario& s, const sim::HumanoidModel& model,
                            const recon::Rig& rig, int64_t max_frames,
                            const std::atomic<bool>* stop,
                            const std::function<void(int64_t, int64_t)>& progress) {
  FilmedSession out;
  const bool analytic = s.observation.path == ObservationPath::kAnalytic;
  std::optional<capture::SimSource> source;
  std::optional<sim::Twin> twin;
  std::optional<capture::AnalyticObserver> observer;
  if (analytic) {
    twin.emplace(model, MakeMotion(s, model), rig, s.source.twin);
    observer.emplace(model, rig, s.observation.analytic);
  } else {
    source.emplace(model, MakeMotion(s, model), rig, s.source);
  }
  const int64_t frames = analytic ? twin->num_frames() : source->num_frames();
  const int64_t total = max_frames > 0 ? std::min(max_frames, frames) : frames;
  capture::FrameSetDetector detector(static_cast<int>(rig.cameras.size()), s.detection);
  double sum = 0;
  int64_t count = 0;
  while (static_cast<int64_t>(out.frames.size()) < total && !(stop && stop->load())) {
    sim::GroundTruthFrame truth;
    if (analytic) {
      if (!out.frames.empty() && !twin->Advance()) break;
      truth = twin->Truth(true);
      out.frames.push_back(observer->Observe(twin->data(), truth));
    } else {
      std::optional<capture::FrameSet> set = source->Next();
      if (!set) break;
      out.frames.push_back(detector.Detect(*set));
      truth = source->truth();
    }
    AddDetectorError(rig, truth, out.frames.back(), &sum, &count);
    if (progress) progress(static_cast<int64_t>(out.frames.size()), total);
  }
  out.detector_rms_px = count > 0 ? std::sqrt(sum / count) : 0;
  out.detection = detector.cameras();
  return out;
}

Scenario WandSession(const Scenario& s) {
  Scenario w = s;
  w.name = s.name + "_wand";
  w.subject = sim::Subject::kCalibrationTools;
  w.marker_set = s.models_dir + "/calibration_tools.yaml";
  w.subjects = {ScenarioSubject{}};  // the tools alone: no one in the volume
  w.calibration_session.lframe_s = s.calibration.lframe_s;
  w.calibration_session.wand_s = s.calibration.wand_s;
  w.calibration_session.seed = s.seed;
  w.stressors = {};
  w.rigid_bodies.clear();  // the wand session films the tools alone
  w.source.twin.rigid_body_paths.clear();
  w.source.twin.mode = sim::SimMode::kKinematic;  // the tools are played, not servoed
  w.source.ground_truth_views = true;
  return w;
}

RigCalibration CalibrateFromWandSession(const Scenario& s, const std::atomic<bool>* stop,
                                        const std::function<void(int64_t, int64_t)>& progress) {
  const Scenario w = WandSession(s);
  const auto model = BuildModel(w);
  const recon::Rig truth = MakeTrueRig(w);
  FilmedSession filmed = FilmAndDetect(w, *model, truth, 0, stop, progress);
  RigCalibration r;
  r.frames = static_cast<int64_t>(filmed.frames.size());
  r.detector_rms_px = filmed.detector_rms_px;
  if (stop && stop->load()) {
    r.interrupted = true;
    return r;
  }
  recon::CalibrationInput input;
  input.initial = MakeNominalRig(w);
  input.tools = recon::CalibrationTools::FromMarkerSet(MarkerSet::Load(w.marker_set), w.marker_set);
  input.frames = std::move(filmed.frames);
  r.result = recon::CalibrateRig(input);
  r.detection = filmed.detection;
  for (const recon::CameraCalibrationReport& c : r.result.cameras) {
    if (!c.calibrated) {
      throw RuntimeFailure(s.file + ": the wand session could not calibrate " + c.name + ": " +
                           c.problem +
                           " (give calibration: {source: truth} or a calibration file)");
    }
  }
  r.rig = r.result.rig;
  r.errors = recon::CompareWithTruth(r.rig, truth);
  return r;
}

}  // namespace mocap::scenarios
