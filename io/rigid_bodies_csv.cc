#include "io/rigid_bodies_csv.h"

#include <sstream>

#include "core/error.h"

namespace mocap::io {

RigidBodiesCsvWriter::RigidBodiesCsvWriter(const std::string& path, std::vector<std::string> bodies)
    : path_(path), bodies_(std::move(bodies)), out_(path) {
  if (!out_) throw RuntimeFailure(path + ": cannot write");
  out_ << "frame,time_s,body,state,x_m,y_m,z_m,qw,qx,qy,qz,residual_mm,markers_seen\n";
}

void RigidBodiesCsvWriter::Append(int64_t frame_id, double time_s,
                                  const std::vector<recon::BodyPose>& poses) {
  MOCAP_CHECK(poses.size() == bodies_.size());
  std::ostringstream rows;
  rows.precision(9);
  for (size_t b = 0; b < poses.size(); ++b) {
    const recon::BodyPose& p = poses[b];
    rows << frame_id << "," << time_s << "," << bodies_[b] << "," << recon::BodyStateName(p.state);
    if (recon::PlacesBody(p.state)) {
      const Eigen::Quaterniond& q = p.world_from_body.rotation;
      rows << "," << p.pivot.x() << "," << p.pivot.y() << "," << p.pivot.z() << "," << q.w() << ","
           << q.x() << "," << q.y() << "," << q.z() << "," << p.residual_mm;
    } else {
      rows << ",,,,,,,,";
    }
    rows << "," << p.markers_seen << "\n";
  }
  out_ << rows.str();
  if (!out_) throw RuntimeFailure(path_ + ": cannot write");
}

void RigidBodiesCsvWriter::Close() {
  if (out_.is_open()) out_.close();
}

}  // namespace mocap::io
