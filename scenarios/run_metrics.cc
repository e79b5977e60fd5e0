#include "scenarios/run_metrics.h"

#include <algorithm>

#include "core/error.h"
#include "recon/calibration.h"

namespace mocap::scenarios {

namespace {

// The calibration block's error fields: the worst camera's, each figure on its own.
void PutWorstErrors(const std::vector<recon::CameraError>& errors, nlohmann::json* block) {
  double centre = 0, rotation = 0, focal = 0;
  for (const recon::CameraError& e : errors) {
    centre = std::max(centre, e.center_error_mm);
    rotation = std::max(rotation, e.rotation_error_deg);
    focal = std::max(focal, e.focal_error_pct);
  }
  (*block)["center_error_mm_max"] = centre;
  (*block)["rotation_error_deg_max"] = rotation;
  (*block)["focal_error_pct_max"] = focal;
}

}  // namespace

nlohmann::json RunMetrics(const Scenario& s, const PipelineResult& r) {
  const scenarios::ReconstructionMetrics& rm = r.recon;
  nlohmann::json j;
  j["scenario"] = s.name;
  j["fps"] = s.rig.fps;
  j["frames"] = r.frames;
  j["cameras"] = r.cameras;
  j["markers"] = r.markers;
  j["interrupted"] = r.interrupted;
  j["calibration"] = {{"source", r.calibration_source}};
  if (r.calibration_source == "file") j["calibration"]["file"] = s.calibration.file;
  if (r.calibration) {
    const RigCalibration& c = *r.calibration;
    j["calibration"]["frames"] = c.frames;
    j["calibration"]["wand_frames_used"] = c.result.wand_frames_used;
    j["calibration"]["reproj_rms_px"] = c.result.reprojection_rms_px;
    j["calibration"]["wand_length_mm"] = c.result.wand_length_mean_mm;
    j["calibration"]["wand_length_std_mm"] = c.result.wand_length_std_mm;
    PutWorstErrors(c.errors, &j["calibration"]);
  }
  if (s.stressors.calibration_error.any()) {
    // The error fields describe the calibration the tracker used: the stressed one.
    j["calibration"]["stressed"] = true;
    PutWorstErrors(recon::CompareWithTruth(r.tracker_rig, MakeTrueRig(s)), &j["calibration"]);
  }
  if (s.stressors.dropped_frames > 0) j["capture"]["dropped_frames"] = r.dropped_frames;
  // Cameras the tracker found out of calibration (bumped) and re-aimed from the others.
  int flagged = 0, reaimed = 0;
  for (size_t c = 0; c < r.camera_states.size(); ++c) {
    const recon::CameraWatchState& w = r.camera_states[c];
    flagged += w.times_flagged > 0;
    reaimed += w.times_reaimed > 0;
    if (w.times_flagged == 0) continue;
    j["camera_watch"]["cameras"].push_back(
        {{"camera", r.tracker_rig.cameras[c].name}, {"state", recon::CameraCalibrationName(w.state)},
         {"flagged_frame", w.flagged_frame}, {"reaimed_frame", w.reaimed_frame}, {"times_flagged", w.times_flagged},
         {"reaim_rms_px", w.reaim_rms_px}, {"reaim_pairs", w.reaim_pairs}});
  }
  if (!r.camera_states.empty()) {
    j["camera_watch"]["flagged"] = flagged;
    j["camera_watch"]["reaimed"] = reaimed;
  }
  j["marker3d"] = {{"rmse_mm", rm.rmse_mm}, {"p99_mm", rm.p99_mm}, {"recall", rm.recall},
                   {"ghosts_per_frame", rm.ghosts_per_frame}, {"oracle_rmse_mm", rm.oracle_rmse_mm}};
  j["labeling"] = {{"accuracy", rm.accuracy}, {"macro_f1", rm.macro_f1}, {"swaps", rm.swaps},
                   {"first_labeled_frame", r.first_labeled_frame}};
  j["gaps"] = {{"frames_filled", rm.frames_filled}, {"filled_rmse_mm", rm.filled_rmse_mm},
               {"filled_rmse_upto_50ms_mm", rm.filled_rmse_short_mm}, {"filled_rmse_upto_500ms_mm", rm.filled_rmse_medium_mm},
               {"missing", rm.missing}};
  const scenarios::JointMetrics& jm = r.joints;
  j["joints"] = {{"rmse_deg_mean", jm.rmse_deg_mean}, {"rmse_deg_max", jm.rmse_deg_max},
                 {"root_position_rmse_mm", jm.root_position_rmse_mm}, {"worst_joint", jm.worst_joint},
                 {"frames", jm.frames}, {"marker_residual_rms_mm", jm.marker_rms_mm},
                 {"marker_residual_max_mm", jm.marker_max_mm}, {"held_joint_frames", jm.held_joints},
                 {"solver", !s.ik.options.refine                  ? "closed_form"
                            : s.ik.options.refine_only_when_needed ? "closed_form+refinement_when_needed"
                                                                    : "closed_form+refinement"}};
  for (const auto& [name, deg] : jm.per_joint_deg) j["joints"]["per_joint_deg"][name] = deg;
  for (const auto& [name, v] : jm.per_dof) j["joints"]["per_dof"][name] = v;
  if (r.subject) {
    j["subject"] = {{"scale", r.subject->scale}, {"tpose_frames", r.subject->tpose_frames},
                    {"tpose_fit_rms_mm", r.subject->tpose_fit_rms_m * 1000}};
  }
  j["timing"] = {{"detect_ms_median", r.detect_ms_median}, {"recon_ms_median", r.recon_ms_median},
                 {"ik_ms_median", r.ik_ms_median}, {"render_fps", r.render_fps}};
  j["render"] = {{"gl", r.gl}, {"camera_frames", r.frames * r.cameras}};
  return j;
}

// Threshold keys are "block.field_min" / "block.field_max" (e.g. "timing.render_fps_min").
std::vector<std::string> FailedThresholds(const Scenario& s, const nlohmann::json& metrics) {
  std::vector<std::string> failed;
  for (const auto& [key, limit] : s.thresholds) {
    const bool is_min = key.size() > 4 && key.substr(key.size() - 4) == "_min";
    const bool is_max = key.size() > 4 && key.substr(key.size() - 4) == "_max";
    const std::string path = "/" + key.substr(0, key.size() - (is_min || is_max ? 4 : 0));
    const size_t dot = path.find('.');
    if (!(is_min || is_max) || dot == std::string::npos) {
      throw InputError(s.file + ": thresholds." + key + ": expected block.field_min or block.field_max");
    }
    const nlohmann::json::json_pointer ptr(std::string(path).replace(dot, 1, "/"));
    if (!metrics.contains(ptr) || !metrics[ptr].is_number()) {
      throw InputError(s.file + ": thresholds." + key + ": no such metric in metrics.json");
    }
    const double v = metrics[ptr].get<double>();
    if ((is_min && v < limit) || (is_max && v > limit)) {
      failed.push_back(key + ": " + std::to_string(v) + (is_min ? " < " : " > ") + std::to_string(limit));
    }
  }
  return failed;
}

}  // namespace mocap::scenarios
