#pragma once
// The calibration tools' geometry (read from the same marker-set file the twin wears them from,
// models/calibration_tools.yaml) and how one camera's image of each is recognised and labeled.

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/marker_set.h"
#include "recon/observations.h"

namespace mocap::recon {

struct CalibrationTools {
  // Wand markers W0, W1, W2 along the wand's axis, metres from W0 (0 < W1 < W2, W1 nearer W0).
  std::array<double, 3> wand_offsets_m{0, 0.18, 0.5};
  // L-frame markers L0 (corner), L1, L2 (long arm, +X), L3 (short arm, +Y): their positions
  // in the world frame the calibration delivers (the L-frame defines it).
  std::array<Eigen::Vector3d, 4> lframe_m;
  double marker_diameter_m = 0.025;

  double wand_length_m() const { return wand_offsets_m[2]; }
  // From a marker set with markers W0..W2 on body "wand" (offsets on its +X axis) and L0..L3 on
  // body "lframe"; InputError naming the file and marker when the set does not describe them.
  static CalibrationTools FromMarkerSet(const MarkerSet& set, const std::string& file);
};

// Image of the wand in one camera: exactly three unmerged points on a line (within
// `line_tolerance_px` plus 1% of its length), at least `min_length_px` long, with the middle
// point dividing it as the wand does (within `ratio_tolerance`). Returns W0, W1, W2 pixels.
struct WandLabelOptions {
  double min_length_px = 25;
  double line_tolerance_px = 1.0;
  double ratio_tolerance = 0.1;
};
std::optional<std::array<Eigen::Vector2d, 3>> LabelWand(const std::vector<ImagePoint>& points,
                                                        const CalibrationTools& tools,
                                                        const WandLabelOptions& options = {});

// Image of the L-frame in one camera: exactly four unmerged points, three on a line (the long
// arm) and one off it (the short arm's end). Returns L0, L1, L2, L3 pixels.
std::optional<std::array<Eigen::Vector2d, 4>> LabelLFrame(const std::vector<ImagePoint>& points,
                                                          const CalibrationTools& tools);

}  // namespace mocap::recon
