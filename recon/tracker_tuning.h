#pragma once
// The marker tracker's tuning: the numbers its stages apply beyond the options a scenario's
// tracker block sets (TrackerOptions), each with why it has its value. The defaults are the
// values every scenario, test and measurement in docs/ is made with; code may set them (a study
// of one rule, a test of a stage), a scenario file does not. docs/tracking.md tells the stages.

#include <string>

#include "core/option_table.h"

namespace mocap::recon {

struct TrackerTuning {
  // Swap repair (tracker_swaps.cc). Two cluster labels are exchanged back when their distances
  // misfit by more than this (root of the summed squares), m.
  double swap_misfit_m = 0.01;
  // A marker whose steady distances misfit by this many spreads (root of the summed squares)
  // may have swapped labels with another across segments.
  double swap_sigmas = 6.0;

  // Re-acquisition (tracker_reacquisition.cc). A lost marker's gate grows this fast with the
  // gap (m/s), up to the maximum (m).
  double reacquire_growth_mps = 0.5;
  double reacquire_gate_max_m = 0.15;
  // A marker with no fill (lost before anything was learned of it) is looked for where the
  // three markers measured now that stood nearest it in the start pose, within this (m), carry
  // its place then; not where those three stood nearly in a line (twice their triangle's area
  // below this, m^2).
  double start_carry_reach_m = 0.35;
  double start_carry_min_area2_m2 = 0.002;
  // A marker lost this long (s) may have a fill drifted off its images: it is sought among
  // two-view points as one not seen since the labels came back is, and a loose pair away from
  // its prediction is judged by its partners alone.
  double two_view_search_after_s = 0.05;
  // Missing markers are sought among the unlabeled points in any pose this often (s).
  double completion_interval_s = 0.02;

  // Measurement from views (tracker_views.cc). Measurements are weighed against the prediction
  // once the noise has been learned from this many 3+-view measurements (each learned with
  // weight noise_learn_rate, an exponential average).
  int min_noise_samples = 200;
  double noise_learn_rate = 0.01;
  // Once the image noise is learned, a marker's worst whole view among 3+ is dropped while it
  // is off by more than this many sigmas of it (a disk 5-20 % hidden keeps its roundness and
  // most of its light, yet its centre is off by 0.05-0.3 px: 10-40 sigma of the twin's
  // detector).
  double view_outlier_sigmas = 5.0;
  // How far off a whole image's ray may pass, and a partly hidden one's (its centre off by up
  // to a pixel): at the volume's far side, m.
  double whole_ray_sigma_m = 0.0005;
  double partial_ray_sigma_m = 0.005;

  // Gap filling (tracker_gap_filling.cc). The fill's relative velocity: measured over this
  // many frames before a gap, followed this long (s).
  int relative_velocity_frames = 4;
  double relative_motion_horizon_s = 0.1;
  // A gap's reference is the last measurement from whole images if it is this recent (frames).
  int max_good_lag_frames = 4;
  // A donor whose distance to the hidden marker varied less than this (1 sigma, m) moves with
  // it (carries it rigidly); up to loose_spread_m it still says, by its weight, how far away it
  // is.
  double steady_spread_m = 0.0015;
  double loose_spread_m = 0.010;
  // A donor's weight floor: its distance is never taken as surer than this (m).
  double donor_floor_m = 0.0005;
  // Ranking donors: a metre of distance counts as this much spread (m).
  double nearness_per_m = 0.005;
  // Loose donors join a fill as its gap begins, fully this much later (s).
  double loose_ramp_s = 0.2;
  // A camera's ray joins a fill only when it passes this near what the donors say (m).
  double ray_gate_m = 0.015;
  // How far off a marker measured from a partly hidden image is taken to be, as a fill's
  // donor (m).
  double partial_donor_sigma_m = 0.001;
  // A fill this far off any sphere its own segment puts it on (a steady donor's, a pivot's) is
  // not reported (m): those donors no longer agree with the distances they kept.
  double max_fill_misfit_m = 0.010;
  // Pivot fits: every this many frames of the window; ridge pull towards the cluster, per
  // frame.
  int pivot_stride = 3;
  double pivot_ridge = 1e-4;

  // Loose-pair pinning (tracker_loose_pairs.cc). A marker measured from two views, one not
  // whole, is pulled towards where they and the prediction put it with this weight
  // (1 / (30 mm)^2) beside its steady partners' distances.
  double loose_pair_pull = 1e3;
  // Loose markers that are each other's partners are placed in turn this many times.
  int pin_sweeps = 4;

  // So a partly hidden view weighs this much beside a whole one where both place a marker.
  double partial_view_weight() const {
    return (whole_ray_sigma_m / partial_ray_sigma_m) * (whole_ray_sigma_m / partial_ray_sigma_m);
  }
  // Empty when valid, else a message naming the first value out of its range
  // (TrackerTuningRanges) or the rule between two values it breaks.
  std::string Validate() const;
};

// Each tuning value's name, member and range (not a scenario block: no file sets them).
const OptionTable<TrackerTuning>& TrackerTuningRanges();

}  // namespace mocap::recon
