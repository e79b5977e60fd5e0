#include "capture/blob_detector.h"

namespace mocap::capture {

std::vector<Blob> DetectBlobs(const Image& image, const DetectorOptions& o) {
  const int w = image.width, h = image.height;
  std::vector<uint8_t> taken(static_cast<size_t>(w) * h, 0);
  std::vector<int> stack;
  std::vector<Blob> blobs;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t start = static_cast<size_t>(v) * w + u;
      if (taken[start] || image.pixels[start] < o.seed_threshold) continue;
      double sw = 0, su = 0, sv = 0;
      int area = 0, peak = 0;
      stack.assign(1, static_cast<int>(start));
      taken[start] = 1;
      while (!stack.empty()) {
        const int idx = stack.back();
        stack.pop_back();
        const int x = idx % w, y = idx / w;
        const int value = image.pixels[idx];
        const double weight = value - o.black_level;
        sw += weight;
        su += weight * x;
        sv += weight * y;
        ++area;
        peak = std::max(peak, value);
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const int nx = x + dx, ny = y + dy;
            if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
            const size_t n = static_cast<size_t>(ny) * w + nx;
            if (taken[n] || image.pixels[n] < o.grow_threshold) continue;
            taken[n] = 1;
            stack.push_back(static_cast<int>(n));
          }
        }
      }
      if (area < o.min_area_px || area > o.max_area_px || sw <= 0) continue;
      blobs.push_back({{su / sw, sv / sw}, area, sw, peak});
    }
  }
  return blobs;
}

}  // namespace mocap::capture
