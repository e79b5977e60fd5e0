#include "capture/background.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace mocap::capture {
namespace {

constexpr int kTilePx = 32;
constexpr int kBrightRank = 20;  // the marker peak: this many pixels are at least as bright
constexpr double kGrowSigmas = 4, kSeedSigmas = 6;
// The default thresholds' offsets over the default black level (DetectorOptions: 40, 14, 6).
constexpr double kDefaultSeedOverBlack = 34, kDefaultGrowOverBlack = 8;
constexpr double kSeedShareOfMarker = 0.4;

// The value below which `share` of a histogram's counts lie.
int Quantile(const std::array<int64_t, 256>& histogram, int64_t total, double share) {
  const int64_t target = static_cast<int64_t>(share * static_cast<double>(total));
  int64_t below = 0;
  for (int v = 0; v < 256; ++v) {
    below += histogram[v];
    if (below > target) return v;
  }
  return 255;
}

// Sigma of the pixel noise from horizontal neighbours' differences: their variance is twice the
// noise's where the scene is smooth; the markers' and bodies' edges are clipped away, three
// rounds of 4 sigma.
double NoiseFromDifferences(const Image& image) {
  std::array<int64_t, 511> diffs{};
  for (int y = 0; y < image.height; ++y) {
    const uint8_t* row = image.pixels.data() + static_cast<size_t>(y) * image.width;
    for (int x = 0; x + 1 < image.width; ++x) ++diffs[row[x + 1] - row[x] + 255];
  }
  double limit = 255;
  double sigma_d = 0;
  for (int round = 0; round < 3; ++round) {
    double sum = 0;
    int64_t n = 0;
    for (int d = -255; d <= 255; ++d) {
      if (std::abs(d) > limit) continue;
      sum += static_cast<double>(diffs[d + 255]) * d * d;
      n += diffs[d + 255];
    }
    sigma_d = n > 0 ? std::sqrt(sum / static_cast<double>(n)) : 0;
    limit = std::max(2.0, 4 * sigma_d);
  }
  return sigma_d / std::sqrt(2.0);
}

// The brightest tile's median: what the glow of skin and clothes reaches over an area.
int BrightestTileMedian(const Image& image) {
  int best = 0;
  for (int ty = 0; ty + kTilePx <= image.height; ty += kTilePx) {
    for (int tx = 0; tx + kTilePx <= image.width; tx += kTilePx) {
      std::array<int64_t, 256> h{};
      for (int y = ty; y < ty + kTilePx; ++y) {
        const uint8_t* row = image.pixels.data() + static_cast<size_t>(y) * image.width + tx;
        for (int x = 0; x < kTilePx; ++x) ++h[row[x]];
      }
      best = std::max(best, Quantile(h, kTilePx * kTilePx, 0.5));
    }
  }
  return best;
}

}  // namespace

BackgroundEstimate EstimateBackground(const Image& image) {
  BackgroundEstimate b;
  if (image.pixels.empty()) return b;
  std::array<int64_t, 256> histogram{};
  for (uint8_t v : image.pixels) ++histogram[v];
  const int64_t total = static_cast<int64_t>(image.pixels.size());
  b.black_dn = Quantile(histogram, total, 0.5);
  b.noise_dn = NoiseFromDifferences(image);
  b.background_dn = std::max(b.black_dn, static_cast<double>(BrightestTileMedian(image)));
  int64_t brighter = 0;
  for (int v = 255; v >= 0; --v) {
    brighter += histogram[v];
    if (brighter >= kBrightRank || v == 0) {
      b.marker_peak_dn = v;
      break;
    }
  }
  return b;
}

BackgroundEstimate SensorBackground(double black_dn, double read_noise_dn, double marker_level_dn) {
  BackgroundEstimate b;
  b.black_dn = black_dn;
  b.noise_dn = std::sqrt(read_noise_dn * read_noise_dn + 1.0 / 12.0);  // quantization
  b.background_dn = black_dn;
  b.marker_peak_dn = std::min(255.0, black_dn + marker_level_dn);
  return b;
}

DetectorOptions ThresholdsFor(const BackgroundEstimate& b, const DetectorOptions& base) {
  DetectorOptions o = base;
  const double marker_height = std::max(0.0, b.marker_peak_dn - b.black_dn);
  const double seed_over_black =
      std::min(kDefaultSeedOverBlack, kSeedShareOfMarker * marker_height);
  const double seed =
      std::max(b.background_dn + kSeedSigmas * b.noise_dn, b.black_dn + seed_over_black);
  const double grow =
      std::max(b.background_dn + kGrowSigmas * b.noise_dn, b.black_dn + kDefaultGrowOverBlack);
  o.grow_threshold = std::clamp(static_cast<int>(std::ceil(grow)), 1, 254);
  o.seed_threshold = std::clamp(static_cast<int>(std::ceil(seed)), o.grow_threshold, 255);
  o.min_peak = o.seed_threshold;
  // A pixel at the grow threshold joins or leaves a blob with the noise; weighed by its height over
  // black it would shake the centroid by that much, so the weights start at most the default's
  // 8 DN below the grow threshold (at the default sensor that is black itself).
  o.black_level =
      std::clamp(o.grow_threshold - kDefaultGrowOverBlack, b.black_dn, o.grow_threshold - 1.0);
  return o;
}

}  // namespace mocap::capture
