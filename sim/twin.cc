#include "sim/twin.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

#include "core/error.h"
#include "sim/mujoco_util.h"

namespace mocap::sim {
namespace {

// Sight lines per (camera, marker) for the visibility truth.
constexpr int kSightLines = 37;
// ... and for partly hidden markers, whose flag depends on the share being above one half.
constexpr int kFineSightLines = 400;
// Lines on the rim that check a marker the coarse lines call wholly visible or hidden.
constexpr int kRimSightLines = 48;

// Sight lines spread evenly over a unit disk (a sunflower pattern, equal area per line): each
// (cos, sin, radius) of its point.
std::vector<Eigen::Vector3d> SunflowerPattern(int lines) {
  std::vector<Eigen::Vector3d> out;
  for (int s = 0; s < lines; ++s) {
    const double angle = s * 2.39996322972865332;  // the golden angle
    out.emplace_back(std::cos(angle), std::sin(angle), std::sqrt((s + 0.5) / lines));
  }
  return out;
}

// ... on a ring just inside the rim.
std::vector<Eigen::Vector3d> RimPattern(int lines) {
  std::vector<Eigen::Vector3d> out;
  for (int s = 0; s < lines; ++s) {
    const double angle = 2 * M_PI * s / lines;
    out.emplace_back(std::cos(angle), std::sin(angle), 0.97);
  }
  return out;
}

// Least distance between the segments [a0, a1] and [b0, b1]: the closest points' parameters
// solved in closed form and clamped to the segments, each clamp followed by the other
// parameter's best answer to it.
double SegmentDistance(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1,
                       const Eigen::Vector3d& b0, const Eigen::Vector3d& b1) {
  const Eigen::Vector3d da = a1 - a0, db = b1 - b0, gap = a0 - b0;
  const double aa = da.squaredNorm(), bb = db.squaredNorm(), ab = da.dot(db);
  const double a_gap = da.dot(gap), b_gap = db.dot(gap);
  constexpr double kPoint = 1e-18;  // a segment this short (squared) is a point
  double s = 0, t = 0;
  if (aa <= kPoint && bb <= kPoint) return gap.norm();
  if (aa <= kPoint) {
    t = std::clamp(b_gap / bb, 0.0, 1.0);
  } else if (bb <= kPoint) {
    s = std::clamp(-a_gap / aa, 0.0, 1.0);
  } else {
    const double denom = aa * bb - ab * ab;  // 0 for parallel segments: any s will do
    s = denom > 0 ? std::clamp((ab * b_gap - a_gap * bb) / denom, 0.0, 1.0) : 0.0;
    t = (ab * s + b_gap) / bb;
    if (t < 0) {
      t = 0;
      s = std::clamp(-a_gap / aa, 0.0, 1.0);
    } else if (t > 1) {
      t = 1;
      s = std::clamp((ab - a_gap) / aa, 0.0, 1.0);
    }
  }
  return (gap + s * da - t * db).norm();
}

}  // namespace

const OptionTable<SoftTissueOptions>& SoftTissueOptionKeys() {
  static const OptionTable<SoftTissueOptions> kKeys = {
      {"mm_per_rad", &SoftTissueOptions::mm_per_rad, Closed(0, 100), "mm per radian"},
      {"max_mm", &SoftTissueOptions::max_mm, AboveUpTo(0, 100), "mm"},
  };
  return kKeys;
}

const OptionTable<TwinOptions>& TwinStepKeys() {
  static const OptionTable<TwinOptions> kKeys = {
      {"substeps", &TwinOptions::substeps, Closed(1, 100)},
  };
  return kKeys;
}

std::optional<SimMode> SimModeFromName(const std::string& name) {
  if (name == "physics") return SimMode::kPhysics;
  if (name == "kinematic") return SimMode::kKinematic;
  return std::nullopt;
}

Twin::Twin(const HumanoidModel& model, std::unique_ptr<Motion> motion, const recon::Rig& rig,
           const TwinOptions& options)
    : model_(model), motion_(std::move(motion)), rig_(rig), options_(options) {
  InstallMujocoHandlers();
  if (!(options.fps > 0 && options.fps <= 10000))
    throw InputError("twin: fps must be in (0, 10000]");
  if (options.substeps < 1 || options.substeps > 100)
    throw InputError("twin: substeps must be 1 .. 100");
  if (options.mode == SimMode::kPhysics && model_.root_target_body() < 0) {
    throw InputError("twin: this model has no servoed figure; play it kinematically");
  }
  const mjModel* m = model_.model();
  MOCAP_CHECK(options_.rigid_body_paths.size() == model_.rigid_bodies().size());
  for (size_t b = 0; b < model_.rigid_bodies().size(); ++b) {
    const RigidBodyPath& path = options_.rigid_body_paths[b];
    carrier_bodies_.push_back(-1);
    if (path.type != RigidBodyPathType::kCarried) continue;
    carrier_bodies_.back() = mj_name2id(m, mjOBJ_BODY, path.segment.c_str());
    if (carrier_bodies_.back() < 0 || model_.root_target_body() < 0)
      throw InputError(
          "rigid body '" + model_.rigid_bodies()[b].name + "': carried by segment '" +
          path.segment +
          "', which the figure has not (hand_r, hand_l, torso, head, ...: models/humanoid.xml)");
  }
  data_ = mj_makeData(m);
  num_frames_ = static_cast<int64_t>(std::floor(motion_->duration_s() * options.fps + 1e-9)) + 1;
  target_.resize(m->nq);
  target_prev_.resize(m->nq);
  target_next_.resize(m->nq);
  scratch_.resize(m->nv);
  vel_target_.resize(m->nv);
  qacc_.resize(m->nv);
  tau_.resize(m->nv);
  root_dof_.assign(m->nv, 0);
  for (int s = 0; s < model_.num_subjects(); ++s) {
    const SubjectParts& part = model_.subject_parts(s);
    for (int i = 0; i < std::min(6, part.nv); ++i) root_dof_[part.dof_adr + i] = 1;
  }
  // Both modes start exactly on the motion, at rest.
  SetKinematic(0.0);
  if (options_.mode == SimMode::kPhysics) {
    mju_zero(data_->qvel, m->nv);
    mj_forward(m, data_);
  }
  if (options_.soft_tissue.mm_per_rad > 0) {
    std::mt19937_64 rng(options_.soft_tissue.seed * 1000003 + 11);
    std::normal_distribution<double> normal(0, 1);
    const double per_rad_m = options_.soft_tissue.mm_per_rad / 1000 / std::sqrt(3.0);
    for (int i = 0; i < model_.num_subject_markers(); ++i) {
      SkinMarker sm;
      sm.geom = model_.marker_geom(i);
      sm.body = m->geom_bodyid[sm.geom];
      const int parent = m->body_parentid[sm.body];
      if (parent > 0 &&
          m->body_jntnum[sm.body] > 0) {  // a segment turning on a joint against another
        sm.parent = parent;
        sm.start_relative = BodyRotation(parent).transpose() * BodyRotation(sm.body);
      }
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) sm.coupling(r, c) = per_rad_m * normal(rng);
      }
      skin_.push_back(sm);
    }
    SlideMarkersOnSkin();
    for (SkinMarker& sm : skin_) sm.slide_before = sm.slide;
  }
}

