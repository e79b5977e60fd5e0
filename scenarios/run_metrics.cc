#include "scenarios/run_metrics.h"

#include <algorithm>
#include <cmath>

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

// The calibrated rig's place in the world apart from its shape (recon::CompareWorldPlacement):
// where a calibration misses, whether the wand's shape or the L-frame's placing is the cause.
nlohmann::json WorldPlacementJson(const recon::Rig& calibrated, const recon::Rig& truth) {
  const std::optional<recon::WorldPlacementError> p =
      recon::CompareWorldPlacement(calibrated, truth);
  if (!p) return {{"reason", "fewer than 3 cameras calibrated: the rig's place has no turn"}};
  return {{"rotation_deg", p->rotation_deg},
          {"translation_mm", p->translation_mm},
          {"scale_error_pct", p->scale_error_pct},
          {"shape_error_mm_max", p->shape_error_mm_max}};
}

// A figure, or null where it is over nothing (NaN).
nlohmann::json Figure(double v) {
  return std::isnan(v) ? nlohmann::json(nullptr) : nlohmann::json(v);
}

// Why nothing was reconstructed, when the images gave nothing to reconstruct.
std::string NothingFoundCause(const Scenario& s, const PipelineResult& r) {
  if (r.frames == 0) return ": no frame set was tracked";
  if (r.centroid.points > 0) return "";
  return ": the detector found no blob in " + std::to_string(r.frames) + " frame sets of " +
         std::to_string(r.cameras) + " cameras" +
         (s.stressors.blackouts.empty() ? " (markers too dim for its thresholds, or none in view)"
                                        : " (the scenario's blackouts)");
}

void PutCentroid(const Scenario& s, const PipelineResult& r, nlohmann::json* block) {
  const CentroidMetrics& c = r.centroid;
  *block = {{"rmse_px", Figure(c.rmse_px)},
            {"bias_px", Figure(c.bias_px)},
            {"sigma_px", Figure(c.sigma_px)},
            {"recall", Figure(c.recall)},
            {"rmse_px_partly_hidden", Figure(c.rmse_px_partly_hidden)},
            {"views", c.views},
            {"matched", c.matched},
            {"whole", c.whole},
            {"points", c.points},
            {"path", s.observation.path == ObservationPath::kAnalytic ? "analytic" : "rendered"}};
  if (c.views == 0) {
    (*block)["reason"] = "no marker was in sight of any camera";
  } else if (c.matched == 0) {
    (*block)["reason"] = "no image point within 2 px of a marker's true image in " +
                         std::to_string(c.views) + " views in sight" + NothingFoundCause(s, r);
  } else if (c.whole == 0) {
    (*block)["reason"] = "no marker was wholly in sight of a camera and found";
  }
}

void PutMarker3d(const Scenario& s, const PipelineResult& r, nlohmann::json* block) {
  const ReconstructionMetrics& rm = r.recon;
  // The bound's noise: what the centroids were measured to carry, per axis.
  const double crlb_mm = 1000 * std::sqrt(rm.crlb_trace_m2_per_px2) * r.centroid.sigma_px;
  *block = {{"rmse_mm", Figure(rm.rmse_mm)},
            {"p99_mm", Figure(rm.p99_mm)},
            {"recall", Figure(rm.recall)},
            {"ghosts_per_frame", Figure(rm.ghosts_per_frame)},
            {"oracle_rmse_mm", Figure(rm.oracle_rmse_mm)},
            {"crlb_rmse_mm", Figure(crlb_mm)},
            {"scored", rm.scored},
            {"eligible", rm.eligible}};
  if (rm.eligible == 0) {
    (*block)["reason"] = "no marker was seen by 2 or more cameras";
  } else if (rm.scored == 0) {
    (*block)["reason"] =
        "no marker was reconstructed and labeled right in " + std::to_string(rm.eligible) +
        " (frame, marker) pairs seen by 2 or more cameras" + NothingFoundCause(s, r);
  }
}

}  // namespace

