// The charts' drawing vocabulary: 1-2-5 tick steps and ticks on random ranges, tick and note
// labels that read back to their values, percentiles against their definition, text placed
// where its alignment says, dashes where they should be, and PNG files that decode to the image.

#include "report/draw.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"

namespace mocap::report::internal {
namespace {

// The ink's columns and rows on a white canvas: the box of every pixel darker than 200.
cv::Rect DrawInkBox(const cv::Mat& image) {
  cv::Mat grey;
  cv::extractChannel(image, grey, 0);
  cv::Mat ink = grey < 200;
  return cv::boundingRect(ink);
}

cv::Mat DrawWhite(int width, int height) {
  return cv::Mat(height, width, CV_8UC3, cv::Scalar::all(255));
}

TEST(Draw, NiceStepIsOneTwoOrFiveTimesAPowerOfTenAndGivesAboutTheTargetIntervals) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> exponent(-6, 6), target(2, 12);
  for (int i = 0; i < 2000; ++i) {
    const double range = std::pow(10.0, exponent(rng)), t = target(rng);
    const double step = NiceStep(range, t);
    const double mantissa = step / std::pow(10.0, std::floor(std::log10(step) + 1e-12));
    const bool one_two_five = std::abs(mantissa - 1) < 1e-9 || std::abs(mantissa - 2) < 1e-9 ||
                              std::abs(mantissa - 5) < 1e-9;
    ASSERT_TRUE(one_two_five) << "range " << range << " target " << t << " step " << step;
    // Rounding the raw step to the nearest of 1, 2, 5, 10 moves it by at most x1.5 either way
    // (5 for 3..7: 0.6 to 1.4).
    const double intervals = range / step;
    ASSERT_GE(intervals, 0.6 * t - 1e-9) << range << " " << t;
    ASSERT_LE(intervals, 1.5 * t + 1e-9) << range << " " << t;
  }
  // Nothing to divide: one unit.
  for (double bad : {0.0, -3.0, std::nan(""), HUGE_VAL}) EXPECT_EQ(NiceStep(bad, 5), 1) << bad;
}

TEST(Draw, TicksAreTheStepsMultiplesWithinTheRangeEndsIncluded) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> centre(-1000, 1000), exponent(-3, 3);
  for (int i = 0; i < 500; ++i) {
    const double span = std::pow(10.0, exponent(rng));
    const double lo = centre(rng) * span, hi = lo + span;
    const double step = NiceStep(hi - lo, 6);
    const std::vector<double> ticks = TicksWithin(lo, hi, step);
    ASSERT_FALSE(ticks.empty());
    for (size_t k = 0; k < ticks.size(); ++k) {
      const double multiple = ticks[k] / step;
      ASSERT_NEAR(multiple, std::round(multiple), 1e-6) << ticks[k] << " step " << step;
      ASSERT_GE(ticks[k], lo - 1e-6 * step);
      ASSERT_LE(ticks[k], hi + 1e-6 * step);
      if (k > 0) {
        ASSERT_NEAR(ticks[k] - ticks[k - 1], step, 1e-9 * std::max(1.0, std::abs(ticks[k])));
      }
    }
    // None missing at either end.
    EXPECT_LT(ticks.front() - step, lo);
    EXPECT_GT(ticks.back() + step, hi);
  }
  // Ends on multiples are ticks themselves.
  const std::vector<double> tenths = TicksWithin(0.3, 1.2, 0.1);
  ASSERT_EQ(tenths.size(), 10u);
  EXPECT_NEAR(tenths.front(), 0.3, 1e-12);
  EXPECT_NEAR(tenths.back(), 1.2, 1e-12);
  EXPECT_TRUE(TicksWithin(0, 1, 0).empty());
  EXPECT_TRUE(TicksWithin(0, 1, -0.5).empty());
  EXPECT_TRUE(TicksWithin(2, 1, 0.5).empty());
}

TEST(Draw, TickLabelsHaveTheStepsDecimalsAndReadBackToTheTick) {
  std::mt19937_64 rng(13);
  std::uniform_int_distribution<int> exponent(-5, 4), multiple(-200, 200), mantissa(0, 2);
  for (int i = 0; i < 1000; ++i) {
    const int e = exponent(rng);
    const double step = std::array<double, 3>{1, 2, 5}[mantissa(rng)] * std::pow(10.0, e);
    const double value = multiple(rng) * step;
    const std::string label = FormatTick(value, step);
    const size_t point = label.find('.');
    const int decimals =
        point == std::string::npos ? 0 : static_cast<int>(label.size() - point - 1);
    ASSERT_EQ(decimals, std::max(0, -e)) << label << " step " << step;
    ASSERT_NEAR(std::strtod(label.c_str(), nullptr), value, 1e-9 * std::max(1.0, std::abs(value)))
        << label;
  }
  // A zero that rounding left a hair below zero is not written "-0".
  EXPECT_EQ(FormatTick(-1e-17, 0.1), "0.0");
  EXPECT_EQ(FormatTick(-3e-13, 1), "0");
}

