#include "apps/plan_command.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/error.h"
#include "plan/plan_files.h"
#include "plan/planner.h"
#include "plan/room.h"

namespace mocap::apps {
namespace {

void PrintRow(const char* what, const plan::Prediction& p) {
  std::printf("%-6s %9.2f%% %10.4f %10.4f %10.4f %9.2f%%\n", what, 100 * p.coverage_share,
              p.worst_rmse_mm, p.max_rmse_mm, p.mean_rmse_mm, 100 * p.marker_share);
}

}  // namespace

int Plan(const PlanArgs& a) {
  if (!std::filesystem::exists(std::filesystem::path(a.models) / "markers.yaml")) {
    throw InputError("--models: " + a.models +
                     " holds no markers.yaml (the models folder the plan's scenarios film with)");
  }
  const std::vector<plan::Lens> lenses =
      a.lenses.empty() ? std::vector<plan::Lens>{} : plan::LoadLenses(a.lenses);
  const plan::Room room = plan::LoadRoom(a.room, lenses);
  plan::PlanOptions o;
  o.cameras = a.cameras;
  o.seed = a.seed;
  o.starts = a.starts;
  o.progress = [](const std::string& line) {
    std::fprintf(stderr, "plan: %s\n", line.c_str());
    std::fflush(stderr);
  };
  const plan::StudioPlan result = plan::PlanStudio(room, o);
  plan::WritePlanFiles(room, result, o, a.out, a.models);
  std::printf("\n%-6s %10s %10s %10s %10s %10s\n", "", "coverage", "p99 mm", "max mm", "RMS mm",
              "markers");
  PrintRow("plan", result.predicted);
  PrintRow("ring", result.ring_predicted);
  std::printf("\n%d cameras, %lld layouts tried in %.1f s\noutput %s\n", a.cameras,
              static_cast<long long>(result.layouts_tried), result.wall_s, a.out.c_str());
  if (std::isnan(result.predicted.mean_rmse_mm)) {
    std::fprintf(
        stderr,
        "mocap: the plan sees no marker on the subjects whole from two cameras: no 3D error can be "
        "predicted (plan.json's figures are null)\n");
    return 3;
  }
  if (std::isinf(result.predicted.worst_rmse_mm)) {
    std::fprintf(
        stderr,
        "mocap: warning: %d of %d markers on the subjects are seen whole by fewer than two cameras "
        "(over 1 %%): the worst error is not predicted (accuracy.png shows where)\n",
        result.predicted.unseen_markers, result.predicted.markers);
  }
  if (result.predicted.uncovered > 0) {
    std::fprintf(stderr,
                 "mocap: the plan leaves %d of %d volume points seen by fewer than %d cameras "
                 "(coverage.png shows "
                 "where): more cameras, other lenses or mounts\n",
                 result.predicted.uncovered, result.predicted.volume_points, room.min_views);
    return 3;
  }
  return 0;
}

}  // namespace mocap::apps
