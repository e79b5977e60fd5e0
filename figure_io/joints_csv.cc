#include "figure_io/joints_csv.h"

#include <sstream>

#include "core/error.h"

namespace mocap::figure_io {

JointsCsvWriter::JointsCsvWriter(const std::string& joints_path, const std::string& centres_path, const ik::Figure& figure)
    : figure_(figure), joints_(joints_path) {
  if (!joints_) throw RuntimeFailure(joints_path + ": cannot write");
  joints_ << "frame";
  for (const std::string& name : figure.DofNames()) joints_ << "," << name;
  joints_ << ",residual_rms_mm\n";
  if (centres_path.empty()) return;
  centres_.open(centres_path);
  if (!centres_) throw RuntimeFailure(centres_path + ": cannot write");
  centres_ << "frame";
  for (const ik::Segment& seg : figure.segments) centres_ << "," << seg.name << "_x," << seg.name << "_y," << seg.name << "_z";
  centres_ << "\n";
}

void JointsCsvWriter::Append(int64_t frame_id, const ik::IkResult& result) {
  // Each row is formed whole and written with one call, then flushed.
  std::ostringstream row;
  row.precision(10);
  row << frame_id;
  for (const double v : result.pose.Dofs(figure_)) row << "," << v;
  row << "," << result.marker_rms_m * 1000 << "\n";
  joints_ << row.str() << std::flush;
  if (!centres_.is_open()) return;
  std::ostringstream c;
  c.precision(10);
  c << frame_id;
  for (const Eigen::Vector3d& p : result.placed.joint_centre) c << "," << p.x() << "," << p.y() << "," << p.z();
  c << "\n";
  centres_ << c.str() << std::flush;
}

}  // namespace mocap::figure_io
