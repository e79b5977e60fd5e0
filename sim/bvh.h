// Biovision BVH motion files as plain value types.
//
// The parser is the trust boundary for motion data coming from disk, so it
// validates everything and reports every problem as a one-line
// mocap::InputError naming the file and line; code downstream of a BvhClip
// returned by ParseBvh may assume its structure is consistent.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <string_view>
#include <vector>

namespace mocap::sim {

// One animated degree of freedom; the order within a joint is significant.
enum class BvhChannel { kXposition, kYposition, kZposition, kXrotation, kYrotation, kZrotation };

// A skeleton joint as declared by ROOT or JOINT.
struct BvhJoint {
  // Joint name as in the file ("End Site" children are not joints).
  std::string name;
  // Index into BvhClip::joints, -1 for the root; always less than own index.
  int parent = -1;
  // OFFSET, in file units.
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  // Channels in file order, which is also the rotation composition order.
  std::vector<BvhChannel> channels;
  // Index of this joint's first value within a frame row.
  int channel_offset = 0;
  // Whether the joint ends in an End Site (kept so FormatBvh can round-trip).
  bool has_end_site = false;
  // End Site OFFSET; only meaningful when has_end_site.
  Eigen::Vector3d end_site_offset = Eigen::Vector3d::Zero();
};

// A parsed BVH file: skeleton plus raw per-frame channel values.
struct BvhClip {
  // Depth-first file order, root first, so parents precede children.
  std::vector<BvhJoint> joints;
  // Seconds between frames; positive for parsed clips.
  double frame_time_s = 0.0;
  // Values per frame row.
  int num_channels = 0;
  // (frames x num_channels), raw file values (degrees, file units).
  std::vector<std::vector<double>> frames;

  // Index of the joint with this name, or -1.
  int FindJoint(const std::string& name) const;
  // Local rotation of joint j in frame f: the product of its rotation
  // channels in file order (BVH convention: R = R_c1 * R_c2 * R_c3,
  // intrinsic, degrees in file), identity if none. Throws std::out_of_range
  // for bad indices since that is a caller bug, not bad input.
  Eigen::Quaterniond LocalRotation(int frame, int joint) const;
  // Local translation of joint j in frame f: OFFSET plus any position
  // channels. Throws std::out_of_range for bad indices.
  Eigen::Vector3d LocalTranslation(int frame, int joint) const;
  // World (file frame) position of every joint's origin in frame f, by
  // forward kinematics. Throws std::out_of_range for a bad frame index.
  std::vector<Eigen::Vector3d> JointPositions(int frame) const;
};

// Parses BVH text; `source_name` is used in error messages (usually the file
// path). Throws mocap::InputError on any malformed input.
BvhClip ParseBvh(std::string_view text, const std::string& source_name);

// Reads and parses a BVH file; a missing/unreadable file is an InputError
// naming the path.
BvhClip LoadBvh(const std::string& path);

// Writes a clip as BVH text that ParseBvh reads back to an identical clip
// (numbers use shortest round-trip form). Throws std::invalid_argument if the
// clip cannot be expressed as BVH (bad parent order, names with whitespace,
// rows shorter than the channel layout), since such clips are caller bugs.
std::string FormatBvh(const BvhClip& clip);

}  // namespace mocap::sim
