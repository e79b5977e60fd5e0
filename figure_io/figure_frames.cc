#include "figure_io/figure_frames.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace mocap::figure_io {

Eigen::Matrix3d FileFromWorld() {
  Eigen::Matrix3d c;
  c << 0, 1, 0,  //
      0, 0, 1,   //
      1, 0, 0;
  return c;
}

Eigen::Vector3d ToFile(const Eigen::Vector3d& v) { return FileFromWorld() * v; }

Eigen::Quaterniond ToFile(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d c = FileFromWorld();
  return Eigen::Quaterniond(c * q.normalized().toRotationMatrix() * c.transpose()).normalized();
}

std::vector<std::vector<int>> Children(const ik::Figure& figure) {
  std::vector<std::vector<int>> children(figure.segments.size());
  for (size_t i = 0; i < figure.segments.size(); ++i) {
    const int parent = figure.segments[i].parent;
    if (parent >= 0) children[parent].push_back(static_cast<int>(i));
  }
  return children;
}

std::vector<int> DepthFirst(const ik::Figure& figure) {
  const auto children = Children(figure);
  std::vector<int> order, stack;
  for (size_t i = 0; i < figure.segments.size(); ++i) {
    if (figure.segments[i].parent < 0) stack.push_back(static_cast<int>(i));
  }
  MOCAP_CHECK(stack.size() == 1);  // one root: the pelvis
  while (!stack.empty()) {
    const int s = stack.back();
    stack.pop_back();
    order.push_back(s);
    for (auto c = children[s].rbegin(); c != children[s].rend(); ++c) stack.push_back(*c);
  }
  return order;
}

Eigen::Vector3d EndPoint(const ik::Figure& figure, int segment) {
  double farthest = 0;
  for (const ik::FigureMarker& m : figure.markers) {
    if (m.segment == segment) farthest = std::max(farthest, m.offset.norm());
  }
  if (farthest == 0) return 0.5 * figure.segments[segment].offset;
  // The markers nearly as far as the farthest: a pair across the front of the head ends the
  // head midway between them rather than on one side.
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (const ik::FigureMarker& m : figure.markers) {
    if (m.segment == segment && m.offset.norm() >= 0.9 * farthest) {
      sum += m.offset;
      ++n;
    }
  }
  return sum / n;
}

std::vector<const ik::Pose*> FramePoses(const ik::Figure& figure,
                                        const std::vector<ik::Pose>& poses, double rate_hz,
                                        const std::string& path) {
  if (!(rate_hz > 0) || !std::isfinite(rate_hz)) {
    throw InputError(path + ": frame rate must be positive, got " + std::to_string(rate_hz) +
                     " Hz");
  }
  const ik::Pose* last = nullptr;
  std::vector<const ik::Pose*> shown(poses.size(), nullptr);
  for (size_t f = 0; f < poses.size(); ++f) {
    const ik::Pose& p = poses[f];
    if (!p.rotation.empty()) {
      const std::string where = path + ": frame " + std::to_string(f) + ": ";
      if (p.rotation.size() != figure.segments.size()) {
        throw InputError(where + "pose has " + std::to_string(p.rotation.size()) +
                         " rotations, the figure " + std::to_string(figure.segments.size()) +
                         " segments");
      }
      if (!p.root_position.allFinite()) throw InputError(where + "root position is not finite");
      for (size_t s = 0; s < p.rotation.size(); ++s) {
        if (!p.rotation[s].coeffs().allFinite() || p.rotation[s].norm() < 0.5) {
          throw InputError(where + "rotation of " + figure.segments[s].name + " is not a rotation");
        }
      }
      last = &p;
    }
    shown[f] = last;
  }
  if (last == nullptr)
    throw InputError(path + ": no solved pose among " + std::to_string(poses.size()) + " frames");
  const ik::Pose* first = nullptr;
  for (const ik::Pose* p : shown) {
    if (p != nullptr) {
      first = p;
      break;
    }
  }
  for (const ik::Pose*& p : shown) {
    if (p != nullptr) break;
    p = first;
  }
  return shown;
}

}  // namespace mocap::figure_io
