#include "report/frame_overlay.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "report/draw.h"

namespace mocap::report {

using internal::Align;
using internal::Bgr;
using internal::Fixed;
using internal::kShift;

double FrameOverlayLayout::PixelX(double u) const { return frame.x + (u + 0.5) * scale - 0.5; }
double FrameOverlayLayout::PixelY(double v) const { return frame.y + (v + 0.5) * scale - 0.5; }

namespace {

constexpr int kMargin = 20;
constexpr double kMarkerFont = 0.45;
const cv::Scalar kSwatchBackground(40, 40, 40);

bool InFrame(const ImagePoint2& p, const Image& image) {
  return std::isfinite(p.u) && std::isfinite(p.v) && p.u >= -0.5 && p.v >= -0.5 &&
         p.u < image.width - 0.5 && p.v < image.height - 0.5;
}

void DrawCross(cv::Mat& image, cv::Point c, int arm, const cv::Scalar& colour) {
  // Crisp (not antialiased) so the centre pixel carries the colour exactly.
  cv::line(image, {c.x - arm, c.y}, {c.x + arm, c.y}, colour, 1, cv::LINE_8);
  cv::line(image, {c.x, c.y - arm}, {c.x, c.y + arm}, colour, 1, cv::LINE_8);
}

// Text with a dark outline, readable over a dark frame and over a bright blob alike.
void OutlinedText(cv::Mat& image, const std::string& text, cv::Point baseline_left,
                  const cv::Scalar& colour) {
  cv::putText(image, text, baseline_left, cv::FONT_HERSHEY_SIMPLEX, kMarkerFont,
              cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(image, text, baseline_left, cv::FONT_HERSHEY_SIMPLEX, kMarkerFont, colour, 1,
              cv::LINE_AA);
}

// Places a label at the first spot around its marker that covers nothing drawn before (labels,
// other markers' circles) and stays in the frame; failing that, the spot that covers least.
cv::Rect PlaceLabel(const cv::Size& text, cv::Point2d centre, double radius,
                    const std::vector<cv::Rect>& obstacles, const cv::Rect& bounds) {
  cv::Rect best;
  int best_overlap = -1;
  for (double r : {radius + 3, radius + 12}) {
    const double w = text.width, h = text.height;
    // Baseline left ends relative to the centre: right, left, above, below, then diagonals.
    const cv::Point2d offsets[8] = {{r, h / 2},
                                    {-r - w, h / 2},
                                    {-w / 2, -r},
                                    {-w / 2, r + h},
                                    {r * 0.7, -r * 0.7},
                                    {-r * 0.7 - w, -r * 0.7},
                                    {r * 0.7, r * 0.7 + h},
                                    {-r * 0.7 - w, r * 0.7 + h}};
    for (const auto& o : offsets) {
      const cv::Rect box(cvRound(centre.x + o.x) - 1, cvRound(centre.y + o.y) - text.height - 2,
                         text.width + 2, text.height + 5);
      int overlap = box.area() - (box & bounds).area();
      for (const auto& t : obstacles) overlap += (box & t).area();
      if (best_overlap < 0 || overlap < best_overlap) {
        best = box;
        best_overlap = overlap;
      }
      if (overlap == 0) return best;
    }
  }
  return best;
}

void LegendSwatch(cv::Mat& image, int x, int y, int kind, int scale) {
  cv::rectangle(image, cv::Rect(x, y, 26, 26), kSwatchBackground, cv::FILLED);
  const cv::Point c(x + 13, y + 13);
  const int radius = 4 + 2 * scale;
  switch (kind) {
    case 0:
      DrawCross(image, c, 5, Bgr(kDetectionColour));
      break;
    case 1:
      cv::circle(image, c, std::min(radius, 10), Bgr(kMeasuredColour), 2, cv::LINE_AA);
      break;
    case 2:
      cv::circle(image, c, std::min(radius, 10), Bgr(kFilledColour), 2, cv::LINE_AA);
      break;
    default:
      cv::line(image, {x + 4, y + 20}, {x + 22, y + 6}, Bgr(kLinkColour), 1, cv::LINE_AA);
  }
}

const char* const kLegendNames[4] = {"detection", "measured marker (reprojected)",
                                     "filled marker (reprojected)", "detection to reprojection"};

void CheckOverlay(const Image& mono8, const FrameOverlay& overlay) {
  const std::string what =
      "frame overlay" + (overlay.title.empty() ? "" : " '" + overlay.title + "'");
  if (mono8.width < 0 || mono8.height < 0 ||
      mono8.pixels.size() != static_cast<size_t>(mono8.width) * mono8.height) {
    throw InputError(what + ": image is " + std::to_string(mono8.width) + " x " +
                     std::to_string(mono8.height) + " but holds " +
                     std::to_string(mono8.pixels.size()) + " pixels");
  }
  if (overlay.scale < 1 || overlay.scale > 8) {
    throw InputError(what + ": scale " + std::to_string(overlay.scale) + " is outside 1..8");
  }
  if (!(overlay.gain > 0) || !std::isfinite(overlay.gain)) {
    throw InputError(what + ": gain " + internal::FormatValue(overlay.gain) + " must be above 0");
  }
  if (static_cast<int64_t>(mono8.width) * overlay.scale > 10000 ||
      static_cast<int64_t>(mono8.height) * overlay.scale > 10000) {
    throw InputError(what + ": the image upscaled " + std::to_string(overlay.scale) +
                     "x is over 10000 px; use a smaller scale");
  }
}

// What was drawn and what was left out, for the note under the title; the points outside the
// frame counted into `skipped`.
std::string OverlayNote(const Image& mono8, const FrameOverlay& overlay, int* skipped) {
  int measured = 0, filled = 0, detections = 0;
  *skipped = 0;
  for (const auto& d : overlay.detections) (InFrame(d, mono8) ? detections : *skipped)++;
  for (const auto& m : overlay.markers) {
    if (!InFrame(m.pixel, mono8)) {
      ++*skipped;
      continue;
    }
    (m.state == MarkerState::kMeasured ? measured : filled)++;
  }
  std::string note = std::to_string(detections) + " detections, " +
                     std::to_string(measured + filled) + " markers (" + std::to_string(measured) +
                     " measured, " + std::to_string(filled) + " filled)";
  if (*skipped > 0) note += "; " + std::to_string(*skipped) + " points outside the frame not drawn";
  if (mono8.width > 0 && mono8.height > 0) {
    note += "; " + std::to_string(mono8.width) + " x " + std::to_string(mono8.height) +
            " px shown " + std::to_string(overlay.scale) + "x";
    if (overlay.gain != 1) note += ", brightness x" + internal::FormatValue(overlay.gain);
  }
  return note;
}

int LegendWidth() {
  int width = 0;
  for (const char* n : kLegendNames)
    width += 26 + 8 + internal::TextSize(n, internal::kLabelFont).width + 28;
  return width;
}

// The camera's image, brightened and upscaled, in the frame's rectangle (`inside`), or a grey
// "no image" where there is none.
void DrawCameraImage(const Image& mono8, const FrameOverlay& overlay,
                     const FrameOverlayLayout& layout, cv::Mat* image, cv::Mat* inside) {
  const int frame_w = layout.frame.width, frame_h = layout.frame.height;
  if (mono8.width == 0 || mono8.height == 0) {
    inside->setTo(cv::Scalar(40, 40, 40));
    internal::PutText(*image, "no image", layout.frame.x + frame_w / 2,
                      layout.frame.y + frame_h / 2, internal::kLabelFont, cv::Scalar(220, 220, 220),
                      Align::kCentre);
    return;
  }
  cv::Mat grey(mono8.height, mono8.width, CV_8UC1, const_cast<uint8_t*>(mono8.pixels.data()));
  cv::Mat bright, big;
  grey.convertTo(bright, CV_8UC1, overlay.gain);
  cv::resize(bright, big, cv::Size(frame_w, frame_h), 0, 0, cv::INTER_NEAREST);
  cv::cvtColor(big, *inside, cv::COLOR_GRAY2BGR);
}

// Inside the frame: each marker's link to its detection, its reprojection's circle, the
// detections' crosses, then the labels, clear of every circle but their own and of the labels
// placed before.
void DrawMarkers(const Image& mono8, const FrameOverlay& overlay, const FrameOverlayLayout& layout,
                 cv::Mat* inside) {
  // Coordinates inside the frame's rectangle (drawing there clips to it).
  auto local = [&](const ImagePoint2& p) {
    return cv::Point2d(layout.PixelX(p.u) - layout.frame.x, layout.PixelY(p.v) - layout.frame.y);
  };
  const double radius = 3.0 + 2.5 * overlay.scale;
  for (const auto& m : overlay.markers) {
    if (!m.detection || !InFrame(m.pixel, mono8) || !InFrame(*m.detection, mono8)) continue;
    const cv::Point2d a = local(m.pixel), b = local(*m.detection);
    cv::line(*inside, Fixed(a.x, a.y), Fixed(b.x, b.y), Bgr(kLinkColour), 1, cv::LINE_AA, kShift);
  }
  for (const auto& m : overlay.markers) {
    if (!InFrame(m.pixel, mono8)) continue;
    const cv::Point2d c = local(m.pixel);
    const Rgb colour = m.state == MarkerState::kMeasured ? kMeasuredColour : kFilledColour;
    cv::circle(*inside, Fixed(c.x, c.y), cvRound(radius * (1 << kShift)), Bgr(colour), 2,
               cv::LINE_AA, kShift);
  }
  const int arm = 2 + overlay.scale;
  for (const auto& d : overlay.detections) {
    if (!InFrame(d, mono8)) continue;
    const cv::Point2d c = local(d);
    DrawCross(*inside, cv::Point(cvRound(c.x), cvRound(c.y)), arm, Bgr(kDetectionColour));
  }
  std::vector<cv::Rect> circles(overlay.markers.size());
  for (size_t k = 0; k < overlay.markers.size(); ++k) {
    if (!InFrame(overlay.markers[k].pixel, mono8)) continue;
    const cv::Point2d c = local(overlay.markers[k].pixel);
    const int r = cvRound(radius) + 1;
    circles[k] = cv::Rect(cvRound(c.x) - r, cvRound(c.y) - r, 2 * r + 1, 2 * r + 1);
  }
  std::vector<cv::Rect> labels;
  const cv::Rect bounds(0, 0, layout.frame.width, layout.frame.height);
  for (size_t k = 0; k < overlay.markers.size(); ++k) {
    const auto& m = overlay.markers[k];
    if (!InFrame(m.pixel, mono8) || m.label.empty()) continue;
    std::vector<cv::Rect> obstacles = labels;
    for (size_t j = 0; j < circles.size(); ++j) {
      if (j != k && !circles[j].empty()) obstacles.push_back(circles[j]);
    }
    const cv::Size size = internal::TextSize(m.label, kMarkerFont);
    const cv::Rect box = PlaceLabel(size, local(m.pixel), radius, obstacles, bounds);
    labels.push_back(box);
    const Rgb colour = m.state == MarkerState::kMeasured ? kMeasuredColour : kFilledColour;
    OutlinedText(*inside, m.label, {box.x + 1, box.y + size.height + 2}, Bgr(colour));
  }
}

// Title and note above the frame, the legend under it, from `text_x`.
void DrawTitleAndLegend(const FrameOverlay& overlay, const std::string& note, int text_x,
                        int legend_y, cv::Mat* image) {
  int y = 12;
  if (!overlay.title.empty()) {
    internal::PutText(*image, overlay.title, text_x, y + 18, internal::kTitleFont, internal::kInk,
                      Align::kLeft, 2);
    y += 30;
  }
  internal::PutText(*image, note, text_x, y + 13, internal::kNoteFont, internal::kSoftInk);
  int x = text_x;
  for (int k = 0; k < 4; ++k) {
    LegendSwatch(*image, x, legend_y, k, overlay.scale);
    internal::PutText(*image, kLegendNames[k], x + 34, legend_y + 18, internal::kLabelFont,
                      internal::kInk);
    x += 26 + 8 + internal::TextSize(kLegendNames[k], internal::kLabelFont).width + 28;
  }
}

}  // namespace

FrameOverlayLayout WriteFrameOverlay(const std::string& path, const Image& mono8,
                                     const FrameOverlay& overlay) {
  CheckOverlay(mono8, overlay);
  FrameOverlayLayout layout;
  layout.scale = overlay.scale;
  const bool empty = mono8.width == 0 || mono8.height == 0;
  const int frame_w = empty ? 640 : mono8.width * overlay.scale;
  const int frame_h = empty ? 360 : mono8.height * overlay.scale;
  const std::string note = OverlayNote(mono8, overlay, &layout.skipped_points);
  const int legend_width = LegendWidth();
  const int title_width = std::max(internal::TextSize(overlay.title, internal::kTitleFont, 2).width,
                                   internal::TextSize(note, internal::kNoteFont).width);
  const int width =
      std::max({frame_w + 2 * kMargin, legend_width + 2 * kMargin, title_width + 2 * kMargin});
  const int band = 12 + (overlay.title.empty() ? 0 : 30) + 20 + 8;
  layout.frame = {(width - frame_w) / 2, band, frame_w, frame_h};
  const int legend_y = band + frame_h + 14;
  layout.height = legend_y + 26 + 16;
  layout.width = width;

  cv::Mat image(layout.height, width, CV_8UC3, Bgr(kWhite));
  cv::Mat inside = image(cv::Rect(layout.frame.x, layout.frame.y, frame_w, frame_h));
  DrawCameraImage(mono8, overlay, layout, &image, &inside);
  if (!empty) DrawMarkers(mono8, overlay, layout, &inside);
  // Title, note and legend on the white margin, from the frame's left edge unless too wide.
  const int text_x = std::min(layout.frame.x,
                              std::max(kMargin, (width - std::max(legend_width, title_width)) / 2));
  DrawTitleAndLegend(overlay, note, text_x, legend_y, &image);
  internal::WritePng(path, image);
  return layout;
}

}  // namespace mocap::report
