#pragma once
// An options struct as a table of keys: each key of its YAML block, the member it sets and the
// range a value must lie in. The one table drives the keys a block accepts, their parsing
// (core/yaml_options.h), the range checks of options built in code (CheckRanges, from each
// struct's Validate) and the check that scenarios/README.md documents every key with its
// default, so a new key is one line beside its struct.

#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "core/number_text.h"

namespace mocap {

// An interval a number must lie in: each end closed or open, either end infinite. NaN lies in
// none.
struct ValueRange {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;

  bool Holds(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  // As the messages say it: "positive", "0 or more", "in (0, 100)".
  std::string Describe() const {
    const bool finite_lo = std::isfinite(lo), finite_hi = std::isfinite(hi);
    if (!finite_hi && finite_lo && lo == 0) return lo_open ? "positive" : "0 or more";
    if (!finite_hi && finite_lo) return (lo_open ? "above " : "at least ") + Significant(lo, 6);
    return std::string("in ") + (lo_open ? "(" : "[") + Significant(lo, 6) + ", " +
           Significant(hi, 6) + (hi_open ? ")" : "]");
  }
};

inline constexpr double kNoEnd = std::numeric_limits<double>::infinity();
// [lo, hi]
constexpr ValueRange Closed(double lo, double hi) { return {lo, hi, false, false}; }
// (lo, hi]
constexpr ValueRange AboveUpTo(double lo, double hi) { return {lo, hi, true, false}; }
// [lo, hi)
constexpr ValueRange FromBelow(double lo, double hi) { return {lo, hi, false, true}; }
// (lo, hi)
constexpr ValueRange Between(double lo, double hi) { return {lo, hi, true, true}; }
// (0, inf)
constexpr ValueRange Positive() { return {0, kNoEnd, true, false}; }

// One key: its name in the block, the member it sets, the values it takes (numbers) and the
// unit a message names after the range.
template <class Options>
struct OptionKey {
  std::string_view key;
  std::variant<double Options::*, int Options::*, bool Options::*> member;
  ValueRange range = {};
  std::string_view unit = "";
};

template <class Options>
using OptionTable = std::vector<OptionKey<Options>>;

// The key's value in `options` as a number (a flag: 0 or 1).
template <class Options>
double NumberOf(const OptionKey<Options>& key, const Options& options) {
  return std::visit([&](auto member) { return static_cast<double>(options.*member); }, key.member);
}

// "KEY must be RANGE[ UNIT]" for the first key whose value is out of its range; empty when
// every value holds.
template <class Options>
std::string CheckRanges(const OptionTable<Options>& table, const Options& options) {
  for (const OptionKey<Options>& k : table) {
    if (std::holds_alternative<bool Options::*>(k.member)) continue;
    if (!k.range.Holds(NumberOf(k, options))) {
      return std::string(k.key) + " must be " + k.range.Describe() +
             (k.unit.empty() ? "" : " " + std::string(k.unit));
    }
  }
  return "";
}

// The key's value as a file or the README writes it: "4", "0.015", "true".
template <class Options>
std::string ValueText(const OptionKey<Options>& key, const Options& options) {
  if (const auto* flag = std::get_if<bool Options::*>(&key.member))
    return options.**flag ? "true" : "false";
  return Significant(NumberOf(key, options), 6);
}

}  // namespace mocap
