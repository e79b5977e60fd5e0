#pragma once
// BVH (Biovision hierarchy) files of the figure's motion, for animation tools (Blender,
// MotionBuilder, ...).
//
//  - HIERARCHY: ROOT pelvis, one JOINT per segment named by the segment, OFFSET = the segment's
//    joint centre in its parent's frame (the subject's `Segment::offset`); each leaf ends in an
//    End Site at its farthest markers (toe, finger, front of the head; see
//    figure_io/figure_frames.h).
//  - Axes: Y up. File (x, y, z) = our world's (y, z, x): X left, Y up, Z forward (the figure
//    faces +Z in its zero pose). Rotations are conjugated the same way, so every segment frame
//    is still parallel to the file's axes in the zero pose.
//  - Units: `units_per_metre` (centimetres by default, as most BVH files); angles in degrees.
//  - Channels: the root "Xposition Yposition Zposition Zrotation Xrotation Yrotation" (position
//    in the file's axes, ROOT OFFSET 0 0 0 so the channels are the pelvis origin itself), every
//    other joint "Zrotation Xrotation Yrotation". Under the standard convention (child =
//    parent * T(offset) * Rz * Rx * Ry, the listed order) this reproduces the poses exactly;
//    file Z, X, Y are our X, Y, Z, so the three values are Pose::Dofs' intrinsic X-Y-Z angles
//    up to the choice among equal rotations (each frame's is the one nearest the previous
//    frame's, so curves do not jump by 360 deg). A hinge has one non-zero angle.
//  - MOTION: one line per pose, Frame Time = 1 / rate_hz. A frame that was not solved (a Pose
//    with no rotations) repeats the previous solved pose; frames before the first solved one
//    show that one.

#include <string>
#include <vector>

#include "ik/figure.h"

namespace mocap::figure_io {

struct BvhOptions {
  double units_per_metre = 100;  // 100: centimetres (most BVH files and readers), 1: metres
  std::string Validate() const;  // empty when valid
};

// Writes `poses` (one per frame, at rate_hz) of `figure` to `path`. InputError (naming the
// path and the frame) on bad arguments (see figure_io/figure_frames.h); RuntimeFailure when
// the file cannot be written.
void WriteBvh(const std::string& path, const ik::Figure& figure, const std::vector<ik::Pose>& poses,
              double rate_hz, const BvhOptions& options = {});

}  // namespace mocap::figure_io
