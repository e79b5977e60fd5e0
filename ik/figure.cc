#include "ik/figure.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace mocap::ik {
namespace {

constexpr double kDeg = M_PI / 180.0;

Segment Make(const std::string& name, const std::string& joint, int parent, JointKind kind,
             Eigen::Vector3d offset, Eigen::Vector3d axis = Eigen::Vector3d::UnitY(),
             double lower_deg = 0, double upper_deg = 0) {
  Segment s;
  s.name = name;
  s.joint = joint;
  s.parent = parent;
  s.kind = kind;
  s.offset = offset;
  s.axis = axis;
  s.lower = lower_deg * kDeg;
  s.upper = upper_deg * kDeg;
  return s;
}

}  // namespace

int Segment::dofs() const {
  switch (kind) {
    case JointKind::kFree:
      return 6;
    case JointKind::kBall:
      return 3;
    case JointKind::kHinge:
      return 1;
    case JointKind::kTwoHinges:
      return 2;
  }
  return 0;
}

Figure Figure::Reference(const MarkerSet& markers) {
  using V = Eigen::Vector3d;
  using K = JointKind;
  Figure f;
  f.marker_set = markers.name;
  // The paper's figure at 1.70 m: the proportions models/humanoid.xml is drawn to (a test checks
  // that the two agree), so that the twin's subject is this figure scaled.
  auto& s = f.segments;
  s.push_back(Make("pelvis", "root", -1, K::kFree, V(0, 0, 0.90)));
  s.push_back(Make("chest", "lumbar", 0, K::kBall, V(0, 0, 0.12), V::UnitY(), 0, 60));
  s.push_back(Make("head", "neck", 1, K::kBall, V(0, 0, 0.40), V::UnitY(), 0, 70));
  for (const double side : {1.0, -1.0}) {
    const std::string l = side > 0 ? "_l" : "_r";
    const int chest = 1;
    const int upper = static_cast<int>(s.size());
    s.push_back(Make("upperarm" + l, "shoulder" + l, chest, K::kBall, V(0, 0.19 * side, 0.36),
                     V::UnitY(), 0, 170));
    s.push_back(Make("forearm" + l, "elbow" + l, upper, K::kHinge, V(0, 0.29 * side, 0),
                     V(0, 0, -side), 0, 150));
    s.push_back(Make("hand" + l, "wrist" + l, upper + 1, K::kHinge, V(0, 0.25 * side, 0),
                     V(-side, 0, 0), -70, 80));
  }
  for (const double side : {1.0, -1.0}) {
    const std::string l = side > 0 ? "_l" : "_r";
    const int thigh = static_cast<int>(s.size());
    s.push_back(
        Make("thigh" + l, "hip" + l, 0, K::kBall, V(0, 0.085 * side, 0), V::UnitY(), 0, 125));
    s.push_back(
        Make("shank" + l, "knee" + l, thigh, K::kHinge, V(0, 0, -0.42), V::UnitY(), 0, 150));
    Segment foot = Make("foot" + l, "ankle_flex" + l, thigh + 1, K::kTwoHinges, V(0, 0, -0.40),
                        V::UnitY(), -30, 50);
    foot.joint2 = "ankle_inv" + l;
    foot.axis2 = V(-side, 0, 0);
    foot.lower2 = -25 * kDeg;
    foot.upper2 = 25 * kDeg;
    s.push_back(foot);
  }
  for (const MarkerSpec& m : markers.markers) {
    const int seg = f.Find(m.body);
    if (seg < 0)
      throw InputError("marker set '" + markers.name + "': marker " + m.name + " sits on '" +
                       m.body + "', which the figure does not have");
    f.markers.push_back({m.name, seg, m.offset});
  }
  return f;
}

int Figure::Find(const std::string& segment_name) const {
  for (size_t i = 0; i < segments.size(); ++i) {
    if (segments[i].name == segment_name) return static_cast<int>(i);
  }
  return -1;
}

int Figure::num_dofs() const {
  int n = 0;
  for (const Segment& s : segments) n += s.dofs();
  return n;
}

std::vector<std::string> Figure::DofNames() const {
  std::vector<std::string> names;
  for (const Segment& s : segments) {
    switch (s.kind) {
      case JointKind::kFree:
        for (const char* c : {"_x", "_y", "_z", "_rx", "_ry", "_rz"}) names.push_back(s.joint + c);
        break;
      case JointKind::kBall:
        for (const char* c : {"_x", "_y", "_z"}) names.push_back(s.joint + c);
        break;
      case JointKind::kHinge:
        names.push_back(s.joint);
        break;
      case JointKind::kTwoHinges:
        names.push_back(s.joint);
        names.push_back(s.joint2);
        break;
    }
  }
  return names;
}

Pose Figure::ZeroPose(const Eigen::Vector3d& root_position) const {
  Pose p;
  p.root_position = root_position;
  p.rotation.assign(segments.size(), Eigen::Quaterniond::Identity());
  return p;
}

