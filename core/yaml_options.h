#pragma once
// A YAML block read through its options table (core/option_table.h): the block's keys are the
// table's, each value parsed as its member's type and checked against its range where it stands
// in the file, so the message names file, line, key and the values it takes.

#include <string>
#include <string_view>
#include <vector>

#include "core/option_table.h"
#include "core/yaml_util.h"

namespace mocap {

// The table's keys, then `others` (those the caller reads by hand: names, paths, lists).
template <class Options>
std::vector<std::string_view> KeyNames(const OptionTable<Options>& table,
                                       const std::vector<std::string_view>& others = {}) {
  std::vector<std::string_view> keys;
  for (const OptionKey<Options>& k : table) keys.push_back(k.key);
  keys.insert(keys.end(), others.begin(), others.end());
  return keys;
}

// Sets every member whose key `block` holds; keys it lacks keep their value. Other keys are the
// caller's to refuse (YamlNode::RequireKeys with KeyNames).
template <class Options>
void ReadOptionKeys(const YamlNode& block, const OptionTable<Options>& table, Options* options) {
  for (const OptionKey<Options>& k : table) {
    if (!block.Has(k.key)) continue;
    const YamlNode value = block[k.key];
    if (const auto* flag = std::get_if<bool Options::*>(&k.member)) {
      options->** flag = value.AsBool();
      continue;
    }
    const double number = value.AsDouble();
    if (!k.range.Holds(number)) {
      value.Fail("must be " + k.range.Describe() +
                 (k.unit.empty() ? "" : " " + std::string(k.unit)));
    }
    if (const auto* whole = std::get_if<int Options::*>(&k.member)) {
      options->** whole = static_cast<int>(value.AsInt());
    } else {
      options->*std::get<double Options::*>(k.member) = number;
    }
  }
}

}  // namespace mocap