std::vector<std::string> UncomputedBlocks(const nlohmann::json& metrics) {
  std::vector<std::string> out;
  for (const char* block : {"calibration", "centroid", "marker3d", "labeling", "joints"}) {
    if (metrics.contains(block) && metrics[block].contains("reason")) {
      out.push_back(std::string(block) + ": " + metrics[block]["reason"].get<std::string>());
    }
  }
  if (metrics.contains("subjects")) {
    for (const auto& [name, subject] : metrics["subjects"].items())
      for (const char* block : {"labeling", "joints"})
        if (subject[block].contains("reason"))
          out.push_back("subjects." + name + "." + block + ": " +
                        subject[block]["reason"].get<std::string>());
  }
  if (metrics.contains("rigid_bodies")) {
    for (const auto& [name, body] : metrics["rigid_bodies"].items())
      if (body.contains("reason"))
        out.push_back("rigid_bodies." + name + ": " + body["reason"].get<std::string>());
  }
  return out;
}

// rigid_bodies: per body its pose errors, tracked share and swaps; a body never placed, or
// never in sight, names why.
void PutRigidBodies(const PipelineResult& r, nlohmann::json* j) {
  for (const RigidBodyMetrics& m : r.rigid_bodies) {
    nlohmann::json b = {{"position_rmse_mm", Figure(m.position_rmse_mm)},
                        {"position_max_mm", Figure(m.position_max_mm)},
                        {"rotation_rmse_deg", Figure(m.rotation_rmse_deg)},
                        {"tracked_share", Figure(m.tracked_share)},
                        {"swaps", m.swaps},
                        {"wrong_frames", m.wrong_frames},
                        {"frames_in_sight", m.frames_in_sight},
                        {"frames_placed", m.frames_placed},
                        {"frames_predicted", m.frames_predicted},
                        {"frames_ambiguous", m.frames_ambiguous},
                        {"residual_rms_mm", Figure(m.residual_rms_mm)}};
    if (!m.first_refusal.empty()) b["first_refusal"] = m.first_refusal;
    if (m.frames_placed == 0) {
      b["reason"] =
          "never placed" + (m.first_refusal.empty() ? std::string() : ": " + m.first_refusal);
    } else if (m.frames_in_sight == 0) {
      b["reason"] = "never in sight: no frame showed three of its markers to two cameras";
    }
    (*j)["rigid_bodies"][m.name] = b;
  }
}

// labeling: accuracy, F1 and swaps of one subject's markers or all of them.
nlohmann::json LabelingJson(const Scenario& s, const PipelineResult& r,
                            const ReconstructionMetrics& rm, int64_t first_labeled_frame) {
  nlohmann::json j = {{"accuracy", Figure(rm.accuracy)},
                      {"macro_f1", Figure(rm.macro_f1)},
                      {"swaps", rm.swaps},
                      {"first_labeled_frame", first_labeled_frame},
                      {"points", rm.points}};
  if (rm.points == 0) j["reason"] = "no reconstructed point to label" + NothingFoundCause(s, r);
  return j;
}

nlohmann::json GapsJson(const ReconstructionMetrics& rm) {
  nlohmann::json j = {{"frames_filled", rm.frames_filled},
                      {"filled_rmse_mm", Figure(rm.filled_rmse_mm)},
                      {"filled_rmse_upto_50ms_mm", Figure(rm.filled_rmse_short_mm)},
                      {"filled_rmse_upto_500ms_mm", Figure(rm.filled_rmse_medium_mm)},
                      {"missing", rm.missing}};
  if (rm.frames_filled == 0) j["note"] = "no frame was filled: the fill errors are over nothing";
  return j;
}

