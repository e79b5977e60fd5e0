#pragma once
// Maps of a planned studio (`mocap plan`'s coverage.png and accuracy.png): the room's floor
// plan and a side view, the capture volume's sample values coloured cell by cell (each cell
// showing the worst value of the samples above or behind it), the obstacles, and the cameras
// with their lines of sight to where they aim. A plain value in, one PNG out (report/charts.h's
// conventions: InputError for inconsistent input, RuntimeFailure when the file cannot be
// written).

#include <Eigen/Core>
#include <string>
#include <vector>

namespace mocap::report {

struct StudioMapCamera {
  std::string name;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d look_at = Eigen::Vector3d::Zero();
};

// An upright cylinder (half_size: radius, radius, half height) or a box (half sizes).
struct StudioMapObstacle {
  bool cylinder = true;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d half_size = Eigen::Vector3d::Zero();
};

// A sample of the volume; NaN: no value (a cell of none but those is drawn grey).
struct StudioMapValue {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double value = 0;
};

struct StudioMap {
  std::string title;
  std::string scale_label;             // what the colours mean, with the unit
  std::vector<Eigen::Vector2d> floor;  // the room's floor polygon (m)
  double room_height_m = 3;
  Eigen::Vector3d volume_min = Eigen::Vector3d::Zero(), volume_max = Eigen::Vector3d::Zero();
  std::vector<StudioMapObstacle> obstacles;
  std::vector<StudioMapCamera> cameras;
  std::vector<StudioMapValue> values;
  double cell_m = 0.25;            // the cells' size
  bool higher_is_better = false;   // a cell shows its samples' least (true) or most (false)
  double lo = 0, hi = 1;           // the colour scale's ends (values beyond are clamped)
  std::vector<std::string> notes;  // under the title
};

void WriteStudioMap(const std::string& path, const StudioMap& map);

}  // namespace mocap::report
