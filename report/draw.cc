#include "report/draw.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace mocap::report::internal {

namespace {
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
}  // namespace

cv::Size TextSize(const std::string& text, double scale, int thickness) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, scale, thickness, &baseline);
}

void PutText(cv::Mat& image, const std::string& text, int x, int y, double scale,
             const cv::Scalar& colour, Align align, int thickness) {
  if (text.empty()) return;
  const int w = TextSize(text, scale, thickness).width;
  if (align == Align::kCentre) x -= w / 2;
  if (align == Align::kRight) x -= w;
  cv::putText(image, text, cv::Point(x, y), kFont, scale, colour, thickness, cv::LINE_AA);
}

void PutVerticalText(cv::Mat& image, const std::string& text, int cx, int cy, double scale,
                     const cv::Scalar& colour) {
  if (text.empty()) return;
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, 1, &baseline);
  cv::Mat strip(size.height + baseline + 4, size.width + 4, image.type(), cv::Scalar::all(255));
  cv::putText(strip, text, cv::Point(2, size.height + 2), kFont, scale, colour, 1, cv::LINE_AA);
  cv::Mat turned;
  cv::rotate(strip, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  // Clip to the image; dark ink over white combines by the darker of the two.
  cv::Rect target(cx - turned.cols / 2, cy - turned.rows / 2, turned.cols, turned.rows);
  const cv::Rect clipped = target & cv::Rect(0, 0, image.cols, image.rows);
  if (clipped.empty()) return;
  cv::Mat source =
      turned(cv::Rect(clipped.x - target.x, clipped.y - target.y, clipped.width, clipped.height));
  cv::Mat destination = image(clipped);
  cv::min(destination, source, destination);
}

int MaxTextWidth(const std::vector<std::string>& texts, double scale) {
  int w = 0;
  for (const auto& t : texts) w = std::max(w, TextSize(t, scale).width);
  return w;
}

double NiceStep(double range, double target) {
  if (!(range > 0) || !std::isfinite(range)) return 1;
  const double raw = range / std::max(target, 1.0);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double normal = raw / magnitude;
  const double nice = normal < 1.5 ? 1 : normal < 3 ? 2 : normal < 7 ? 5 : 10;
  return nice * magnitude;
}

std::vector<double> TicksWithin(double lo, double hi, double step) {
  std::vector<double> ticks;
  if (!(step > 0) || !(hi >= lo)) return ticks;
  // A little slack so that a tick on an end survives rounding.
  const double slack = step * 1e-6;
  const double first = std::ceil((lo - slack) / step);
  for (double k = first; k * step <= hi + slack && ticks.size() < 1000; k += 1) {
    ticks.push_back(k * step);
  }
  return ticks;
}

std::string FormatTick(double value, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  if (std::abs(value) < step * 1e-6) value = 0;  // no "-0"
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  return text;
}

std::string FormatValue(double value) {
  char text[64];
  std::snprintf(text, sizeof text, "%.3g", value);
  return text;
}

double Percentile(std::vector<double> values, double p) {
  std::erase_if(values, [](double v) { return !std::isfinite(v); });
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const double rank = std::clamp(p, 0.0, 100.0) / 100.0 * (values.size() - 1);
  const size_t below = static_cast<size_t>(std::floor(rank));
  const size_t above = std::min(below + 1, values.size() - 1);
  return values[below] + (rank - below) * (values[above] - values[below]);
}

void DashedLine(cv::Mat& image, cv::Point2d a, cv::Point2d b, const cv::Scalar& colour, double dash,
                double gap, int thickness) {
  const cv::Point2d d = b - a;
  const double length = std::hypot(d.x, d.y);
  if (length <= 0) return;
  const cv::Point2d unit = d / length;
  for (double s = 0; s < length; s += dash + gap) {
    const cv::Point2d p = a + unit * s;
    const cv::Point2d q = a + unit * std::min(s + dash, length);
    cv::line(image, Fixed(p.x, p.y), Fixed(q.x, q.y), colour, thickness, cv::LINE_AA, kShift);
  }
}

void WritePng(const std::string& path, const cv::Mat& bgr) {
  std::vector<uchar> bytes;
  try {
    if (!cv::imencode(".png", bgr, bytes)) {
      throw RuntimeFailure("cannot write chart " + path + ": PNG encoding failed");
    }
  } catch (const cv::Exception& e) {
    throw RuntimeFailure("cannot write chart " + path + ": PNG encoding failed: " + e.what());
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) {
    throw RuntimeFailure("cannot write chart " + path + ": " + std::strerror(errno));
  }
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw RuntimeFailure("cannot write chart " + path + ": write failed");
}

// The colour map's 256 entries (viridis: perceptually even, readable in grey, colour-blind safe).
const std::vector<cv::Vec3b>& Viridis() {
  static const std::vector<cv::Vec3b> lut = [] {
    cv::Mat ramp(1, 256, CV_8UC1);
    for (int i = 0; i < 256; ++i) ramp.at<uint8_t>(0, i) = static_cast<uint8_t>(i);
    cv::Mat colours;
    cv::applyColorMap(ramp, colours, cv::COLORMAP_VIRIDIS);
    std::vector<cv::Vec3b> out(256);
    for (int i = 0; i < 256; ++i) out[i] = colours.at<cv::Vec3b>(0, i);
    return out;
  }();
  return lut;
}

}  // namespace mocap::report::internal
