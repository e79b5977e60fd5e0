#pragma once
// An 8-bit single-channel image (GenICam Mono8), row-major, top row first.

#include <cstdint>
#include <vector>

namespace mocap {

// Mono8 pixels; pixel (u, v) is at pixels[v * width + u].
struct Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;  // (height x width)

  Image() = default;
  Image(int w, int h) : width(w), height(h), pixels(static_cast<size_t>(w) * h, 0) {}
  uint8_t at(int u, int v) const { return pixels[static_cast<size_t>(v) * width + u]; }
  uint8_t& at(int u, int v) { return pixels[static_cast<size_t>(v) * width + u]; }
  bool operator==(const Image&) const = default;
};

}  // namespace mocap
