#pragma once
// Pictures of a run: PNG charts a person would rather look at than read.
//
// Every chart is a plain value (a struct of vectors and strings) handed to a Write* function,
// which draws it with OpenCV (antialiased lines, FONT_HERSHEY_SIMPLEX text, white background)
// and writes one PNG. The functions know nothing of scenarios or the tracker: the caller puts
// the numbers in. Each returns the layout it drew (pixel rectangles and the data-to-pixel
// mapping), so a test can read the PNG back and look where a value should be.
//
// Errors: InputError for inconsistent input (series of different lengths, labels that do not
// match the rows, non-finite x), naming the chart and what is wrong; RuntimeFailure naming the
// path when the file cannot be written. Empty data draws the axes and a "no data" note.
//
// Pixels: x right, y down, (0, 0) the centre of the top-left pixel. Text is drawn in OpenCV's
// Hershey font, which has ASCII only: write "deg", not the degree sign.

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace mocap::report {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A colour as a person writes it (red, green, blue), not OpenCV's BGR.
struct Rgb {
  uint8_t r = 0;
  uint8_t g = 0;
  uint8_t b = 0;
  bool operator==(const Rgb&) const = default;
};

inline constexpr Rgb kWhite{255, 255, 255};
// Heatmap cells with no value (NaN, "no data" in the legend): a neutral grey that neither the
// colour map nor the palette uses.
inline constexpr Rgb kMissingColour{190, 190, 190};

// The qualitative palette of line series and default categories: 15 colours that stay apart
// (the first 10 are Tableau's, then darker variants); index wraps around.
Rgb PaletteColour(int index);

// A pixel rectangle [x, x + width) x [y, y + height).
struct PixelRect {
  int x = 0;
  int y = 0;
  int width = 0;
  int height = 0;
  bool Contains(double px, double py) const {
    return px >= x && py >= y && px < x + width && py < y + height;
  }
};

// ---------------------------------------------------------------------------------------------
// Line charts: several named series over one shared x axis.

struct Series {
  std::string name;           // in the legend
  std::vector<double> y;      // one per x; NaN = no value (the line breaks there)
  std::optional<Rgb> colour;  // default: PaletteColour(index of the series)
};

// A horizontal reference line, dashed, labelled at its right end ("target 1 mm").
struct Threshold {
  double y = 0;
  std::string label;
};

struct LineChart {
  std::string title;
  std::string x_label = "time (s)";
  std::string y_label;         // with its unit: "error (mm)"
  std::vector<double> x;       // finite, non-decreasing
  std::vector<Series> series;  // each as long as x; up to ~15 stay distinguishable
  std::vector<Threshold> thresholds;
  bool log_y = false;  // log10 y axis; values <= 0 are left out (gaps)
  // The y range is [y_min, y_max]; NaN = automatic: from the finite values and thresholds,
  // rounded out to ticks (starting at 0 when every value is >= 0 on a linear axis).
  double y_min = kNaN;
  double y_max = kNaN;
  // Errors have spikes: with a value in (0, 100], the automatic y_max is this percentile of
  // all finite values, so the bulk is readable. Points above y_max (fixed or clipped) run off
  // the top and are marked by a triangle at the top edge; a note under the title counts them.
  double clip_percentile = kNaN;
  int width = 1400;
  int height = 600;
};

// Where a line chart was drawn: map data to pixels with PixelX / PixelY.
struct LineChartLayout {
  int width = 0;  // the image
  int height = 0;
  PixelRect plot;               // the axes' inside
  double x_min = 0, x_max = 1;  // data at the plot's left and right edges
  double y_min = 0, y_max = 1;  // data at the plot's bottom and top edges
  bool log_y = false;
  std::vector<Rgb> series_colours;  // as drawn, one per series
  int clipped_points = 0;           // finite values above y_max (marked at the top edge)
  double PixelX(double x) const;
  double PixelY(double y) const;  // log10 mapping when log_y
};

LineChartLayout WriteLineChart(const std::string& path, const LineChart& chart);

// ---------------------------------------------------------------------------------------------
// Heatmaps: rows (markers, joints) x columns (frames).

// How columns are reduced when there are more of them than pixels across the plot. NaN
// columns are left out of a bin; a bin shows "no data" only when all its columns are NaN.
enum class Binning {
  kMax,   // the largest finite value of the bin: a one-frame spike stays visible (default)
  kMean,  // the mean of the bin's finite values
};

// A cell kind for categorical heatmaps (a marker's state, a camera's view of it).
struct Category {
  std::string name;
  std::optional<Rgb> colour;  // default: PaletteColour(index)
};

struct Heatmap {
  std::string title;
  std::vector<std::string> row_labels;      // one per row, drawn at the left
  std::vector<std::vector<double>> values;  // (rows x columns); NaN = missing (kMissingColour)
  double column_start = 0;                  // x of column 0's left edge (s)
  double column_step = 1;                   // x per column (s), > 0
  std::string x_label = "time (s)";
  // Continuous cells (categories empty): a viridis colour map over [value_min, value_max],
  // NaN = automatic (the finite values' min, or 0 when none is below 0, and max; max at
  // clip_percentile when that is set, in (0, 100]); values outside are drawn in the end colours.
  // The colour bar shows unit and range.
  std::string unit;  // colour bar label: "error (mm)"
  double value_min = kNaN;
  double value_max = kNaN;
  double clip_percentile = kNaN;
  Binning binning = Binning::kMax;
  // Categorical cells: each value is a category index 0..n-1 (or NaN), and a legend replaces
  // the colour bar. List categories best to worst: a bin of several columns shows the worst
  // (highest index) it holds, so a one-frame loss stays visible.
  std::vector<Category> categories;
  int width = 1400;
  // Pixels per row; 0 = automatic: 16 for up to 40 rows (taller when a few rows would be
  // shorter than the colour bar's 120 px or the legend), fewer beyond (640 px in all).
  int row_height = 0;
};

// Where a heatmap was drawn (in the written image's pixels, also inside panels).
struct HeatmapLayout {
  int width = 0;  // the whole image
  int height = 0;
  PixelRect plot;  // the cells
  int rows = 0;
  int columns = 0;
  PixelRect colour_bar;                 // empty for categorical heatmaps
  double value_min = 0, value_max = 1;  // at the colour bar's bottom and top
  std::vector<Rgb> category_colours;    // as drawn, one per category
  // The centre of a pixel that shows data column `column` of `row` (alone, or in its bin).
  double CellX(int column) const;
  double CellY(int row) const;
  // The centre of the colour bar's pixel row showing `value`.
  double ColourBarY(double value) const;
};

HeatmapLayout WriteHeatmap(const std::string& path, const Heatmap& heatmap);

// ---------------------------------------------------------------------------------------------
// Panels: charts stacked top to bottom in one PNG (one visibility heatmap per camera, or an
// error curve above its heatmap). Every panel is drawn at the figure's width.

using Chart = std::variant<LineChart, Heatmap>;
using ChartLayout = std::variant<LineChartLayout, HeatmapLayout>;

struct Panels {
  std::string title;          // over all panels
  std::vector<Chart> panels;  // each keeps its own title, axes and legend
  int width = 1400;           // overrides each panel's width
};

// One layout per panel, in the written image's pixels.
std::vector<ChartLayout> WritePanels(const std::string& path, const Panels& panels);

}  // namespace mocap::report