Eigen::Matrix3d Twin::BodyRotation(int body) const {
  // xmat is row-major.
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(data_->xmat + 9 * body);
}

void Twin::SlideMarkersOnSkin() {
  const double max_m = options_.soft_tissue.max_mm / 1000;
  for (SkinMarker& sm : skin_) {
    sm.slide_before = sm.slide;
    if (sm.parent < 0) continue;
    const Eigen::Matrix3d body = BodyRotation(sm.body);
    // The joint's turn since the start pose, in the segment's frame.
    const Eigen::AngleAxisd turn(sm.start_relative.transpose() *
                                 BodyRotation(sm.parent).transpose() * body);
    Eigen::Vector3d local = sm.coupling * (turn.angle() * turn.axis());
    if (local.norm() > max_m) local *= max_m / local.norm();
    sm.slide = body * local;
    for (int k = 0; k < 3; ++k) data_->geom_xpos[3 * sm.geom + k] += sm.slide[k];
  }
}

Twin::~Twin() { mj_deleteData(data_); }

void Twin::SetKinematic(double t) {
  const mjModel* m = model_.model();
  const double h = 0.5 / options_.fps;
  motion_->Sample(t, data_->qpos);
  motion_->Sample(std::max(0.0, t - h), target_prev_.data());
  motion_->Sample(t + h, target_next_.data());
  mj_differentiatePos(m, data_->qvel, 2 * h, target_prev_.data(), target_next_.data());
  mj_forward(m, data_);
  PlaceRigidBodies(t);
  if (!skin_.empty()) SlideMarkersOnSkin();
}

