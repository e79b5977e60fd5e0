#include "report/frame_overlay.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "report/test_pictures.h"

namespace mocap::report {
namespace {

TEST(FrameOverlay, DrawsDetectionsAndMarkersWhereTheyAre) {
  const std::vector<ImagePoint2> blobs = {{20.3, 10.7}, {50, 30}};
  const Image frame = Blobs(64, 48, blobs);
  FrameOverlay overlay;
  overlay.title = "camera 0";
  overlay.scale = 4;
  overlay.detections = {blobs[0], blobs[1], {80, 10}};  // the last is outside the frame
  overlay.markers = {{"LASI", {20.8, 10.2}, MarkerState::kMeasured, blobs[0]},
                     {"RASI", {50, 30}, MarkerState::kFilled, std::nullopt},
                     {"GONE", {-3, 4}, MarkerState::kFilled, std::nullopt}};
  const std::string path = OutPath("overlay_basic.png");
  const FrameOverlayLayout layout = WriteFrameOverlay(path, frame, overlay);
  const cv::Mat image = ReadBack(path);
  EXPECT_EQ(image.cols, layout.width);
  EXPECT_EQ(image.rows, layout.height);
  EXPECT_EQ(layout.frame.width, 64 * 4);
  EXPECT_EQ(layout.skipped_points, 2);
  ExpectWhiteMargins(image);
  for (const auto& d : blobs) {
    EXPECT_EQ(At(image, layout.PixelX(d.u), layout.PixelY(d.v)), kDetectionColour);
  }
  // Each marker's circle passes through the points at its radius (3 + 2.5 x scale).
  const double r = 3 + 2.5 * 4;
  EXPECT_TRUE(ColourNear(image, layout.PixelX(20.8), layout.PixelY(10.2) + r, kMeasuredColour));
  EXPECT_TRUE(ColourNear(image, layout.PixelX(50) - r, layout.PixelY(30), kFilledColour));
  // The frame itself: a dark pixel stays dark grey, a blob's centre bright.
  const Rgb background = At(image, layout.PixelX(2), layout.PixelY(45));
  EXPECT_EQ(background.r, background.g);
  EXPECT_LT(background.r, 40);
}

TEST(FrameOverlay, BadInputNamesWhatIsWrong) {
  Image broken(10, 10);
  broken.pixels.resize(50);
  try {
    WriteFrameOverlay(OutPath("bad.png"), broken, {});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("10 x 10 but holds 50 pixels"), std::string::npos)
        << e.what();
  }
  FrameOverlay overlay;
  overlay.scale = 0;
  EXPECT_THROW(WriteFrameOverlay(OutPath("bad.png"), Image(4, 4), overlay), InputError);
  EXPECT_NO_THROW(WriteFrameOverlay(OutPath("overlay_empty.png"), Image(), {}));
  EXPECT_THROW(WriteFrameOverlay(testing::TempDir() + "/no/such/dir/x.png", Image(4, 4), {}),
               RuntimeFailure);
}

}  // namespace
}  // namespace mocap::report
