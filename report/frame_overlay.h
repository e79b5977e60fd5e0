#pragma once
// One camera frame with what the system made of it: the detections, and the reconstructed
// markers projected back into the camera (labelled, measured or filled), written as a PNG.
//
// Image points are in the frame's pixels, (0, 0) the centre of the top-left pixel (the
// detector's and the camera models' convention). The frame is upscaled (nearest neighbour) so
// that single pixels stay visible; points outside the frame or not finite are skipped and
// counted in the note under the title.

#include <optional>
#include <string>
#include <vector>

#include "core/image.h"
#include "report/charts.h"

namespace mocap::report {

// How a reconstructed marker came about (as the tracker reports it).
enum class MarkerState {
  kMeasured,  // triangulated from two or more cameras
  kFilled,    // filled in a gap from its neighbours
};

struct ImagePoint2 {
  double u = 0;
  double v = 0;
};

// A reconstructed marker projected into this camera.
struct ProjectedMarker {
  std::string label;  // drawn beside the circle
  ImagePoint2 pixel;
  MarkerState state = MarkerState::kMeasured;
  // The detection it was assigned to in this camera, if any: a line joins the two, so its
  // length is the reprojection error.
  std::optional<ImagePoint2> detection;
};

inline constexpr Rgb kDetectionColour{60, 255, 60};  // crosses
inline constexpr Rgb kMeasuredColour{0, 200, 255};   // circles of measured markers
inline constexpr Rgb kFilledColour{255, 120, 220};   // circles of filled markers
inline constexpr Rgb kLinkColour{255, 230, 70};      // detection to reprojection

struct FrameOverlay {
  std::string title;                     // "camera 2, frame 1200 (4.580 s)"
  int scale = 2;                         // upscale factor, 1..8
  double gain = 1.0;                     // brightens a dim frame (pixel * gain, saturated)
  std::vector<ImagePoint2> detections;   // blobs found in this frame
  std::vector<ProjectedMarker> markers;  // reconstructed markers, reprojected
};

struct FrameOverlayLayout {
  int width = 0;  // the whole image
  int height = 0;
  PixelRect frame;  // where the upscaled frame lies
  int scale = 1;
  int skipped_points = 0;  // detections and markers outside the frame or not finite
  // The centre of the output pixel block showing frame pixel (u, v).
  double PixelX(double u) const;
  double PixelY(double v) const;
};

FrameOverlayLayout WriteFrameOverlay(const std::string& path, const Image& mono8,
                                     const FrameOverlay& overlay);

}  // namespace mocap::report
