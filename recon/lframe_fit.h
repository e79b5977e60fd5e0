#pragma once
// The L-frame seen by calibrated cameras, fitted to its known shape: the world a calibration
// moves its rig into, checked before it is trusted.
//
// Each camera's image of the frame comes labeled by LabelLFrame, which tells the long arm's
// corner end from its far end by which one the short arm's marker lies nearer in the image. A
// camera that sees the frame low and foreshortened can see it the other way round. So the ends
// are not taken from the images: every pair of cameras says whether it sees them the same way
// round (the pairing whose rays meet), a spanning tree of the surest pairs makes the cameras
// agree, and the corner is then the triangulated end nearer the short arm's marker in metres.
// The fit is checked: the markers' residual, the corner's angle, and each camera's reprojection
// of the fitted frame (a camera that disagrees is left out of the alignment and named).

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/rigid3.h"
#include "recon/rig.h"

namespace mocap::recon {

using LFrameImage = std::array<Eigen::Vector2d, 4>;  // L0 (corner), L1, L2 (long arm), L3

struct LFrameLimits {
  double max_residual_mm = 2.0;      // RMS of the fitted markers from their known places
  double max_angle_error_deg = 0.5;  // the corner's measured angle against the known one
  double max_reprojection_px = 2.0;  // a camera's worst marker against the fitted frame
};

struct LFrameFit {
  bool fitted = false;       // three or more markers triangulated and fitted
  Rigid3d world_from_solve;  // the solve's frame into the L-frame's (the world)
  double residual_mm = 0;
  double angle_error_deg = 0;
  std::vector<int> relabeled;           // cameras whose image had the long arm's ends swapped
  std::vector<int> left_out;            // cameras that disagree with the fit (not in it)
  std::vector<double> reprojection_px;  // per camera: worst marker of the fitted frame (-1: none)
  std::string problem;                  // why the fit cannot be trusted; empty when it holds
};

// `images[c]` is camera c's labeled image of the frame (nullopt: it did not see it); `known` the
// markers' places in the L-frame's own frame (the world).
LFrameFit FitLFrame(const std::vector<RigCamera>& cameras,
                    const std::vector<std::optional<LFrameImage>>& images,
                    const std::array<Eigen::Vector3d, 4>& known, const LFrameLimits& limits = {});

}  // namespace mocap::recon
