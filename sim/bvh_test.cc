#include "sim/bvh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"

namespace mocap::sim {
namespace {

constexpr double kTol = 1e-9;
constexpr double kPi = 3.14159265358979323846;

// Root with translation, a two-joint chain with an End Site, and a leaf leg,
// so both parent indices and sibling channel offsets are exercised.
constexpr char kSkeleton[] = R"(HIERARCHY
ROOT Hips
{
	OFFSET 0 0 0
	CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
	JOINT Spine
	{
		OFFSET 0 10 0
		CHANNELS 3 Zrotation Xrotation Yrotation
		JOINT Head
		{
			OFFSET 0 5 0
			CHANNELS 3 Zrotation Xrotation Yrotation
			End Site
			{
				OFFSET 0 2 0
			}
		}
	}
	JOINT LeftLeg
	{
		OFFSET 3 0 0
		CHANNELS 3 Zrotation Xrotation Yrotation
		End Site
		{
			OFFSET 0 -8 0
		}
	}
}
MOTION
Frames: 3
Frame Time: 0.033333
1 2 3 0 0 0 0 0 0 0 0 0 0 0 0
0 0 0 90 0 0 0 0 0 0 0 0 0 0 0
0 0 0 90 0 0 90 0 0 0 0 0 0 0 0
)";

// Line numbers in the bad-input table refer to this layout:
// 1 HIERARCHY, 2 ROOT, 3 {, 4 OFFSET, 5 CHANNELS, 6 }, 7 MOTION, 8 Frames,
// 9 Frame Time, 10 first row.
constexpr char kMinimal[] =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 3 Xposition Yposition Zposition\n"
    "}\n"
    "MOTION\n"
    "Frames: 1\n"
    "Frame Time: 0.1\n"
    "1 2 3\n";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  if (at == std::string::npos) {
    ADD_FAILURE() << "test bug: '" << from << "' not in text";
    return text;
  }
  return text.replace(at, from.size(), to);
}

// One joint with the given channels and a single frame of values.
std::string SingleJoint(const std::string& channels, int count, const std::string& values) {
  return "HIERARCHY\nROOT A\n{\nOFFSET 1 2 3\nCHANNELS " + std::to_string(count) + " " + channels +
         "\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n" + values + "\n";
}

// Hand-written elementary rotations, independent of Eigen's AngleAxis, so
// the convention check does not just compare the code with itself.
Eigen::Matrix3d Rx(double deg) {
  const double c = std::cos(deg * kPi / 180), s = std::sin(deg * kPi / 180);
  Eigen::Matrix3d m;
  m << 1, 0, 0, 0, c, -s, 0, s, c;
  return m;
}
Eigen::Matrix3d Ry(double deg) {
  const double c = std::cos(deg * kPi / 180), s = std::sin(deg * kPi / 180);
  Eigen::Matrix3d m;
  m << c, 0, s, 0, 1, 0, -s, 0, c;
  return m;
}
Eigen::Matrix3d Rz(double deg) {
  const double c = std::cos(deg * kPi / 180), s = std::sin(deg * kPi / 180);
  Eigen::Matrix3d m;
  m << c, -s, 0, s, c, 0, 0, 0, 1;
  return m;
}

void ExpectNear(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected) {
  EXPECT_TRUE(actual.isApprox(expected, kTol) || (actual - expected).norm() < kTol)
      << "actual " << actual.transpose() << " expected " << expected.transpose();
}

