#pragma once
// Labels from the start pose: the subject stands with arms spread anywhere in the volume,
// facing any way, 1.4 to 2.1 m tall. The marker set's positions in that pose (the template, for
// the reference figure at the origin facing +X) are fitted to the reconstructed points by a
// similarity (scale, heading, position): first guesses from the points' height and the line of
// the arms (both ways round), refined by ICP with one-to-one assignment.

#include <Eigen/Core>
#include <optional>
#include <vector>

namespace mocap::recon {

struct TPoseOptions {
  double max_rms_m = 0.03;                   // matched markers fit the scaled template this well
  double gate_m = 0.12;                      // a point further than this from its marker is not it
  double min_matched_share = 0.85;           // of the template's markers
  double min_scale = 0.8, max_scale = 1.26;  // subject height / template height (1.36 .. 2.14 m)
};

struct TPoseMatch {
  std::vector<int> point_of_marker;  // (markers) index into the points, or -1
  int matched = 0;
  double rms_m = 0;
  double scale = 1;  // subject / template
};

// nullopt when no fit meets the options (not in the start pose, too few points...).
std::optional<TPoseMatch> LabelFromTPose(const std::vector<Eigen::Vector3d>& points,
                                         const std::vector<Eigen::Vector3d>& tpose_template,
                                         const TPoseOptions& options = {});

}  // namespace mocap::recon
