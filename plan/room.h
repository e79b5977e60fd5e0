#pragma once
// A room to plan a studio in (`mocap plan ROOM.yaml`; every key in plan/README.md): its floor
// and height, where cameras may be mounted, what stands in it, the volume to capture, the
// subjects to cover, and the camera bodies and lenses on offer.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "sim/humanoid_model.h"

namespace mocap::plan {

// A camera body with one lens: what the planner may put on a mount.
struct Lens {
  std::string name;
  int width = 512, height = 512;  // pixels
  double focal_px = 750;          // from focal_mm / pixel_um, or from fov_deg across the width
  double pixel_um = 0;            // the sensor's pixel pitch (0: not given)
  // The detector's centroid noise, px per axis, with this sensor (the twin's analytic observer
  // at the scenarios' default sensor: capture::AnalyticObserverOptions::centroid_noise_px).
  double centroid_sigma_px = 0.0072;
};

// Where cameras may hang. Every mount maps parameters (u, v, w) in [0, 1] to a camera centre.
struct Mount {
  enum class Kind { kWalls, kCeiling, kTruss, kTripods };
  Kind kind = Kind::kWalls;
  double low_m = 0, high_m = 0;  // height range (ceiling: at the room's height; truss: one height)
  std::vector<int> walls;  // kWalls: which walls (index i: floor point i to i + 1); empty: all
  Eigen::Vector4d rectangle = Eigen::Vector4d::Zero();  // kTruss: x0, y0, x1, y1 (m)
};

// The volume to capture: a box (centre, half sizes) or an upright cylinder (centre at mid height;
// half_size = (radius, radius, half height)).
struct CaptureVolume {
  enum class Shape { kBox, kCylinder };
  Shape shape = Shape::kBox;
  Eigen::Vector3d centre = Eigen::Vector3d(0, 0, 1);
  Eigen::Vector3d half_size = Eigen::Vector3d(1.5, 1.5, 1);
  bool Contains(const Eigen::Vector3d& p, double margin_m = 1e-9) const;
};

struct Room {
  std::string file;  // where it was read from
  std::string name = "room";
  std::vector<Eigen::Vector2d> floor;  // the floor polygon, counter-clockwise (m)
  double height_m = 3;                 // the ceiling
  std::vector<Mount> mounts;
  std::vector<sim::Prop> obstacles;  // pillars and furniture (hide what is behind them)
  CaptureVolume volume;
  double marker_diameter_m = 0.025;
  std::vector<double> subject_heights_m = {1.5, 1.9};
  double fps = 200;
  double grid_step_m = 0.25;  // between the volume's sample points
  double min_marker_px = 3;   // a marker's image must span this much to count
  int min_views = 3;          // cameras every volume point needs
  std::vector<Lens> lenses;   // the room file's own (replaced by a lens file)
};

// Reads a room file; every bad key or value is an InputError naming file, line and key, and a
// room that cannot be planned (no mount, a volume outside the room or through a wall, a lens
// that cannot see the volume from any mount) is an InputError saying why. Non-empty `lenses`
// (a lens file's) replace the room's own; with neither, the paper's 512 x 512, f = 750 px.
Room LoadRoom(const std::string& path, const std::vector<Lens>& lenses = {});
// Reads a lens file (`lenses: [...]`, the same keys as a room's `lenses`).
std::vector<Lens> LoadLenses(const std::string& path);
// The checks LoadRoom makes, for a room built in code or given new lenses; InputError on the
// first problem.
void CheckRoom(const Room& room);

// Geometry of the room shared by the planner's stages.
bool InsideFloor(const Room& room, const Eigen::Vector2d& p, double margin_m = 0);
// The camera centre a mount gives for parameters in [0, 1] (clamped).
Eigen::Vector3d MountPoint(const Room& room, const Mount& mount, const Eigen::Vector3d& uvw);
// Whether a camera may stand there: in the room, out of the volume and out of every obstacle.
bool CameraPlaceAllowed(const Room& room, const Eigen::Vector3d& p);
// Distance (m) from a floor point to the nearest wall.
double DistanceToWalls(const Room& room, const Eigen::Vector2d& p);
// Whether a point lies in an obstacle grown by `margin_m`.
bool InsideObstacle(const std::vector<sim::Prop>& obstacles, const Eigen::Vector3d& p,
                    double margin_m = 0);
// Whether the straight segment from a to b passes through an obstacle.
bool Blocked(const std::vector<sim::Prop>& obstacles, const Eigen::Vector3d& a,
             const Eigen::Vector3d& b);
// "walls", "ceiling", "truss" or "tripods".
const char* MountKindName(Mount::Kind kind);

}  // namespace mocap::plan
