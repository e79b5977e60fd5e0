#pragma once
// Frames whose images say which camera and frame they are (pixel 0: the camera, pixels 1-2: the
// frame id's low and high bytes, over a pattern of both), so that a copy received over the
// network can be checked whole against the one sent, and named when it is not.

#include <cstdint>
#include <string>

#include "capture/frame_set.h"

namespace mocap::capture {

inline Frame LabelledFrame(int camera, int64_t id, double fps, int width, int height) {
  Frame f;
  f.camera = camera;
  f.frame_id = id;
  f.timestamp_s = id / fps;
  f.image = Image(width, height);
  for (size_t i = 0; i < f.image.pixels.size(); ++i)
    f.image.pixels[i] = static_cast<uint8_t>(i * 7 + camera * 31 + id * 3);
  f.image.pixels[0] = static_cast<uint8_t>(camera);
  f.image.pixels[1] = static_cast<uint8_t>(id & 0xff);
  f.image.pixels[2] = static_cast<uint8_t>(id >> 8);
  return f;
}

// "camera C's frame N", as a labelled image says.
inline std::string LabelOf(const Image& image) {
  return "camera " + std::to_string(image.pixels[0]) + "'s frame " +
         std::to_string(image.pixels[1] | image.pixels[2] << 8);
}

}  // namespace mocap::capture
