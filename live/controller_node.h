#pragma once
// The figure controller rank of an MPI session (the paper's robot or CG-figure computer): every
// frame's joints from rank 0 (kTagJoints: frame id, the DOFs in ik::Pose::Dofs order, the IK
// residual), written to `out_dir`/controller_joints.csv as joints.csv is written, until rank 0's
// end message. A robot or a CG figure would be driven from here.

#include <string>

#include "core/marker_set.h"

namespace mocap::live {

// The joints' row width follows the figure of `markers`. MPI must be initialised.
void RunControllerNode(const MarkerSet& markers, const std::string& out_dir);

}  // namespace mocap::live
