#include "scenarios/scenario_keys.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>

#include "core/error.h"
#include "scenarios/scenario_test_support.h"
#include "sim/test_support.h"

namespace mocap::scenarios {
namespace {

// A row of scenarios/README.md's key table: the keys its first cell names, and the whole row.
struct ReadmeRow {
  std::vector<std::string> keys;
  std::string text;
};

std::vector<ReadmeRow> ReadmeKeyRows() {
  std::ifstream in(sim::RepoRoot() + "/scenarios/README.md");
  EXPECT_TRUE(in.good()) << "no scenarios/README.md under " << sim::RepoRoot();
  std::vector<ReadmeRow> rows;
  const std::regex quoted("`([^`]+)`");
  for (std::string line; std::getline(in, line);) {
    if (!line.starts_with("| `")) continue;
    const std::string first_cell = line.substr(2, line.find(" | ", 2) - 2);
    ReadmeRow row{{}, line};
    for (std::sregex_iterator m(first_cell.begin(), first_cell.end(), quoted), end; m != end; ++m)
      row.keys.push_back((*m)[1]);
    rows.push_back(std::move(row));
  }
  return rows;
}

bool Names(const ReadmeRow& row, const std::string& key) {
  return std::find(row.keys.begin(), row.keys.end(), key) != row.keys.end();
}

// The row documenting `block.key`: the one naming it, or the row of the block or of a block
// holding it where that lists the keys in its text ("`stressors.soft_tissue` |
// `{mm_per_rad, max_mm}` ...", "`rigid_bodies` | ... `path`: `{type: still, position_m, ...`").
// A top-level key that is a block is documented by the rows of its keys (`rig.radius_m`).
const ReadmeRow* RowOf(const std::vector<ReadmeRow>& rows, std::string_view block,
                       std::string_view key) {
  const std::string path =
      block.empty() ? std::string(key) : std::string(block) + "." + std::string(key);
  for (const ReadmeRow& row : rows) {
    if (Names(row, path)) return &row;
    if (block.empty()) {
      for (const std::string& k : row.keys) {
        if (k.starts_with(path + ".")) return &row;
      }
    }
  }
  const std::regex word("\\b" + std::string(key) + "\\b");
  for (std::string enclosing(block); !enclosing.empty();) {
    for (const ReadmeRow& row : rows) {
      if (Names(row, enclosing) && std::regex_search(row.text, word)) return &row;
    }
    const size_t dot = enclosing.rfind('.');
    enclosing.resize(dot == std::string::npos ? 0 : dot);
  }
  return nullptr;
}

// Whether the row states `text` (a default: a number, compared as a number, or true / false).
bool States(const ReadmeRow& row, const std::string& text) {
  if (text == "true" || text == "false")
    return std::regex_search(row.text, std::regex("\\b" + text + "\\b"));
  const double value = std::stod(text);
  const std::regex number("-?[0-9]+(\\.[0-9]+)?(e-?[0-9]+)?");
  for (std::sregex_iterator m(row.text.begin(), row.text.end(), number), end; m != end; ++m) {
    if (std::abs(std::stod(m->str()) - value) <= 1e-12 * std::max(1.0, std::abs(value)))
      return true;
  }
  return false;
}

TEST(ScenarioKeys, TheReadmeDocumentsEveryKeyOfEveryBlockWithItsDefault) {
  const std::vector<ReadmeRow> rows = ReadmeKeyRows();
  ASSERT_GT(rows.size(), 30u);
  for (const ScenarioBlock& block : ScenarioBlocks()) {
    for (std::string_view key : block.Keys()) {
      EXPECT_NE(RowOf(rows, block.path, key), nullptr)
          << "scenarios/README.md has no row for "
          << (block.path.empty() ? "" : std::string(block.path) + ".") << key;
    }
    for (const TableKey& k : block.tabled) {
      const ReadmeRow* row = RowOf(rows, block.path, k.key);
      if (row == nullptr) continue;
      EXPECT_TRUE(States(*row, k.default_text))
          << "scenarios/README.md's row for " << block.path << "." << k.key
          << " does not state its default " << k.default_text << ":\n"
          << row->text;
    }
  }
}

// A README key under a table-driven block (the longest block path it starts with) that the
// block does not accept is a stale one.
TEST(ScenarioKeys, TheReadmeNamesNoKeyABlockRefuses) {
  for (const ReadmeRow& row : ReadmeKeyRows()) {
    for (const std::string& name : row.keys) {
      const ScenarioBlock* owner = nullptr;
      for (const ScenarioBlock& block : ScenarioBlocks()) {
        const std::string prefix = std::string(block.path) + ".";
        if (name.starts_with(prefix) && (!owner || block.path.size() > owner->path.size()))
          owner = &block;
      }
      if (owner == nullptr) {
        // A key of no block's: a top-level one.
        const std::vector<std::string_view> top = ScenarioBlockAt("").Keys();
        const std::string head = name.substr(0, name.find('.'));
        EXPECT_NE(std::find(top.begin(), top.end(), head), top.end())
            << "scenarios/README.md documents " << name << ", which a scenario does not accept";
        continue;
      }
      const std::string key = name.substr(owner->path.size() + 1);
      const std::vector<std::string_view> keys = owner->Keys();
      EXPECT_NE(std::find(keys.begin(), keys.end(), key), keys.end())
          << "scenarios/README.md documents " << name << ", which " << owner->path
          << " does not accept";
    }
  }
}

// The block's YAML at its path ("a.b" nests b under a), holding `key: value`, and the line of
// the value (after `head`'s lines).
std::string NestedBlock(std::string_view path, std::string_view key, const std::string& value,
                        int head_lines, int* line) {
  std::string text, indent;
  size_t from = 0;
  *line = head_lines;
  while (true) {
    const size_t dot = path.find('.', from);
    text += indent + std::string(path.substr(from, dot - from)) + ":\n";
    ++*line;
    indent += "  ";
    if (dot == std::string_view::npos) break;
    from = dot + 1;
  }
  ++*line;
  return text + indent + std::string(key) + ": " + value + "\n";
}

// A value just past either end of a key's range (drawn), a whole number where one is asked.
double DrawOutside(const TableKey& k, std::mt19937* rng) {
  std::uniform_real_distribution<double> past(1e-6, 10);
  std::bernoulli_distribution above(0.5);
  const bool over = std::isfinite(k.range.hi) && (!std::isfinite(k.range.lo) || above(*rng));
  const double step = past(*rng);
  if (over) return k.whole ? std::floor(k.range.hi) + 1 + std::floor(step) : k.range.hi + step;
  if (k.range.lo_open && above(*rng)) return k.range.lo;
  return k.whole ? std::ceil(k.range.lo) - 1 - std::floor(step) : k.range.lo - step;
}

TEST(ScenarioKeys, EveryKeyRefusesValuesOutsideItsRangeWhereItStandsOnRandomDraws) {
  const std::string head = "name: keys\nsubject: {}\nmotion: [{type: walk}]\n";
  std::mt19937 rng(1224);
  int checked = 0;
  for (int round = 0; round < 3; ++round) {
    for (const ScenarioBlock& block : ScenarioBlocks()) {
      for (const TableKey& k : block.tabled) {
        if (k.flag || (!std::isfinite(k.range.lo) && !std::isfinite(k.range.hi))) continue;
        const double value = DrawOutside(k, &rng);
        int line = 0;
        const std::string text =
            head + NestedBlock(block.path, k.key, Significant(value, 17), 3, &line);
        const std::string msg = LoadErrorOf(text, "keys.yaml");
        const std::string expected = "keys.yaml:" + std::to_string(line) + ": " +
                                     std::string(block.path) + "." + std::string(k.key) +
                                     ": must be " + k.range.Describe();
        EXPECT_NE(msg.find(expected), std::string::npos) << text << "->\n" << msg;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 3 * 30);
}

TEST(ScenarioKeys, AskingForABlockTheListLacksIsABug) {
  EXPECT_THROW(ScenarioBlockAt("trackr"), std::logic_error);
  EXPECT_EQ(ScenarioBlockAt("tracker").path, "tracker");
  // A block of several shapes is asked for by its shape.
  EXPECT_THROW(ScenarioBlockAt("rigid_bodies.path"), std::logic_error);
  EXPECT_EQ(ScenarioBlockAt("rigid_bodies.path", "still").shape, "still");
}

// A rigid body's path of one type refuses the keys only another type takes, at their line,
// listing its own.
TEST(ScenarioKeys, ARigidBodysPathRefusesAnotherTypesKeys) {
  const std::string head =
      "name: shapes\nrig: {cameras: 6}\nsubject: {height_m: 1.7, models_dir: " + sim::RepoRoot() +
      "/models, marker_set: " + sim::RepoRoot() +
      "/models/markers.yaml}\nmotion:\n  - {type: walk, duration_s: 1.0}\nrigid_bodies:\n"
      "  - name: box\n    markers: [[0, 0, 0], [0.1, 0, 0], [0, 0.07, 0], [0, 0, 0.05]]\n";
  const std::vector<std::string> shapes = {"still", "figure_eight", "carried"};
  for (const std::string& shape : shapes) {
    const ScenarioBlock& own = ScenarioBlockAt("rigid_bodies.path", shape);
    for (const std::string& other : shapes) {
      for (std::string_view key : ScenarioBlockAt("rigid_bodies.path", other).Keys()) {
        const std::vector<std::string_view> keys = own.Keys();
        if (std::find(keys.begin(), keys.end(), key) != keys.end()) continue;
        const std::string error = LoadErrorOf(
            head + "    path: {type: " + shape + ", " + std::string(key) + ": 1}\n", "shapes.yaml");
        EXPECT_NE(error.find("shapes.yaml:9: rigid_bodies[0].path." + std::string(key) +
                             ": unknown key (known: type, "),
                  std::string::npos)
            << shape << " with " << key << ": " << error;
      }
    }
  }
}

}  // namespace
}  // namespace mocap::scenarios
