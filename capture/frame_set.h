#pragma once
// What every camera backend produces and every later stage consumes: per camera a frame id,
// a timestamp and a Mono8 image, grouped into the frame set of one instant.

#include <cstdint>
#include <optional>
#include <vector>

#include "core/image.h"

namespace mocap::capture {

// One camera's image of one instant.
struct Frame {
  int camera = 0;          // index into the rig
  int64_t frame_id = 0;    // the rig's clock
  double timestamp_s = 0;  // mid-exposure, seconds on the rig's clock
  Image image;             // Mono8
  double arrival_s = 0;    // when it reached this machine (steady clock, s; 0: not known):
                           // where the live latency is measured from
};

// All cameras' frames of one instant (a camera may be missing from a set).
struct FrameSet {
  int64_t frame_id = 0;
  double timestamp_s = 0;
  std::vector<Frame> frames;
};

// A source of frame sets: the twin, a recording, or real cameras.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // The next frame set, or nullopt at the end of the stream.
  virtual std::optional<FrameSet> Next() = 0;
  // Number of cameras of the rig this source films with.
  virtual int num_cameras() const = 0;
};

}  // namespace mocap::capture
