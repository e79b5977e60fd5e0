#pragma once
// Private to report/: the drawing vocabulary the charts share (text, ticks, PNG files).

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "report/charts.h"

namespace mocap::report::internal {

inline cv::Scalar Bgr(Rgb c) { return cv::Scalar(c.b, c.g, c.r); }

inline const cv::Scalar kInk = Bgr({30, 30, 30});      // text, axes
inline const cv::Scalar kSoftInk = Bgr({95, 95, 95});  // notes, tick labels of minor things
inline const cv::Scalar kGrid = Bgr({228, 228, 228});  // grid lines
inline const cv::Scalar kMinorGrid = Bgr({242, 242, 242});
inline const cv::Scalar kFrame = Bgr({110, 110, 110});  // the axes' box

// Font sizes (FONT_HERSHEY_SIMPLEX scales), chosen to read at 100% zoom.
inline constexpr double kTitleFont = 0.75;
inline constexpr double kLabelFont = 0.55;
inline constexpr double kTickFont = 0.47;
inline constexpr double kNoteFont = 0.47;

enum class Align { kLeft, kCentre, kRight };

// Width and height (cap height, without the descent) of one line of text.
cv::Size TextSize(const std::string& text, double scale, int thickness = 1);
// Draws text with its baseline at y; x is its left end, centre or right end.
void PutText(cv::Mat& image, const std::string& text, int x, int y, double scale,
             const cv::Scalar& colour, Align align = Align::kLeft, int thickness = 1);
// Draws text turned a quarter left (reading upwards), centred on (cx, cy). Dark ink on the
// white canvas only.
void PutVerticalText(cv::Mat& image, const std::string& text, int cx, int cy, double scale,
                     const cv::Scalar& colour);
// The widest of several texts.
int MaxTextWidth(const std::vector<std::string>& texts, double scale);

// Ticks for a linear axis over [lo, hi]: a 1-2-5 step giving about `target` intervals.
double NiceStep(double range, double target);
std::vector<double> TicksWithin(double lo, double hi, double step);
// A tick label with as many decimals as the step needs ("0.25" never: steps are 1-2-5).
std::string FormatTick(double value, double step);
// A number for notes: three significant digits.
std::string FormatValue(double value);

// The p-th percentile (0..100) of finite values, interpolated; NaN when there are none.
double Percentile(std::vector<double> values, double p);

// Dashed line from a to b (pixels), antialiased.
void DashedLine(cv::Mat& image, cv::Point2d a, cv::Point2d b, const cv::Scalar& colour,
                double dash = 8, double gap = 5, int thickness = 1);

// Sub-pixel drawing: OpenCV takes fixed-point coordinates with `kShift` fraction bits.
inline constexpr int kShift = 4;
inline cv::Point Fixed(double x, double y) {
  return cv::Point(cvRound(x * (1 << kShift)), cvRound(y * (1 << kShift)));
}

// The colour map's 256 entries (viridis: perceptually even, readable in grey, colour-blind safe),
// BGR.
const std::vector<cv::Vec3b>& Viridis();

// Encodes the image as PNG and writes it; RuntimeFailure naming the path if that fails.
void WritePng(const std::string& path, const cv::Mat& bgr);

}  // namespace mocap::report::internal
