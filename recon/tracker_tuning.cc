#include "recon/tracker_tuning.h"

namespace mocap::recon {

const OptionTable<TrackerTuning>& TrackerTuningRanges() {
  using T = TrackerTuning;
  static const OptionTable<T> kRanges = {
      {"swap_misfit_m", &T::swap_misfit_m, Positive(), "m"},
      {"swap_sigmas", &T::swap_sigmas, Positive()},
      {"reacquire_growth_mps", &T::reacquire_growth_mps, Closed(0, kNoEnd), "m/s"},
      {"reacquire_gate_max_m", &T::reacquire_gate_max_m, Positive(), "m"},
      {"start_carry_reach_m", &T::start_carry_reach_m, Positive(), "m"},
      {"start_carry_min_area2_m2", &T::start_carry_min_area2_m2, Closed(0, kNoEnd), "m^2"},
      {"two_view_search_after_s", &T::two_view_search_after_s, Closed(0, kNoEnd), "s"},
      {"completion_interval_s", &T::completion_interval_s, Closed(0, kNoEnd), "s"},
      {"min_noise_samples", &T::min_noise_samples, Closed(1, kNoEnd)},
      {"noise_learn_rate", &T::noise_learn_rate, AboveUpTo(0, 1)},
      {"view_outlier_sigmas", &T::view_outlier_sigmas, Positive()},
      {"whole_ray_sigma_m", &T::whole_ray_sigma_m, Positive(), "m"},
      {"partial_ray_sigma_m", &T::partial_ray_sigma_m, Positive(), "m"},
      {"relative_velocity_frames", &T::relative_velocity_frames, Closed(1, kNoEnd)},
      {"relative_motion_horizon_s", &T::relative_motion_horizon_s, Closed(0, kNoEnd), "s"},
      {"max_good_lag_frames", &T::max_good_lag_frames, Closed(0, kNoEnd)},
      {"steady_spread_m", &T::steady_spread_m, Positive(), "m"},
      {"loose_spread_m", &T::loose_spread_m, Positive(), "m"},
      {"donor_floor_m", &T::donor_floor_m, Positive(), "m"},
      {"nearness_per_m", &T::nearness_per_m, Closed(0, kNoEnd)},
      {"loose_ramp_s", &T::loose_ramp_s, Positive(), "s"},
      {"ray_gate_m", &T::ray_gate_m, Positive(), "m"},
      {"partial_donor_sigma_m", &T::partial_donor_sigma_m, Closed(0, kNoEnd), "m"},
      {"pivot_stride", &T::pivot_stride, Closed(1, kNoEnd)},
      {"pivot_ridge", &T::pivot_ridge, Closed(0, kNoEnd)},
      {"loose_pair_pull", &T::loose_pair_pull, Closed(0, kNoEnd)},
      {"pin_sweeps", &T::pin_sweeps, Closed(1, kNoEnd)},
  };
  return kRanges;
}

std::string TrackerTuning::Validate() const {
  if (const std::string r = CheckRanges(TrackerTuningRanges(), *this); !r.empty()) return r;
  // A steady donor is a loose one too: loose donors are those up to loose_spread_m.
  if (!(steady_spread_m <= loose_spread_m)) return "steady_spread_m must be at most loose_spread_m";
  // A whole image's ray is the surer one: it weighs more (partial_view_weight at most 1).
  if (!(whole_ray_sigma_m <= partial_ray_sigma_m))
    return "whole_ray_sigma_m must be at most partial_ray_sigma_m";
  return "";
}

}  // namespace mocap::recon
