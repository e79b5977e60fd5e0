#include "report/studio_map.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "report/charts.h"
#include "report/test_pictures.h"

namespace mocap::report {
namespace {

StudioMap Room(double value) {
  StudioMap m;
  m.title = "a room";
  m.scale_label = "cameras";
  m.floor = {{-3, -2.5}, {3, -2.5}, {3, 2.5}, {-3, 2.5}};
  m.room_height_m = 3;
  m.volume_min = Eigen::Vector3d(-1.5, -1.5, 0);
  m.volume_max = Eigen::Vector3d(1.5, 1.5, 2);
  m.higher_is_better = true;
  m.lo = 0;
  m.hi = 8;
  for (double x = -1.5; x <= 1.5; x += 0.25) {
    for (double y = -1.5; y <= 1.5; y += 0.25) {
      for (double z = 0; z <= 2; z += 0.25) m.values.push_back({Eigen::Vector3d(x, y, z), value});
    }
  }
  return m;
}

// How many pixels hold the colour (within antialiasing).
int Count(const cv::Mat& image, Rgb colour) {
  int n = 0;
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) n += Distance(At(image, x, y), colour) < 12;
  }
  return n;
}

constexpr Rgb kCameraRed{214, 39, 40};

TEST(StudioMap, CellsTakeTheColourOfTheirValueAndCamerasAreDrawn) {
  StudioMap good = Room(8);
  good.cameras = {{"cam0", Eigen::Vector3d(2.9, 2.4, 2.8), Eigen::Vector3d(0, 0, 1)}};
  const std::string path = OutPath("studio_map_good.png");
  WriteStudioMap(path, good);
  const cv::Mat image = ReadBack(path);
  ExpectWhiteMargins(image);
  // The top of the colour map (many views: good is bright) fills the volume's cells.
  const Rgb top{253, 231, 37};  // viridis' last entry
  const int bright = Count(image, top);
  EXPECT_GT(bright, 20000);
  EXPECT_GT(Count(image, kCameraRed), 50);
  // No value anywhere: grey cells, no bright one.
  const std::string empty_path = OutPath("studio_map_none.png");
  WriteStudioMap(empty_path, Room(std::nan("")));
  const cv::Mat empty = ReadBack(empty_path);
  EXPECT_LT(Count(empty, top), bright / 100);  // only the colour bar's top
  EXPECT_GT(Count(empty, kMissingColour), 20000);
}

TEST(StudioMap, TheWorstOfACellsSamplesIsShown) {
  // One sample of a column with no views: the floor plan's cell shows 0 (the map's darkest).
  StudioMap m = Room(8);
  m.values.push_back({Eigen::Vector3d(0, 0, 1), 0.0});
  const std::string path = OutPath("studio_map_worst.png");
  WriteStudioMap(path, m);
  const Rgb bottom{68, 1, 84};  // viridis' first entry
  EXPECT_GT(Count(ReadBack(path), bottom), 100);
}

TEST(StudioMap, InconsistentInputIsRefused) {
  StudioMap m = Room(1);
  m.hi = m.lo;
  EXPECT_THROW(WriteStudioMap(OutPath("bad.png"), m), InputError);
  m = Room(1);
  m.floor.resize(2);
  EXPECT_THROW(WriteStudioMap(OutPath("bad.png"), m), InputError);
}

}  // namespace
}  // namespace mocap::report
