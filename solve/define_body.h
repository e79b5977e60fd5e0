#pragma once
// A rigid body's definition from a capture of it: `mocap body define` (apps/body_command.h).
// The body's markers are labeled in the file (a markers.csv, C3D or TRC of a few seconds of the
// object, still or moving); their layout is measured over every frame that shows them all
// measured (recon::MeasureRigidBody) and validated (recon::ValidateRigidBody).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "io/marker_recording.h"
#include "recon/rigid_body.h"

namespace mocap::solve {

struct DefineBodyOptions {
  std::string name;
  std::vector<std::string> labels;  // the body's markers, M1, M2, ... in this order; empty: all
  std::optional<Eigen::Vector3d> pivot_world;  // where the pivot was in the first whole frame
  double diameter_m = 0.014;
  // The markers' spread about their layout above this (RMS) is refused: a marker slipped, or
  // a label names a marker off the body. A capture's noise gives 0.1-0.3 mm.
  double max_spread_mm = 1.0;
};

// InputError naming `source` (the file) and what is wrong: a label the file lacks, fewer than
// three labels, no frame showing every marker measured, a spread past the limit, or a layout
// the tracker cannot tell apart.
recon::MeasuredBody DefineBody(const io::MarkerRecording& recording, const std::string& source,
                               const DefineBodyOptions& options);

}  // namespace mocap::solve
