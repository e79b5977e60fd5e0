#include "report/charts.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <string>
#include <type_traits>
#include <utility>

#include "core/error.h"
#include "report/draw.h"

namespace mocap::report {

using internal::Align;
using internal::Bgr;
using internal::Fixed;
using internal::kShift;
using internal::Viridis;

Rgb PaletteColour(int index) {
  // Tableau 10, then five darker companions that stay apart from them and from each other.
  static constexpr std::array<Rgb, 15> kPalette = {{
      {31, 119, 180},
      {255, 127, 14},
      {44, 160, 44},
      {214, 39, 40},
      {148, 103, 189},
      {140, 86, 75},
      {227, 119, 194},
      {127, 127, 127},
      {188, 189, 34},
      {23, 190, 207},
      {0, 0, 128},
      {128, 0, 0},
      {0, 100, 0},
      {205, 170, 0},
      {80, 0, 110},
  }};
  const int n = static_cast<int>(kPalette.size());
  return kPalette[((index % n) + n) % n];
}

double LineChartLayout::PixelX(double x) const {
  return plot.x + (x - x_min) / (x_max - x_min) * (plot.width - 1);
}

double LineChartLayout::PixelY(double y) const {
  const double t =
      log_y ? (std::log10(y) - std::log10(y_min)) / (std::log10(y_max) - std::log10(y_min))
            : (y - y_min) / (y_max - y_min);
  return plot.y + (1 - t) * (plot.height - 1);
}

double HeatmapLayout::CellX(int column) const {
  const int64_t w = plot.width;
  const int64_t n = std::max(columns, 1);
  const int64_t first = (column * w + n - 1) / n;               // first pixel showing it alone
  const int64_t last = ((column + 1) * w + n - 1) / n - 1;      // last such pixel
  const int64_t px = last < first ? last : (first + last) / 2;  // else: the pixel of its bin
  return static_cast<double>(plot.x + px);
}

double HeatmapLayout::CellY(int row) const {
  const int h = rows > 0 ? plot.height / rows : plot.height;
  const int mid_row = plot.y + row * h + h / 2;  // a whole pixel
  return mid_row;
}

double HeatmapLayout::ColourBarY(double value) const {
  const double t = std::clamp((value - value_min) / (value_max - value_min), 0.0, 1.0);
  return colour_bar.y + std::round((1 - t) * (colour_bar.height - 1));
}

namespace {

std::string Named(const char* kind, const std::string& title) {
  return std::string(kind) + (title.empty() ? "" : " '" + title + "'");
}

std::string Shortened(const std::string& text, size_t n = 40) {
  return text.size() <= n ? text : text.substr(0, n - 3) + "...";
}

void CheckSize(const std::string& what, const char* field, int value, int lo, int hi) {
  if (value < lo || value > hi) {
    throw InputError(what + ": " + field + " " + std::to_string(value) + " is outside " +
                     std::to_string(lo) + ".." + std::to_string(hi));
  }
}

void CheckPercentile(const std::string& what, double p) {
  if (!std::isnan(p) && !(p > 0 && p <= 100)) {
    throw InputError(what + ": clip_percentile " + internal::FormatValue(p) +
                     " is outside (0, 100]");
  }
}

// ---- The title band: the title and grey notes under it, above the axes. ----

constexpr int kTopPad = 12;
constexpr int kTitleStep = 30;
constexpr int kNoteStep = 20;

int TitleBandHeight(const std::string& title, size_t notes) {
  return kTopPad + (title.empty() ? 0 : kTitleStep) + static_cast<int>(notes) * kNoteStep + 8;
}

void DrawTitleBand(cv::Mat& image, int x, const std::string& title,
                   const std::vector<std::string>& notes) {
  int y = kTopPad;
  if (!title.empty()) {
    internal::PutText(image, title, x, y + 18, internal::kTitleFont, internal::kInk, Align::kLeft,
                      2);
    y += kTitleStep;
  }
  for (const auto& note : notes) {
    internal::PutText(image, note, x, y + 13, internal::kNoteFont, internal::kSoftInk);
    y += kNoteStep;
  }
}

void DrawNoData(cv::Mat& image, const PixelRect& plot) {
  internal::PutText(image, "no data", plot.x + plot.width / 2, plot.y + plot.height / 2 + 6,
                    internal::kLabelFont, internal::kSoftInk, Align::kCentre);
}

// The axes' box, one pixel outside the plot so the data area stays free.
void DrawBox(cv::Mat& image, const PixelRect& plot) {
  cv::rectangle(image, cv::Point(plot.x - 1, plot.y - 1),
                cv::Point(plot.x + plot.width, plot.y + plot.height), internal::kFrame, 1);
}

// X ticks under the plot: a step whose labels do not touch.
struct XAxis {
  double step = 1;
  std::vector<double> ticks;
};

XAxis ChooseXAxis(double lo, double hi, int plot_width) {
  XAxis axis;
  for (double target = std::max(2.0, plot_width / 90.0); target >= 1; target /= 1.6) {
    axis.step = internal::NiceStep(hi - lo, target);
    axis.ticks = internal::TicksWithin(lo, hi, axis.step);
    std::vector<std::string> labels;
    for (double t : axis.ticks) labels.push_back(internal::FormatTick(t, axis.step));
    const double spacing = axis.step / (hi - lo) * plot_width;
    if (internal::MaxTextWidth(labels, internal::kTickFont) + 18 < spacing) break;
  }
  return axis;
}

constexpr int kTickLength = 5;
constexpr int kXAxisBand = 64;  // under the plot: ticks, their labels, the axis label

void DrawXAxis(cv::Mat& image, const PixelRect& plot, double lo, double hi,
               const std::string& label, bool grid) {
  const XAxis axis = ChooseXAxis(lo, hi, plot.width);
  const int bottom = plot.y + plot.height;
  for (double t : axis.ticks) {
    const int px = plot.x + cvRound((t - lo) / (hi - lo) * (plot.width - 1));
    if (grid) cv::line(image, {px, plot.y}, {px, bottom - 1}, internal::kGrid, 1);
    cv::line(image, {px, bottom}, {px, bottom + kTickLength}, internal::kFrame, 1);
    internal::PutText(image, internal::FormatTick(t, axis.step), px, bottom + kTickLength + 17,
                      internal::kTickFont, internal::kInk, Align::kCentre);
  }
  internal::PutText(image, label, plot.x + plot.width / 2, bottom + kTickLength + 46,
                    internal::kLabelFont, internal::kInk, Align::kCentre);
}

// ---- Line charts. ----

void CheckLineChart(const LineChart& c, int width) {
  const std::string what = Named("line chart", c.title);
  CheckSize(what, "width", width, 400, 10000);
  CheckSize(what, "height", c.height, 250, 10000);
  for (size_t i = 0; i < c.x.size(); ++i) {
    if (!std::isfinite(c.x[i])) {
      throw InputError(what + ": x[" + std::to_string(i) + "] is not finite");
    }
    if (i > 0 && c.x[i] < c.x[i - 1]) {
      throw InputError(what + ": x[" + std::to_string(i) + "] = " + internal::FormatValue(c.x[i]) +
                       " is below x[" + std::to_string(i - 1) +
                       "] = " + internal::FormatValue(c.x[i - 1]) + " (x must not decrease)");
    }
  }
  for (size_t s = 0; s < c.series.size(); ++s) {
    if (c.series[s].y.size() != c.x.size()) {
      throw InputError(what + ": series '" + c.series[s].name + "' (#" + std::to_string(s) +
                       ") has " + std::to_string(c.series[s].y.size()) + " values but x has " +
                       std::to_string(c.x.size()));
    }
  }
  for (const auto& t : c.thresholds) {
    if (!std::isfinite(t.y)) throw InputError(what + ": threshold '" + t.label + "' is not finite");
  }
  for (double limit : {c.y_min, c.y_max}) {
    if (std::isinf(limit)) throw InputError(what + ": y_min and y_max must be finite or NaN");
  }
  if (!std::isnan(c.y_min) && !std::isnan(c.y_max) && !(c.y_min < c.y_max)) {
    throw InputError(what + ": y_min " + internal::FormatValue(c.y_min) + " is not below y_max " +
                     internal::FormatValue(c.y_max));
  }
  if (c.log_y &&
      ((!std::isnan(c.y_min) && c.y_min <= 0) || (!std::isnan(c.y_max) && c.y_max <= 0))) {
    throw InputError(what + ": a log y axis needs y_min and y_max above 0");
  }
  CheckPercentile(what, c.clip_percentile);
}

// Whether a value can be drawn on the chart's y axis.
bool Drawable(double y, bool log_y) { return std::isfinite(y) && (!log_y || y > 0); }

struct YAxis {
  double lo = 0, hi = 1;
  double step = 1;            // linear only
  std::vector<double> ticks;  // labelled
  std::vector<double> minor;  // log only: 2..9 times each decade
};

YAxis ChooseYAxis(const LineChart& c, int plot_height) {
  std::vector<double> values;
  for (const auto& s : c.series) {
    for (double y : s.y) {
      if (Drawable(y, c.log_y)) values.push_back(y);
    }
  }
  double lo = values.empty() ? (c.log_y ? 1 : 0) : *std::min_element(values.begin(), values.end());
  double hi = values.empty() ? (c.log_y ? 10 : 1) : *std::max_element(values.begin(), values.end());
  if (!values.empty() && !std::isnan(c.clip_percentile)) {
    hi = internal::Percentile(values, c.clip_percentile);
  }
  // Thresholds belong in the picture, with a little room above so a line is not the frame.
  for (const auto& t : c.thresholds) {
    if (!c.log_y || t.y > 0) {
      lo = std::min(lo, t.y);
      hi = std::max(hi, c.log_y ? t.y * 1.2 : t.y + 0.05 * std::max(t.y - std::min(lo, 0.0), 0.0));
    }
  }
  const bool auto_lo = std::isnan(c.y_min), auto_hi = std::isnan(c.y_max);
  if (!auto_lo) lo = c.y_min;
  if (!auto_hi) hi = c.y_max;
  YAxis axis;
  if (c.log_y) {
    double lo_decade = std::floor(std::log10(lo)), hi_decade = std::ceil(std::log10(hi));
    if (hi_decade <= lo_decade) hi_decade = lo_decade + 1;
    axis.lo = auto_lo ? std::pow(10.0, lo_decade) : lo;
    axis.hi = auto_hi ? std::pow(10.0, hi_decade) : hi;
    if (!(axis.lo < axis.hi)) axis.hi = axis.lo * 10;
    const double decades = std::log10(axis.hi) - std::log10(axis.lo);
    const bool label_25 = decades <= 2.5;  // few decades: label 2 and 5 as well
    const bool minor = decades <= 12;      // many: the 2..9 lines would be a grey wash
    // Every decade labelled while they are 30 px apart or more, else every k-th.
    const int every =
        std::max(1, static_cast<int>(std::ceil(decades / std::max(2, plot_height / 30))));
    for (double d = std::floor(std::log10(axis.lo)); d <= std::ceil(std::log10(axis.hi)); ++d) {
      for (int m = 1; m <= 9; ++m) {
        const double v = m * std::pow(10.0, d);
        if (v < axis.lo * (1 - 1e-9) || v > axis.hi * (1 + 1e-9)) continue;
        const bool labelled_decade = static_cast<int64_t>(d) % every == 0;
        if ((m == 1 && labelled_decade) || (label_25 && (m == 2 || m == 5))) {
          axis.ticks.push_back(v);
        } else if (minor) {
          axis.minor.push_back(v);
        }
      }
    }
    return axis;
  }
  if (auto_lo && lo >= 0) lo = 0;  // errors and counts: the zero line belongs in the picture
  if (!(hi > lo)) {
    const double pad = std::max(std::abs(lo) * 0.1, 1.0);
    if (auto_hi)
      hi = lo + pad;
    else
      lo = hi - pad;
  }
  axis.step = internal::NiceStep(hi - lo, std::max(3.0, plot_height / 55.0));
  axis.lo = auto_lo ? std::floor(lo / axis.step + 1e-9) * axis.step : lo;
  axis.hi = auto_hi ? std::ceil(hi / axis.step - 1e-9) * axis.step : hi;
  if (!(axis.hi > axis.lo)) axis.hi = axis.lo + axis.step;
  axis.ticks = internal::TicksWithin(axis.lo, axis.hi, axis.step);
  return axis;
}

std::string YTickLabel(const YAxis& axis, double v, bool log_y) {
  if (!log_y) return internal::FormatTick(v, axis.step);
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

// Clips segment a-b to the rectangle [x0, x1] x [y0, y1] (Liang-Barsky); false if outside.
bool ClipSegment(cv::Point2d& a, cv::Point2d& b, double x0, double y0, double x1, double y1) {
  double t0 = 0, t1 = 1;
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {a.x - x0, x1 - a.x, a.y - y0, y1 - a.y};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      if (q[i] < 0) return false;
      continue;
    }
    const double r = q[i] / p[i];
    if (p[i] < 0)
      t0 = std::max(t0, r);
    else
      t1 = std::min(t1, r);
    if (t0 > t1) return false;
  }
  const cv::Point2d start = a;
  a = start + cv::Point2d(dx, dy) * t0;
  b = start + cv::Point2d(dx, dy) * t1;
  return true;
}

// The least room left and right of a plot: stacked panels share it so their x axes line up.
struct Margins {
  int left = 0;
  int right = 0;
};

Margins MarginsOf(const PixelRect& plot, int width) {
  return {plot.x, width - plot.x - plot.width};
}

// What a line chart is drawn from beside its layout: its y axis and the texts measured while
// laying it out.
struct LineChartParts {
  YAxis y_axis;
  std::vector<std::string> tick_labels;  // one per y tick
  std::vector<std::string> names;        // the legend's, one per series
};

// Vertical layout first (the y ticks depend on the plot's height), then the margins.
LineChartParts LayOutLineChart(const LineChart& c, int width, const Margins& at_least,
                               LineChartLayout* layout) {
  layout->width = width;
  layout->height = c.height;
  layout->log_y = c.log_y;
  for (size_t s = 0; s < c.series.size(); ++s) {
    layout->series_colours.push_back(
        c.series[s].colour.value_or(PaletteColour(static_cast<int>(s))));
  }
  const bool clipping = !std::isnan(c.clip_percentile) || !std::isnan(c.y_max);
  const int band = TitleBandHeight(c.title, clipping ? 1 : 0);
  layout->plot.y = band + 8;
  layout->plot.height = c.height - layout->plot.y - kXAxisBand;
  LineChartParts parts;
  parts.y_axis = ChooseYAxis(c, layout->plot.height);
  layout->y_min = parts.y_axis.lo;
  layout->y_max = parts.y_axis.hi;

  for (double v : parts.y_axis.ticks)
    parts.tick_labels.push_back(YTickLabel(parts.y_axis, v, c.log_y));
  const int y_label_band = c.y_label.empty() ? 12 : 40;
  layout->plot.x = std::max(
      at_least.left, y_label_band + internal::MaxTextWidth(parts.tick_labels, internal::kTickFont) +
                         8 + kTickLength + 2);
  for (const auto& s : c.series) parts.names.push_back(Shortened(s.name));
  const int right =
      std::max(at_least.right,
               !parts.names.empty()
                   ? 24 + 30 + 8 + internal::MaxTextWidth(parts.names, internal::kLabelFont) + 16
                   : 24);
  layout->plot.width = width - layout->plot.x - right;
  if (layout->plot.width < 150) {
    throw InputError(Named("line chart", c.title) + ": width " + std::to_string(width) +
                     " leaves no room for the plot beside the legend");
  }
  if (!c.x.empty()) {
    layout->x_min = c.x.front();
    layout->x_max = c.x.back();
  }
  if (!(layout->x_max > layout->x_min)) {
    layout->x_min -= 0.5;
    layout->x_max += 0.5;
  }
  return parts;
}

// The series over the plot: lines between neighbouring values, a dot for a lone one, a
// triangle at the top edge for values above the axis (counted in the layout). Returns whether
// anything was drawn.
bool DrawSeries(const LineChart& c, LineChartLayout* layout, cv::Mat* image) {
  const PixelRect& plot = layout->plot;
  cv::Mat inside = (*image)(cv::Rect(plot.x, plot.y, plot.width, plot.height));
  const double pad = 4;  // segments are clipped a little outside so thick ends look whole
  bool any_drawn = false;
  // Dense series (more points than pixels across) read better in thin lines.
  const int thickness = c.x.size() > static_cast<size_t>(plot.width) / 2 ? 1 : 2;
  for (size_t s = 0; s < c.series.size(); ++s) {
    const cv::Scalar colour = Bgr(layout->series_colours[s]);
    const auto& y = c.series[s].y;
    double last_mark = -1e9;
    for (size_t i = 0; i < y.size(); ++i) {
      if (!Drawable(y[i], c.log_y)) continue;
      any_drawn = true;
      const cv::Point2d p(layout->PixelX(c.x[i]) - plot.x, layout->PixelY(y[i]) - plot.y);
      if (y[i] > layout->y_max) {
        ++layout->clipped_points;
        if (p.x - last_mark >= 5) {  // one mark per few pixels, not thousands on top of each other
          const cv::Point tri[3] = {Fixed(p.x, 0), Fixed(p.x - 5, 9), Fixed(p.x + 5, 9)};
          cv::fillConvexPoly(inside, tri, 3, colour, cv::LINE_AA, kShift);
          last_mark = p.x;
        }
      }
      const bool left_gap = i == 0 || !Drawable(y[i - 1], c.log_y);
      const bool right_gap = i + 1 == y.size() || !Drawable(y[i + 1], c.log_y);
      if (left_gap && right_gap) {  // a lone value between gaps: a dot
        if (p.y >= 0 && p.y < plot.height) {
          cv::circle(inside, Fixed(p.x, p.y), 2 << kShift, colour, cv::FILLED, cv::LINE_AA, kShift);
        }
        continue;
      }
      if (right_gap) continue;
      cv::Point2d a = p;
      cv::Point2d b(layout->PixelX(c.x[i + 1]) - plot.x, layout->PixelY(y[i + 1]) - plot.y);
      if (ClipSegment(a, b, -pad, -pad, plot.width - 1 + pad, plot.height - 1 + pad)) {
        cv::line(inside, Fixed(a.x, a.y), Fixed(b.x, b.y), colour, thickness, cv::LINE_AA, kShift);
      }
    }
  }
  return any_drawn;
}

// Reference lines across the plot, dashed, each with its label on a white patch at the right.
void DrawThresholds(const LineChart& c, const LineChartLayout& layout, cv::Mat* image) {
  const PixelRect& plot = layout.plot;
  for (const auto& t : c.thresholds) {
    if (!Drawable(t.y, c.log_y) || t.y < layout.y_min || t.y > layout.y_max) continue;
    const double py = layout.PixelY(t.y);
    internal::DashedLine(*image, {double(plot.x), py}, {double(plot.x + plot.width - 1), py},
                         internal::kInk, 9, 5, 1);
    if (t.label.empty()) continue;
    const cv::Size size = internal::TextSize(t.label, internal::kTickFont);
    const int right_x = plot.x + plot.width - 8;
    const int baseline =
        py - 8 - size.height < plot.y ? cvRound(py) + 8 + size.height : cvRound(py) - 7;
    cv::rectangle(*image, cv::Point(right_x - size.width - 4, baseline - size.height - 4),
                  cv::Point(right_x + 3, baseline + 4), Bgr(kWhite), cv::FILLED);
    internal::PutText(*image, t.label, right_x, baseline, internal::kTickFont, internal::kInk,
                      Align::kRight);
  }
}

void DrawSeriesLegend(const LineChartParts& parts, const LineChartLayout& layout, cv::Mat* image) {
  const PixelRect& plot = layout.plot;
  const int x0 = plot.x + plot.width + 24;
  const int step = std::clamp(plot.height / std::max<int>(1, parts.names.size()), 14, 24);
  for (size_t s = 0; s < parts.names.size(); ++s) {
    const int y = plot.y + 8 + static_cast<int>(s) * step;
    cv::line(*image, Fixed(x0, y), Fixed(x0 + 30, y), Bgr(layout.series_colours[s]), 2, cv::LINE_AA,
             kShift);
    internal::PutText(*image, parts.names[s], x0 + 38, y + 6, internal::kLabelFont, internal::kInk);
  }
}

// Under the title of a chart whose y axis is cut: where, why, and how many points lie above.
std::string ClippingNote(const LineChart& c, const LineChartLayout& layout) {
  if (layout.clipped_points == 0) {
    return "no points above the y axis' top (" + internal::FormatValue(layout.y_max) + ")";
  }
  const std::string why = !std::isnan(c.y_max) ? "fixed"
                                               : "the " + internal::FormatValue(c.clip_percentile) +
                                                     "th percentile, rounded up to a tick";
  return "y axis cut at " + internal::FormatValue(layout.y_max) + " (" + why +
         "): " + std::to_string(layout.clipped_points) +
         " points above it, marked by triangles at the top edge";
}

std::pair<cv::Mat, LineChartLayout> RenderLineChart(const LineChart& c, int width,
                                                    const Margins& at_least = {}) {
  CheckLineChart(c, width);
  LineChartLayout layout;
  const LineChartParts parts = LayOutLineChart(c, width, at_least, &layout);
  cv::Mat image(c.height, width, CV_8UC3, Bgr(kWhite));
  const PixelRect& plot = layout.plot;
  // Grid, then reference lines, then the data over them.
  for (double v : parts.y_axis.minor) {
    const int py = cvRound(layout.PixelY(v));
    cv::line(image, {plot.x, py}, {plot.x + plot.width - 1, py}, internal::kMinorGrid, 1);
  }
  for (double v : parts.y_axis.ticks) {
    const int py = cvRound(layout.PixelY(v));
    cv::line(image, {plot.x, py}, {plot.x + plot.width - 1, py}, internal::kGrid, 1);
  }
  DrawXAxis(image, plot, layout.x_min, layout.x_max, c.x_label, /*grid=*/true);
  const bool any_drawn = DrawSeries(c, &layout, &image);
  DrawThresholds(c, layout, &image);
  DrawBox(image, plot);
  for (size_t k = 0; k < parts.y_axis.ticks.size(); ++k) {
    const int py = cvRound(layout.PixelY(parts.y_axis.ticks[k]));
    cv::line(image, {plot.x - 1 - kTickLength, py}, {plot.x - 1, py}, internal::kFrame, 1);
    internal::PutText(image, parts.tick_labels[k], plot.x - kTickLength - 6, py + 5,
                      internal::kTickFont, internal::kInk, Align::kRight);
  }
  internal::PutVerticalText(image, c.y_label, 22, plot.y + plot.height / 2, internal::kLabelFont,
                            internal::kInk);
  DrawSeriesLegend(parts, layout, &image);
  std::vector<std::string> notes;
  if (!std::isnan(c.clip_percentile) || !std::isnan(c.y_max))
    notes.push_back(ClippingNote(c, layout));
  DrawTitleBand(image, plot.x, c.title, notes);
  if (!any_drawn) DrawNoData(image, plot);
  return {image, layout};
}

// ---- Heatmaps. ----

bool Categorical(const Heatmap& h) { return !h.categories.empty(); }

// The legend's name for NaN cells ("missing" is often a category of its own).
constexpr const char* kNoDataLabel = "no data";

void CheckHeatmap(const Heatmap& h, int width) {
  const std::string what = Named("heatmap", h.title);
  CheckSize(what, "width", width, 400, 10000);
  CheckSize(what, "row_height", h.row_height, 0, 200);
  if (h.values.size() != h.row_labels.size()) {
    throw InputError(what + ": " + std::to_string(h.values.size()) + " rows of values but " +
                     std::to_string(h.row_labels.size()) + " row labels");
  }
  for (size_t r = 1; r < h.values.size(); ++r) {
    if (h.values[r].size() != h.values[0].size()) {
      throw InputError(what + ": row " + std::to_string(r) + " ('" + h.row_labels[r] + "') has " +
                       std::to_string(h.values[r].size()) + " columns but row 0 ('" +
                       h.row_labels[0] + "') has " + std::to_string(h.values[0].size()));
    }
  }
  if (!std::isfinite(h.column_start) || !(h.column_step > 0) || !std::isfinite(h.column_step)) {
    throw InputError(what + ": column_start must be finite and column_step above 0 (got " +
                     internal::FormatValue(h.column_start) + ", " +
                     internal::FormatValue(h.column_step) + ")");
  }
  for (double limit : {h.value_min, h.value_max}) {
    if (std::isinf(limit))
      throw InputError(what + ": value_min and value_max must be finite or NaN");
  }
  if (!std::isnan(h.value_min) && !std::isnan(h.value_max) && !(h.value_min < h.value_max)) {
    throw InputError(what + ": value_min " + internal::FormatValue(h.value_min) +
                     " is not below value_max " + internal::FormatValue(h.value_max));
  }
  CheckPercentile(what, h.clip_percentile);
  if (Categorical(h)) {
    const double n = static_cast<double>(h.categories.size());
    for (size_t r = 0; r < h.values.size(); ++r) {
      for (size_t col = 0; col < h.values[r].size(); ++col) {
        const double v = h.values[r][col];
        if (std::isnan(v)) continue;
        if (!(v >= 0 && v < n && v == std::floor(v))) {
          throw InputError(what + ": row " + std::to_string(r) + " ('" + h.row_labels[r] +
                           "') column " + std::to_string(col) + ": " + internal::FormatValue(v) +
                           " is not a category index 0.." +
                           std::to_string(h.categories.size() - 1));
        }
      }
    }
  }
}

cv::Vec3b ToVec(Rgb c) { return cv::Vec3b(c.b, c.g, c.r); }

// What a heatmap is drawn from beside its layout: the values' kinds and the texts, measured
// while laying it out.
struct HeatmapParts {
  bool categorical = false;
  bool any_missing = false;
  std::vector<double> finite;  // every finite value (+-inf: beyond the range, end colours)
  int row_height = 0;
  int bar_height = 0;
  std::vector<std::string> row_labels;
  std::vector<std::string> legend_names;  // categorical: one per category, and "no data"
  std::vector<double> bar_ticks;          // continuous: the colour bar's ticks
  std::vector<std::string> bar_labels;
  std::vector<std::string> notes;  // under the title
};

// The value range of a continuous map: from zero (or below) to the largest value, or the
// percentile asked for; the file's own bounds win.
void SetValueRange(const Heatmap& h, const std::vector<double>& finite, HeatmapLayout* layout) {
  const bool any_finite = !finite.empty();
  double lo = any_finite ? *std::min_element(finite.begin(), finite.end()) : 0;
  double hi = any_finite ? *std::max_element(finite.begin(), finite.end()) : 1;
  if (any_finite && !std::isnan(h.clip_percentile))
    hi = internal::Percentile(finite, h.clip_percentile);
  if (lo >= 0) lo = 0;  // errors: the colour of a perfect value is the bar's bottom
  if (!std::isnan(h.value_min)) lo = h.value_min;
  if (!std::isnan(h.value_max)) hi = h.value_max;
  if (!(hi > lo)) {
    if (std::isnan(h.value_max))
      hi = lo + std::max(std::abs(lo) * 0.1, 1.0);
    else
      lo = hi - std::max(std::abs(hi) * 0.1, 1.0);
  }
  layout->value_min = lo;
  layout->value_max = hi;
}

// Automatic rows: 16 px (room for a label), taller when there are few so the colour bar or
// legend beside them fits, thinner when there are many.
int RowHeight(const Heatmap& h, const HeatmapParts& parts, int rows_given) {
  const int legend_entries =
      static_cast<int>(h.categories.size()) + (parts.categorical && parts.any_missing ? 1 : 0);
  const int min_plot_height = std::max(parts.categorical ? legend_entries * 22 : 0, 120);
  const int rows = std::max(rows_given, 1);
  return h.row_height > 0   ? h.row_height
         : rows_given <= 40 ? std::clamp((min_plot_height + rows - 1) / rows, 16, 60)
                            : std::max(2, 640 / rows);
}

// The margin right of the cells: the legend's, or the colour bar's with its ticks and unit.
int RightMargin(const Heatmap& h, const HeatmapLayout& layout, HeatmapParts* parts) {
  if (parts->categorical) {
    for (const auto& cat : h.categories) parts->legend_names.push_back(Shortened(cat.name, 30));
    if (parts->any_missing) parts->legend_names.push_back(kNoDataLabel);
    return 28 + 16 + 8 + internal::MaxTextWidth(parts->legend_names, internal::kLabelFont) + 16;
  }
  const double bar_step = internal::NiceStep(layout.value_max - layout.value_min,
                                             std::max(2.0, parts->bar_height / 40.0));
  parts->bar_ticks = internal::TicksWithin(layout.value_min, layout.value_max, bar_step);
  for (double v : parts->bar_ticks) parts->bar_labels.push_back(internal::FormatTick(v, bar_step));
  const int missing_width =
      parts->any_missing ? 22 + internal::TextSize(kNoDataLabel, internal::kTickFont).width : 0;
  return 28 +
         std::max(20 + 6 + kTickLength +
                      internal::MaxTextWidth(parts->bar_labels, internal::kTickFont) +
                      (h.unit.empty() ? 0 : 34),
                  missing_width) +
         16;
}

// Rows, then margins: row labels on the left, the colour bar or legend on the right, the title
// band above (with a note where pixel columns show bins of data columns).
HeatmapParts LayOutHeatmap(const Heatmap& h, int width, const Margins& at_least,
                           HeatmapLayout* layout) {
  HeatmapParts parts;
  parts.categorical = Categorical(h);
  layout->width = width;
  layout->rows = static_cast<int>(h.values.size());
  layout->columns = layout->rows > 0 ? static_cast<int>(h.values[0].size()) : 0;
  for (size_t k = 0; k < h.categories.size(); ++k) {
    layout->category_colours.push_back(
        h.categories[k].colour.value_or(PaletteColour(static_cast<int>(k))));
  }
  for (const auto& row : h.values) {
    for (double v : row) {
      if (std::isnan(v)) parts.any_missing = true;
      if (std::isfinite(v)) parts.finite.push_back(v);
    }
  }
  if (!parts.categorical) SetValueRange(h, parts.finite, layout);

  parts.row_height = RowHeight(h, parts, layout->rows);
  for (const auto& l : h.row_labels) parts.row_labels.push_back(Shortened(l, 24));
  layout->plot.x = std::max(
      {40, at_least.left, internal::MaxTextWidth(parts.row_labels, internal::kTickFont) + 20});
  const int plot_height = layout->rows > 0 ? layout->rows * parts.row_height : 48;
  parts.bar_height = std::max(plot_height, 120);
  const int right = std::max(RightMargin(h, *layout, &parts), at_least.right);
  layout->plot.width = width - layout->plot.x - right;
  if (layout->plot.width < 150) {
    throw InputError(Named("heatmap", h.title) + ": width " + std::to_string(width) +
                     " leaves no room for the cells beside the labels");
  }

  if (layout->columns > layout->plot.width) {
    char text[160];
    std::snprintf(text, sizeof text, "%d columns in %d px: each pixel shows the %s of %.1f columns",
                  layout->columns, layout->plot.width,
                  parts.categorical            ? "worst state"
                  : h.binning == Binning::kMax ? "maximum"
                                               : "mean",
                  static_cast<double>(layout->columns) / layout->plot.width);
    parts.notes.push_back(text);
  }
  const int band = TitleBandHeight(h.title, parts.notes.size());
  layout->plot.y = band + 6;
  layout->plot.height = plot_height;
  const int legend_height = parts.categorical
                                ? static_cast<int>(parts.legend_names.size()) * 22
                                : parts.bar_height + (parts.any_missing ? 34 : 0) + 12;
  layout->height =
      std::max(layout->plot.y + plot_height + kXAxisBand, layout->plot.y + legend_height + 12);
  return parts;
}

// Cells: each pixel column reduces its bin of data columns (one column when not binned).
void DrawHeatmapCells(const Heatmap& h, const HeatmapParts& parts, const HeatmapLayout& layout,
                      cv::Mat* image) {
  if (layout.rows == 0 || layout.columns == 0) return;
  const PixelRect& plot = layout.plot;
  const auto& lut = Viridis();
  const cv::Vec3b missing = ToVec(kMissingColour);
  const int64_t n = layout.columns, w = plot.width;
  for (int r = 0; r < layout.rows; ++r) {
    const auto& row = h.values[r];
    for (int px = 0; px < plot.width; ++px) {
      const int64_t c0 = px * n / w;
      const int64_t c1 = std::max(c0 + 1, (px + 1) * n / w);
      double reduced = std::nan("");
      double sum = 0;
      int count = 0;
      for (int64_t col = c0; col < c1; ++col) {
        const double v = row[col];
        if (std::isnan(v)) continue;
        sum += v;
        ++count;
        if (std::isnan(reduced) || v > reduced) reduced = v;
      }
      if (!parts.categorical && h.binning == Binning::kMean && count > 0) reduced = sum / count;
      cv::Vec3b colour = missing;
      if (!std::isnan(reduced)) {
        if (parts.categorical) {
          colour = ToVec(layout.category_colours[static_cast<size_t>(reduced)]);
        } else {
          const double t = std::clamp(
              (reduced - layout.value_min) / (layout.value_max - layout.value_min), 0.0, 1.0);
          colour = lut[static_cast<size_t>(std::lround(t * 255))];
        }
      }
      for (int y = 0; y < parts.row_height; ++y) {
        image->at<cv::Vec3b>(plot.y + r * parts.row_height + y, plot.x + px) = colour;
      }
    }
  }
}

void DrawCategoryLegend(const HeatmapParts& parts, const HeatmapLayout& layout, int legend_x,
                        cv::Mat* image) {
  for (size_t k = 0; k < parts.legend_names.size(); ++k) {
    const int y = layout.plot.y + static_cast<int>(k) * 22;
    const Rgb colour =
        k < layout.category_colours.size() ? layout.category_colours[k] : kMissingColour;
    cv::rectangle(*image, cv::Rect(legend_x, y, 16, 16), Bgr(colour), cv::FILLED);
    cv::rectangle(*image, cv::Rect(legend_x, y, 16, 16), internal::kFrame, 1);
    internal::PutText(*image, parts.legend_names[k], legend_x + 24, y + 13, internal::kLabelFont,
                      internal::kInk);
  }
}

// The colour bar with its ticks and unit; arrow heads where values lie beyond its range, and
// the "no data" swatch.
void DrawColourBar(const Heatmap& h, const HeatmapParts& parts, int legend_x, HeatmapLayout* layout,
                   cv::Mat* image) {
  const PixelRect& plot = layout->plot;
  const int bar_height = parts.bar_height;
  layout->colour_bar = {legend_x, plot.y, 20, bar_height};
  const auto& lut = Viridis();
  for (int y = 0; y < bar_height; ++y) {
    const double t = 1 - static_cast<double>(y) / (bar_height - 1);
    const cv::Vec3b& c = lut[static_cast<size_t>(std::lround(t * 255))];
    cv::line(*image, {legend_x, plot.y + y}, {legend_x + 19, plot.y + y},
             cv::Scalar(c[0], c[1], c[2]), 1);
  }
  cv::rectangle(*image, cv::Rect(legend_x - 1, plot.y - 1, 22, bar_height + 2), internal::kFrame,
                1);
  const std::vector<double>& finite = parts.finite;
  const bool above =
      !finite.empty() && *std::max_element(finite.begin(), finite.end()) > layout->value_max;
  const bool below =
      !finite.empty() && *std::min_element(finite.begin(), finite.end()) < layout->value_min;
  const int label_x = legend_x + 20 + kTickLength + 5;
  for (size_t k = 0; k < parts.bar_ticks.size(); ++k) {
    const int py = cvRound(layout->ColourBarY(parts.bar_ticks[k]));
    cv::line(*image, {legend_x + 20, py}, {legend_x + 20 + kTickLength, py}, internal::kFrame, 1);
    internal::PutText(*image, parts.bar_labels[k], label_x, py + 5, internal::kTickFont,
                      internal::kInk);
  }
  const int bar_labels_width = internal::MaxTextWidth(parts.bar_labels, internal::kTickFont);
  internal::PutVerticalText(*image, h.unit, label_x + bar_labels_width + 18,
                            plot.y + bar_height / 2, internal::kLabelFont, internal::kInk);
  int note_y = plot.y + bar_height + 8;
  if (above) {
    const cv::Point tri[3] = {
        {legend_x + 10, plot.y - 9}, {legend_x + 2, plot.y - 2}, {legend_x + 18, plot.y - 2}};
    cv::fillConvexPoly(*image, tri, 3, cv::Scalar(lut[255][0], lut[255][1], lut[255][2]),
                       cv::LINE_AA);
  }
  if (below) {
    const int b = plot.y + bar_height;
    const cv::Point tri[3] = {
        {legend_x + 10, b + 8}, {legend_x + 2, b + 1}, {legend_x + 18, b + 1}};
    cv::fillConvexPoly(*image, tri, 3, cv::Scalar(lut[0][0], lut[0][1], lut[0][2]), cv::LINE_AA);
    note_y += 8;
  }
  if (parts.any_missing) {
    cv::rectangle(*image, cv::Rect(legend_x, note_y + 4, 16, 16), Bgr(kMissingColour), cv::FILLED);
    cv::rectangle(*image, cv::Rect(legend_x, note_y + 4, 16, 16), internal::kFrame, 1);
    internal::PutText(*image, kNoDataLabel, legend_x + 22, note_y + 17, internal::kTickFont,
                      internal::kInk);
  }
}

std::pair<cv::Mat, HeatmapLayout> RenderHeatmap(const Heatmap& h, int width,
                                                const Margins& at_least = {}) {
  CheckHeatmap(h, width);
  HeatmapLayout layout;
  const HeatmapParts parts = LayOutHeatmap(h, width, at_least, &layout);
  const PixelRect& plot = layout.plot;
  cv::Mat image(layout.height, width, CV_8UC3, Bgr(kWhite));
  DrawHeatmapCells(h, parts, layout, &image);
  DrawBox(image, plot);
  // Row labels, thinned out when rows are too close for text.
  const int label_every = std::max(1, (13 + parts.row_height - 1) / parts.row_height);
  for (int r = 0; r < layout.rows; r += label_every) {
    internal::PutText(image, parts.row_labels[r], plot.x - 8, cvRound(layout.CellY(r)) + 5,
                      internal::kTickFont, internal::kInk, Align::kRight);
  }
  const double x0 = h.column_start,
               x1 = h.column_start + std::max(layout.columns, 1) * h.column_step;
  DrawXAxis(image, plot, x0, x1, h.x_label, /*grid=*/false);
  const int legend_x = plot.x + plot.width + 28;
  if (parts.categorical) {
    DrawCategoryLegend(parts, layout, legend_x, &image);
  } else {
    DrawColourBar(h, parts, legend_x, &layout, &image);
  }
  DrawTitleBand(image, plot.x, h.title, parts.notes);
  if (layout.rows == 0 || layout.columns == 0) DrawNoData(image, plot);
  return {image, layout};
}

// Moves a layout down by `dy` pixels (a panel placed under others).
void Offset(LineChartLayout& l, int dy) { l.plot.y += dy; }
void Offset(HeatmapLayout& l, int dy) {
  l.plot.y += dy;
  l.colour_bar.y += dy;
}

}  // namespace

