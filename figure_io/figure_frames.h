#pragma once
// What the BVH and glTF writers share (internal to figure_io): the one axis conversion, the
// figure's tree walked parents first, leaf end points, and the rule for frames not solved.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "ik/figure.h"

namespace mocap::figure_io {

// file_from_world: our world (Z up, X forward, Y left) to the files' Y-up axes (X left, Y up,
// Z forward: glTF's, whose assets face +Z; most BVH readers assume Y up). A proper rotation (a
// cyclic permutation): file (x, y, z) = ours (y, z, x).
Eigen::Matrix3d FileFromWorld();
Eigen::Vector3d ToFile(const Eigen::Vector3d& v);
// A rotation written in the file's axes: C q C^T, as unit quaternion.
Eigen::Quaterniond ToFile(const Eigen::Quaterniond& q);

// Children of every segment, in figure order.
std::vector<std::vector<int>> Children(const ik::Figure& figure);
// Segments depth first from the root (the BVH hierarchy's order, which its MOTION lines follow).
std::vector<int> DepthFirst(const ik::Figure& figure);

// A leaf segment's far end in its own frame (our axes, m): the mean of its markers farthest from
// its joint centre (those within 10% of the farthest: a foot's toe, a hand's finger marker, the
// middle of the front head markers); a leaf without markers continues its parent's direction
// for half its own length.
Eigen::Vector3d EndPoint(const ik::Figure& figure, int segment);

// The pose each frame shows: a frame whose Pose has no rotations (not solved) repeats the last
// solved one before it; frames before the first solved one take that one. Throws InputError
// (naming `path` and the frame) when no frame is solved, a pose has the wrong number of
// rotations or is not finite, or rate_hz is not positive and finite. Pointers into `poses`.
std::vector<const ik::Pose*> FramePoses(const ik::Figure& figure,
                                        const std::vector<ik::Pose>& poses, double rate_hz,
                                        const std::string& path);

}  // namespace mocap::figure_io