void Twin::PlaceRigidBodies(double t) {
  const int n = static_cast<int>(model_.rigid_bodies().size());
  if (n == 0) return;
  const mjModel* m = model_.model();
  const int first = model_.rigid_body_first_marker(0);
  std::vector<Eigen::Vector3d> before;
  for (int i = first; i < model_.num_markers(); ++i)
    before.emplace_back(
        Eigen::Map<const Eigen::Vector3d>(data_->geom_xpos + 3 * model_.marker_geom(i)));
  const bool placed_before = !rigid_poses_.empty();
  rigid_poses_.resize(n);
  for (int b = 0; b < n; ++b) {
    const RigidBodyPath& path = options_.rigid_body_paths[b];
    if (carrier_bodies_[b] >= 0) {
      const int segment = carrier_bodies_[b];
      Rigid3d world_from_segment;
      world_from_segment.translation = Eigen::Map<const Eigen::Vector3d>(data_->xpos + 3 * segment);
      world_from_segment.rotation =
          Eigen::Quaterniond(data_->xquat[4 * segment], data_->xquat[4 * segment + 1],
                             data_->xquat[4 * segment + 2], data_->xquat[4 * segment + 3]);
      rigid_poses_[b] = CarriedPose(path, world_from_segment);
    } else {
      rigid_poses_[b] = PathPose(path, t);
    }
    const int mocap = model_.rigid_body_mocap(b);
    const Eigen::Quaterniond& q = rigid_poses_[b].rotation;
    for (int k = 0; k < 3; ++k) data_->mocap_pos[3 * mocap + k] = rigid_poses_[b].translation[k];
    const double wxyz[4] = {q.w(), q.x(), q.y(), q.z()};
    for (int k = 0; k < 4; ++k) data_->mocap_quat[4 * mocap + k] = wxyz[k];
  }
  mj_kinematics(m, data_);
  rigid_marker_velocity_.assign(before.size(), Eigen::Vector3d::Zero());
  if (!placed_before) return;  // at rest at the start, as the figure
  for (size_t i = 0; i < before.size(); ++i) {
    const Eigen::Map<const Eigen::Vector3d> now(
        data_->geom_xpos + 3 * model_.marker_geom(first + static_cast<int>(i)));
    rigid_marker_velocity_[i] = (now - before[i]) * options_.fps;
  }
}

