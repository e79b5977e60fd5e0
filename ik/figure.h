#pragma once
// The human figure of the paper: 15 links, 34 DOF, as a tree of segments built from data
// (joint centres and marker offsets in segment frames), not read from the twin's MuJoCo model:
// a real subject is measured (ik/subject.h), not known in advance.
//
// Glossary and conventions
//  - Segment frame: origin at the segment's proximal joint centre; in the start pose (the zero
//    pose: standing, arms spread) every frame is parallel to the pelvis frame: X forward, Y left,
//    Z up. The root segment is the pelvis; its origin is midway between the hip centres.
//  - `offset` of a segment: its joint centre in its parent's frame (the parent's length vector).
//  - Joints: the root is free (position + orientation, 6 DOF); lumbar, neck, shoulders and hips
//    are balls (3 DOF each); elbows, wrists and knees hinges (1 DOF); each ankle is two hinges,
//    flexion then inversion (2 DOF). 6 + 6x3 + 6x1 + 2x2 = 34.
//  - A segment's rotation in a Pose is parent_from_segment (the root's: world_from_pelvis).
//    A hinge's angle turns about its axis, given in the segment's frame.
//  - The 34 DOF in order (`Pose::Dofs`): root position x y z (m), root orientation, then each
//    ball as three angles and each hinge as one, segments in figure order. Balls and the root's
//    orientation are intrinsic X-Y-Z angles: R = Rx(a) Ry(b) Rz(c) (radians).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "core/marker_set.h"

namespace mocap::ik {

enum class JointKind { kFree, kBall, kHinge, kTwoHinges };

// One link of the figure and the joint that attaches it to its parent.
struct Segment {
  std::string name;    // the marker set's body name (pelvis, thigh_l, ...)
  std::string joint;   // the joint's name (root, hip_l, ...); for two hinges,
  std::string joint2;  // ... and the second's (ankle_flex_l, ankle_inv_l)
  int parent = -1;     // index; parents come before children
  JointKind kind = JointKind::kBall;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // joint centre in the parent's frame, m
  Eigen::Vector3d axis = Eigen::Vector3d::UnitY();   // first hinge axis, segment frame
  Eigen::Vector3d axis2 = Eigen::Vector3d::UnitX();  // second hinge axis (two hinges)
  double lower = 0, upper = 0;    // first hinge's range, rad; a ball's cone half-angle in
                                  // `upper`
  double lower2 = 0, upper2 = 0;  // second hinge's range, rad
  int dofs() const;
};

// A marker as the figure wears it.
struct FigureMarker {
  std::string name;
  int segment = -1;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // in the segment's frame, m
};

// The figure's configuration: the root's position and every segment's rotation against its
// parent. For a hinge the rotation is about its axis only.
struct Pose {
  Eigen::Vector3d root_position = Eigen::Vector3d::Zero();  // pelvis origin, world, m
  std::vector<Eigen::Quaterniond> rotation;                 // (segments) parent_from_segment
  // The 34 DOF in the documented order (see the header comment).
  std::vector<double> Dofs(const struct Figure& figure) const;
  // The inverse: a pose from its DOF. InputError when there are not figure.num_dofs() of them.
  static Pose FromDofs(const struct Figure& figure, const std::vector<double>& dofs);
};

// Where everything is in the world for a pose.
struct PoseInWorld {
  std::vector<Eigen::Quaterniond> rotation;   // (segments) world_from_segment
  std::vector<Eigen::Vector3d> joint_centre;  // (segments) segment origins, world
  std::vector<Eigen::Vector3d> marker;        // (markers) world
};

struct Figure {
  std::string marker_set;             // the marker set it is dressed with
  std::vector<Segment> segments;      // parents first
  std::vector<FigureMarker> markers;  // marker-set order

  // The 15-link figure at the reference proportions (1.70 m), dressed with `markers` (their
  // offsets as the marker set gives them). InputError when a marker sits on a body the figure
  // does not have.
  static Figure Reference(const MarkerSet& markers);
  int Find(const std::string& segment_name) const;  // index or -1
  int num_dofs() const;                             // 34
  // Names of the 34 DOF, in Pose::Dofs order (root_x, ..., hip_l_x, knee_l, ...).
  std::vector<std::string> DofNames() const;
  // Segment lengths: |offset| of every segment but the root (m).
  double Length(int segment) const { return segments[segment].offset.norm(); }
  // The zero pose (the start pose at the origin; root at `root_position`).
  Pose ZeroPose(const Eigen::Vector3d& root_position = Eigen::Vector3d::Zero()) const;
  // Forward kinematics.
  PoseInWorld Place(const Pose& pose) const;
};

// Intrinsic X-Y-Z angles of a rotation (R = Rx(a) Ry(b) Rz(c)) and back.
Eigen::Vector3d XyzAngles(const Eigen::Matrix3d& rotation);
Eigen::Matrix3d FromXyzAngles(const Eigen::Vector3d& angles);
// Angle of a rotation about `axis` (unit) after removing any swing away from it (twist).
double TwistAngle(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& axis);

}  // namespace mocap::ik