PoseInWorld Figure::Place(const Pose& pose) const {
  MOCAP_CHECK(pose.rotation.size() == segments.size());
  PoseInWorld w;
  const size_t n = segments.size();
  w.rotation.resize(n);
  w.joint_centre.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const Segment& s = segments[i];
    if (s.parent < 0) {
      w.rotation[i] = pose.rotation[i];
      w.joint_centre[i] = pose.root_position;
    } else {
      w.rotation[i] = w.rotation[s.parent] * pose.rotation[i];
      w.joint_centre[i] = w.joint_centre[s.parent] + w.rotation[s.parent] * s.offset;
    }
  }
  w.marker.resize(markers.size());
  for (size_t m = 0; m < markers.size(); ++m) {
    const FigureMarker& fm = markers[m];
    w.marker[m] = w.joint_centre[fm.segment] + w.rotation[fm.segment] * fm.offset;
  }
  return w;
}

std::vector<double> Pose::Dofs(const Figure& figure) const {
  std::vector<double> dofs;
  dofs.reserve(34);
  for (size_t i = 0; i < figure.segments.size(); ++i) {
    const Segment& s = figure.segments[i];
    switch (s.kind) {
      case JointKind::kFree: {
        for (int k = 0; k < 3; ++k) dofs.push_back(root_position[k]);
        const Eigen::Vector3d a = XyzAngles(rotation[i].toRotationMatrix());
        for (int k = 0; k < 3; ++k) dofs.push_back(a[k]);
        break;
      }
      case JointKind::kBall: {
        const Eigen::Vector3d a = XyzAngles(rotation[i].toRotationMatrix());
        for (int k = 0; k < 3; ++k) dofs.push_back(a[k]);
        break;
      }
      case JointKind::kHinge:
        dofs.push_back(TwistAngle(rotation[i], s.axis));
        break;
      case JointKind::kTwoHinges: {
        const double first = TwistAngle(rotation[i], s.axis);
        const Eigen::Quaterniond rest =
            Eigen::Quaterniond(Eigen::AngleAxisd(-first, s.axis)) * rotation[i];
        dofs.push_back(first);
        dofs.push_back(TwistAngle(rest, s.axis2));
        break;
      }
    }
  }
  return dofs;
}

Pose Pose::FromDofs(const Figure& figure, const std::vector<double>& dofs) {
  if (static_cast<int>(dofs.size()) != figure.num_dofs()) {
    throw InputError("a pose of figure '" + figure.marker_set + "' needs " +
                     std::to_string(figure.num_dofs()) + " DOF, got " +
                     std::to_string(dofs.size()));
  }
  Pose pose;
  size_t k = 0;
  auto angles = [&] {
    const Eigen::Vector3d a(dofs[k], dofs[k + 1], dofs[k + 2]);
    k += 3;
    return Eigen::Quaterniond(FromXyzAngles(a));
  };
  for (const Segment& s : figure.segments) {
    switch (s.kind) {
      case JointKind::kFree:
        pose.root_position = Eigen::Vector3d(dofs[0], dofs[1], dofs[2]);
        k = 3;
        pose.rotation.push_back(angles());
        break;
      case JointKind::kBall:
        pose.rotation.push_back(angles());
        break;
      case JointKind::kHinge:
        pose.rotation.emplace_back(Eigen::AngleAxisd(dofs[k++], s.axis));
        break;
      case JointKind::kTwoHinges: {
        const Eigen::AngleAxisd first(dofs[k], s.axis), second(dofs[k + 1], s.axis2);
        k += 2;
        pose.rotation.push_back(Eigen::Quaterniond(first * second));
        break;
      }
    }
  }
  return pose;
}

Eigen::Vector3d XyzAngles(const Eigen::Matrix3d& r) {
  // R = Rx(a) Ry(b) Rz(c): r(0,2) = sin b, r(1,2) = -sin a cos b, r(2,2) = cos a cos b,
  // r(0,1) = -cos b sin c, r(0,0) = cos b cos c.
  const double b = std::asin(std::clamp(r(0, 2), -1.0, 1.0));
  const double a = std::atan2(-r(1, 2), r(2, 2));
  const double c = std::atan2(-r(0, 1), r(0, 0));
  return {a, b, c};
}

Eigen::Matrix3d FromXyzAngles(const Eigen::Vector3d& angles) {
  return (Eigen::AngleAxisd(angles[0], Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(angles[1], Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(angles[2], Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

double TwistAngle(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& axis) {
  // Swing-twist decomposition: the twist's quaternion is the rotation's projected on the axis.
  // q and -q are one rotation: take w >= 0 so that the angle lies in [-pi, pi].
  const double sign = rotation.w() < 0 ? -1.0 : 1.0;
  return 2.0 * std::atan2(sign * rotation.vec().dot(axis), sign * rotation.w());
}

}  // namespace mocap::ik
