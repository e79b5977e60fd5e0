#pragma once
// The blocks of a scenario file and their keys, each listed once: the keys its options tables set
// (core/option_table.h; each with the default a scenario without it gets) and the keys
// scenario.cc reads by hand (names, paths, lists, places, ranges that depend on another key); a
// list's block holds each entry's keys. LoadScenario accepts exactly these keys in each block;
// scenario_keys_test.cc checks that scenarios/README.md documents each of them (a table's with its
// default) and no key they lack. The top level is the block at "" (the empty path); where a
// block's entries take several shapes (a rigid body given inline or from a file, its path's
// type), each shape is a block of its own at the same path.

#include <string>
#include <string_view>
#include <vector>

#include "core/option_table.h"
#include "scenarios/scenario.h"

namespace mocap::scenarios {

// The tables of the scenario's own settings (those of the stages' options structs sit beside
// the structs: recon::TrackerOptionKeys, sim::RenderOptionKeys, ...).
const OptionTable<CalibrationSettings>& CalibrationKeys();
const OptionTable<IkSettings>& IkSettingKeys();
const OptionTable<Stressors>& StressorKeys();
const OptionTable<Stressors::CalibrationError>& CalibrationErrorKeys();

struct TableKey {
  std::string_view key;
  std::string default_text;  // ValueText of a default Scenario's
  ValueRange range;          // numbers
  bool flag = false;         // true or false
  bool whole = false;        // a whole number
};

struct ScenarioBlock {
  std::string_view path;  // "tracker", "stressors.soft_tissue"; "": the top level
  std::vector<TableKey> tabled;
  std::vector<std::string_view> by_hand;
  std::string_view shape = {};  // which of an entry's shapes (a rigid body's path: still, ...)
  // Every key the block accepts: the tables', then those read by hand.
  std::vector<std::string_view> Keys() const;
};

// Every block, the table-driven ones first.
const std::vector<ScenarioBlock>& ScenarioBlocks();
// The block at `path` (of that `shape`); std::logic_error when there is none (a parser asking
// for a block the list lacks is a bug).
const ScenarioBlock& ScenarioBlockAt(std::string_view path, std::string_view shape = {});

}  // namespace mocap::scenarios