// joints: the figure's errors, null with the cause where the subject was never measured.
nlohmann::json JointsJson(const Scenario& s, const JointMetrics& jm, bool measured,
                          const std::string& subject_error) {
  nlohmann::json j = {
      {"rmse_deg_mean", Figure(jm.rmse_deg_mean)},
      {"rmse_deg_max", Figure(jm.rmse_deg_max)},
      {"root_position_rmse_mm", Figure(jm.root_position_rmse_mm)},
      {"worst_joint", jm.worst_joint},
      {"frames", jm.frames},
      {"marker_residual_rms_mm", Figure(jm.marker_rms_mm)},
      {"marker_residual_max_mm", Figure(jm.marker_max_mm)},
      {"held_joint_frames", jm.held_joints},
      {"solver", !s.ik.options.refine                   ? "closed_form"
                 : s.ik.options.refine_only_when_needed ? "closed_form+refinement_when_needed"
                                                        : "closed_form+refinement"}};
  for (const auto& [name, deg] : jm.per_joint_deg) j["per_joint_deg"][name] = deg;
  for (const auto& [name, v] : jm.per_dof) j["per_dof"][name] = v;
  if (!measured) {
    j["reason"] = "the subject could not be measured: " + subject_error;
  } else if (jm.frames == 0) {
    j["reason"] = "no frame was solved after the subject was measured";
  }
  return j;
}

nlohmann::json SubjectJson(const std::optional<ik::SubjectCalibration>& subject, int attempts,
                           int64_t measured_at, const std::string& first_failure) {
  nlohmann::json j = {{"measured", subject.has_value()}, {"attempts", attempts}};
  if (subject) {
    j.update({{"scale", subject->scale},
              {"tpose_frames", subject->tpose_frames},
              {"tpose_fit_rms_mm", subject->tpose_fit_rms_m * 1000},
              {"measured_at_frame", measured_at},
              {"placed_from_reference", subject->placed_from_reference}});
  }
  if (!first_failure.empty()) j["first_failure"] = first_failure;
  return j;
}

