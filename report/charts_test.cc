#include "report/charts.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "core/error.h"
#include "report/frame_overlay.h"
#include "report/test_pictures.h"

namespace mocap::report {
namespace {

// ---- Line charts. ----

TEST(LineChart, SeriesAreDrawnWhereTheAxesPutTheirValues) {
  LineChart chart;
  chart.title = "two lines";
  chart.y_label = "value (mm)";
  chart.x = Times(101, 0.1);
  Series rising{"rising", {}}, falling{"falling", {}};
  for (double x : chart.x) {
    rising.y.push_back(1 + 0.3 * x);
    falling.y.push_back(9 - 0.5 * x);
  }
  chart.series = {rising, falling};
  const std::string path = OutPath("line_basic.png");
  const LineChartLayout layout = WriteLineChart(path, chart);
  const cv::Mat image = ReadBack(path);
  ASSERT_EQ(image.cols, 1400);
  ASSERT_EQ(image.rows, 600);
  ExpectWhiteMargins(image);
  ASSERT_EQ(layout.series_colours.size(), 2u);
  EXPECT_NE(layout.series_colours[0], layout.series_colours[1]);
  EXPECT_LE(layout.y_min, 1.0);
  EXPECT_GE(layout.y_max, 9.0);
  for (int i : {5, 20, 50, 80, 95}) {
    const double x = chart.x[i];
    EXPECT_TRUE(
        ColourNear(image, layout.PixelX(x), layout.PixelY(rising.y[i]), layout.series_colours[0]))
        << "rising at x = " << x;
    EXPECT_TRUE(
        ColourNear(image, layout.PixelX(x), layout.PixelY(falling.y[i]), layout.series_colours[1]))
        << "falling at x = " << x;
    // Well away from the line, the series' colour is absent.
    EXPECT_FALSE(ColourNear(image, layout.PixelX(x), layout.PixelY(rising.y[i]) + 25,
                            layout.series_colours[0], 2));
  }
}

TEST(LineChart, NanLeavesAGapInTheLine) {
  LineChart chart;
  chart.x = Times(101, 0.1);
  Series s{"with gap", std::vector<double>(101, 2.0)};
  for (int i = 40; i <= 60; ++i) s.y[i] = std::nan("");
  chart.series = {s};
  const std::string path = OutPath("line_gap.png");
  const LineChartLayout layout = WriteLineChart(path, chart);
  const cv::Mat image = ReadBack(path);
  const Rgb colour = layout.series_colours[0];
  EXPECT_TRUE(ColourNear(image, layout.PixelX(3.0), layout.PixelY(2.0), colour));
  EXPECT_TRUE(ColourNear(image, layout.PixelX(7.0), layout.PixelY(2.0), colour));
  for (double x : {4.3, 5.0, 5.7}) {
    for (int y = layout.plot.y; y < layout.plot.y + layout.plot.height; ++y) {
      ASSERT_GT(Distance(At(image, layout.PixelX(x), y), colour), 60)
          << "line drawn at x = " << x << ", pixel row " << y;
    }
  }
}

TEST(LineChart, ClipsSpikesAtAPercentileAndMarksThem) {
  LineChart chart;
  chart.y_label = "error (mm)";
  chart.x = Times(200, 0.01);
  Series s{"error", {}};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> noise(0.2, 0.8);
  for (size_t i = 0; i < chart.x.size(); ++i) s.y.push_back(noise(rng));
  s.y[100] = 40;  // a spike
  s.y[150] = 25;
  chart.series = {s};
  chart.clip_percentile = 95;
  const std::string path = OutPath("line_clipped.png");
  const LineChartLayout layout = WriteLineChart(path, chart);
  EXPECT_LT(layout.y_max, 5.0);
  EXPECT_EQ(layout.clipped_points, 2);
  const cv::Mat image = ReadBack(path);
  // The marks sit just inside the top edge above the spikes, wider than the (near vertical)
  // line that runs off the top there.
  for (int i : {100, 150}) {
    for (int side : {-3, 3}) {
      EXPECT_TRUE(ColourNear(image, layout.PixelX(chart.x[i]) + side, layout.plot.y + 8,
                             layout.series_colours[0], 0))
          << i;
    }
  }
  EXPECT_FALSE(ColourNear(image, layout.PixelX(chart.x[50]) + 3, layout.plot.y + 8,
                          layout.series_colours[0], 0));
  // Without clipping the axis takes the spike.
  chart.clip_percentile = kNaN;
  EXPECT_GE(WriteLineChart(OutPath("line_unclipped.png"), chart).y_max, 40.0);
}

TEST(LineChart, LogAxisSpacesDecadesEvenlyAndDrawsThresholds) {
  LineChart chart;
  chart.x = Times(50, 0.1);
  Series s{"error", {}};
  for (size_t i = 0; i < chart.x.size(); ++i) s.y.push_back(std::pow(10.0, -1 + 3.0 * i / 49));
  s.y[10] = 0;  // not drawable on a log axis: a gap, not a failure
  chart.series = {s};
  chart.log_y = true;
  chart.thresholds = {{1.0, "target 1 mm"}};
  const std::string path = OutPath("line_log.png");
  const LineChartLayout layout = WriteLineChart(path, chart);
  EXPECT_NEAR(layout.PixelY(1) - layout.PixelY(10), layout.PixelY(10) - layout.PixelY(100), 1e-9);
  const cv::Mat image = ReadBack(path);
  for (int i : {5, 25, 45}) {
    EXPECT_TRUE(ColourNear(image, layout.PixelX(chart.x[i]), layout.PixelY(s.y[i]),
                           layout.series_colours[0]))
        << i;
  }
  // The dashed threshold line: dark pixels along its row, on dashes and off them.
  int dark = 0, light = 0;
  const double y = layout.PixelY(1.0);
  for (int x = layout.plot.x + 10; x < layout.plot.x + 400; ++x) {
    const Rgb p = At(image, x, y);
    if (p.r < 120 && p.g < 120 && p.b < 120)
      ++dark;
    else
      ++light;
  }
  EXPECT_GT(dark, 150);
  EXPECT_GT(light, 80);
}

TEST(LineChart, EmptyDataDrawsAnEmptyChart) {
  LineChart chart;
  chart.title = "nothing yet";
  const std::string path = OutPath("line_empty.png");
  const LineChartLayout layout = WriteLineChart(path, chart);
  const cv::Mat image = ReadBack(path);
  EXPECT_EQ(image.cols, chart.width);
  ExpectWhiteMargins(image);
  EXPECT_LT(layout.x_min, layout.x_max);
  chart.x = {0, 1, 2};
  chart.series = {{"all missing", {kNaN, kNaN, kNaN}}};
  EXPECT_NO_THROW(WriteLineChart(path, chart));
}

TEST(LineChart, BadInputNamesWhatIsWrong) {
  LineChart chart;
  chart.title = "errors";
  chart.x = {0, 1, 2};
  chart.series = {{"LASI", {1, 2, 3}}, {"RASI", {1, 2}}};
  try {
    WriteLineChart(OutPath("bad.png"), chart);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'RASI'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("2 values but x has 3"), std::string::npos) << e.what();
  }
  chart.series = {{"LASI", {1, 2, 3}}};
  chart.x = {0, 2, 1};
  EXPECT_THROW(WriteLineChart(OutPath("bad.png"), chart), InputError);
  chart.x = {0, 1, 2};
  chart.log_y = true;
  chart.y_min = -1;
  EXPECT_THROW(WriteLineChart(OutPath("bad.png"), chart), InputError);
  chart.log_y = false;
  chart.y_min = kNaN;
  const std::string unwritable = testing::TempDir() + "/no/such/folder/chart.png";
  try {
    WriteLineChart(unwritable, chart);
    FAIL() << "no error";
  } catch (const RuntimeFailure& e) {
    EXPECT_NE(std::string(e.what()).find(unwritable), std::string::npos) << e.what();
  }
}

// ---- Heatmaps. ----

TEST(Heatmap, MissingCellsAreGreyAndValuesFollowTheColourBar) {
  Heatmap h;
  h.title = "error per marker";
  h.unit = "error (mm)";
  h.row_labels = {"low", "gappy", "high"};
  h.values.assign(3, std::vector<double>(50, 0));
  for (int c = 0; c < 50; ++c) {
    h.values[0][c] = 0.0;
    h.values[1][c] = c >= 10 && c < 20 ? kNaN : 1.0;
    h.values[2][c] = 2.0;
  }
  h.column_step = 0.1;
  const std::string path = OutPath("heatmap_basic.png");
  const HeatmapLayout layout = WriteHeatmap(path, h);
  const cv::Mat image = ReadBack(path);
  EXPECT_EQ(image.cols, 1400);
  EXPECT_EQ(image.rows, layout.height);
  ExpectWhiteMargins(image);
  EXPECT_DOUBLE_EQ(layout.value_min, 0.0);
  EXPECT_DOUBLE_EQ(layout.value_max, 2.0);
  for (int c : {10, 15, 19}) EXPECT_EQ(At(image, layout.CellX(c), layout.CellY(1)), kMissingColour);
  const double bar_x = layout.colour_bar.x + layout.colour_bar.width / 2.0;
  for (int c : {0, 25, 49}) {
    EXPECT_EQ(At(image, layout.CellX(c), layout.CellY(0)), At(image, bar_x, layout.ColourBarY(0)));
    EXPECT_EQ(At(image, layout.CellX(c), layout.CellY(2)), At(image, bar_x, layout.ColourBarY(2)));
    EXPECT_NE(At(image, layout.CellX(c), layout.CellY(0)),
              At(image, layout.CellX(c), layout.CellY(2)));
  }
  EXPECT_NE(At(image, layout.CellX(30), layout.CellY(1)), kMissingColour);
}

TEST(Heatmap, BinsManyColumnsByMaxOrMean) {
  Heatmap h;
  h.row_labels = {"spiky"};
  h.values = {std::vector<double>(5000, 0.0)};
  h.values[0][2345] = 10.0;
  h.value_min = 0;
  h.value_max = 10;
  h.binning = Binning::kMax;
  const std::string path = OutPath("heatmap_binned.png");
  HeatmapLayout layout = WriteHeatmap(path, h);
  ASSERT_LT(layout.plot.width, 5000);
  cv::Mat image = ReadBack(path);
  const double bar_x = layout.colour_bar.x + 10;
  EXPECT_EQ(At(image, layout.CellX(2345), layout.CellY(0)),
            At(image, bar_x, layout.ColourBarY(10)));
  EXPECT_EQ(At(image, layout.CellX(1000), layout.CellY(0)), At(image, bar_x, layout.ColourBarY(0)));
  h.binning = Binning::kMean;
  layout = WriteHeatmap(path, h);
  image = ReadBack(path);
  EXPECT_NE(At(image, layout.CellX(2345), layout.CellY(0)),
            At(image, bar_x, layout.ColourBarY(10)));
}

TEST(Heatmap, CategoricalCellsTakeTheirCategoryColour) {
  Heatmap h;
  h.title = "marker state";
  h.row_labels = {"LASI", "RASI"};
  h.categories = {
      {"measured", Rgb{60, 170, 90}}, {"filled", Rgb{240, 170, 40}}, {"missing", Rgb{200, 40, 40}}};
  h.values = {{0, 0, 1, 1, 2, 2, kNaN, kNaN}, {2, 2, 2, 2, 0, 0, 0, 0}};
  const std::string path = OutPath("heatmap_categories.png");
  const HeatmapLayout layout = WriteHeatmap(path, h);
  const cv::Mat image = ReadBack(path);
  ASSERT_EQ(layout.category_colours.size(), 3u);
  for (int c = 0; c < 8; ++c) {
    for (int r = 0; r < 2; ++r) {
      const double v = h.values[r][c];
      const Rgb expected =
          std::isnan(v) ? kMissingColour : h.categories[static_cast<int>(v)].colour.value();
      EXPECT_EQ(At(image, layout.CellX(c), layout.CellY(r)), expected) << r << ", " << c;
    }
  }
  EXPECT_TRUE(layout.colour_bar.width == 0);
}

TEST(Heatmap, BadInputNamesWhatIsWrong) {
  Heatmap h;
  h.title = "joints";
  h.row_labels = {"hip_l", "hip_r"};
  h.values = {{1, 2, 3}};
  try {
    WriteHeatmap(OutPath("bad.png"), h);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("1 rows of values but 2 row labels"), std::string::npos)
        << e.what();
  }
  h.values = {{1, 2, 3}, {1, 2}};
  try {
    WriteHeatmap(OutPath("bad.png"), h);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("row 1 ('hip_r') has 2 columns"), std::string::npos)
        << e.what();
  }
  h.values = {{0, 1, 2}, {0, 1, 1.5}};
  h.categories = {{"a"}, {"b"}, {"c"}};
  try {
    WriteHeatmap(OutPath("bad.png"), h);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("column 2: 1.5 is not a category"), std::string::npos)
        << e.what();
  }
  h.categories.clear();
  h.column_step = 0;
  EXPECT_THROW(WriteHeatmap(OutPath("bad.png"), h), InputError);
}

