#pragma once
// The digital twin: MuJoCo steps the humanoids (one per subject) through a motion, frame by frame
// at the rig's rate, and records the ground truth of every frame.
//
// Physics mode: PD servos (computed-torque, on every joint, including the ball joints that
// MuJoCo's <position> actuators cannot servo) follow the motion while a soft weld to a mocap
// body holds the root; the truth is what the physics did. Kinematic mode: qpos is the motion.

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/option_table.h"
#include "core/rigid3.h"
#include "recon/rig.h"
#include "sim/humanoid_model.h"
#include "sim/motion.h"
#include "sim/rigid_body_path.h"

namespace mocap::sim {

enum class SimMode { kPhysics, kKinematic };
// "physics" / "kinematic" as the enum (nullopt for anything else).
std::optional<SimMode> SimModeFromName(const std::string& name);

// Skin that slides over the bone (soft-tissue artefact): each marker moves against its segment
// by `mm_per_rad` for every radian its segment has turned against its parent since the start
// pose, along a fixed random direction per marker and per axis of that turn, at most `max_mm`.
// Markers on the root segment (the pelvis's bony landmarks) stay. The truth's marker positions
// are where the markers are; qpos stays the bones'.
struct SoftTissueOptions {
  double mm_per_rad = 0;  // 0: markers fixed to their segments
  double max_mm = 20;
  uint64_t seed = 1;
};

// The keys of a scenario's `stressors.soft_tissue` block.
const OptionTable<SoftTissueOptions>& SoftTissueOptionKeys();

struct TwinOptions {
  SimMode mode = SimMode::kPhysics;
  double fps = 262.0;      // frames per second (the rig's)
  int substeps = 4;        // physics steps per frame
  double servo_hz = 20.0;  // PD servo bandwidth: stiffness (2 pi f)^2, critical damping
  SoftTissueOptions soft_tissue;
  // Where each of the model's rigid bodies goes, in the model's order.
  std::vector<RigidBodyPath> rigid_body_paths;
};

// The keys of a scenario's `sim` block read as numbers (`mode` is a name).
const OptionTable<TwinOptions>& TwinStepKeys();

// What one camera sees of one marker, by geometry (not by image processing).
struct MarkerView {
  bool in_view = false;        // centre projects inside the image, in front of the camera
  bool visible = false;        // in view and at least half of its disk is in clear sight
  float visible_fraction = 0;  // share of its disk in clear sight (37 equal-area sight lines,
                               // 400 when partly hidden)
  bool merged = false;         // its image comes within 5 px of another (partly) visible one
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // true (distorted) pixel of the centre
  double depth_m = 0;                               // along the optical axis
  double diameter_px = 0;                           // projected diameter
};

// The truth of one frame.
struct GroundTruthFrame {
  int64_t frame_id = 0;
  double time_s = 0;         // mid-exposure
  std::vector<double> qpos;  // (nq)
  // Every marker sphere (HumanoidModel::num_markers: the marker set's, then the rigid bodies').
  std::vector<Eigen::Vector3d> marker_world;     // (markers) centres, metres
  std::vector<Eigen::Vector3d> marker_velocity;  // (markers) metres per second
  std::vector<Rigid3d> rigid_bodies;             // (rigid bodies) world_from_body
  std::vector<std::vector<MarkerView>> views;    // (cameras x markers)
};

class Twin {
 public:
  // The twin keeps references to `model` and `rig`; both must outlive it.
  Twin(const HumanoidModel& model, std::unique_ptr<Motion> motion, const recon::Rig& rig,
       const TwinOptions& options);
  ~Twin();
  Twin(const Twin&) = delete;
  Twin& operator=(const Twin&) = delete;

  // Number of frames in the capture (the motion's duration at the rig's rate).
  int64_t num_frames() const { return num_frames_; }
  // The current frame (0 after construction).
  int64_t frame_id() const { return frame_id_; }
  // Steps to the next frame; false (and no change) past the last one.
  bool Advance();
  // Ground truth of the current frame; per-camera visibility (ray casting, the costly part)
  // only when `with_views`.
  GroundTruthFrame Truth(bool with_views = true) const;
  // The state of the current frame (for rendering).
  mjData* data() { return data_; }
  const HumanoidModel& model() const { return model_; }
  const Motion& motion() const { return *motion_; }
  double time_s() const { return static_cast<double>(frame_id_) / options_.fps; }