LineChartLayout WriteLineChart(const std::string& path, const LineChart& chart) {
  auto [image, layout] = RenderLineChart(chart, chart.width);
  internal::WritePng(path, image);
  return layout;
}

HeatmapLayout WriteHeatmap(const std::string& path, const Heatmap& heatmap) {
  auto [image, layout] = RenderHeatmap(heatmap, heatmap.width);
  internal::WritePng(path, image);
  return layout;
}

std::vector<ChartLayout> WritePanels(const std::string& path, const Panels& panels) {
  CheckSize(Named("panels", panels.title), "width", panels.width, 400, 10000);
  // Draws every panel with at least the given margins; returns the margins they needed.
  std::vector<cv::Mat> images;
  std::vector<ChartLayout> layouts;
  const int band = panels.title.empty() ? 0 : TitleBandHeight(panels.title, 0) + 4;
  int top = band;
  auto draw_all = [&](const Margins& at_least) {
    images.clear();
    layouts.clear();
    top = band;
    Margins needed;
    for (size_t k = 0; k < panels.panels.size(); ++k) {
      try {
        std::visit(
            [&](const auto& c) {
              auto [image, layout] = [&] {
                if constexpr (std::is_same_v<std::decay_t<decltype(c)>, LineChart>) {
                  return RenderLineChart(c, panels.width, at_least);
                } else {
                  return RenderHeatmap(c, panels.width, at_least);
                }
              }();
              const Margins m = MarginsOf(layout.plot, panels.width);
              needed = {std::max(needed.left, m.left), std::max(needed.right, m.right)};
              Offset(layout, top);
              layout.width = panels.width;
              top += image.rows;
              images.push_back(image);
              layouts.push_back(layout);
            },
            panels.panels[k]);
      } catch (const InputError& e) {
        throw InputError(Named("panels", panels.title) + ", panel " + std::to_string(k) + ": " +
                         e.what());
      }
    }
    return needed;
  };
  // Twice: first to learn the widest labels and legends, then with every plot's edges aligned.
  draw_all(draw_all({}));
  const int height = std::max(top, band + 60);
  cv::Mat figure(height, panels.width, CV_8UC3, Bgr(kWhite));
  int y = band;
  for (size_t k = 0; k < images.size(); ++k) {
    images[k].copyTo(figure(cv::Rect(0, y, panels.width, images[k].rows)));
    if (k > 0) cv::line(figure, {12, y}, {panels.width - 13, y}, internal::kGrid, 1);
    y += images[k].rows;
  }
  if (!panels.title.empty()) {
    internal::PutText(figure, panels.title, 16, kTopPad + 20, 0.9, internal::kInk, Align::kLeft, 2);
  }
  if (images.empty()) {
    internal::PutText(figure, "no data", panels.width / 2, band + 36, internal::kLabelFont,
                      internal::kSoftInk, Align::kCentre);
  }
  for (auto& l : layouts) {
    std::visit([&](auto& layout) { layout.height = height; }, l);
  }
  internal::WritePng(path, figure);
  return layouts;
}

}  // namespace mocap::report