TEST(Heatmap, EmptyDrawsANote) {
  Heatmap h;
  h.title = "no frames";
  const std::string path = OutPath("heatmap_empty.png");
  EXPECT_NO_THROW(WriteHeatmap(path, h));
  ExpectWhiteMargins(ReadBack(path));
  h.row_labels = {"a"};
  h.values = {{}};
  EXPECT_NO_THROW(WriteHeatmap(path, h));
}

// ---- Panels. ----

TEST(Panels, StackChartsAndReportEachPanelsLayout) {
  Panels panels;
  panels.title = "visibility";
  for (int camera = 0; camera < 2; ++camera) {
    Heatmap h;
    h.title = "camera " + std::to_string(camera);
    h.row_labels = {"A", "B"};
    h.categories = {{"visible"}, {"hidden"}};
    h.values = {{0, 1, kNaN, 0}, {1, 1, 0, camera == 1 ? kNaN : 0}};
    panels.panels.push_back(h);
  }
  LineChart line;
  line.title = "count";
  line.x = {0, 1, 2, 3};
  line.series = {{"visible markers", {2, 1, 1, 2}}};
  panels.panels.push_back(line);
  const std::string path = OutPath("panels_basic.png");
  const std::vector<ChartLayout> layouts = WritePanels(path, panels);
  ASSERT_EQ(layouts.size(), 3u);
  const cv::Mat image = ReadBack(path);
  EXPECT_EQ(image.cols, panels.width);
  ExpectWhiteMargins(image);
  const auto& first = std::get<HeatmapLayout>(layouts[0]);
  const auto& second = std::get<HeatmapLayout>(layouts[1]);
  const auto& third = std::get<LineChartLayout>(layouts[2]);
  EXPECT_EQ(image.rows, second.height);
  EXPECT_GT(second.plot.y, first.plot.y + first.plot.height);
  EXPECT_GT(third.plot.y, second.plot.y + second.plot.height);
  EXPECT_EQ(At(image, first.CellX(2), first.CellY(0)), kMissingColour);
  EXPECT_EQ(At(image, second.CellX(3), second.CellY(1)), kMissingColour);
  EXPECT_EQ(At(image, second.CellX(1), second.CellY(1)), second.category_colours[1]);
  EXPECT_TRUE(ColourNear(image, third.PixelX(0.5), third.PixelY(1.5), third.series_colours[0]));

  panels.panels.push_back(Heatmap{.title = "broken", .row_labels = {"x"}});
  try {
    WritePanels(path, panels);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("panel 3"), std::string::npos) << e.what();
  }
}

