#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "recon/marker_tracker.h"

namespace mocap::recon {
namespace {

TEST(TrackerOptions, TheDefaultsHoldEveryRangeAndRule) {
  EXPECT_EQ(TrackerOptions{}.Validate(), "");
  EXPECT_EQ(CheckRanges(TrackerOptionKeys(), TrackerOptions{}), "");
}

// Options built in code meet the same ranges as a scenario's tracker block: any key set past its
// range (drawn) is named by Validate, with the range.
TEST(TrackerOptions, ValidateNamesAKeyPastItsRangeOnRandomDraws) {
  std::mt19937 rng(24);
  std::uniform_real_distribution<double> past(1e-6, 5);
  std::uniform_int_distribution<size_t> which(0, TrackerOptionKeys().size() - 1);
  for (int trial = 0; trial < 60; ++trial) {
    const OptionKey<TrackerOptions>& k = TrackerOptionKeys()[which(rng)];
    const double step = past(rng);
    const double value =
        std::isfinite(k.range.hi) && trial % 2 == 0 ? k.range.hi + step : k.range.lo - step;
    TrackerOptions options;
    options.*std::get<double TrackerOptions::*>(k.member) = value;
    EXPECT_EQ(options.Validate().find(std::string(k.key) + " must be " + k.range.Describe()), 0u)
        << k.key << " = " << value << ": " << options.Validate();
  }
}

TEST(TrackerOptions, RulesBetweenKeysAreNamed) {
  TrackerOptions options;
  options.min_light_share = 0.95;  // in its range, above whole_light_share's 0.9
  EXPECT_EQ(options.Validate(), "min_light_share must be at most whole_light_share");
  options = {};
  options.fill_donors = 0;
  EXPECT_EQ(options.Validate(), "fill_donors must be at least 1");
}

}  // namespace
}  // namespace mocap::recon