void Twin::PhysicsStep(double t) {
  const mjModel* m = model_.model();
  const double dt = m->opt.timestep;
  motion_->Sample(t, target_.data());
  motion_->Sample(std::max(0.0, t - dt), target_prev_.data());
  // Each subject's root follows its target through the weld.
  for (int s = 0; s < model_.num_subjects(); ++s) {
    const SubjectParts& part = model_.subject_parts(s);
    const int mocap = m->body_mocapid[part.root_target_body];
    for (int k = 0; k < 3; ++k) data_->mocap_pos[3 * mocap + k] = target_[part.qpos_adr + k];
    for (int k = 0; k < 4; ++k) data_->mocap_quat[4 * mocap + k] = target_[part.qpos_adr + 3 + k];
  }

  mj_step1(m, data_);
  // Computed-torque PD on the joints: qacc* = kp e + kd (v* - v), tau = M qacc* + bias.
  const double w = 2 * M_PI * options_.servo_hz;
  const double kp = w * w, kd = 2 * w;
  std::vector<double>& err = scratch_;
  std::vector<double>& vel_target = vel_target_;
  std::vector<double>& qacc = qacc_;
  std::vector<double>& tau = tau_;
  mj_differentiatePos(m, err.data(), 1.0, data_->qpos, target_.data());
  mj_differentiatePos(m, vel_target.data(), dt, target_prev_.data(), target_.data());
  for (int i = 0; i < m->nv; ++i) qacc[i] = kp * err[i] + kd * (vel_target[i] - data_->qvel[i]);
  for (int i = 0; i < m->nv; ++i) {
    if (root_dof_[i]) qacc[i] = 0;  // the free roots are the welds' job
  }
  mj_mulM(m, data_, tau.data(), qacc.data());
  for (int i = 0; i < m->nv; ++i)
    data_->qfrc_applied[i] = root_dof_[i] ? 0.0 : tau[i] + data_->qfrc_bias[i];
  mj_step2(m, data_);
}

bool Twin::Advance() {
  if (frame_id_ + 1 >= num_frames_) return false;
  ++frame_id_;
  const double t = time_s();
  if (options_.mode == SimMode::kKinematic) {
    SetKinematic(t);
  } else {
    const double frame_dt = 1.0 / options_.fps;
    for (int s = 0; s < options_.substeps; ++s) {
      PhysicsStep(t - frame_dt + frame_dt * (s + 1) / options_.substeps);
    }
    // Position and velocity dependent quantities of the frame's final state.
    mj_forward(model_.model(), data_);
    PlaceRigidBodies(t);
    if (!skin_.empty()) SlideMarkersOnSkin();
  }
  return true;
}

GroundTruthFrame Twin::Truth(bool with_views) const {
  const mjModel* m = model_.model();
  GroundTruthFrame truth;
  truth.frame_id = frame_id_;
  truth.time_s = time_s();
  truth.qpos.assign(data_->qpos, data_->qpos + m->nq);
  const int subject_markers = model_.num_subject_markers();
  for (int i = 0; i < model_.num_markers(); ++i) {
    const int g = model_.marker_geom(i);
    truth.marker_world.emplace_back(data_->geom_xpos[3 * g], data_->geom_xpos[3 * g + 1],
                                    data_->geom_xpos[3 * g + 2]);
    if (i >= subject_markers) {  // a mocap body's: no velocity of its own in MuJoCo
      truth.marker_velocity.push_back(rigid_marker_velocity_[i - subject_markers]);
      continue;
    }
    mjtNum vel[6];
    mj_objectVelocity(m, data_, mjOBJ_GEOM, g, vel, 0);
    truth.marker_velocity.emplace_back(vel[3], vel[4], vel[5]);
    if (!skin_.empty()) {
      // vel is the segment's velocity at the slid place: the slide's own velocity (over the last
      // frame, in the world) already holds the turn's part (omega x slide).
      const Eigen::Vector3d omega(vel[0], vel[1], vel[2]);
      truth.marker_velocity.back() +=
          (skin_[i].slide - skin_[i].slide_before) * options_.fps - omega.cross(skin_[i].slide);
    }
  }
  truth.rigid_bodies = rigid_poses_;
  if (with_views) truth.views = ObserveMarkers(model_, data_, rig_, truth.marker_world);
  return truth;
}

double FirstSurfaceHit(const mjModel* model, const mjData* data, const Eigen::Vector3d& origin,
                       const Eigen::Vector3d& unit_dir, int* geom) {
  static_assert(kMarkerGeomGroup == 3);
  mjtByte groups[mjNGROUP] = {1, 1, 1, 0, 1, 1};  // everything but marker spheres
  int hit_geom = -1;
  const double hit = mj_ray(model, data, origin.data(), unit_dir.data(), groups, 1, -1, &hit_geom);
  if (geom != nullptr) *geom = hit_geom;
  return hit;
}