// ---- Examples shaped like a run's data (set MOCAP_REPORT_EXAMPLES=DIR to keep them). ----

const std::vector<std::string> kMarkers = {"LASI", "RASI", "LPSI", "RPSI", "C7",   "CLAV", "LSHO",
                                           "RSHO", "LFHD", "RFHD", "BHD",  "LELB", "LWRA", "LWRB",
                                           "LFIN", "RELB", "RWRA", "RWRB", "RFIN", "LKNE", "LANK",
                                           "LHEE", "LTOE", "RKNE", "RANK", "RHEE", "RTOE"};

// Error per marker over 10 s at 262 fps: noise, gaps where the marker is lost, a few spikes.
std::vector<std::vector<double>> MarkerErrors(int frames) {
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0, 1);
  std::vector<std::vector<double>> errors(kMarkers.size(), std::vector<double>(frames));
  for (size_t m = 0; m < kMarkers.size(); ++m) {
    const double scale = 0.25 + 0.02 * m;
    double wander = 0;  // noise correlated over ~10 frames, as a tracker's error is
    for (int f = 0; f < frames; ++f) {
      wander = 0.9 * wander + 0.03 * noise(rng);
      errors[m][f] = std::abs(scale * (1 + 0.3 * std::sin(f * 0.01 + m)) + wander);
    }
    if (m % 5 == 2) {
      const int start = 300 + 131 * m;
      for (int f = start; f < std::min(frames, start + 40 + 10 * static_cast<int>(m)); ++f) {
        errors[m][f] = kNaN;
      }
    }
    if (m % 7 == 3) errors[m][900 + 60 * m] = 6.5 + m * 0.2;
  }
  return errors;
}