TEST(BvhParseTest, ReadsSkeletonAndMotion) {
  const BvhClip clip = ParseBvh(kSkeleton, "walk.bvh");
  ASSERT_EQ(clip.joints.size(), 4u);
  EXPECT_EQ(clip.joints[0].name, "Hips");
  EXPECT_EQ(clip.joints[1].name, "Spine");
  EXPECT_EQ(clip.joints[2].name, "Head");
  EXPECT_EQ(clip.joints[3].name, "LeftLeg");
  EXPECT_EQ(clip.joints[0].parent, -1);
  EXPECT_EQ(clip.joints[1].parent, 0);
  EXPECT_EQ(clip.joints[2].parent, 1);
  EXPECT_EQ(clip.joints[3].parent, 0);
  ExpectNear(clip.joints[1].offset, {0, 10, 0});
  ExpectNear(clip.joints[3].offset, {3, 0, 0});
  EXPECT_EQ(clip.joints[0].channel_offset, 0);
  EXPECT_EQ(clip.joints[1].channel_offset, 6);
  EXPECT_EQ(clip.joints[2].channel_offset, 9);
  EXPECT_EQ(clip.joints[3].channel_offset, 12);
  ASSERT_EQ(clip.joints[0].channels.size(), 6u);
  EXPECT_EQ(clip.joints[0].channels[0], BvhChannel::kXposition);
  EXPECT_EQ(clip.joints[0].channels[3], BvhChannel::kZrotation);
  EXPECT_EQ(clip.joints[0].channels[5], BvhChannel::kYrotation);
  EXPECT_FALSE(clip.joints[0].has_end_site);
  EXPECT_FALSE(clip.joints[1].has_end_site);
  EXPECT_TRUE(clip.joints[2].has_end_site);
  ExpectNear(clip.joints[2].end_site_offset, {0, 2, 0});
  EXPECT_TRUE(clip.joints[3].has_end_site);
  ExpectNear(clip.joints[3].end_site_offset, {0, -8, 0});
  EXPECT_EQ(clip.num_channels, 15);
  EXPECT_DOUBLE_EQ(clip.frame_time_s, 0.033333);
  ASSERT_EQ(clip.frames.size(), 3u);
  for (const auto& row : clip.frames) EXPECT_EQ(row.size(), 15u);
  EXPECT_DOUBLE_EQ(clip.frames[0][2], 3.0);
  EXPECT_DOUBLE_EQ(clip.frames[2][6], 90.0);
  EXPECT_EQ(clip.FindJoint("Head"), 2);
  EXPECT_EQ(clip.FindJoint("Nope"), -1);
}

TEST(BvhParseTest, AcceptsCrlfBomAndAttachedBraces) {
  std::string text =
      "\xEF\xBB\xBFHIERARCHY\r\nROOT Hips{OFFSET 0 0 0 "
      "CHANNELS 1 Zrotation End Site{OFFSET 1 0 0}}\r\n"
      "MOTION\r\nFrames: 2\r\nFrame Time: 0.5\r\n10\r\n+20\r\n";
  const BvhClip clip = ParseBvh(text, "crlf.bvh");
  ASSERT_EQ(clip.frames.size(), 2u);
  EXPECT_DOUBLE_EQ(clip.frames[1][0], 20.0);
  EXPECT_TRUE(clip.joints[0].has_end_site);
}

TEST(BvhRotationTest, NinetyAboutZMapsXToY) {
  const BvhClip clip = ParseBvh(SingleJoint("Zrotation Xrotation Yrotation", 3, "90 0 0"), "z.bvh");
  ExpectNear(clip.LocalRotation(0, 0) * Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY());
}

TEST(BvhRotationTest, MatchesHandComputedProductInFileOrder) {
  const BvhClip clip =
      ParseBvh(SingleJoint("Zrotation Xrotation Yrotation", 3, "30 45 60"), "zxy.bvh");
  const Eigen::Matrix3d expected = Rz(30) * Rx(45) * Ry(60);
  EXPECT_TRUE(clip.LocalRotation(0, 0).toRotationMatrix().isApprox(expected, kTol));
}

TEST(BvhRotationTest, ChannelOrderChangesTheResult) {
  // Same angles (X=90, Z=90), different declaration order.
  const BvhClip zxy =
      ParseBvh(SingleJoint("Zrotation Xrotation Yrotation", 3, "90 90 0"), "zxy.bvh");
  const BvhClip xzy =
      ParseBvh(SingleJoint("Xrotation Zrotation Yrotation", 3, "90 90 0"), "xzy.bvh");
  // Rz(90) * Rx(90): y -> z -> z.
  ExpectNear(zxy.LocalRotation(0, 0) * Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ());
  // Rx(90) * Rz(90): y -> -x -> -x.
  ExpectNear(xzy.LocalRotation(0, 0) * Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitX());
}

TEST(BvhRotationTest, NoRotationChannelsIsIdentity) {
  const BvhClip clip = ParseBvh(SingleJoint("Xposition Zposition", 2, "10 -1"), "pos.bvh");
  EXPECT_TRUE(clip.LocalRotation(0, 0).isApprox(Eigen::Quaterniond::Identity(), kTol));
  ExpectNear(clip.LocalTranslation(0, 0), {11, 2, 2});
}