SightCone::SightCone(const mjModel* m, const mjData* d, const Eigen::Vector3d& eye,
                     const Eigen::Vector3d& centre, double radius)
    : m_(m), d_(d) {
  const Eigen::Vector3d axis = centre - eye;
  const double length2 = axis.squaredNorm();
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_group[g] == kMarkerGeomGroup || m->geom_rgba[4 * g + 3] == 0) continue;
    const int type = m->geom_type[g];
    if (type == mjGEOM_MESH || type == mjGEOM_HFIELD) fallback_ = true;
    if (type == mjGEOM_PLANE) {
      // A plane the sight line cannot cross (the eye and the whole sphere on one side of it)
      // is hit, if at all, beyond the marker.
      const Eigen::Vector3d at(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1],
                               d->geom_xpos[3 * g + 2]);
      const Eigen::Vector3d normal(d->geom_xmat[9 * g + 2], d->geom_xmat[9 * g + 5],
                                   d->geom_xmat[9 * g + 8]);
      const double eye_side = normal.dot(eye - at), centre_side = normal.dot(centre - at);
      if (!(eye_side * centre_side > 0 && std::abs(centre_side) > radius)) geoms_.push_back(g);
      continue;
    }
    // Every sight line, up to where it enters the sphere, lies within `radius` of the segment
    // from the eye to the centre: a surface farther than that from the segment cannot hide it.
    const Eigen::Vector3d p(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
    constexpr double kRounding = 1e-9;  // keeps the cull on the safe side of rounding
    const double t = std::clamp((p - eye).dot(axis) / length2, 0.0, 1.0);
    // The bounding sphere first (cheap); a capsule's own axis then, exactly.
    if ((eye + t * axis - p).norm() > m->geom_rbound[g] + radius + kRounding) continue;
    if (type == mjGEOM_CAPSULE) {  // its axis segment, exactly (the limbs: a third of the bound)
      const Eigen::Vector3d half = m->geom_size[3 * g + 1] *
                                   Eigen::Vector3d(d->geom_xmat[9 * g + 2], d->geom_xmat[9 * g + 5],
                                                   d->geom_xmat[9 * g + 8]);
      if (SegmentDistance(eye, centre, p - half, p + half) >
          m->geom_size[3 * g] + radius + kRounding) {
        continue;
      }
    }
    geoms_.push_back(g);
  }
}

double SightCone::FirstHit(const Eigen::Vector3d& eye, const Eigen::Vector3d& unit,
                           int* geom) const {
  if (fallback_) return FirstSurfaceHit(m_, d_, eye, unit, geom);
  double best = -1;
  int best_geom = -1;
  for (int g : geoms_) {
    const double t = mju_rayGeom(d_->geom_xpos + 3 * g, d_->geom_xmat + 9 * g,
                                 m_->geom_size + 3 * g, eye.data(), unit.data(), m_->geom_type[g]);
    if (t >= 0 && (best < 0 || t < best)) {
      best = t;
      best_geom = g;
    }
  }
  if (geom != nullptr) *geom = best_geom;
  return best;
}

