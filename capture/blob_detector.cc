#include "capture/blob_detector.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/error.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace mocap::capture {

const OptionTable<DetectorOptions>& DetectorThresholdKeys() {
  using O = DetectorOptions;
  static const OptionTable<O> kKeys = {
      {"seed_threshold", &O::seed_threshold, Closed(1, 255), "DN"},
      {"grow_threshold", &O::grow_threshold, Closed(1, 255), "DN"},
      {"black_level", &O::black_level, FromBelow(0, 255), "DN"},
  };
  return kKeys;
}

std::string DetectorOptions::Validate() const {
  if (const std::string r = CheckRanges(DetectorThresholdKeys(), *this); !r.empty()) return r;
  if (seed_threshold < 1 || seed_threshold > 255) return "seed_threshold must be 1 .. 255";
  if (grow_threshold < 1 || grow_threshold > seed_threshold)
    return "grow_threshold must be 1 .. seed_threshold";
  if (!(black_level >= 0 && black_level < grow_threshold))
    return "black_level must be 0 .. below grow_threshold";
  if (min_area_px < 1 || max_area_px < min_area_px) return "need 1 <= min_area_px <= max_area_px";
  if (!(min_roundness >= 0 && min_roundness <= 1)) return "min_roundness must be 0 .. 1";
  if (!(streak_roundness >= 0 && streak_roundness <= min_roundness))
    return "streak_roundness must be 0 .. min_roundness";
  if (min_peak < 0 || min_peak > 255) return "min_peak must be 0 .. 255";
  return "";
}

namespace {
// The moments' eigenvalues, major first.
std::pair<double, double> Eigenvalues(const BlobMoments& m) {
  const double mean = 0.5 * (m.cxx + m.cyy);
  const double diff =
      std::sqrt(std::max(0.0, 0.25 * (m.cxx - m.cyy) * (m.cxx - m.cyy) + m.cxy * m.cxy));
  return {mean + diff, std::max(0.0, mean - diff)};
}
}  // namespace

double BlobMoments::Roundness() const {
  const auto [major, minor] = Eigenvalues(*this);
  return major > 0 ? std::sqrt(minor / major) : 1.0;
}

Eigen::Vector2d BlobMoments::Split() const {
  const auto [major, minor] = Eigenvalues(*this);
  const double angle = 0.5 * std::atan2(2 * cxy, cxx - cyy);  // of the major axis
  return std::sqrt(major - minor) * Eigen::Vector2d(std::cos(angle), std::sin(angle));
}

BlobDetector::BlobDetector(const DetectorOptions& options) : options_(options) {
  const std::string problem = options.Validate();
  if (!problem.empty()) throw InputError("detector: " + problem);
}

void BlobDetector::Grow(const Image& image, int seed) {
  const int w = image.width, h = image.height;
  const uint8_t* px = image.pixels.data();
  const int grow = options_.grow_threshold;
  const double black = options_.black_level;
  double sw = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  int area = 0, peak = 0;
  stack_.clear();
  stack_.push_back(seed);
  visited_[seed] = 1;
  touched_.push_back(seed);
  while (!stack_.empty()) {
    const int idx = stack_.back();
    stack_.pop_back();
    const int x = idx % w, y = idx / w;
    const int value = px[idx];
    const double wt = value - black;
    sw += wt;
    sx += wt * x;
    sy += wt * y;
    sxx += wt * x * x;
    syy += wt * y * y;
    sxy += wt * x * y;
    ++area;
    peak = std::max(peak, value);
    const int y0 = std::max(0, y - 1), y1 = std::min(h - 1, y + 1);
    const int x0 = std::max(0, x - 1), x1 = std::min(w - 1, x + 1);
    for (int ny = y0; ny <= y1; ++ny) {
      for (int nx = x0; nx <= x1; ++nx) {
        const int n = ny * w + nx;
        if (visited_[n] || px[n] < grow) continue;
        visited_[n] = 1;
        touched_.push_back(n);
        stack_.push_back(n);
      }
    }
  }
  if (area < options_.min_area_px || area > options_.max_area_px || peak < options_.min_peak ||
      sw <= 0) {
    return;
  }
  Blob b;
  b.centroid = {sx / sw, sy / sw};
  b.area_px = area;
  b.intensity = sw;
  b.peak = peak;
  b.saturated = peak >= 255;
  // Weighted second central moments; their eigenvalues' ratio measures elongation.
  const double cxx = sxx / sw - b.centroid.x() * b.centroid.x();
  const double cyy = syy / sw - b.centroid.y() * b.centroid.y();
  const double cxy = sxy / sw - b.centroid.x() * b.centroid.y();
  const BlobMoments moments{cxx, cxy, cyy};
  b.roundness = moments.Roundness();
  if (b.roundness < options_.min_roundness) {
    if (area < options_.merged_min_area_px || b.roundness < options_.streak_roundness) return;
    b.merged = true;
    b.split = moments.Split();
  }
  blobs_.push_back(b);
}

const std::vector<Blob>& BlobDetector::Detect(const Image& image,
                                              const std::vector<RegionOfInterest>& rois) {
  const int w = image.width, h = image.height;
  const size_t n = static_cast<size_t>(w) * h;
  if (visited_.size() != n) visited_.assign(n, 0);
  blobs_.clear();
  const uint8_t* px = image.pixels.data();
  const uint8_t seed = static_cast<uint8_t>(options_.seed_threshold);
  auto consider = [&](int idx) {
    if (visited_[idx]) return;
    if (!rois.empty()) {
      const Eigen::Vector2d p(idx % w, idx / w);
      bool inside = false;
      for (const RegionOfInterest& r : rois)
        inside = inside || (p - r.centre).squaredNorm() <= r.radius_px * r.radius_px;
      if (!inside) return;
    }
    Grow(image, idx);
  };
  auto scan = [&](int row, int x_begin, int x_end) {
    const uint8_t* line = px + static_cast<size_t>(row) * w;
    int x = x_begin;
#if defined(__SSE2__)
    const __m128i threshold = _mm_set1_epi8(static_cast<char>(seed));
    for (; x + 16 <= x_end; x += 16) {
      const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(line + x));
      unsigned mask =
          static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(_mm_max_epu8(v, threshold), v)));
      while (mask != 0) {
        const int bit = __builtin_ctz(mask);
        consider(row * w + x + bit);
        mask &= mask - 1;
      }
    }
#endif
    for (; x < x_end; ++x) {
      if (line[x] >= seed) consider(row * w + x);
    }
  };
  if (rois.empty()) {
    for (int y = 0; y < h; ++y) scan(y, 0, w);
  } else {
    // Scan only the rows and columns each region covers (regions may overlap: visited pixels
    // are skipped).
    for (const RegionOfInterest& r : rois) {
      const int y0 = std::max(0, static_cast<int>(std::floor(r.centre.y() - r.radius_px)));
      const int y1 = std::min(h - 1, static_cast<int>(std::ceil(r.centre.y() + r.radius_px)));
      const int x0 = std::max(0, static_cast<int>(std::floor(r.centre.x() - r.radius_px)));
      const int x1 = std::min(w - 1, static_cast<int>(std::ceil(r.centre.x() + r.radius_px)));
      for (int y = y0; y <= y1; ++y) scan(y, x0, x1 + 1);
    }
  }
  for (int idx : touched_) visited_[idx] = 0;
  touched_.clear();
  return blobs_;
}

std::vector<Blob> DetectBlobs(const Image& image, const DetectorOptions& options) {
  BlobDetector detector(options);
  return detector.Detect(image);
}

}  // namespace mocap::capture
