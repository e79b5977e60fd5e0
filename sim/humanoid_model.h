#pragma once
// Builds the twin's MuJoCo model: studio + humanoid (scaled to the subject's height) + one
// sphere geom per marker of the marker set + scenario props, composed in memory and compiled.

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "core/marker_set.h"

namespace mocap::sim {

// An occluding object in the volume (IR-dark, hides markers, does not collide).
struct Prop {
  std::string name;
  std::string shape = "cylinder";  // "cylinder" (a pillar) or "box" (a table)
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // centre, world, metres
  Eigen::Vector3d size = Eigen::Vector3d(0.15, 1.0, 0.0);  // cylinder: radius, half height;
                                                           // box: half sizes
};

// What stands in the studio: the figure, or the calibration tools (a wand and an L-frame, each
// on a free joint, with the markers of models/calibration_tools.yaml).
enum class Subject { kHumanoid, kCalibrationTools };

// What to build.
struct ModelOptions {
  std::string models_dir = "models";  // holds studio.xml and humanoid.xml
  Subject subject = Subject::kHumanoid;
  double height_m = 1.70;             // subject height; the reference figure is 1.70 m
  MarkerSet markers;                  // usually MarkerSet::Load(models_dir + "/markers.yaml")
  std::vector<Prop> props;
};

// Geom group of marker spheres: hidden from the GL pass and from occlusion rays.
inline constexpr int kMarkerGeomGroup = 3;
// Reference height of models/humanoid.xml.
inline constexpr double kReferenceHeightM = 1.70;

// The compiled model and where the markers are in it. Immutable after Build.
class HumanoidModel {
 public:
  // Throws InputError naming the file (and MuJoCo's message) when the MJCF or marker set is bad.
  static std::unique_ptr<HumanoidModel> Build(const ModelOptions& options);
  ~HumanoidModel();
  HumanoidModel(const HumanoidModel&) = delete;
  HumanoidModel& operator=(const HumanoidModel&) = delete;

  const mjModel* model() const { return model_; }
  const MarkerSet& markers() const { return markers_; }
  // Geom id of marker i.
  int marker_geom(int i) const { return marker_geoms_[i]; }
  // Marker sphere radius in metres (not scaled with the subject).
  double marker_radius() const { return markers_.diameter_m / 2; }
  // Subject height / reference height.
  double scale() const { return scale_; }
  // The composed MJCF text that was compiled.
  const std::string& mjcf() const { return mjcf_; }
  // Body ids of the 15 figure links (every body under and including the pelvis).
  const std::vector<int>& link_bodies() const { return link_bodies_; }
  // Id of the mocap body the root is welded to in physics mode; -1 for the calibration tools
  // (they are only played kinematically).
  int root_target_body() const { return root_target_body_; }
  Subject subject() const { return subject_; }

 private:
  HumanoidModel() = default;
  mjModel* model_ = nullptr;
  MarkerSet markers_;
  std::vector<int> marker_geoms_;
  std::vector<int> link_bodies_;
  int root_target_body_ = -1;
  Subject subject_ = Subject::kHumanoid;
  double scale_ = 1.0;
  std::string mjcf_;
};

// The marker set's positions in the start pose (the zero pose) of the reference figure
// (kReferenceHeightM), standing at the origin facing +X: the template labeling starts from.
std::vector<Eigen::Vector3d> StartPoseMarkerTemplate(const std::string& models_dir, const MarkerSet& markers);

// Reads a whole text file; InputError naming the path when it cannot.
std::string ReadTextFile(const std::string& path);

}  // namespace mocap::sim
