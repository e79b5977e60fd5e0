#pragma once
// What `mocap plan` writes (plan/README.md): rig.yaml (the planned cameras as a scenario's
// `rig:` block), plan.json (the prediction for the plan and for the ring, per camera its lens
// and pose), plan_scenario.yaml and ring_scenario.yaml (the twin filming each layout: the
// default walk, the room's obstacles as props, observed analytically), coverage.png and
// accuracy.png.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "plan/planner.h"
#include "plan/room.h"

namespace mocap::plan {

// The rig block of a scenario: `rig: {fps, camera_list: [...]}`.
std::string RigYaml(const Room& room, const std::vector<PlannedCamera>& cameras);
// A scenario filming the layout: the default walk from the volume's centre. `models_dir`: the
// models folder (written as an absolute path, so that the file may be moved).
std::string ScenarioYaml(const Room& room, const std::vector<PlannedCamera>& cameras,
                         const std::string& name, const std::string& models_dir);
nlohmann::json PlanJson(const Room& room, const StudioPlan& plan, const PlanOptions& options);
// Writes every file into `out_dir` (created); RuntimeFailure naming a file that cannot be written.
void WritePlanFiles(const Room& room, const StudioPlan& plan, const PlanOptions& options,
                    const std::string& out_dir, const std::string& models_dir);

}  // namespace mocap::plan
