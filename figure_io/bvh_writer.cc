#include "figure_io/bvh_writer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "core/error.h"
#include "figure_io/figure_frames.h"

namespace mocap::figure_io {
namespace {

constexpr double kDeg = 180.0 / M_PI;

// R = Rz(a) Rx(b) Ry(c): R(2,1) = sin b, R(0,1) = -sin a cos b, R(1,1) = cos a cos b,
// R(2,0) = -cos b sin c, R(2,2) = cos b cos c.
Eigen::Vector3d ZxyAngles(const Eigen::Matrix3d& r) {
  const double b = std::asin(std::clamp(r(2, 1), -1.0, 1.0));
  return {std::atan2(-r(0, 1), r(1, 1)), b, std::atan2(-r(2, 0), r(2, 2))};
}

double Nearest(double angle, double previous) {
  return angle + 2 * M_PI * std::round((previous - angle) / (2 * M_PI));
}

// Of the two angle triples of one rotation, (a, b, c) and (a + pi, pi - b, c + pi), each moved
// by whole turns, the one nearest the previous frame's.
Eigen::Vector3d Continue(const Eigen::Vector3d& angles, const Eigen::Vector3d& previous) {
  Eigen::Vector3d best = angles;
  double best_distance = INFINITY;
  for (const Eigen::Vector3d& candidate :
       {angles, Eigen::Vector3d(angles[0] + M_PI, M_PI - angles[1], angles[2] + M_PI)}) {
    Eigen::Vector3d c;
    for (int k = 0; k < 3; ++k) c[k] = Nearest(candidate[k], previous[k]);
    const double d = (c - previous).squaredNorm();
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  return best;
}

void Append(std::string& line, const char* format, double value) {
  char buffer[64];
  const int n = std::snprintf(buffer, sizeof(buffer), format, value);
  line.append(buffer, static_cast<size_t>(n));
}

void AppendVector(std::string& line, const Eigen::Vector3d& v) {
  for (int k = 0; k < 3; ++k) Append(line, k == 0 ? "%.6f" : " %.6f", v[k]);
}

class HierarchyWriter {
 public:
  HierarchyWriter(const ik::Figure& figure, double units)
      : figure_(figure), children_(Children(figure)), units_(units) {}

  void Joint(std::string& out, int s, int depth) const {
    const std::string indent(2 * static_cast<size_t>(depth), ' ');
    const ik::Segment& seg = figure_.segments[s];
    out += indent + (seg.parent < 0 ? "ROOT " : "JOINT ") + seg.name + "\n" + indent + "{\n";
    // The root's OFFSET is zero: its position channels are the pelvis origin.
    const Eigen::Vector3d offset = seg.parent < 0 ? Eigen::Vector3d(Eigen::Vector3d::Zero())
                                                  : Eigen::Vector3d(ToFile(seg.offset) * units_);
    out += indent + "  OFFSET ";
    AppendVector(out, offset);
    out += "\n" + indent + "  CHANNELS " +
           (seg.parent < 0 ? "6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
                           : "3 Zrotation Xrotation Yrotation\n");
    for (const int c : children_[s]) Joint(out, c, depth + 1);
    if (children_[s].empty()) {
      out += indent + "  End Site\n" + indent + "  {\n" + indent + "    OFFSET ";
      AppendVector(out, ToFile(EndPoint(figure_, s)) * units_);
      out += "\n" + indent + "  }\n";
    }
    out += indent + "}\n";
  }

 private:
  const ik::Figure& figure_;
  std::vector<std::vector<int>> children_;
  double units_;
};

}  // namespace

std::string BvhOptions::Validate() const {
  if (!(units_per_metre > 0) || !std::isfinite(units_per_metre)) {
    return "units_per_metre must be positive, got " + std::to_string(units_per_metre);
  }
  return "";
}

void WriteBvh(const std::string& path, const ik::Figure& figure, const std::vector<ik::Pose>& poses,
              double rate_hz, const BvhOptions& options) {
  if (const std::string e = options.Validate(); !e.empty()) throw InputError(path + ": " + e);
  const std::vector<const ik::Pose*> shown = FramePoses(figure, poses, rate_hz, path);
  const std::vector<int> order = DepthFirst(figure);

  std::ofstream file(path);
  if (!file) throw RuntimeFailure(path + ": cannot write BVH file");
  std::string text = "HIERARCHY\n";
  HierarchyWriter(figure, options.units_per_metre).Joint(text, order.front(), 0);
  text += "MOTION\nFrames: " + std::to_string(shown.size()) + "\n";
  Append(text, "Frame Time: %.9f\n", 1.0 / rate_hz);
  file << text;

  std::vector<Eigen::Vector3d> previous(figure.segments.size(), Eigen::Vector3d::Zero());
  std::string line;
  for (const ik::Pose* pose : shown) {
    line.clear();
    AppendVector(line, ToFile(pose->root_position) * options.units_per_metre);
    for (const int s : order) {
      const Eigen::Matrix3d r = ToFile(pose->rotation[s]).toRotationMatrix();
      previous[s] = Continue(ZxyAngles(r), previous[s]);
      line += ' ';
      AppendVector(line, previous[s] * kDeg);
    }
    line += '\n';
    file << line;
  }
  file.flush();
  if (!file) throw RuntimeFailure(path + ": write failed");
}

}  // namespace mocap::figure_io
