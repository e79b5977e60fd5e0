#include <string>

#include "recon/marker_tracker.h"

namespace mocap::recon {

const OptionTable<TrackerOptions>& TrackerOptionKeys() {
  using T = TrackerOptions;
  static const OptionTable<T> kKeys = {
      {"gate_px", &T::gate_px, Between(0, 100), "px"},
      {"filled_gate_px", &T::filled_gate_px, Between(0, 100), "px"},
      {"max_residual_px", &T::max_residual_px, Positive(), "px"},
      {"view_outlier_px", &T::view_outlier_px, Positive(), "px"},
      {"min_roundness", &T::min_roundness, Closed(0, 1)},
      {"whole_light_share", &T::whole_light_share, Closed(0, 1)},
      {"min_light_share", &T::min_light_share, Closed(0, 1)},
      {"two_view_gate_m", &T::two_view_gate_m, Positive(), "m"},
      {"two_view_min_angle_deg", &T::two_view_min_angle_deg, FromBelow(0, 90), "deg"},
      {"reacquire_gate_m", &T::reacquire_gate_m, Positive(), "m"},
      {"fill_window_s", &T::fill_window_s, AboveUpTo(0, 10), "s"},
      {"max_fill_s", &T::max_fill_s, Closed(0, 10), "s"},
      {"relabel_after_s", &T::relabel_after_s, Positive(), "s"},
  };
  return kKeys;
}

std::string TrackerOptions::Validate() const {
  const std::string c = correspondence.Validate();
  if (!c.empty()) return c;
  if (const std::string r = CheckRanges(TrackerOptionKeys(), *this); !r.empty()) return r;
  if (!(fps > 0)) return "fps must be positive";
  if (fill_donors < 1) return "fill_donors must be at least 1";
  if (!(max_acceleration > 0)) return "max_acceleration must be positive";
  if (!(min_light_share <= whole_light_share))
    return "min_light_share must be at most whole_light_share";
  if (!(two_view_weak_gate_m > 0)) return "two_view_weak_gate_m must be positive";
  if (!(learn_every_s > 0)) return "learn_every_s must be positive";
  if (min_learned_frames < 10) return "min_learned_frames must be at least 10";
  if (const std::string p = any_pose.Validate(); !p.empty()) return "any_pose: " + p;
  if (const std::string w = camera_watch.Validate(); !w.empty()) return "camera_watch: " + w;
  if (const std::string t = tuning.Validate(); !t.empty()) return "tuning: " + t;
  return "";
}

}  // namespace mocap::recon
