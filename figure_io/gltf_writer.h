#pragma once
// glTF 2.0 binary files (.glb) of the figure's motion and, optionally, the markers: for any
// glTF viewer or tool (Blender, three.js, the Khronos sample viewer).
//
//  - Axes and units: glTF's, Y up, metres. The data are converted, no extra root node: file
//    (x, y, z) = our world's (y, z, x) (X left, Y up, Z forward; the figure faces +Z as glTF
//    assets do), rotations conjugated alike, the same conversion as the BVH files.
//  - Nodes: one per segment, named by it (several figures: NAME:segment), children as in the
//  figure; translation = the
//    segment's offset (the root's: the pelvis origin, animated), rotation = parent_from_segment
//    (animated). The nodes' static values are frame 0's. Each segment's mesh is an octahedral
//    "bone" from its joint centre to each child's (a leaf's: to its farthest markers), so a
//    viewer shows a stick figure; no skin.
//  - Markers (optional): a node "markers" holding one node per marker, named by it, with an
//    animated translation (world position) and an octahedron of `marker_radius_m`. A marker not
//    present keeps its last seen position (before it is first seen: its first) and is scaled
//    to 0 while hidden (a scale channel only for markers ever hidden; never seen: scale 0).
//  - Rigid bodies (optional): a node "bodies" holding one node per body, named by it, posed as
//    the body's own frame (animated translation and rotation: world from body) with a mesh of
//    bones from its origin to each of its markers. A body not placed holds its last placed pose
//    (before it is first placed: its first) and is scaled to 0 while not placed (a scale
//    channel only for bodies ever not placed; never placed: scale 0).
//  - One animation "motion", LINEAR samplers, keyframe i at i / rate_hz s, all sharing one
//    time accessor. Frames not solved repeat the previous solved pose (as in BVH files).
//  - One binary buffer; per-frame data stored once (one block of rotations, one of
//    translations, one of scales), buffer views 4-byte aligned, min/max on POSITION and
//    animation input. Checked by the Khronos validator (tools/gltf-validator/).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "ik/figure.h"

namespace mocap::figure_io {

struct MarkerSample {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // world, m (our Z-up axes)
  bool present = false;
};

// Marker positions to show beside the figure.
struct MarkerTracks {
  std::vector<std::string> names;                 // (markers)
  std::vector<std::vector<MarkerSample>> frames;  // (frames x markers); frames as the poses
};

// A rigid body's pose in one frame: world from body.
struct BodySample {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // its frame's origin, m (our Z-up axes)
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  // world from body
  bool placed = false;
};

// A rigid body to show beside the figures.
struct BodyTrack {
  std::string name;
  std::vector<Eigen::Vector3d> markers;  // in the body's frame, m: its mesh's bones end there
  std::vector<BodySample> frames;        // frames as the poses
};

struct GlbOptions {
  double marker_radius_m = 0.0125;  // the octahedron drawn per marker (a 25 mm marker)
  std::string Validate() const;     // empty when valid
};

// Writes `poses` (one per frame, at rate_hz) of `figure`, and `markers` when it has names, to
// `path`. InputError (naming the path and the frame or marker) on bad arguments: those of
// WriteBvh, and marker frames that do not match the poses or the names; RuntimeFailure when
// the file cannot be written.
void WriteGlb(const std::string& path, const ik::Figure& figure, const std::vector<ik::Pose>& poses,
              double rate_hz, const MarkerTracks& markers = {}, const GlbOptions& options = {});

// One subject's figure and motion, for a file of several.
struct FigureMotion {
  std::string name;  // the subject's: its nodes are NAME:segment
  ik::Figure figure;
  std::vector<ik::Pose> poses;  // one per frame, as WriteGlb's
};
// Several subjects' figures in one file (every one as many frames), each figure's nodes named
// NAME:segment, its roots in the scene; one figure is WriteGlb's file. `bodies`, each as many
// frames as the figures, under the node "bodies"; InputError where a body's frames do not
// match the poses or a placed pose is not finite.
void WriteGlb(const std::string& path, const std::vector<FigureMotion>& figures, double rate_hz,
              const MarkerTracks& markers = {}, const std::vector<BodyTrack>& bodies = {},
              const GlbOptions& options = {});

}  // namespace mocap::figure_io