std::vector<std::vector<MarkerView>> ObserveMarkers(const HumanoidModel& model, const mjData* data,
                                                    const recon::Rig& rig,
                                                    const std::vector<Eigen::Vector3d>& markers) {
  const mjModel* m = model.model();
  static const std::vector<Eigen::Vector3d> coarse = SunflowerPattern(kSightLines),
                                            fine = SunflowerPattern(kFineSightLines),
                                            rim = RimPattern(kRimSightLines);
  std::vector<std::vector<MarkerView>> out(rig.cameras.size());
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const recon::RigCamera& cam = rig.cameras[c];
    const Eigen::Vector3d eye = cam.CenterInWorld();
    const Eigen::Matrix3d world_from_cam =
        cam.cam_from_world.rotation.conjugate().toRotationMatrix();
    out[c].resize(markers.size());
    for (size_t k = 0; k < markers.size(); ++k) {
      MarkerView& view = out[c][k];
      const double r = model.marker_radius(static_cast<int>(k));
      const Eigen::Vector3d p = cam.cam_from_world * markers[k];
      view.depth_m = p.z();
      if (p.z() <= 0.05) continue;
      view.pixel = recon::ImgFromCam(cam.intrinsics, p);
      view.diameter_px = 2 * cam.intrinsics.fx() * r / p.z();
      const int w = cam.intrinsics.width, h = cam.intrinsics.height;
      view.in_view = view.pixel.x() >= 0 && view.pixel.y() >= 0 && view.pixel.x() <= w - 1 &&
                     view.pixel.y() <= h - 1;
      if (!view.in_view) continue;
      // Sight lines to kSightLines points spread evenly over the disk the camera sees (a
      // sunflower pattern, equal area per line); a line is clear when nothing is hit before it
      // enters the sphere (2 mm tolerance, as in image formation).
      const Eigen::Vector3d to_centre = markers[k] - eye;
      const Eigen::Vector3d axis = to_centre.normalized();
      const Eigen::Vector3d e1 = axis.cross(world_from_cam.col(1)).normalized();
      const Eigen::Vector3d e2 = axis.cross(e1);
      const SightCone candidates(m, data, eye, markers[k], r);
      if (candidates.clear()) {  // nothing near the sight lines: every one is clear
        view.visible_fraction = 1;
        view.visible = true;
        continue;
      }
      // Occluders met by the coarse lines: two or more may leave a gap between them.
      int first_occluder = -1;
      bool several_occluders = false;
      auto clear = [&](const Eigen::Vector3d& offset) {
        const Eigen::Vector3d unit = (to_centre + offset).normalized();
        const double b = unit.dot(to_centre);
        const double entry =
            b - std::sqrt(std::max(0.0, b * b - (to_centre.squaredNorm() - r * r)));
        int geom = -1;
        const double hit = candidates.FirstHit(eye, unit, &geom);
        const bool is_clear = hit < 0 || hit > entry - 0.002;
        if (!is_clear) {
          if (first_occluder < 0) first_occluder = geom;
          several_occluders = several_occluders || geom != first_occluder;
        }
        return is_clear;
      };
      // Share of `lines` sight lines, evenly spread over the disk (sunflower pattern).
      auto disk_share = [&](const std::vector<Eigen::Vector3d>& pattern) {
        int n = 0;
        for (const Eigen::Vector3d& q : pattern)
          n += clear(r * q.z() * (q.x() * e1 + q.y() * e2)) ? 1 : 0;
        return static_cast<float>(n) / static_cast<float>(pattern.size());
      };
      // Share of sight lines on a ring just inside the rim, where slivers show first.
      auto rim_share = [&]() { return disk_share(rim); };
      view.visible_fraction = disk_share(coarse);
      // Partly hidden, a sliver at the rim, or hidden by several surfaces that may leave a gap
      // between them narrower than the coarse lines' spacing: measure finer.
      const bool whole = view.visible_fraction == 0.0f || view.visible_fraction == 1.0f;
      if (!whole || several_occluders || rim_share() != view.visible_fraction) {
        view.visible_fraction = disk_share(fine);
      }
      view.visible = view.visible_fraction >= 0.5f;
    }
    // Two markers whose images come within 5 px, one of them at least partly visible, are
    // both flagged merged: their blobs join through the PSF tails.
    for (size_t a = 0; a < markers.size(); ++a) {
      for (size_t b = a + 1; b < markers.size(); ++b) {
        MarkerView& va = out[c][a];
        MarkerView& vb = out[c][b];
        if (!va.in_view || !vb.in_view || (va.visible_fraction == 0 && vb.visible_fraction == 0))
          continue;
        if ((va.pixel - vb.pixel).norm() < 0.5 * (va.diameter_px + vb.diameter_px) + 5.0) {
          va.merged = vb.merged = true;
        }
      }
    }
  }
  return out;
}

}  // namespace mocap::sim