TEST(ReportExamples, ErrorCurvesHeatmapsVisibilityAndOverlay) {
  constexpr int kFrames = 2620;
  constexpr double kDt = 1.0 / 262;
  const auto errors = MarkerErrors(kFrames);

  LineChart curves;
  curves.title = "Marker error over time (15 of 27 markers)";
  curves.y_label = "error (mm)";
  curves.x = Times(kFrames, kDt);
  for (size_t m = 0; m < 15; ++m) curves.series.push_back({kMarkers[m], errors[m]});
  curves.thresholds = {{1.0, "target 1 mm"}};
  curves.clip_percentile = 99.5;
  const LineChartLayout cl = WriteLineChart(OutPath("example_line_chart.png"), curves);
  EXPECT_GT(cl.clipped_points, 0);
  curves.title = "Marker error over time, log scale";
  curves.log_y = true;
  curves.clip_percentile = kNaN;
  curves.series.resize(4);
  WriteLineChart(OutPath("example_line_chart_log.png"), curves);

  Heatmap error_map;
  error_map.title = "Marker error per frame";
  error_map.unit = "error (mm)";
  error_map.row_labels = kMarkers;
  error_map.values = errors;
  error_map.column_step = kDt;
  error_map.clip_percentile = 99.5;
  const HeatmapLayout hl = WriteHeatmap(OutPath("example_heatmap.png"), error_map);
  EXPECT_EQ(hl.rows, 27);

  // Joint angle errors: the mean over joints above the per-joint heatmap, in one PNG.
  const std::vector<std::string> joints = {
      "lumbar", "neck",   "shoulder_l", "elbow_l", "wrist_l", "shoulder_r", "elbow_r", "wrist_r",
      "hip_l",  "knee_l", "ankle_l",    "hip_r",   "knee_r",  "ankle_r",    "root"};
  Heatmap joint_map;
  joint_map.title = "Joint angle error per frame";
  joint_map.unit = "error (deg)";
  joint_map.row_labels = joints;
  joint_map.column_step = kDt;
  joint_map.clip_percentile = 99.5;
  LineChart joint_mean;
  joint_mean.title = "Mean joint angle error";
  joint_mean.y_label = "error (deg)";
  joint_mean.x = Times(kFrames, kDt);
  joint_mean.series = {{"mean of 15 joints", std::vector<double>(kFrames, 0.0)}};
  for (size_t j = 0; j < joints.size(); ++j) {
    std::vector<double> row(kFrames);
    for (int f = 0; f < kFrames; ++f) {
      row[f] = (0.2 + 0.1 * j) * (1 + 0.8 * std::sin(f * 0.004 + j)) * errors[j][f] / 0.4;
      if (std::isnan(row[f])) row[f] = 3.0;  // a lost marker: the joint guessed worse
      joint_mean.series[0].y[f] += row[f] / joints.size();
    }
    joint_map.values.push_back(row);
  }
  joint_mean.thresholds = {{1.0, "target 1 deg"}};
  WritePanels(OutPath("example_joint_panels.png"),
              {.title = "Joints", .panels = {joint_mean, joint_map}});

  // Visibility per camera: visible / partial / hidden / out of view.
  Panels visibility;
  visibility.title = "Marker visibility per camera";
  std::mt19937 rng(3);
  for (int camera = 0; camera < 6; ++camera) {
    Heatmap h;
    h.title = "camera " + std::to_string(camera);
    h.row_labels = kMarkers;
    h.column_step = kDt;
    h.categories = {{"visible", Rgb{70, 160, 90}},
                    {"partly hidden", Rgb{245, 190, 60}},
                    {"hidden", Rgb{200, 60, 50}},
                    {"out of view", Rgb{90, 90, 110}}};
    for (size_t m = 0; m < kMarkers.size(); ++m) {
      std::vector<double> row(kFrames, 0);
      const double phase = camera * 1.1 + m * 0.7;
      for (int f = 0; f < kFrames; ++f) {
        const double s = std::sin(f * 2 * M_PI / 262 * 0.9 + phase);
        row[f] = s > 0.93 ? 2 : s > 0.8 ? 1 : 0;
      }
      if ((m + camera) % 9 == 0) {
        for (int f = 1500; f < 1900; ++f) row[f] = 3;
      }
      h.values.push_back(row);
    }
    visibility.panels.push_back(h);
  }
  const auto vl = WritePanels(OutPath("example_panels.png"), visibility);
  EXPECT_EQ(vl.size(), 6u);

  // One camera frame: 27 blobs, their detections, markers reprojected (two filled).
  std::vector<ImagePoint2> blobs;
  std::uniform_real_distribution<double> spread(-1, 1);
  for (size_t m = 0; m < kMarkers.size(); ++m) {
    const double a = m * 0.9;
    blobs.push_back({256 + 90 * std::cos(a) + 25 * spread(rng),
                     250 + 160 * std::sin(a * 0.5) + 25 * spread(rng)});
  }
  const Image frame = Blobs(512, 512, blobs, 8.0, /*body=*/true);
  FrameOverlay overlay;
  overlay.gain = 1.5;
  overlay.title = "Camera 2, frame 1200 (4.580 s)";
  for (size_t m = 0; m < blobs.size(); ++m) {
    const bool filled = m == 5 || m == 17;
    if (!filled) overlay.detections.push_back(blobs[m]);
    ImagePoint2 reprojected{blobs[m].u + 0.8 * spread(rng), blobs[m].v + 0.8 * spread(rng)};
    overlay.markers.push_back({kMarkers[m], reprojected,
                               filled ? MarkerState::kFilled : MarkerState::kMeasured,
                               filled ? std::nullopt : std::optional<ImagePoint2>(blobs[m])});
  }
  overlay.detections.push_back({400, 60});  // a ghost: detected, not a marker
  const FrameOverlayLayout ol = WriteFrameOverlay(OutPath("example_overlay.png"), frame, overlay);
  const cv::Mat image = ReadBack(OutPath("example_overlay.png"));
  EXPECT_EQ(At(image, ol.PixelX(400), ol.PixelY(60)), kDetectionColour);
}

}  // namespace
}  // namespace mocap::report
