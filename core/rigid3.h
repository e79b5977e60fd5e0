#pragma once
// Rigid transforms named target_from_source (COLMAP's convention): a point p_in_source maps to
// p_in_target = target_from_source * p_in_source.

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace mocap {

// A rotation and a translation: p_target = rotation * p_source + translation.
struct Rigid3d {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  // Applies the transform to a point.
  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return rotation * p + translation; }
  // Composes: (a_from_b * b_from_c) is a_from_c.
  Rigid3d operator*(const Rigid3d& rhs) const {
    return {rotation * rhs.rotation, rotation * rhs.translation + translation};
  }
  // source_from_target.
  Rigid3d Inverse() const {
    const Eigen::Quaterniond inv = rotation.conjugate();
    return {inv, -(inv * translation)};
  }
  // The 3x4 matrix [R | t].
  Eigen::Matrix<double, 3, 4> ToMatrix() const {
    Eigen::Matrix<double, 3, 4> m;
    m.leftCols<3>() = rotation.toRotationMatrix();
    m.col(3) = translation;
    return m;
  }
};

// The rotation and translation (no scaling) that best move the points `from` onto `to`, least
// squares, as a 4x4 homogeneous matrix.
inline Eigen::Matrix4d RigidFit(const Eigen::Matrix3Xd& from, const Eigen::Matrix3Xd& to) {
  return Eigen::umeyama(from, to, /*with_scaling=*/false);
}

// The angle of the rotation between two orientations, degrees (0 .. 180).
inline double AngleBetweenDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b) * 180 / M_PI;
}

// The angle of a rotation matrix, radians (0 .. pi); one a little off a rotation (a product of
// fitted ones) is clamped rather than NaN.
inline double RotationAngleRad(const Eigen::Matrix3d& r) {
  return std::acos(std::clamp((r.trace() - 1) / 2, -1.0, 1.0));
}

}  // namespace mocap
