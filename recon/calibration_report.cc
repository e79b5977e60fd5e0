#include "recon/calibration_report.h"

#include <algorithm>

namespace mocap::recon {

nlohmann::json CalibrationReportJson(const CalibrationReportContext& context,
                                     const CalibrationInput& input, const CalibrationResult& r,
                                     const std::vector<CameraError>& errors) {
  const double detector_rms_px = context.detector_rms_px;
  const nlohmann::json& detection = context.detection;
  nlohmann::json j;
  j["input"] = context.input;
  j["initialization"] = r.initialization;
  j["frames"] = input.frames.size();
  j["wand_frames_found"] = r.wand_frames_found;
  j["wand_frames_used"] = r.wand_frames_used;
  j["reprojection_rms_px"] = r.reprojection_rms_px;
  if (detector_rms_px >= 0) j["detector_rms_px"] = detector_rms_px;
  j["wand_length_mm"] = {{"nominal", 1000 * input.tools.wand_length_m()},
                         {"mean", r.wand_length_mean_mm},
                         {"std", r.wand_length_std_mm},
                         {"frames", r.wand_length_frames}};
  j["world_frame"] = r.world_frame;
  // No L-frame fitted (the world is a camera's frame): no residual, not a zero one.
  const bool fitted = r.world_frame == "lframe";
  j["lframe"] = {{"frames", r.lframe_frames},
                 {"residual_mm", fitted ? nlohmann::json(r.lframe_residual_mm) : nlohmann::json()},
                 {"angle_error_deg", r.lframe_angle_error_deg},
                 {"relabeled", r.lframe_relabeled},
                 {"left_out", r.lframe_left_out}};
  if (!r.world_problem.empty()) j["lframe"]["problem"] = r.world_problem;
  if (!detection.empty()) j["detection"] = detection;
  j["solver"] = {{"iterations", r.iterations}, {"seconds", r.solve_s}};
  nlohmann::json worst = {{"center_error_mm_max", 0.0},
                          {"rotation_error_deg_max", 0.0},
                          {"focal_error_pct_max", 0.0},
                          {"distortion_error_pct_max", 0.0}};
  for (const CameraCalibrationReport& c : r.cameras) {
    nlohmann::json cj = {{"name", c.name},
                         {"calibrated", c.calibrated},
                         {"wand_frames", c.wand_frames},
                         {"observations_used", c.observations_used},
                         {"reprojection_rms_px", c.reprojection_rms_px},
                         {"world_residual_mm", c.world_residual_mm},
                         {"saw_lframe", c.saw_lframe}};
    if (c.lframe_reprojection_px >= 0) cj["lframe_reprojection_px"] = c.lframe_reprojection_px;
    if (!c.calibrated) cj["problem"] = c.problem;
    for (const CameraError& e : errors) {
      if (e.name != c.name) continue;
      cj["truth"] = {{"center_error_mm", e.center_error_mm},
                     {"rotation_error_deg", e.rotation_error_deg},
                     {"focal_error_pct", e.focal_error_pct},
                     {"principal_error_px", e.principal_error_px},
                     {"distortion_error_pct", e.distortion_error_pct}};
      worst["center_error_mm_max"] =
          std::max(worst["center_error_mm_max"].get<double>(), e.center_error_mm);
      worst["rotation_error_deg_max"] =
          std::max(worst["rotation_error_deg_max"].get<double>(), e.rotation_error_deg);
      worst["focal_error_pct_max"] =
          std::max(worst["focal_error_pct_max"].get<double>(), e.focal_error_pct);
      worst["distortion_error_pct_max"] =
          std::max(worst["distortion_error_pct_max"].get<double>(), e.distortion_error_pct);
    }
    j["cameras"].push_back(cj);
  }
  if (context.truth_known) j["truth"] = worst;
  return j;
}

}  // namespace mocap::recon
