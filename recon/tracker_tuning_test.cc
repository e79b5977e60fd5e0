#include "recon/tracker_tuning.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "recon/marker_tracker.h"

namespace mocap::recon {
namespace {

TEST(TrackerTuning, TheDefaultsHoldEveryRangeAndRule) {
  EXPECT_EQ(TrackerTuning{}.Validate(), "");
  // A partly hidden view weighs a hundredth of a whole one: (0.5 mm / 5 mm)^2.
  EXPECT_DOUBLE_EQ(TrackerTuning{}.partial_view_weight(), 0.01);
}

// Any value set past its range (drawn, real and whole) is named by Validate, with the range, and
// by the tracker options holding it.
TEST(TrackerTuning, ValidateNamesAValuePastItsRangeOnRandomDraws) {
  std::mt19937 rng(1224);
  std::uniform_real_distribution<double> past(1e-6, 5);
  std::uniform_int_distribution<size_t> which(0, TrackerTuningRanges().size() - 1);
  for (int trial = 0; trial < 80; ++trial) {
    const OptionKey<TrackerTuning>& k = TrackerTuningRanges()[which(rng)];
    const bool above = std::isfinite(k.range.hi) && trial % 2 == 0;
    TrackerTuning tuning;
    std::string value;
    if (const auto* real = std::get_if<double TrackerTuning::*>(&k.member)) {
      tuning.** real = above ? k.range.hi + past(rng) : k.range.lo - past(rng);
      value = std::to_string(tuning.**real);
    } else {
      const int whole = static_cast<int>(above ? k.range.hi : k.range.lo) + (above ? 1 : -1);
      tuning.**std::get_if<int TrackerTuning::*>(&k.member) = whole;
      value = std::to_string(whole);
    }
    const std::string expected = std::string(k.key) + " must be " + k.range.Describe();
    EXPECT_EQ(tuning.Validate().find(expected), 0u) << value << ": " << tuning.Validate();
    TrackerOptions options;
    options.tuning = tuning;
    EXPECT_EQ(options.Validate(), "tuning: " + tuning.Validate());
  }
}

TEST(TrackerTuning, RulesBetweenValuesAreNamed) {
  TrackerTuning tuning;
  tuning.steady_spread_m = 0.02;  // in its range, above loose_spread_m's 0.01
  EXPECT_EQ(tuning.Validate(), "steady_spread_m must be at most loose_spread_m");
  tuning = {};
  tuning.partial_ray_sigma_m = 0.0001;  // a partly hidden image's ray surer than a whole one's
  EXPECT_EQ(tuning.Validate(), "whole_ray_sigma_m must be at most partial_ray_sigma_m");
}

}  // namespace
}  // namespace mocap::recon