TEST(BvhRotationTest, BadIndicesAreOutOfRange) {
  const BvhClip clip = ParseBvh(kSkeleton, "walk.bvh");
  EXPECT_THROW(clip.LocalRotation(3, 0), std::out_of_range);
  EXPECT_THROW(clip.LocalRotation(0, 4), std::out_of_range);
  EXPECT_THROW(clip.LocalTranslation(-1, 0), std::out_of_range);
  EXPECT_THROW(clip.JointPositions(99), std::out_of_range);
}

TEST(BvhKinematicsTest, JointPositionsOnKnownPoses) {
  const BvhClip clip = ParseBvh(kSkeleton, "walk.bvh");
  // Rest pose translated by the root position channels.
  std::vector<Eigen::Vector3d> p = clip.JointPositions(0);
  ASSERT_EQ(p.size(), 4u);
  ExpectNear(p[0], {1, 2, 3});
  ExpectNear(p[1], {1, 12, 3});
  ExpectNear(p[2], {1, 17, 3});
  ExpectNear(p[3], {4, 2, 3});
  // Root turned 90 deg about Z: the whole body swings with it.
  p = clip.JointPositions(1);
  ExpectNear(p[0], {0, 0, 0});
  ExpectNear(p[1], {-10, 0, 0});
  ExpectNear(p[2], {-15, 0, 0});
  ExpectNear(p[3], {0, 3, 0});
  // Spine turned a further 90: Head's offset is rotated by both (180 total)
  // while Spine's own position still uses only the root's rotation.
  p = clip.JointPositions(2);
  ExpectNear(p[1], {-10, 0, 0});
  ExpectNear(p[2], {-10, -5, 0});
  ExpectNear(p[3], {0, 3, 0});
}

void ExpectSameClip(const BvhClip& a, const BvhClip& b) {
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (size_t i = 0; i < a.joints.size(); ++i) {
    EXPECT_EQ(a.joints[i].name, b.joints[i].name);
    EXPECT_EQ(a.joints[i].parent, b.joints[i].parent);
    EXPECT_EQ(a.joints[i].offset, b.joints[i].offset);
    EXPECT_EQ(a.joints[i].channels, b.joints[i].channels);
    EXPECT_EQ(a.joints[i].channel_offset, b.joints[i].channel_offset);
    EXPECT_EQ(a.joints[i].has_end_site, b.joints[i].has_end_site);
    EXPECT_EQ(a.joints[i].end_site_offset, b.joints[i].end_site_offset);
  }
  EXPECT_EQ(a.num_channels, b.num_channels);
  EXPECT_EQ(a.frame_time_s, b.frame_time_s);
  EXPECT_EQ(a.frames, b.frames);  // Exact: FormatBvh must be lossless.
}

TEST(BvhFormatTest, RoundTripsExactly) {
  BvhClip clip = ParseBvh(kSkeleton, "walk.bvh");
  clip.frames[1][0] = 0.1;
  clip.frames[1][1] = -123.456;
  clip.frames[1][2] = 1e-7;
  clip.frames[2][14] = 12345678.900000001;
  clip.joints[3].offset = {1.0 / 3.0, -2.5e10, 0.0};
  clip.frame_time_s = 1.0 / 120.0;
  const std::string text = FormatBvh(clip);
  const BvhClip back = ParseBvh(text, "roundtrip.bvh");
  ExpectSameClip(clip, back);
  EXPECT_EQ(FormatBvh(back), text);
}

TEST(BvhFormatTest, RejectsClipsThatCannotBeWritten) {
  BvhClip clip = ParseBvh(kSkeleton, "walk.bvh");
  BvhClip spaced = clip;
  spaced.joints[1].name = "Left Arm";
  EXPECT_THROW(FormatBvh(spaced), std::invalid_argument);
  BvhClip short_row = clip;
  short_row.frames[0].pop_back();
  EXPECT_THROW(FormatBvh(short_row), std::invalid_argument);
  BvhClip bad_parent = clip;
  bad_parent.joints[1].parent = 3;
  EXPECT_THROW(FormatBvh(bad_parent), std::invalid_argument);
  EXPECT_THROW(FormatBvh(BvhClip{}), std::invalid_argument);
}

TEST(BvhLoadTest, LoadsFileAndNamesMissingPath) {
  const std::string path = testing::TempDir() + "bvh_test_load.bvh";
  {
    std::ofstream out(path, std::ios::binary);
    out << kSkeleton;
  }
  const BvhClip clip = LoadBvh(path);
  EXPECT_EQ(clip.joints.size(), 4u);
  std::remove(path.c_str());

  const std::string missing = "/nonexistent/dir/missing_walk.bvh";
  try {
    LoadBvh(missing);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadBvh(testing::TempDir()), InputError);
}

