#pragma once
// The figure's joints per frame as CSV, written as frames come (an interrupted session keeps
// every whole row):
//
//   joints.csv:         frame,<the 34 DOF names, Pose::Dofs order>,residual_rms_mm
//                       (metres and radians, ik/figure.h's convention; the IK's marker residual)
//   joint_centres.csv:  frame,<segment>_x,<segment>_y,<segment>_z,...  (each segment's origin,
//                       its proximal joint centre, world metres)

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "ik/figure_solver.h"

namespace mocap::figure_io {

class JointsCsvWriter {
 public:
  // `figure` gives the column layout (the same tree for every subject). RuntimeFailure naming
  // the path when a file cannot be made. An empty `centres_path`: no joint_centres.csv.
  JointsCsvWriter(const std::string& joints_path, const std::string& centres_path,
                  const ik::Figure& figure);
  void Append(int64_t frame_id, const ik::IkResult& result);

 private:
  const ik::Figure& figure_;
  std::ofstream joints_, centres_;
};

// joint_centres.csv read back (the viewer draws the figure from it): the segments its header
// names, and each row's frame id and centres.
struct JointCentresTrack {
  std::vector<std::string> segments;
  std::vector<int64_t> frames;                        // ascending
  std::vector<std::vector<Eigen::Vector3d>> centres;  // (frames) x (segments), world metres
};
// InputError naming the file and line: a header that is not frame,<s>_x,<s>_y,<s>_z...; a row
// with another column count, a field that is not a finite number, frames not ascending. A last
// row cut short (a session interrupted while writing it) is dropped.
JointCentresTrack ReadJointCentresCsv(const std::string& path);

}  // namespace mocap::figure_io
