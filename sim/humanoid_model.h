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
  std::string shape = "cylinder";                      // "cylinder" (a pillar) or "box" (a table)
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
  double height_m = 1.70;  // subject height; the reference figure is 1.70 m
  // Further subjects in the same volume (S2, S3, ...): one humanoid each, of these heights,
  // wearing the same marker set; every MJCF name of subject k (k >= 2) is prefixed "Sk_".
  std::vector<double> more_subjects_height_m;
  MarkerSet markers;  // usually MarkerSet::Load(models_dir + "/markers.yaml")
  std::vector<Prop> props;
  std::vector<RigidBodyModel> rigid_bodies;
};

// Geom group of marker spheres: hidden from the GL pass and from occlusion rays.
inline constexpr int kMarkerGeomGroup = 3;
// Reference height of models/humanoid.xml.
inline constexpr double kReferenceHeightM = 1.70;

// Where one subject's humanoid sits in the compiled model. Every subject has humanoid.xml's
// bodies and joints in its order: its qpos and qvel entries are one contiguous span each.
struct SubjectParts {
  std::string prefix;         // "" for the first subject, "S2_", "S3_", ... for the others
  double scale = 1.0;         // its height / the reference height
  int first_marker = 0;       // its marker set's first marker (of all)
  int qpos_adr = 0, nq = 0;   // its span of qpos (the root's free joint first)
  int dof_adr = 0, nv = 0;    // ... and of qvel
  int root_target_body = -1;  // the mocap body its root is welded to (physics mode)
};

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
  // The subjects (one for the calibration tools: their spans are empty).
  int num_subjects() const { return static_cast<int>(subjects_.size()); }
  const SubjectParts& subject_parts(int k) const { return subjects_[k]; }
  // The subjects' markers: the marker set's, once per subject (rigid bodies' markers follow).
  int num_subject_markers() const { return num_subjects() * markers_.size(); }
  // Every marker sphere: each subject's marker set in turn, then each rigid body's in order.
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
  // The first subject's height / reference height.
  double scale() const { return subjects_[0].scale; }
  // The composed MJCF text that was compiled.
  const std::string& mjcf() const { return mjcf_; }
  // Body ids of the first subject's 15 figure links (every body under and including the pelvis).
  const std::vector<int>& link_bodies() const { return link_bodies_; }
  // Id of the mocap body the first subject's root is welded to in physics mode; -1 for the
  // calibration tools (they are only played kinematically).
  int root_target_body() const { return subjects_[0].root_target_body; }
  Subject subject() const { return subject_; }

 private:
  HumanoidModel() = default;
  // The rigid bodies' mocap bodies and marker geoms in the compiled model, after the marker set's.
  void AddRigidBodies(const std::vector<RigidBodyModel>& bodies);
  // Each subject's root, spans and root target in the compiled model.
  void FindSubjects(std::vector<SubjectParts>* subjects, const std::string& humanoid_path) const;
  mjModel* model_ = nullptr;
  MarkerSet markers_;
  std::vector<int> marker_geoms_;
  std::vector<RigidBodyModel> rigid_bodies_;
  std::vector<int> rigid_body_mocaps_, rigid_body_first_markers_;
  std::vector<int> link_bodies_;
  std::vector<SubjectParts> subjects_;
  Subject subject_ = Subject::kHumanoid;
  std::string mjcf_;
};

// The marker set's positions in the start pose (the zero pose) of the reference figure
// (kReferenceHeightM), standing at the origin facing +X: the template labeling starts from.
std::vector<Eigen::Vector3d> StartPoseMarkerTemplate(const std::string& models_dir,
                                                     const MarkerSet& markers);

// Reads a whole text file; InputError naming the path when it cannot.
std::string ReadTextFile(const std::string& path);

}  // namespace mocap::sim
