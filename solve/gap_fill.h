#pragma once
// Gaps in a whole take's labeled markers, filled from the markers that move rigidly with each
// one: the offline counterpart of the tracker's fill (recon/marker_tracker.h, step 4), which
// can look both ways in time because the whole take is known.
//
// For a marker missing over frames a..b, seen at A = a - 1 and B = b + 1:
//  1. Donors: the other markers whose distance to it held steadiest in the second before A and
//     the second after B (spread, then nearness: a marker on its own segment, or on a joint
//     axis it sits across, keeps its distance within millimetres). Pivots: points fixed to a
//     rigid cluster (a segment's three or more markers) it kept a constant distance from over
//     those seconds (a joint centre: the knee marker's hip centre, on the pelvis), by a sphere
//     fit of its path in the cluster's frame.
//  2. A first guess: the donors seen at A and now (at most four, weighed by steadiness) carry it
//     rigidly from A forward and from B backward, blended linearly in time.
//  3. The path through the gap that bends least between the frames seen either side of it (its
//     second differences weighed by the marker's own acceleration around the gap: a cubic
//     spline's prior) while keeping its distances to the steady donors and the pivots seen in
//     each frame (weighed by their spreads), by Gauss-Newton on the whole gap at once: the
//     whole take is known, so both sides of the gap pin it, and where no donor is seen the
//     path is the spline. A gap at either end of the take has one side. With a guide (the figure
//     solved on the markers seen), each frame is also pulled to where it puts the marker.
// Gaps longer than max_gap_s stay missing. Filled samples are flagged filled (no residual, no
// cameras), as the tracker flags its own.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "io/marker_recording.h"

namespace mocap::solve {

struct GapFillOptions {
  double max_gap_s = 2.0;          // longer gaps stay missing
  double window_s = 1.0;           // each side of a gap: where the donors' distances are measured
  double steady_spread_m = 0.004;  // donors whose distance kept within this (standard deviation)
  int max_donors = 4;              // carry a marker at most
  std::string Validate() const;    // empty when valid
};

struct GapFillReport {
  int64_t gaps = 0;         // runs of missing frames of the markers asked for
  int64_t filled_gaps = 0;  // filled whole
  int64_t filled_samples = 0;
  int64_t left_samples = 0;             // missing still (gaps too long, no donor, never seen)
  std::vector<std::string> never_seen;  // markers missing in every frame
};

// Where a model puts every marker in every frame (the figure solved on the markers seen: it
// knows that the toe turns with the heel about the ankle's hinges, which two distances cannot
// say), and how far from the markers it puts them where they are seen: a pull on each filled
// frame, weighed by that.
struct FillGuide {
  std::vector<std::vector<Eigen::Vector3d>> position;  // [frame][label]; NaN where it has none
  std::vector<std::vector<double>> sigma_m;            // [frame][label]; NaN where it has none
};

// Fills the gaps of `markers` (indices into rec->labels) in place; any marker of the list may
// carry another. `clusters`: the markers of each rigid segment with three or more (their
// pivots pin the others). `guide` (may be null) pulls each filled frame to where a model puts
// it. Samples already there are not changed.
GapFillReport FillGaps(const std::vector<int>& markers,
                       const std::vector<std::vector<int>>& clusters, const GapFillOptions& options,
                       io::MarkerRecording* rec, const FillGuide* guide = nullptr);

}  // namespace mocap::solve