TEST(Draw, NoteValuesKeepThreeSignificantDigits) {
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> exponent(-8, 8);
  std::bernoulli_distribution negative(0.3);
  for (int i = 0; i < 1000; ++i) {
    const double v = (negative(rng) ? -1 : 1) * std::pow(10.0, exponent(rng));
    const std::string text = FormatValue(v);
    // Three significant digits: within half a unit of the third digit, 0.5 % at most.
    ASSERT_NEAR(std::strtod(text.c_str(), nullptr), v, 5e-3 * std::abs(v)) << text;
  }
}

TEST(Draw, PercentileInterpolatesTheSortedFiniteValues) {
  std::mt19937_64 rng(15);
  std::uniform_real_distribution<double> value(-50, 50), p(0, 100);
  std::uniform_int_distribution<int> count(1, 40);
  for (int i = 0; i < 300; ++i) {
    std::vector<double> values(count(rng));
    for (double& v : values) v = value(rng);
    std::vector<double> sorted = values;
    std::sort(sorted.begin(), sorted.end());
    std::vector<double> with_junk = values;
    with_junk.insert(with_junk.begin() + with_junk.size() / 2, {std::nan(""), HUGE_VAL, -HUGE_VAL});
    EXPECT_EQ(Percentile(values, 0), sorted.front());
    EXPECT_EQ(Percentile(values, 100), sorted.back());
    EXPECT_EQ(Percentile(values, -20), sorted.front());  // clamped
    EXPECT_EQ(Percentile(values, 250), sorted.back());
    const double q = p(rng);
    const double rank = q / 100 * (sorted.size() - 1);
    const size_t below = static_cast<size_t>(rank);
    const double expected =
        below + 1 < sorted.size()
            ? sorted[below] + (rank - below) * (sorted[below + 1] - sorted[below])
            : sorted[below];
    EXPECT_NEAR(Percentile(values, q), expected, 1e-9);
    // What is not a number is not a value.
    EXPECT_NEAR(Percentile(with_junk, q), expected, 1e-9);
    // The rank of a value is at least the share of values below it.
    const double at = Percentile(values, q);
    const auto under =
        std::count_if(sorted.begin(), sorted.end(), [&](double v) { return v < at - 1e-12; });
    EXPECT_LE(static_cast<double>(under), rank + 1);
  }
  EXPECT_TRUE(std::isnan(Percentile({}, 50)));
  EXPECT_TRUE(std::isnan(Percentile({std::nan(""), HUGE_VAL}, 50)));
}

TEST(Draw, TextLandsWhereItsAlignmentSays) {
  const std::string text = "AREA 87.5 HIT";  // no descenders: the ink stops at the baseline
  const cv::Size size = TextSize(text, kLabelFont);
  EXPECT_GT(TextSize(text + "xx", kLabelFont).width, size.width);
  EXPECT_EQ(MaxTextWidth({"a", text, "bb"}, kLabelFont), size.width);
  EXPECT_EQ(MaxTextWidth({}, kLabelFont), 0);
  const int x = 200, y = 60;
  for (const Align align : {Align::kLeft, Align::kCentre, Align::kRight}) {
    cv::Mat image = DrawWhite(400, 100);
    PutText(image, text, x, y, kLabelFont, kInk, align);
    const cv::Rect box = DrawInkBox(image);
    ASSERT_GT(box.area(), 0);
    // Glyphs sit a pixel or two inside their advance box.
    const double start = align == Align::kLeft     ? x
                         : align == Align::kCentre ? x - size.width / 2.0
                                                   : x - size.width;
    EXPECT_NEAR(box.x, start, 4) << static_cast<int>(align);
    EXPECT_NEAR(box.x + box.width, start + size.width, 4) << static_cast<int>(align);
    EXPECT_LE(box.y + box.height, y + 2);  // capitals and digits rest on the baseline
  }
  cv::Mat untouched = DrawWhite(50, 50);
  PutText(untouched, "", 10, 10, kLabelFont, kInk);
  EXPECT_EQ(DrawInkBox(untouched).area(), 0);
}

TEST(Draw, VerticalTextReadsUpwardsCentredOnItsPoint) {
  const std::string text = "bound (mm)";
  const cv::Size size = TextSize(text, kLabelFont);
  cv::Mat image = DrawWhite(120, 300);
  PutVerticalText(image, text, 60, 150, kLabelFont, kInk);
  const cv::Rect box = DrawInkBox(image);
  // Turned a quarter: the text's width runs down the image.
  EXPECT_NEAR(box.height, size.width, 4);
  EXPECT_LT(box.width, size.height + 8);
  EXPECT_NEAR(box.y + box.height / 2.0, 150, 4);
  EXPECT_NEAR(box.x + box.width / 2.0, 60, 6);
  // Reading upwards: its first letter ("b", with an ascender on its left) at the bottom.
  cv::Mat first = DrawWhite(120, 300);
  PutVerticalText(first, "b", 60, 250, kLabelFont, kInk);
  EXPECT_GT(DrawInkBox(first).y, box.y + box.height / 2);
  // Off the edge it is clipped, not a crash, and the image keeps its size.
  cv::Mat edge = DrawWhite(40, 40);
  PutVerticalText(edge, text, 0, 0, kLabelFont, kInk);
  PutVerticalText(edge, text, 500, 500, kLabelFont, kInk);
  EXPECT_EQ(edge.size(), cv::Size(40, 40));
}