TEST(BvhLoadTest, ParseErrorsNameTheFilePath) {
  const std::string path = testing::TempDir() + "bvh_test_bad.bvh";
  {
    std::ofstream out(path, std::ios::binary);
    out << Replace(kMinimal, "1 2 3\n", "1 2\n");
  }
  try {
    LoadBvh(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":10:"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

struct BadCase {
  const char* label;
  std::string text;
  // Must appear in the message; includes ":LINE:" where a line is known.
  std::string expect;
};

std::string DeepNesting(int depth) {
  std::string s = "HIERARCHY\nROOT J0\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n";
  for (int i = 1; i < depth; ++i) {
    s += "JOINT J" + std::to_string(i) + " { OFFSET 0 1 0\n";
  }
  for (int i = 0; i < depth; ++i) s += "}\n";
  return s + "MOTION\nFrames: 1\nFrame Time: 0.1\n0\n";
}

std::vector<BadCase> BadCases() {
  const std::string m = kMinimal;
  return {
      {"empty", "", "bad.bvh: unexpected end of file"},
      {"whitespace only", " \n\t\n", "bad.bvh: unexpected end of file"},
      {"not bvh", "FOO", "bad.bvh:1: expected 'HIERARCHY'"},
      {"binary garbage", std::string("\0\xff\x01\x7f{}", 6),
       "bad.bvh:1: expected 'HIERARCHY' at start of file, got '\\x00\\xff"},
      {"missing root", "HIERARCHY\nJOINT A\n", "bad.bvh:2: expected 'ROOT'"},
      {"missing joint brace",
       "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n JOINT Spine\n OFFSET 0 1 0\n"
       "}\n}\n",
       "bad.bvh:6: expected '{' after JOINT name, got 'OFFSET'"},
      {"missing joint name", Replace(m, "ROOT Hips", "ROOT {"),
       "bad.bvh:2: expected ROOT name, got '{'"},
      {"unknown channel", Replace(m, "Zposition", "Wrotation"),
       "bad.bvh:5: unknown channel 'Wrotation'"},
      {"duplicate channel", Replace(m, "Zposition", "Xposition"),
       "bad.bvh:5: duplicate channel 'Xposition'"},
      {"seven channels", Replace(m, "CHANNELS 3", "CHANNELS 7"),
       "bad.bvh:5: expected a channel count from 0 to 6"},
      {"negative channels", Replace(m, "CHANNELS 3", "CHANNELS -1"),
       "bad.bvh:5: expected a channel count"},
      {"channel count text", Replace(m, "CHANNELS 3", "CHANNELS three"),
       "bad.bvh:5: expected a channel count"},
      {"no channels", Replace(m, "CHANNELS 3 Xposition Yposition Zposition", "CHANNELS 0"),
       "bad.bvh:7: hierarchy declares no channels"},
      {"missing offset", Replace(m, "  OFFSET 0 0 0\n", "\n"), "bad.bvh:6: missing OFFSET"},
      {"duplicate offset", Replace(m, "OFFSET 0 0 0", "OFFSET 0 0 0 OFFSET 1 1 1"),
       "bad.bvh:4: duplicate OFFSET"},
      {"nan offset", Replace(m, "OFFSET 0 0 0", "OFFSET nan 0 0"),
       "bad.bvh:4: expected a finite number in OFFSET"},
      {"huge offset", Replace(m, "OFFSET 0 0 0", "OFFSET 0 1e999 0"),
       "bad.bvh:4: expected a finite number"},
      {"short offset", Replace(m, "OFFSET 0 0 0", "OFFSET 0 0"),
       "bad.bvh:5: expected a finite number in OFFSET in ROOT 'Hips', got "
       "'CHANNELS'"},
      {"duplicate joint names",
       Replace(m, "}\nMOTION", "JOINT Hips\n{\nOFFSET 0 1 0\n}\n}\nMOTION"),
       "bad.bvh:6: duplicate joint name 'Hips'"},
      {"end site without braces", Replace(m, "}\nMOTION", "End Site\nOFFSET 0 1 0\n}\nMOTION"),
       "bad.bvh:7: expected '{' after End Site"},
      {"end site unclosed", Replace(m, "}\nMOTION", "End Site\n{\nOFFSET 0 1 0\nMOTION"),
       "bad.bvh:9: expected '}' to close End Site"},
      {"end without site", Replace(m, "}\nMOTION", "End\n{\n}\n}\nMOTION"),
       "bad.bvh:7: expected 'Site'"},
      {"two end sites",
       Replace(m, "}\nMOTION", "End Site { OFFSET 0 1 0 }\nEnd Site { OFFSET 0 1 0 }\n}\nMOTION"),
       "bad.bvh:7: duplicate End Site"},
      {"stray keyword", Replace(m, "}\nMOTION", "ROTATION\n}\nMOTION"),
       "bad.bvh:6: expected OFFSET, CHANNELS, JOINT, End Site or '}'"},
      {"truncated hierarchy", "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0",
       "bad.bvh: unexpected end of file, expected a number"},
      {"unclosed root", "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n",
       "bad.bvh: unexpected end of file, missing '}' in ROOT 'Hips'"},
      {"second root", Replace(m, "}\nMOTION", "}\nROOT B\n{\nOFFSET 0 0 0\n}\nMOTION"),
       "bad.bvh:7: expected 'MOTION'"},
      {"missing motion", Replace(m, "MOTION", "MOTIONS"), "bad.bvh:7: expected 'MOTION'"},
      {"negative frames", Replace(m, "Frames: 1", "Frames: -1"),
       "bad.bvh:8: frame count must be positive, got -1"},
      {"zero frames", Replace(m, "Frames: 1", "Frames: 0"),
       "bad.bvh:8: frame count must be positive, got 0"},
      {"text frames", Replace(m, "Frames: 1", "Frames: many"),
       "bad.bvh:8: expected an integer frame count"},
      {"fractional frames", Replace(m, "Frames: 1", "Frames: 1.5"),
       "bad.bvh:8: expected an integer frame count"},
      {"frames beyond int", Replace(m, "Frames: 1", "Frames: 999999999999"),
       "bad.bvh:8: frame count '999999999999' is too large"},
      {"frames beyond int64", Replace(m, "Frames: 1", "Frames: 99999999999999999999999999"),
       "bad.bvh:8: frame count"},
      {"huge frames no data", Replace(Replace(m, "Frames: 1", "Frames: 2000000000"), "1 2 3\n", ""),
       "bad.bvh: unexpected end of file in MOTION section (frame 1 of "
       "2000000000)"},
      {"frames more than data", Replace(m, "Frames: 1", "Frames: 3") + "4 5 6\n",
       "bad.bvh: unexpected end of file in MOTION section (frame 3 of 3)"},
      {"zero frame time", Replace(m, "Time: 0.1", "Time: 0"),
       "bad.bvh:9: frame time must be a positive number"},
      {"negative frame time", Replace(m, "Time: 0.1", "Time: -0.1"),
       "bad.bvh:9: frame time must be a positive number"},
      {"nan frame time", Replace(m, "Time: 0.1", "Time: NaN"),
       "bad.bvh:9: frame time must be a positive number, got 'NaN'"},
      {"inf frame time", Replace(m, "Time: 0.1", "Time: inf"), "bad.bvh:9: frame time"},
      {"missing frame time", Replace(m, "Frame Time: 0.1", "Time: 0.1"),
       "bad.bvh:9: expected 'Frame'"},
      {"short row", Replace(m, "1 2 3\n", "1 2\n"), "bad.bvh:10: frame 1 has 2 values, expected 3"},
      {"long row", Replace(m, "1 2 3\n", "1 2 3 4\n"),
       "bad.bvh:10: frame 1 has 4 values, expected 3"},
      {"row split across lines", Replace(m, "1 2 3\n", "1 2\n3\n"),
       "bad.bvh:10: frame 1 has 2 values, expected 3"},
      {"text in row", Replace(m, "1 2 3\n", "1 x 3\n"),
       "bad.bvh:10: frame 1 value 2: expected a finite number, got 'x'"},
      {"nan in row", Replace(m, "1 2 3\n", "1 2 nan\n"), "bad.bvh:10: frame 1 value 3"},
      {"overflow in row", Replace(m, "1 2 3\n", "1e400 2 3\n"), "bad.bvh:10: frame 1 value 1"},
      {"extra rows", m + "4 5 6\n",
       "bad.bvh:11: unexpected data after the last frame (1 frames declared)"},
      {"too deep", DeepNesting(300), "bad.bvh:261: joints nested deeper than 256"},
      {"long garbage token", "HIERARCHY " + std::string(100000, 'x'),
       "bad.bvh:1: expected 'ROOT' after HIERARCHY, got 'xxxxxxxx"},
  };
}

TEST(BvhErrorTest, BadInputsRaiseOneLineInputError) {
  for (const BadCase& c : BadCases()) {
    SCOPED_TRACE(c.label);
    try {
      ParseBvh(c.text, "bad.bvh");
      ADD_FAILURE() << "no error for: " << c.label;
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(c.expect), std::string::npos)
          << "message: " << msg << "\nwanted: " << c.expect;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
      EXPECT_LT(msg.size(), 300u) << msg;
    }
  }
}

TEST(BvhErrorTest, DepthLimitIsInclusive) {
  EXPECT_EQ(ParseBvh(DeepNesting(256), "deep.bvh").joints.size(), 256u);
  EXPECT_THROW(ParseBvh(DeepNesting(257), "deep.bvh"), InputError);
}

TEST(BvhErrorTest, ControlCharactersInSourceNameAreEscaped) {
  try {
    ParseBvh("", "a\nb.bvh");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("a\\x0ab.bvh"), std::string::npos);
  }
}

// Parses `text` and insists the only outcomes are success or InputError;
// on success the clip must also be usable and re-writable. Counts the successes in `accepted`.
void ParseSafely(const std::string& text, int* accepted = nullptr) {
  try {
    const BvhClip clip = ParseBvh(text, "fuzz.bvh");
    if (accepted) ++*accepted;
    for (int f = 0; f < static_cast<int>(clip.frames.size()); ++f) {
      ASSERT_EQ(clip.JointPositions(f).size(), clip.joints.size());
    }
    const BvhClip back = ParseBvh(FormatBvh(clip), "fuzz-roundtrip.bvh");
    ASSERT_EQ(back.frames, clip.frames);
  } catch (const InputError& e) {
    const std::string msg = e.what();
    ASSERT_NE(msg.find("fuzz.bvh"), std::string::npos) << msg;
    ASSERT_EQ(msg.find('\n'), std::string::npos) << msg;
  } catch (const std::exception& e) {
    FAIL() << "unexpected exception: " << e.what() << "\ninput:\n" << text;
  }
}

TEST(BvhFuzzTest, PrefixesFlipsAndDeletionsOnlyThrowInputError) {
  const std::string valid = kSkeleton;
  int accepted = 0;
  for (size_t n = 0; n <= valid.size(); ++n) {
    ParseSafely(valid.substr(0, n), &accepted);
  }
  const char kFlips[] = {'\0', '\xff', '{', '}', ' ', '\n', '9', '-', 'x', 'e'};
  for (size_t i = 0; i < valid.size(); ++i) {
    for (const char c : kFlips) {
      std::string mutated = valid;
      mutated[i] = c;
      ParseSafely(mutated, &accepted);
    }
    std::string deleted = valid;
    deleted.erase(i, 1);
    ParseSafely(deleted, &accepted);
    if (testing::Test::HasFatalFailure()) return;
  }
  // Some mutations (e.g. a digit changed) are still valid files.
  EXPECT_GT(accepted, 0);
}

TEST(BvhFuzzTest, RandomTokenSoupOnlyThrowsInputError) {
  const std::vector<std::string> kWords = {
      "HIERARCHY", "ROOT",      "JOINT",     "End",       "Site",   "{",         "}",     "OFFSET",
      "CHANNELS",  "0",         "3",         "6",         "7",      "-1",        "1.5",   "nan",
      "1e999",     "Xrotation", "Yposition", "Zrotation", "MOTION", "Frames:",   "Frame", "Time:",
      "0.1",       "A",         "B",         "\n",        "\r",     "2147483648"};
  // Every outcome is checked by ParseSafely; a soup is seldom a valid file, so the successes
  // are not counted.
  std::mt19937 rng(12345);
  for (int trial = 0; trial < 3000; ++trial) {
    // Starting from a valid prefix gets the soup past the first keywords.
    std::string text = trial % 2 == 0 ? "HIERARCHY\nROOT R\n{\n" : "";
    const int len = static_cast<int>(rng() % 60);
    for (int k = 0; k < len; ++k) {
      text += kWords[rng() % kWords.size()];
      text += ' ';
    }
    ParseSafely(text);
    if (testing::Test::HasFatalFailure()) return;
  }
}

}  // namespace
}  // namespace mocap::sim
