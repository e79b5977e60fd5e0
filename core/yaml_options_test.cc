#include "core/yaml_options.h"

#include <gtest/gtest.h>

#include <functional>
#include <random>

#include "core/error.h"

namespace mocap {
namespace {

struct Knobs {
  double gain = 0.5;
  int steps = 4;
  bool on = false;
};

const OptionTable<Knobs>& KnobKeys() {
  static const OptionTable<Knobs> kKeys = {
      {"gain", &Knobs::gain, AboveUpTo(0, 2), "dB"},
      {"steps", &Knobs::steps, Closed(1, 100)},
      {"on", &Knobs::on},
  };
  return kKeys;
}

std::string ReadError(const std::string& text, Knobs* knobs) {
  try {
    const YamlNode block = YamlNode::LoadString(text, "k.yaml")["knobs"];
    block.RequireKeys(KeyNames(KnobKeys(), {"name"}));
    ReadOptionKeys(block, KnobKeys(), knobs);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ValueRange, HoldsItsEndsAsWrittenAndNeverNaN) {
  EXPECT_TRUE(Closed(0, 1).Holds(0));
  EXPECT_TRUE(Closed(0, 1).Holds(1));
  EXPECT_FALSE(AboveUpTo(0, 1).Holds(0));
  EXPECT_TRUE(AboveUpTo(0, 1).Holds(1));
  EXPECT_TRUE(FromBelow(0, 1).Holds(0));
  EXPECT_FALSE(FromBelow(0, 1).Holds(1));
  EXPECT_FALSE(Between(0, 1).Holds(0));
  EXPECT_FALSE(Positive().Holds(0));
  EXPECT_TRUE(Positive().Holds(1e300));
  EXPECT_FALSE(Closed(0, 1).Holds(std::nan("")));
  EXPECT_FALSE(ValueRange{}.Holds(std::nan("")));
  EXPECT_EQ(AboveUpTo(0, 10).Describe(), "in (0, 10]");
  EXPECT_EQ(FromBelow(0.25, 1).Describe(), "in [0.25, 1)");
  EXPECT_EQ(Positive().Describe(), "positive");
  EXPECT_EQ((ValueRange{0, kNoEnd, false, false}.Describe()), "0 or more");
}

// Values drawn inside each range are read into their members; keys the block lacks keep
// theirs.
TEST(ReadOptionKeys, ValuesInRangeAreReadAndAbsentKeysKeptOnRandomDraws) {
  std::mt19937 rng(20261224);
  std::uniform_real_distribution<double> gain(1e-6, 2);
  std::uniform_int_distribution<int> steps(1, 100);
  for (int trial = 0; trial < 50; ++trial) {
    const double g = gain(rng);
    const int n = steps(rng);
    const bool with_steps = trial % 2 == 0;
    Knobs knobs;
    const std::string text = "knobs:\n  name: x\n  gain: " + Significant(g, 17) +
                             (with_steps ? "\n  steps: " + std::to_string(n) : "") +
                             "\n  on: true\n";
    ASSERT_EQ(ReadError(text, &knobs), "") << text;
    EXPECT_EQ(knobs.gain, g);
    EXPECT_EQ(knobs.steps, with_steps ? n : Knobs{}.steps);
    EXPECT_TRUE(knobs.on);
  }
}

// A value outside its range, of the wrong type or under an unknown key is refused naming the
// file, the line, the key and what it takes; the options are left as they were read so far.
TEST(ReadOptionKeys, BadValuesAreNamedWhereTheyStandOnRandomDraws) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> past(1e-9, 1e6);
  for (int trial = 0; trial < 30; ++trial) {
    const double over = 2 + past(rng);
    Knobs knobs;
    std::string msg = ReadError("knobs:\n  gain: " + Significant(over, 17) + "\n", &knobs);
    EXPECT_NE(msg.find("k.yaml:2: knobs.gain: must be in (0, 2] dB"), std::string::npos) << msg;
    EXPECT_EQ(knobs.gain, Knobs{}.gain);
    const int below = -static_cast<int>(past(rng) / 1e3);
    msg = ReadError("knobs:\n  on: false\n  steps: " + std::to_string(below) + "\n", &knobs);
    EXPECT_NE(msg.find("k.yaml:3: knobs.steps: must be in [1, 100]"), std::string::npos) << msg;
  }
  Knobs knobs;
  EXPECT_NE(ReadError("knobs: {gain: 0}\n", &knobs).find("knobs.gain: must be in (0, 2]"),
            std::string::npos);
  EXPECT_NE(ReadError("knobs: {steps: 2.5}\n", &knobs).find("knobs.steps"), std::string::npos);
  EXPECT_NE(ReadError("knobs: {on: maybe}\n", &knobs).find("knobs.on"), std::string::npos);
  EXPECT_NE(ReadError("knobs: {gain: .nan}\n", &knobs).find("knobs.gain: expected a finite number"),
            std::string::npos);
  const std::string msg = ReadError("knobs:\n  gian: 1\n", &knobs);
  EXPECT_NE(msg.find("k.yaml:2: knobs.gian: unknown key (known: gain, steps, on, name)"),
            std::string::npos)
      << msg;
}

// CheckRanges names the first member out of its range, as Validate reports options built in
// code; flags have none.
TEST(CheckRanges, NamesTheFirstMemberOutOfRange) {
  Knobs knobs;
  EXPECT_EQ(CheckRanges(KnobKeys(), knobs), "");
  knobs.steps = 0;
  EXPECT_EQ(CheckRanges(KnobKeys(), knobs), "steps must be in [1, 100]");
  knobs.gain = -1;
  EXPECT_EQ(CheckRanges(KnobKeys(), knobs), "gain must be in (0, 2] dB");
  EXPECT_EQ(ValueText(KnobKeys()[0], Knobs{}), "0.5");
  EXPECT_EQ(ValueText(KnobKeys()[1], Knobs{}), "4");
  EXPECT_EQ(ValueText(KnobKeys()[2], Knobs{}), "false");
}

}  // namespace
}  // namespace mocap
