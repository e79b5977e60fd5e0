#include "report/studio_map.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "report/draw.h"

namespace mocap::report {
namespace {

using internal::Align;
using internal::Bgr;
using internal::Fixed;
using internal::kShift;

constexpr int kPanelPx = 560;  // the larger of a panel's sides
constexpr int kMarginPx = 40;

// Metres of one panel's plane to pixels: `u` right, `v` up.
struct Frame {
  double u0, v0, scale;  // the plane's lower-left corner, px per m
  int x0, y0, height;    // the panel's top-left pixel and height
  cv::Point2d Px(double u, double v) const {
    return {x0 + (u - u0) * scale, y0 + height - (v - v0) * scale};
  }
};

cv::Scalar ColourOf(const StudioMap& m, double value) {
  if (!std::isfinite(value)) return Bgr(kMissingColour);
  const double t = std::clamp((value - m.lo) / std::max(m.hi - m.lo, 1e-12), 0.0, 1.0);
  // Good is bright: yellow for many views, or for a small error.
  const int i = static_cast<int>(std::lround(255 * (m.higher_is_better ? t : 1 - t)));
  const cv::Vec3b c = internal::Viridis()[i];
  return cv::Scalar(c[0], c[1], c[2]);
}

// a worse than b; no value is the least bad (a cell is grey only when none of it has one).
bool Worse(const StudioMap& m, double a, double b) {
  if (std::isnan(a)) return false;
  if (std::isnan(b)) return true;
  return m.higher_is_better ? a < b : a > b;
}

// The worst value per cell of a plane (axes a, b of the samples' positions).
std::map<std::pair<int, int>, double> Cells(const StudioMap& m, int a, int b) {
  std::map<std::pair<int, int>, double> cells;
  for (const StudioMapValue& s : m.values) {
    const std::pair<int, int> key(static_cast<int>(std::floor(s.position[a] / m.cell_m + 0.5)),
                                  static_cast<int>(std::floor(s.position[b] / m.cell_m + 0.5)));
    const auto it = cells.find(key);
    if (it == cells.end() || Worse(m, s.value, it->second)) cells[key] = s.value;
  }
  return cells;
}

void DrawPanel(cv::Mat& img, const StudioMap& m, const Frame& f, bool plan_view,
               const std::string& label) {
  const int a = 0, b = plan_view ? 1 : 2;
  // The room's outline: the floor polygon, or the side's extent.
  std::vector<cv::Point> outline;
  if (plan_view) {
    for (const Eigen::Vector2d& p : m.floor) {
      const cv::Point2d q = f.Px(p.x(), p.y());
      outline.push_back(Fixed(q.x, q.y));
    }
  } else {
    double lo = m.floor[0].x(), hi = lo;
    for (const Eigen::Vector2d& p : m.floor) lo = std::min(lo, p.x()), hi = std::max(hi, p.x());
    for (const auto& [u, v] :
         {std::pair{lo, 0.0}, {hi, 0.0}, {hi, m.room_height_m}, {lo, m.room_height_m}}) {
      const cv::Point2d q = f.Px(u, v);
      outline.push_back(Fixed(q.x, q.y));
    }
  }
  cv::fillPoly(img, std::vector<std::vector<cv::Point>>{outline}, Bgr({250, 250, 250}), cv::LINE_AA,
               kShift);
  for (const auto& [key, value] : Cells(m, a, b)) {
    // Each cell centred on its samples, cut at the volume's box (its edge samples' cells would
    // reach half a cell past it).
    const double u = key.first * m.cell_m, v = key.second * m.cell_m, h = m.cell_m / 2;
    const double u0 = std::max(u - h, m.volume_min[a]), u1 = std::min(u + h, m.volume_max[a]);
    const double v0 = std::max(v - h, m.volume_min[b]), v1 = std::min(v + h, m.volume_max[b]);
    if (!(u0 < u1 && v0 < v1)) continue;
    const cv::Point2d p0 = f.Px(u0, v1), p1 = f.Px(u1, v0);
    cv::rectangle(img, Fixed(p0.x, p0.y), Fixed(p1.x, p1.y), ColourOf(m, value), cv::FILLED,
                  cv::LINE_8, kShift);
  }
  // The volume's bounding box.
  const cv::Point2d v0 = f.Px(m.volume_min[a], m.volume_max[b]),
                    v1 = f.Px(m.volume_max[a], m.volume_min[b]);
  cv::rectangle(img, Fixed(v0.x, v0.y), Fixed(v1.x, v1.y), internal::kInk, 1, cv::LINE_AA, kShift);
  for (const StudioMapObstacle& o : m.obstacles) {
    const cv::Scalar grey = Bgr({120, 120, 120});
    if (o.cylinder && plan_view) {
      const cv::Point2d c = f.Px(o.centre.x(), o.centre.y());
      cv::circle(img, Fixed(c.x, c.y), static_cast<int>(o.half_size.x() * f.scale * (1 << kShift)),
                 grey, cv::FILLED, cv::LINE_AA, kShift);
    } else {
      const cv::Point2d p0 =
          f.Px(o.centre[a] - o.half_size[a], o.centre[b] + o.half_size[plan_view ? b : 2]);
      const cv::Point2d p1 =
          f.Px(o.centre[a] + o.half_size[a], o.centre[b] - o.half_size[plan_view ? b : 2]);
      cv::rectangle(img, Fixed(p0.x, p0.y), Fixed(p1.x, p1.y), grey, cv::FILLED, cv::LINE_AA,
                    kShift);
    }
  }
  cv::polylines(img, std::vector<std::vector<cv::Point>>{outline}, true, internal::kFrame, 2,
                cv::LINE_AA, kShift);
  for (const StudioMapCamera& c : m.cameras) {
    const cv::Point2d p = f.Px(c.position[a], c.position[b]), t = f.Px(c.look_at[a], c.look_at[b]);
    internal::DashedLine(img, p, t, internal::kSoftInk, 6, 5, 1);
    cv::circle(img, Fixed(p.x, p.y), 6 << kShift, Bgr({214, 39, 40}), cv::FILLED, cv::LINE_AA,
               kShift);
    internal::PutText(img, c.name, static_cast<int>(p.x) + 8, static_cast<int>(p.y) - 6,
                      internal::kTickFont, internal::kInk);
  }
  internal::PutText(img, label, f.x0, f.y0 - 10, internal::kLabelFont, internal::kInk);
}

void DrawScale(cv::Mat& img, const StudioMap& m, int x, int y, int height) {
  constexpr int kWidth = 18;
  for (int k = 0; k < height; ++k) {
    const double value = m.hi - (m.hi - m.lo) * k / std::max(1, height - 1);
    cv::line(img, {x, y + k}, {x + kWidth, y + k}, ColourOf(m, value));
  }
  cv::rectangle(img, {x, y}, {x + kWidth, y + height}, internal::kFrame);
  internal::PutText(img, internal::FormatValue(m.hi), x + kWidth + 6, y + 6, internal::kTickFont,
                    internal::kInk);
  internal::PutText(img, internal::FormatValue(m.lo), x + kWidth + 6, y + height,
                    internal::kTickFont, internal::kInk);
  cv::rectangle(img, {x, y + height + 14}, {x + kWidth, y + height + 28}, Bgr(kMissingColour),
                cv::FILLED);
  internal::PutText(img, "none", x + kWidth + 6, y + height + 27, internal::kTickFont,
                    internal::kInk);
  internal::PutVerticalText(img, m.scale_label, x + kWidth + 62, y + height / 2,
                            internal::kLabelFont, internal::kInk);
}

}  // namespace

void WriteStudioMap(const std::string& path, const StudioMap& m) {
  if (m.floor.size() < 3)
    throw InputError("studio map '" + m.title + "': the floor needs 3 or more points");
  if (!(m.cell_m > 0) || !(m.room_height_m > 0))
    throw InputError("studio map '" + m.title + "': cell and height must be positive");
  if (!(m.hi > m.lo))
    throw InputError("studio map '" + m.title + "': the scale's hi must exceed its lo");
  Eigen::Vector2d lo = m.floor[0], hi = m.floor[0];
  for (const Eigen::Vector2d& p : m.floor) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const double span = std::max({hi.x() - lo.x(), hi.y() - lo.y(), m.room_height_m});
  const double scale = kPanelPx / span;
  const int plan_w = static_cast<int>((hi.x() - lo.x()) * scale),
            plan_h = static_cast<int>((hi.y() - lo.y()) * scale);
  const int side_h = static_cast<int>(m.room_height_m * scale);
  const int title_h = 40 + 22 * static_cast<int>(m.notes.size());
  const int width = kMarginPx * 4 + 2 * plan_w + 120;
  const int height = title_h + 40 + std::max(plan_h, side_h) + kMarginPx;
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  internal::PutText(img, m.title, kMarginPx, 30, internal::kTitleFont, internal::kInk);
  for (size_t i = 0; i < m.notes.size(); ++i) {
    internal::PutText(img, m.notes[i], kMarginPx, 56 + 22 * static_cast<int>(i),
                      internal::kNoteFont, internal::kSoftInk);
  }
  const int top = title_h + 30;
  const Frame plan{lo.x(), lo.y(), scale, kMarginPx, top, plan_h};
  const Frame side{lo.x(), 0, scale, 2 * kMarginPx + plan_w, top, side_h};
  DrawPanel(img, m, plan, true, "floor plan (x right, y up; worst over height)");
  DrawPanel(img, m, side, false, "side view (x right, z up; worst over y)");
  DrawScale(img, m, 3 * kMarginPx + 2 * plan_w, top, std::max(80, std::min(plan_h, side_h) - 40));
  internal::WritePng(path, img);
}

}  // namespace mocap::report
