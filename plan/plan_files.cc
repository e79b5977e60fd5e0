#include "plan/plan_files.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "report/studio_map.h"

namespace mocap::plan {
namespace {

std::string Vec(const Eigen::Vector3d& v) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(3);
  s << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return s.str();
}

nlohmann::json Figure(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json PredictionJson(const Room& room, const Prediction& p) {
  nlohmann::json j = {{"coverage_share", Figure(p.coverage_share)},
                      {"worst_rmse_mm", Figure(p.worst_rmse_mm)},
                      {"max_rmse_mm", Figure(p.max_rmse_mm)},
                      {"mean_rmse_mm", Figure(p.mean_rmse_mm)},
                      {"marker_share", Figure(p.marker_share)},
                      {"volume_points", p.volume_points},
                      {"uncovered_points", p.uncovered},
                      {"min_views", room.min_views},
                      {"markers", p.markers},
                      {"unseen_markers", p.unseen_markers}};
  if (std::isnan(p.mean_rmse_mm)) {
    j["rmse_reason"] = "no marker on the subjects is seen whole by two cameras";
  } else if (!std::isfinite(p.worst_rmse_mm)) {
    j["worst_reason"] =
        "more than 1 % of the markers on the subjects are seen whole by fewer than two cameras";
  }
  return j;
}

nlohmann::json CamerasJson(const Room& room, const std::vector<PlannedCamera>& cameras) {
  nlohmann::json list = nlohmann::json::array();
  for (const PlannedCamera& c : cameras) {
    const Lens& lens = room.lenses[c.lens];
    list.push_back({{"name", c.name},
                    {"lens", lens.name},
                    {"width", lens.width},
                    {"height", lens.height},
                    {"focal_px", lens.focal_px},
                    {"position_m", {c.position.x(), c.position.y(), c.position.z()}},
                    {"look_at_m", {c.look_at.x(), c.look_at.y(), c.look_at.z()}}});
  }
  return list;
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  if (!f) throw RuntimeFailure(path + ": cannot write");
}

report::StudioMap BaseMap(const Room& room, const std::vector<PlannedCamera>& cameras) {
  report::StudioMap m;
  m.floor = room.floor;
  m.room_height_m = room.height_m;
  m.volume_min = room.volume.centre - room.volume.half_size;
  m.volume_max = room.volume.centre + room.volume.half_size;
  for (const sim::Prop& o : room.obstacles) {
    m.obstacles.push_back(
        {o.shape == "cylinder", o.position,
         o.shape == "cylinder" ? Eigen::Vector3d(o.size.x(), o.size.x(), o.size.y()) : o.size});
  }
  for (const PlannedCamera& c : cameras) m.cameras.push_back({c.name, c.position, c.look_at});
  m.cell_m = room.grid_step_m;
  return m;
}

std::string Percent(double share) {
  std::ostringstream s;
  s.precision(4);
  s << 100 * share << "%";
  return s.str();
}

std::string Mm(double v) {
  if (std::isinf(v)) return "none (over 1 % of the markers unseen)";
  if (!std::isfinite(v)) return "none";
  std::ostringstream s;
  s.precision(3);
  s << v << " mm";
  return s.str();
}

void WriteMaps(const Room& room, const StudioPlan& plan, const std::string& dir) {
  const Samples& samples = plan.samples;
  report::StudioMap coverage = BaseMap(room, plan.cameras);
  coverage.title = "Coverage: cameras seeing each point of the volume (" + room.name + ", " +
                   std::to_string(plan.cameras.size()) + " cameras)";
  coverage.scale_label = "cameras";
  coverage.higher_is_better = true;
  coverage.lo = 0;
  coverage.hi = std::max(room.min_views + 1.0, static_cast<double>(plan.cameras.size()));
  coverage.notes = {"plan: " + Percent(plan.predicted.coverage_share) + " of the volume seen by " +
                        std::to_string(room.min_views) +
                        "+ cameras; ring: " + Percent(plan.ring_predicted.coverage_share),
                    "a cell shows the fewest cameras of the points above it (floor plan) or behind "
                    "it (side view)"};
  for (size_t i = 0; i < samples.volume.size(); ++i) {
    coverage.values.push_back(
        {samples.volume[i], static_cast<double>(plan.predicted.volume_views[i])});
  }
  report::WriteStudioMap(dir + "/coverage.png", coverage);

  report::StudioMap accuracy = BaseMap(room, plan.cameras);
  accuracy.title =
      "Predicted 3D error of markers on subjects standing and crouching (" + room.name + ")";
  accuracy.scale_label = "bound (mm)";
  accuracy.lo = 0;
  accuracy.hi =
      std::isfinite(plan.predicted.max_rmse_mm) ? std::max(1e-3, plan.predicted.max_rmse_mm) : 1.0;
  accuracy.notes = {
      "plan: 99th percentile " + Mm(plan.predicted.worst_rmse_mm) + ", RMS " +
          Mm(plan.predicted.mean_rmse_mm) + "; ring: 99th percentile " +
          Mm(plan.ring_predicted.worst_rmse_mm) + ", RMS " + Mm(plan.ring_predicted.mean_rmse_mm),
      std::to_string(plan.predicted.unseen_markers) + " of " +
          std::to_string(plan.predicted.markers) +
          " markers seen whole by fewer than two cameras (grey: every marker of the cell)"};
  // Each subject's markers in the cell it stands in.
  accuracy.cell_m = samples.body_step_m;
  for (size_t i = 0; i < samples.markers.size(); ++i) {
    const MarkerSample& m = samples.markers[i];
    accuracy.values.push_back({Eigen::Vector3d(m.body_xy.x(), m.body_xy.y(), m.position.z()),
                               plan.predicted.marker_rmse_mm[i]});
  }
  report::WriteStudioMap(dir + "/accuracy.png", accuracy);
}

}  // namespace

std::string RigYaml(const Room& room, const std::vector<PlannedCamera>& cameras) {
  std::ostringstream s;
  s << "rig:\n  fps: " << room.fps << "\n  camera_list:\n";
  for (const PlannedCamera& c : cameras) {
    const Lens& lens = room.lenses[c.lens];
    s << "    - {name: " << c.name << ", position_m: " << Vec(c.position)
      << ", look_at_m: " << Vec(c.look_at) << ",\n       width: " << lens.width
      << ", height: " << lens.height << ", focal_px: " << lens.focal_px << "}  # " << lens.name
      << "\n";
  }
  return s.str();
}

std::string ScenarioYaml(const Room& room, const std::vector<PlannedCamera>& cameras,
                         const std::string& name, const std::string& models_dir) {
  const std::string models = std::filesystem::absolute(models_dir).lexically_normal().string();
  const Eigen::Vector3d& c = room.volume.centre;
  std::ostringstream s;
  s << "# The twin filming a layout of `mocap plan " << room.file
    << "`: the default walk from the\n"
    << "# volume's centre, the room's obstacles as props, observed analytically. Keys: "
       "scenarios/README.md.\n"
    << "name: " << name << "\nseed: 1\n"
    << RigYaml(room, cameras) << "subject: {height_m: 1.70, models_dir: " << models
    << ", marker_set: " << models << "/markers.yaml,\n"
    << "          start_xy_m: [" << c.x() << ", " << c.y() << "], heading_deg: 0}\n";
  if (!room.obstacles.empty()) {
    s << "props:\n";
    for (const sim::Prop& o : room.obstacles) {
      s << "  - {name: " << o.name << ", shape: " << o.shape << ", position_m: " << Vec(o.position)
        << ", size_m: ";
      if (o.shape == "cylinder") {
        s << "[" << o.size.x() << ", " << o.size.y() << "]}\n";
      } else {
        s << Vec(o.size) << "}\n";
      }
    }
  }
  s << "motion:\n  - {type: walk, duration_s: 2.0, speed: 1.0}\n"
    << "sim: {mode: physics, substeps: 4}\n"
    << "render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: "
       "0.001}\n"
    << "noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: "
       "6}\n"
    << "observation: {path: analytic}\n"
    << "thresholds: {}\n";
  return s.str();
}

nlohmann::json PlanJson(const Room& room, const StudioPlan& plan, const PlanOptions& options) {
  return {{"room", room.file},
          {"name", room.name},
          {"cameras", options.cameras},
          {"seed", options.seed},
          {"predicted", PredictionJson(room, plan.predicted)},
          {"ring",
           {{"predicted", PredictionJson(room, plan.ring_predicted)},
            {"radius_m", plan.ring_layout.radius_m},
            {"height_m", plan.ring_layout.height_m},
            {"lens", room.lenses[plan.ring_layout.lens].name},
            {"cameras", CamerasJson(room, plan.ring)}}},
          {"camera_list", CamerasJson(room, plan.cameras)},
          {"search",
           {{"starts", options.starts},
            {"layouts_tried", plan.layouts_tried},
            {"wall_s", plan.wall_s}}}};
}

void WritePlanFiles(const Room& room, const StudioPlan& plan, const PlanOptions& options,
                    const std::string& dir, const std::string& models_dir) {
  std::filesystem::create_directories(dir);
  WriteText(dir + "/rig.yaml", "# The planned cameras (`mocap plan " + room.file +
                                   "`): a scenario's rig block.\n" + RigYaml(room, plan.cameras));
  WriteText(dir + "/plan.json", PlanJson(room, plan, options).dump(2) + "\n");
  WriteText(dir + "/plan_scenario.yaml",
            ScenarioYaml(room, plan.cameras, "plan_" + room.name, models_dir));
  WriteText(dir + "/ring_scenario.yaml",
            ScenarioYaml(room, plan.ring, "ring_" + room.name, models_dir));
  WriteMaps(room, plan, dir);
}

}  // namespace mocap::plan
