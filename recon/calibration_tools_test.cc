// The calibration tools read from a marker set (each bad set refused with the marker or rule it
// breaks), and the wand's and the L-frame's images labeled on random draws: any order, any
// turn and size, a little centroid noise; what is not the tool is refused.

#include "recon/calibration_tools.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"

namespace mocap::recon {
namespace {

// A marker set describing tools of the given wand offsets and L-frame arms (x of L1 and L2, y of
// L3).
MarkerSet ToolsSet(double w1, double w2, double l1, double l2, double l3) {
  MarkerSet set;
  set.name = "tools";
  set.diameter_m = 0.019;
  set.markers = {{"W0", "wand", {0, 0, 0}},       {"W1", "wand", {w1, 0, 0}},
                 {"W2", "wand", {w2, 0, 0}},      {"L0", "lframe", {0, 0, 0.03}},
                 {"L1", "lframe", {l1, 0, 0.03}}, {"L2", "lframe", {l2, 0, 0.03}},
                 {"L3", "lframe", {0, l3, 0.03}}};
  return set;
}

CalibrationTools StandardTools() {
  return CalibrationTools::FromMarkerSet(ToolsSet(0.18, 0.5, 0.35, 0.8, 0.5), "tools.yaml");
}

std::vector<ImagePoint> ToolPoints(const std::vector<Eigen::Vector2d>& pixels) {
  std::vector<ImagePoint> points;
  for (const Eigen::Vector2d& p : pixels) points.push_back({p, false});
  return points;
}

// The message of the InputError `read` throws ("" when it throws none).
template <class F>
std::string ToolsError(F read) {
  try {
    read();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CalibrationToolsFromMarkerSet, TakesTheWandAndLFrameGeometryOfAnyValidSet) {
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> length(0.2, 1.2), share(0.12, 0.43), arm(0.2, 1.0);
  for (int i = 0; i < 100; ++i) {
    const double w2 = length(rng), w1 = share(rng) * w2, l2 = arm(rng), l1 = share(rng) * l2,
                 l3 = arm(rng);
    const MarkerSet set = ToolsSet(w1, w2, l1, l2, l3);
    const CalibrationTools tools = CalibrationTools::FromMarkerSet(set, "t.yaml");
    EXPECT_EQ(tools.wand_offsets_m[0], 0);
    EXPECT_EQ(tools.wand_offsets_m[1], w1);
    EXPECT_EQ(tools.wand_offsets_m[2], w2);
    EXPECT_EQ(tools.wand_length_m(), w2);
    EXPECT_EQ(tools.marker_diameter_m, set.diameter_m);
    for (int k = 0; k < 4; ++k) EXPECT_EQ(tools.lframe_m[k], set.markers[3 + k].offset) << k;
  }
}

TEST(CalibrationToolsFromMarkerSet, BadSetsNameTheFileAndTheMarkerOrRule) {
  for (const std::string name : {"W0", "W2", "L0", "L3"}) {
    MarkerSet set = ToolsSet(0.18, 0.5, 0.35, 0.8, 0.5);
    set.markers.erase(set.markers.begin() + set.Find(name));
    const std::string body = name[0] == 'W' ? "wand" : "lframe";
    EXPECT_EQ(ToolsError([&] { CalibrationTools::FromMarkerSet(set, "tools.yaml"); }),
              "tools.yaml: calibration tools need marker " + name + " (on body " + body + ")");
  }
  MarkerSet moved = ToolsSet(0.18, 0.5, 0.35, 0.8, 0.5);
  moved.markers[moved.Find("L2")].body = "wand";
  EXPECT_EQ(ToolsError([&] { CalibrationTools::FromMarkerSet(moved, "tools.yaml"); }),
            "tools.yaml: marker L2 must be on body lframe, not wand");
  MarkerSet bent = ToolsSet(0.18, 0.5, 0.35, 0.8, 0.5);
  bent.markers[bent.Find("W1")].offset.z() = 0.01;
  EXPECT_NE(ToolsError([&] {
              CalibrationTools::FromMarkerSet(bent, "tools.yaml");
            }).find("tools.yaml: wand marker W1 must lie on the wand's +X axis"),
            std::string::npos);
  // Ends that cannot be told apart: the middle marker halfway, or at an end.
  for (const auto& [first, second] :
       std::vector<std::pair<double, double>>{{0.25, 0.5}, {0.02, 0.5}, {0.6, 0.5}, {0.2, 0.2}}) {
    const double w1 = first,
                 w2 = second;  // a lambda may not capture a structured binding (Clang 14)
    EXPECT_NE(ToolsError([&] {
                CalibrationTools::FromMarkerSet(ToolsSet(w1, w2, 0.35, 0.8, 0.5), "tools.yaml");
              }).find("tools.yaml: wand offsets must be 0 < W1 < W2"),
              std::string::npos)
        << w1 << " " << w2;
  }
  MarkerSet shifted = ToolsSet(0.18, 0.5, 0.35, 0.8, 0.5);
  for (int k = 0; k < 3; ++k) shifted.markers[k].offset.x() += 0.05;  // W0 not at the origin
  EXPECT_NE(ToolsError([&] {
              CalibrationTools::FromMarkerSet(shifted, "tools.yaml");
            }).find("wand offsets"),
            std::string::npos);
}

TEST(CalibrationToolsLabelWand, LabelsRandomWandImagesInAnyOrder) {
  const CalibrationTools tools = StandardTools();
  const double ratio = tools.wand_offsets_m[1] / tools.wand_offsets_m[2];
  std::mt19937_64 rng(32);
  std::uniform_real_distribution<double> place(0, 1000), angle(-M_PI, M_PI), length(30, 500),
      noise(-0.25, 0.25);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector2d a{place(rng), place(rng)};
    const double turn = angle(rng), l = length(rng);
    const Eigen::Vector2d dir(std::cos(turn), std::sin(turn));
    std::vector<Eigen::Vector2d> truth = {a, a + ratio * l * dir, a + l * dir};
    for (Eigen::Vector2d& p : truth) p += Eigen::Vector2d{noise(rng), noise(rng)};
    std::vector<Eigen::Vector2d> shuffled = truth;
    std::shuffle(shuffled.begin(), shuffled.end(), rng);
    const auto labels = LabelWand(ToolPoints(shuffled), tools);
    ASSERT_TRUE(labels.has_value()) << "length " << l << " turn " << turn;
    for (int k = 0; k < 3; ++k) ASSERT_EQ((*labels)[k], truth[k]) << k;
  }
}

TEST(CalibrationToolsLabelWand, RefusesWhatIsNotTheWand) {
  const CalibrationTools tools = StandardTools();
  const WandLabelOptions options;
  const double ratio = tools.wand_offsets_m[1] / tools.wand_offsets_m[2];
  std::mt19937_64 rng(33);
  std::uniform_real_distribution<double> place(0, 1000), angle(-M_PI, M_PI), length(40, 500);
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector2d a{place(rng), place(rng)};
    const double turn = angle(rng), l = length(rng);
    const Eigen::Vector2d dir(std::cos(turn), std::sin(turn)), across(-dir.y(), dir.x());
    const Eigen::Vector2d w0 = a, w1 = a + ratio * l * dir, w2 = a + l * dir;
    // Bent: the middle marker off the line by more than the tolerance.
    const double off = 1.5 * (options.line_tolerance_px + 0.01 * l);
    EXPECT_FALSE(LabelWand(ToolPoints({w0, w1 + off * across, w2}), tools));
    // Divided otherwise than the wand is.
    EXPECT_FALSE(LabelWand(
        ToolPoints({w0, a + (ratio + 1.5 * options.ratio_tolerance) * l * dir, w2}), tools));
    // Too short to trust, though shaped as the wand.
    const double short_l = 0.9 * options.min_length_px;
    EXPECT_FALSE(LabelWand(ToolPoints({a, a + ratio * short_l * dir, a + short_l * dir}), tools));
    // A point more or fewer, or one merged.
    EXPECT_FALSE(LabelWand(ToolPoints({w0, w1, w2, w2 + 30 * across}), tools));
    EXPECT_FALSE(LabelWand(ToolPoints({w0, w2}), tools));
    std::vector<ImagePoint> merged = ToolPoints({w0, w1, w2});
    merged[std::uniform_int_distribution<int>(0, 2)(rng)].merged = true;
    EXPECT_FALSE(LabelWand(merged, tools));
    // The same points unbent are the wand (the refusals are the changes' doing).
    EXPECT_TRUE(LabelWand(ToolPoints({w0, w1, w2}), tools));
  }
}

TEST(CalibrationToolsLabelLFrame, LabelsRandomLFrameImagesInAnyOrderTurnAndSize) {
  const CalibrationTools tools = StandardTools();
  std::mt19937_64 rng(34);
  std::uniform_real_distribution<double> place(200, 800), angle(-M_PI, M_PI), scale(60, 600),
      noise(-0.2, 0.2);
  for (int i = 0; i < 1000; ++i) {
    const double turn = angle(rng), s = scale(rng);
    // Seen from above or from below the floor's plane (mirrored).
    const double mirror = std::bernoulli_distribution(0.5)(rng) ? -1 : 1;
    const Eigen::Vector2d origin{place(rng), place(rng)};
    const Eigen::Matrix2d r =
        Eigen::Rotation2Dd(turn).toRotationMatrix() * Eigen::Vector2d(1, mirror).asDiagonal();
    std::vector<Eigen::Vector2d> truth;
    for (const Eigen::Vector3d& p : tools.lframe_m)
      truth.push_back(origin + s * r * p.head<2>() + Eigen::Vector2d{noise(rng), noise(rng)});
    std::vector<Eigen::Vector2d> shuffled = truth;
    std::shuffle(shuffled.begin(), shuffled.end(), rng);
    const auto labels = LabelLFrame(ToolPoints(shuffled), tools);
    ASSERT_TRUE(labels.has_value()) << "scale " << s << " turn " << turn;
    for (int k = 0; k < 4; ++k) ASSERT_EQ((*labels)[k], truth[k]) << k;
  }
}

TEST(CalibrationToolsLabelLFrame, RefusesWhatIsNotTheLFrame) {
  const CalibrationTools tools = StandardTools();
  std::mt19937_64 rng(35);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), scale(60, 600);
  for (int i = 0; i < 300; ++i) {
    const Eigen::Matrix2d r = Eigen::Rotation2Dd(angle(rng)).toRotationMatrix();
    const double s = scale(rng);
    std::vector<Eigen::Vector2d> px;
    for (const Eigen::Vector3d& p : tools.lframe_m)
      px.push_back(Eigen::Vector2d(500, 500) + s * r * p.head<2>());
    const Eigen::Vector2d along = r.col(0), across = r.col(1);
    const double long_arm = s * tools.lframe_m[2].x();
    EXPECT_TRUE(LabelLFrame(ToolPoints(px), tools));
    // The short arm's marker nearly on the long arm's line: no L.
    std::vector<Eigen::Vector2d> flat = px;
    flat[3] = px[0] + 0.1 * long_arm * across + 0.3 * long_arm * along;
    EXPECT_FALSE(LabelLFrame(ToolPoints(flat), tools));
    // The long arm's middle marker where another frame's would be.
    std::vector<Eigen::Vector2d> other = px;
    other[1] = px[0] + 0.7 * long_arm * along;
    EXPECT_FALSE(LabelLFrame(ToolPoints(other), tools));
    // Three points, five, or one merged.
    EXPECT_FALSE(LabelLFrame(ToolPoints({px[0], px[1], px[2]}), tools));
    EXPECT_FALSE(LabelLFrame(ToolPoints({px[0], px[1], px[2], px[3], px[3] + 40 * along}), tools));
    std::vector<ImagePoint> merged = ToolPoints(px);
    merged[std::uniform_int_distribution<int>(0, 3)(rng)].merged = true;
    EXPECT_FALSE(LabelLFrame(merged, tools));
  }
  // Too small an image to trust: the long arm under 20 px.
  std::vector<Eigen::Vector2d> tiny;
  for (const Eigen::Vector3d& p : tools.lframe_m)
    tiny.push_back(Eigen::Vector2d(50, 50) + 20 * p.head<2>());
  EXPECT_FALSE(LabelLFrame(ToolPoints(tiny), tools));
}

}  // namespace
}  // namespace mocap::recon