TEST(Draw, DashedLineLeavesGapsBetweenItsDashes) {
  cv::Mat image = DrawWhite(300, 20);
  const double dash = 8, gap = 5;
  DashedLine(image, {10, 10}, {290, 10}, cv::Scalar::all(0), dash, gap);
  for (double s = 0; s < 276; s += 0.5) {  // short of the end's antialiased cap
    const double phase = std::fmod(s, dash + gap);
    const int value = image.at<cv::Vec3b>(10, static_cast<int>(std::round(10 + s)))[0];
    if (phase >= 1.5 && phase <= dash - 1.5) {
      EXPECT_LT(value, 100) << "dash at " << s;
    } else if (phase >= dash + 1.5 && phase <= dash + gap - 1.5) {
      EXPECT_GT(value, 200) << "gap at " << s;
    }
  }
  cv::Mat nothing = DrawWhite(30, 30);
  DashedLine(nothing, {10, 10}, {10, 10}, cv::Scalar::all(0));
  EXPECT_EQ(DrawInkBox(nothing).area(), 0);
}

TEST(Draw, FixedPointCoordinatesKeepSixteenthsOfAPixel) {
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> coordinate(-2000, 2000);
  for (int i = 0; i < 1000; ++i) {
    const double x = coordinate(rng), y = coordinate(rng);
    const cv::Point p = Fixed(x, y);
    ASSERT_LE(std::abs(p.x / double(1 << kShift) - x), 0.5 / (1 << kShift) + 1e-12);
    ASSERT_LE(std::abs(p.y / double(1 << kShift) - y), 0.5 / (1 << kShift) + 1e-12);
  }
}

TEST(Draw, ViridisRunsFromDarkPurpleToYellowGettingLighter) {
  const std::vector<cv::Vec3b>& lut = Viridis();
  ASSERT_EQ(lut.size(), 256u);
  auto lightness = [](const cv::Vec3b& bgr) {
    return 0.114 * bgr[0] + 0.587 * bgr[1] + 0.299 * bgr[2];
  };
  // Its published ends: #440154 and #fde725 (BGR here), to within OpenCV's table.
  const cv::Vec3b first = lut.front(), last = lut.back();
  EXPECT_NEAR(first[2], 0x44, 6);
  EXPECT_NEAR(first[1], 0x01, 6);
  EXPECT_NEAR(first[0], 0x54, 6);
  EXPECT_NEAR(last[2], 0xfd, 6);
  EXPECT_NEAR(last[1], 0xe7, 6);
  EXPECT_NEAR(last[0], 0x25, 6);
  // Perceptually even: lighter step by step (over a few entries: 8-bit rounding).
  for (size_t i = 4; i < lut.size(); i += 4)
    EXPECT_GT(lightness(lut[i]), lightness(lut[i - 4])) << i;
  EXPECT_EQ(&Viridis(), &lut);  // built once
}

TEST(Draw, WrittenPngDecodesToTheSameImage) {
  std::mt19937_64 rng(17);
  std::uniform_int_distribution<int> byte(0, 255);
  cv::Mat image(37, 53, CV_8UC3);
  for (int r = 0; r < image.rows; ++r)
    for (int c = 0; c < image.cols; ++c)
      for (int k = 0; k < 3; ++k) image.at<cv::Vec3b>(r, c)[k] = static_cast<uint8_t>(byte(rng));
  const std::string path = testing::TempDir() + "/draw_test_random.png";
  WritePng(path, image);
  const cv::Mat back = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_EQ(back.size(), image.size());
  EXPECT_EQ(cv::norm(back, image, cv::NORM_INF), 0);
  std::filesystem::remove(path);
}

TEST(Draw, PngThatCannotBeWrittenNamesItsPath) {
  const std::string nowhere = testing::TempDir() + "/draw_test_no_such_folder/chart.png";
  try {
    WritePng(nowhere, DrawWhite(4, 4));
    FAIL() << "wrote into a folder that does not exist";
  } catch (const RuntimeFailure& e) {
    EXPECT_NE(std::string(e.what()).find(nowhere), std::string::npos) << e.what();
  }
  const std::string empty = testing::TempDir() + "/draw_test_empty.png";
  try {
    WritePng(empty, cv::Mat());
    FAIL() << "encoded an empty image";
  } catch (const RuntimeFailure& e) {
    EXPECT_NE(std::string(e.what()).find(empty), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("PNG encoding failed"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(empty));
}

}  // namespace
}  // namespace mocap::report::internal
