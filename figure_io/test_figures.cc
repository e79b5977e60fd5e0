#include "figure_io/test_figures.h"

#include <cstdlib>

#include "core/marker_set.h"
#include "figure_io/sample_motion.h"

namespace mocap::figure_io {

std::string Root() {
  const char* root = std::getenv("MOCAP_ROOT");
  return root != nullptr ? root : ".";
}

Eigen::Vector3d YUp(const Eigen::Vector3d& v) { return {v.y(), v.z(), v.x()}; }
Eigen::Matrix3d YUp(const Eigen::Matrix3d& r) {
  Eigen::Matrix3d c;
  c << 0, 1, 0, 0, 0, 1, 1, 0, 0;
  return c * r * c.transpose();
}

double AngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

ik::Figure Subject() {
  ik::Figure figure = ik::Figure::Reference(MarkerSet::Load(Root() + "/models/markers.yaml"));
  for (ik::Segment& s : figure.segments) s.offset *= 1.07;
  for (ik::FigureMarker& m : figure.markers) m.offset *= 1.07;
  figure.segments[figure.Find("forearm_l")].offset.y() += 0.02;
  return figure;
}

std::vector<ik::Pose> Poses(const ik::Figure& figure) {
  std::vector<ik::Pose> poses = SamplePoses(figure, kFrames, kRate);
  for (int f = kGapFrom; f < kGapTo; ++f) poses[f] = ik::Pose{};
  return poses;
}

const ik::Pose& Shown(const std::vector<ik::Pose>& poses, int f) {
  while (poses[f].rotation.empty()) --f;
  return poses[f];
}

}  // namespace mocap::figure_io