namespace {

// The calibration the tracker used: where it came from, how well it fits, and why its world
// cannot be trusted where it cannot.
nlohmann::json CalibrationJson(const Scenario& s, const PipelineResult& r) {
  nlohmann::json j = {{"source", r.calibration_source}};
  if (r.calibration_source == "file") j["file"] = s.calibration.file;
  if (r.calibration) {
    const RigCalibration& c = *r.calibration;
    j["frames"] = c.frames;
    j["wand_frames_used"] = c.result.wand_frames_used;
    j["reproj_rms_px"] = c.result.reprojection_rms_px;
    j["wand_length_mm"] = c.result.wand_length_mean_mm;
    j["wand_length_std_mm"] = c.result.wand_length_std_mm;
    PutWorstErrors(c.errors, &j);
    j["world_placement"] = WorldPlacementJson(c.rig, MakeTrueRig(s));
    j["lframe_residual_mm"] = c.result.world_frame == "lframe"
                                  ? nlohmann::json(c.result.lframe_residual_mm)
                                  : nlohmann::json();
    if (!c.result.lframe_relabeled.empty()) j["lframe_relabeled"] = c.result.lframe_relabeled;
    if (!c.result.lframe_left_out.empty()) j["lframe_left_out"] = c.result.lframe_left_out;
    if (!c.result.world_problem.empty()) {
      j["reason"] = "the wand session's world cannot be trusted: " + c.result.world_problem;
    } else if (c.result.world_frame != "lframe") {
      // Without the L-frame the world is a camera's frame: nothing says where the floor is.
      j["reason"] =
          "no L-frame was fitted in the wand session (seen by fewer than two cameras): the world "
          "is " +
          c.result.world_frame + "'s frame, not the floor's";
    }
  }
  if (s.stressors.calibration_error.any()) {
    // The error fields describe the calibration the tracker used: the stressed one.
    j["stressed"] = true;
    PutWorstErrors(recon::CompareWithTruth(r.tracker_rig, MakeTrueRig(s)), &j);
  }
  return j;
}

// Cameras the tracker found out of calibration (bumped) and re-aimed from the others.
void PutCameraWatch(const PipelineResult& r, nlohmann::json* j) {
  int flagged = 0, reaimed = 0;
  for (size_t c = 0; c < r.camera_states.size(); ++c) {
    const recon::CameraWatchState& w = r.camera_states[c];
    flagged += w.times_flagged > 0;
    reaimed += w.times_reaimed > 0;
    if (w.times_flagged == 0) continue;
    (*j)["camera_watch"]["cameras"].push_back({{"camera", r.tracker_rig.cameras[c].name},
                                               {"state", recon::CameraCalibrationName(w.state)},
                                               {"flagged_frame", w.flagged_frame},
                                               {"reaimed_frame", w.reaimed_frame},
                                               {"times_flagged", w.times_flagged},
                                               {"reaim_rms_px", w.reaim_rms_px},
                                               {"reaim_pairs", w.reaim_pairs}});
  }
  if (!r.camera_states.empty()) {
    (*j)["camera_watch"]["flagged"] = flagged;
    (*j)["camera_watch"]["reaimed"] = reaimed;
  }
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
  j["calibration"] = CalibrationJson(s, r);
  if (s.stressors.dropped_frames > 0) j["capture"]["dropped_frames"] = r.dropped_frames;
  PutCameraWatch(r, &j);
  j["detection"] = capture::DetectionJson(r.detection, r.tracker_rig);
  j["detection"]["thresholds"] = s.observation.path == ObservationPath::kAnalytic ? "sensor model"
                                 : s.detection.adaptive ? "estimated per camera"
                                                        : "fixed";
  PutCentroid(s, r, &j["centroid"]);
  PutMarker3d(s, r, &j["marker3d"]);
  j["labeling"] = LabelingJson(s, r, rm, r.first_labeled_frame);
  if (r.subjects.size() > 1) j["labeling"]["cross_subject_swaps"] = r.cross_subject_swaps;
  j["gaps"] = GapsJson(rm);
  j["joints"] = JointsJson(s, r.joints, r.subject.has_value(), r.subject_error);
  if (r.subjects.size() > 1 && !r.subject_error.empty()) {
    j["joints"]["reason"] = "not every subject could be measured: " + r.subject_error;
  }
  PutRigidBodies(r, &j);
  j["subject"] =
      SubjectJson(r.subject, r.subject_attempts, r.subject_measured_frame, r.subject_first_failure);
  if (r.subjects.size() > 1) {
    for (const SubjectOutcome& o : r.subjects) {
      nlohmann::json& b = j["subjects"][o.name];
      b["labeling"] = LabelingJson(s, r, o.recon, o.first_labeled_frame);
      b["labeling"]["recall"] = Figure(o.recon.recall);
      b["gaps"] = GapsJson(o.recon);
      b["joints"] = JointsJson(s, o.joints, o.subject.has_value(), o.subject_error);
      b["subject"] = SubjectJson(o.subject, o.subject_attempts, o.subject_measured_frame,
                                 o.subject_first_failure);
    }
  }
  // A stage that never ran (no frame solved, say) has no time: null.
  j["timing"] = {{"detect_ms_median", Figure(r.detect_ms_median)},
                 {"recon_ms_median", Figure(r.recon_ms_median)},
                 {"ik_ms_median", Figure(r.ik_ms_median)},
                 {"pipeline_ms_median", Figure(r.pipeline_ms_median)},
                 {"pipeline_ms_p99", Figure(r.pipeline_ms_p99)},
                 {"render_fps", r.render_fps}};
  if (!r.rigid_bodies.empty())
    j["timing"]["rigid_bodies_ms_median"] = Figure(r.rigid_bodies_ms_median);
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
      throw InputError(s.file + ": thresholds." + key +
                       ": expected block.field_min or block.field_max");
    }
    std::string pointer = path;  // block.field, or block.name.field (rigid_bodies.drone.swaps)
    std::replace(pointer.begin(), pointer.end(), '.', '/');
    const nlohmann::json::json_pointer ptr(pointer);
    if (!metrics.contains(ptr) || !(metrics[ptr].is_number() || metrics[ptr].is_null())) {
      throw InputError(s.file + ": thresholds." + key + ": no such metric in metrics.json");
    }
    if (metrics[ptr].is_null()) {
      const nlohmann::json& block = metrics[ptr.parent_pointer()];
      failed.push_back(key + ": null (" +
                       block.value("reason", block.value("note", std::string("not computed"))) +
                       ")");
      continue;
    }
    const double v = metrics[ptr].get<double>();
    if ((is_min && v < limit) || (is_max && v > limit)) {
      failed.push_back(key + ": " + std::to_string(v) + (is_min ? " < " : " > ") +
                       std::to_string(limit));
    }
  }
  return failed;
}

}  // namespace mocap::scenarios
