#pragma once
// Scores the image points that reconstruction receives against the true projections
// (DESIGN.md's centroid block): every camera's view of a marker at least half in sight
// (sim::MarkerView::visible) and not merged with another is matched to the nearest unmerged
// image point within 2 px of the marker's true (distorted) pixel.
//
//  - recall: share of those views matched;
//  - rmse_px: RMS of the 2-D error of the matched views whose disk is wholly in sight;
//    bias_px: the length of their mean error; sigma_px: their noise per axis about that mean
//    (what triangulation's bound is read with). A partly hidden disk's centroid is off its
//    centre by the part hidden, not by noise: those views have their own RMS,
//    rmse_px_partly_hidden.
// The points are scored as the tracker gets them: after the scenario's detection stressors.

#include <cstdint>

#include "recon/observations.h"
#include "sim/twin.h"

namespace mocap::scenarios {

struct CentroidMetrics {
  int64_t views = 0;    // (frame, camera, marker) views at least half in sight, not merged
  int64_t matched = 0;  // ... with an image point within 2 px
  int64_t whole = 0;    // ... of them wholly in sight
  int64_t points = 0;   // image points of every camera, all told
  // NaN when nothing was matched (or, for recall, no view was in sight).
  double recall = 0, rmse_px = 0, bias_px = 0, sigma_px = 0, rmse_px_partly_hidden = 0;
};

class CentroidScorer {
 public:
  void Add(const sim::GroundTruthFrame& truth, const recon::ObservationFrame& points);
  CentroidMetrics Metrics() const;

 private:
  int64_t views_ = 0, matched_ = 0, points_ = 0, whole_ = 0;
  double sum_x_ = 0, sum_y_ = 0, sum_sq_ = 0;  // wholly in sight
  double partial_sum_sq_ = 0;
};

}  // namespace mocap::scenarios
