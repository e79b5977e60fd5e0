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

// A rigid body the twin films: its markers (spheres, in its own frame) on a mocap body that the
// twin places each frame. Its markers follow the marker set's in the model's marker list.
struct RigidBodyModel {
  std::string name;
  std::vector<Eigen::Vector3d> markers;  // in the body's frame (m)
  double diameter_m = 0.014;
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
  std::vector<RigidBodyModel> rigid_bodies;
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
  // Every marker sphere: the marker set's, then each rigid body's in order.
  int num_markers() const { return static_cast<int>(marker_geoms_.size()); }
  // Geom id of marker i (of all).
  int marker_geom(int i) const { return marker_geoms_[i]; }
  // The marker set's sphere radius in metres (not scaled with the subject).
  double marker_radius() const { return markers_.diameter_m / 2; }
  // The radius of marker i (of all).
  double marker_radius(int i) const { return model_->geom_size[3 * marker_geoms_[i]]; }
  const std::vector<RigidBodyModel>& rigid_bodies() const { return rigid_bodies_; }
  // Rigid body b's mocap index (into mjData::mocap_pos) and its first marker (of all).
  int rigid_body_mocap(int b) const { return rigid_body_mocaps_[b]; }
  int rigid_body_first_marker(int b) const { return rigid_body_first_markers_[b]; }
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
  // The rigid bodies' mocap bodies and marker geoms in the compiled model, after the marker set's.
  void AddRigidBodies(const std::vector<RigidBodyModel>& bodies);
  mjModel* model_ = nullptr;
  MarkerSet markers_;
  std::vector<int> marker_geoms_;
  std::vector<RigidBodyModel> rigid_bodies_;
  std::vector<int> rigid_body_mocaps_, rigid_body_first_markers_;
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