 private:
  void SetKinematic(double t);
  void PhysicsStep(double t);
  // Moves the marker spheres (geom_xpos) by the soft-tissue model, after each forward pass.
  void SlideMarkersOnSkin();
  // Places the rigid bodies at time t (a carried one on its segment as the state has it) and
  // brings the geoms' places up to date; their markers' velocity over the last frame.
  void PlaceRigidBodies(double t);
  Eigen::Matrix3d BodyRotation(int body) const;  // world_from_body of the current state
  const HumanoidModel& model_;
  std::unique_ptr<Motion> motion_;
  const recon::Rig& rig_;
  TwinOptions options_;
  mjData* data_ = nullptr;
  int64_t num_frames_ = 0;
  int64_t frame_id_ = 0;
  std::vector<double> target_, target_prev_, target_next_;
  std::vector<double> scratch_, vel_target_, qacc_, tau_;  // (nv) servo work space
  std::vector<uint8_t> root_dof_;  // (nv) a subject's free root (held by its weld, not servoed)
  struct SkinMarker {              // soft tissue, per marker
    int geom = -1, body = -1, parent = -1;  // parent -1: the marker stays
    Eigen::Matrix3d start_relative;         // parent_from_body at the start pose
    Eigen::Matrix3d coupling;               // body-frame slide (m) per body-frame turn (rad)
    Eigen::Vector3d slide = Eigen::Vector3d::Zero(),
                    slide_before = Eigen::Vector3d::Zero();  // world, m
  };
  std::vector<SkinMarker> skin_;
  std::vector<int> carrier_bodies_;                     // per rigid body: its segment, -1 none
  std::vector<Rigid3d> rigid_poses_;                    // per rigid body, now
  std::vector<Eigen::Vector3d> rigid_marker_velocity_;  // the rigid bodies' markers
};

// Distance along the unit ray to the first surface a camera sees (everything but marker
// spheres), or a negative number when nothing is hit. The one definition of "hidden".
// `geom` (optional) receives the id of the geom hit, -1 for none.
double FirstSurfaceHit(const mjModel* model, const mjData* data, const Eigen::Vector3d& origin,
                       const Eigen::Vector3d& unit_dir, int* geom = nullptr);

// The geoms that can block a sight line from `eye` to a sphere (centre, radius): those whose
// shape (a capsule's own, any other's bounding sphere) comes within reach of the segment. Casting
// against these alone answers what FirstSurfaceHit answers against all geoms, several times faster
// (it falls back to FirstSurfaceHit for meshes and height fields, which mju_rayGeom does not
// handle). Valid for rays that end at the sphere, for the state `d` held when it was made.
class SightCone {
 public:
  SightCone(const mjModel* m, const mjData* d, const Eigen::Vector3d& eye,
            const Eigen::Vector3d& centre, double radius);
  // Distance along the unit ray to the first surface, or -1; `geom` (optional) gets its id.
  double FirstHit(const Eigen::Vector3d& eye, const Eigen::Vector3d& unit,
                  int* geom = nullptr) const;
  // Nothing can block the sight lines: every FirstHit is -1 (or beyond the sphere).
  bool clear() const { return geoms_.empty() && !fallback_; }

 private:
  const mjModel* m_;
  const mjData* d_;
  std::vector<int> geoms_;
  bool fallback_ = false;
};

// Line-of-sight visibility of every marker from every camera (mj_ray against everything except
// marker spheres). `data` must hold the kinematics of the frame.
std::vector<std::vector<MarkerView>> ObserveMarkers(const HumanoidModel& model, const mjData* data,
                                                    const recon::Rig& rig,
                                                    const std::vector<Eigen::Vector3d>& markers);

}  // namespace mocap::sim
