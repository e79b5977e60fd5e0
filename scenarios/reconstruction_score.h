#pragma once
// Scores reconstruction and labeling against the twin's truth (DESIGN.md's metrics contract):
//
//  - A reconstructed point (a measured labeled marker, or an unlabeled point) is the true
//    marker nearest it within 10 mm, or a ghost when there is none.
//  - marker3d.recall: share of (frame, marker) pairs seen by 2+ cameras (visible: half its
//    disk or more) for which the marker's label holds a measured point within 10 mm of it.
//  - marker3d.rmse_mm / p99_mm: error of those correctly labeled points (the p99 from a
//    QuantileSketch: within its 0.2% of the exact order statistic, so that a session of any
//    length is scored in bounded memory; the RMSEs are exact); oracle_rmse_mm: what
//    least-squares triangulation with the true calibration and the true correspondences (each
//    camera's detection nearest the marker's true image, within 2 px, unmerged) gives on the
//    same detections, over the same (frame, marker) pairs; crlb_trace_px2: the mean, over those
//    pairs, of the Cramer-Rao bound of triangulating the marker from the cameras that see it
//    (recon::TriangulationCrlbTrace, m^2 per px^2 of centroid noise: times the measured
//    centroid noise squared, it is the physical limit of one frame's triangulation).
//  - ghosts_per_frame: points that are no true marker, per frame (a point on a marker of the
//    truth that is not scored, another subject's or a rigid body's, is not one).
//  - labeling.accuracy and macro_f1 (SOMA): every point classified as its label (ghost when
//    unlabeled) against its true class (the markers, plus ghost).
//  - labeling.swaps: times a label's measured point becomes another true marker;
//    cross_subject_swaps: those that become another subject's.
//  - gaps: filled (frame, marker) pairs, their RMSE, and RMSE by the length of the gap they
//    belong to (up to 50 ms, up to 0.5 s).
// A figure over nothing (an RMSE of no point, a share of no pair) is NaN, never 0 or 1.

#include <vector>

#include "core/quantile_sketch.h"
#include "recon/marker_tracker.h"
#include "recon/observations.h"
#include "recon/rig.h"
#include "sim/twin.h"

namespace mocap::scenarios {

struct ReconstructionMetrics {
  int64_t frames = 0;
  double rmse_mm = 0, p99_mm = 0, oracle_rmse_mm = 0, recall = 0, ghosts_per_frame = 0;
  double crlb_trace_m2_per_px2 = 0;  // mean bound of the scored pairs (see above)
  int64_t scored = 0;                // correctly labeled measured pairs (rmse_mm's)
  int64_t eligible = 0, recalled = 0, points = 0, ghosts = 0;
  double accuracy = 0, macro_f1 = 0;
  int swaps = 0;
  int cross_subject_swaps = 0;  // ... another subject's marker (several subjects)
  int64_t frames_filled = 0;
  double filled_rmse_mm = 0, filled_rmse_short_mm = 0, filled_rmse_medium_mm = 0;
  int64_t filled_short = 0, filled_medium = 0;  // filled pairs in gaps up to 50 ms / 0.5 s
  int64_t missing = 0;  // (frame, marker) pairs seen by 2+ cameras left missing
};

class ReconstructionScorer {
 public:
  // Keeps a reference to `true_rig`. Scores the truth's markers [first_marker, first_marker +
  // num_markers) against the tracked frame's; `subject_markers`: markers per subject among them
  // (several subjects, for cross_subject_swaps; 0: one subject).
  ReconstructionScorer(const recon::Rig& true_rig, int num_markers, double fps,
                       int first_marker = 0, int subject_markers = 0);
  void Add(const sim::GroundTruthFrame& truth, const recon::ObservationFrame& detections,
           const recon::TrackedFrame& tracked);
  ReconstructionMetrics Metrics() const;

 private:
  void CloseGap(int marker);
  // Whether p lies on a marker of the truth this scorer does not score (another subject's, a
  // rigid body's): an unlabeled point there is neither a ghost nor a label's, and not counted.
  bool OnMarkerNotScored(const sim::GroundTruthFrame& truth, const Eigen::Vector3d& p) const;
  const recon::Rig& rig_;
  int n_, first_, subject_markers_;
  double fps_;
  ReconstructionMetrics m_;
  QuantileSketch errors_, oracle_errors_, filled_errors_;  // mm
  double crlb_sum_ = 0;
  int64_t crlb_count_ = 0;
  std::vector<int64_t> tp_, fp_, fn_;  // per class (markers, then ghost)
  int64_t correct_ = 0;
  std::vector<int> last_identity_;  // per label: the true marker its point was last frame
  // Per marker: errors of the open gap, kept until its length (which decides where they count)
  // is known: as long as the longest gap (only a marker filled for good grows with the session).
  std::vector<std::vector<double>> gap_errors_;
  double short_sum_ = 0, medium_sum_ = 0;
};

}  // namespace mocap::scenarios
