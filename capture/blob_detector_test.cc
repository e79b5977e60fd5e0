#include "capture/blob_detector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "core/error.h"
#include "core/random_draws.h"

namespace mocap::capture {
namespace {

// A disc of `radius` px at (cx, cy), integrated over each pixel (16 x 16 sub-samples), at
// `level` DN above a black level of 6, optionally with Gaussian noise.
void DrawDisc(Image* img, double cx, double cy, double radius, double level) {
  for (int v = static_cast<int>(cy - radius - 2); v <= cy + radius + 2; ++v) {
    for (int u = static_cast<int>(cx - radius - 2); u <= cx + radius + 2; ++u) {
      if (u < 0 || v < 0 || u >= img->width || v >= img->height) continue;
      int inside = 0;
      for (int a = 0; a < 16; ++a) {
        for (int b = 0; b < 16; ++b) {
          const double x = u - 0.5 + (a + 0.5) / 16, y = v - 0.5 + (b + 0.5) / 16;
          inside += (x - cx) * (x - cx) + (y - cy) * (y - cy) <= radius * radius;
        }
      }
      const int value = img->at(u, v) + static_cast<int>(std::lround(level * inside / 256.0));
      img->at(u, v) = static_cast<uint8_t>(std::min(255, value));
    }
  }
}

Image Blank(int w = 128, int h = 96) {
  Image img(w, h);
  std::fill(img.pixels.begin(), img.pixels.end(), 6);
  return img;
}

TEST(BlobDetector, SubPixelCentroidsOfDiscs) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> pos(20, 100), frac(0, 1);
  double worst = 0;
  for (int i = 0; i < 200; ++i) {
    Image img = Blank();
    const double cx = pos(rng), cy = 20 + frac(rng) * 50;
    DrawDisc(&img, cx, cy, 2.0 + frac(rng), 200);
    const std::vector<Blob> blobs = DetectBlobs(img);
    ASSERT_EQ(blobs.size(), 1u);
    worst = std::max(worst, (blobs[0].centroid - Eigen::Vector2d(cx, cy)).norm());
    EXPECT_FALSE(blobs[0].merged);
    EXPECT_GT(blobs[0].roundness, 0.9);
  }
  EXPECT_LT(worst, 0.05);  // area sampling without a PSF: the detector adds no error of its own
}

TEST(BlobDetector, FlagsMergedAndRejectsGlintsAndStreaks) {
  Image img = Blank();
  DrawDisc(&img, 30.3, 30.1, 2.2, 200);
  DrawDisc(&img, 34.6, 30.4, 2.2, 200);               // touching the first: one merged blob
  img.at(80, 20) = 250;                               // a one-pixel glint
  for (int u = 60; u < 75; ++u) img.at(u, 70) = 120;  // a thin streak
  DrawDisc(&img, 100.5, 60.5, 2.5, 200);              // a clean marker
  const std::vector<Blob> blobs = DetectBlobs(img);
  ASSERT_EQ(blobs.size(), 2u);
  EXPECT_TRUE(blobs[0].merged);
  EXPECT_NEAR(blobs[0].centroid.x(), 32.45, 0.1);
  EXPECT_GT(blobs[0].split.norm(), 1.5);  // half of 4.3 px, less the pixels' own spread
  EXPECT_FALSE(blobs[1].merged);
  EXPECT_NEAR(blobs[1].centroid.x(), 100.5, 0.05);
}

// Two equal discs touching, at any angle: the merged blob's halves (centroid +- split) are
// their centres.
TEST(BlobDetector, AMergedBlobSplitsIntoItsTwoDiscs) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> frac(0, 1);
  double worst = 0;
  int merged = 0;
  for (int i = 0; i < 200; ++i) {
    Image img = Blank();
    const double radius = 2.2 + 0.4 * frac(rng), angle = 2 * M_PI * frac(rng);
    const double apart = 2 * radius + 0.3 + 0.7 * frac(rng);  // touching, not overlapping
    const Eigen::Vector2d a = Eigen::Vector2d(50, 40) + 10 * Draw2(frac, rng);
    const Eigen::Vector2d b = a + apart * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    DrawDisc(&img, a.x(), a.y(), radius, 200);
    DrawDisc(&img, b.x(), b.y(), radius, 200);
    const std::vector<Blob> blobs = DetectBlobs(img);
    ASSERT_EQ(blobs.size(), 1u);
    if (!blobs[0].merged) continue;
    ++merged;
    const Eigen::Vector2d plus = blobs[0].centroid + blobs[0].split,
                          minus = blobs[0].centroid - blobs[0].split;
    worst = std::max(worst, std::min(std::max((plus - a).norm(), (minus - b).norm()),
                                     std::max((plus - b).norm(), (minus - a).norm())));
  }
  std::printf("merged %d of 200; worst half off its disc's centre %.3f px\n", merged, worst);
  EXPECT_GE(merged, 190);
  EXPECT_LT(worst, 0.1);
}

TEST(BlobDetector, RegionsOfInterestLimitTheSearch) {
  Image img = Blank();
  DrawDisc(&img, 20.5, 20.5, 2.5, 200);
  DrawDisc(&img, 90.5, 60.5, 2.5, 200);
  BlobDetector detector;
  EXPECT_EQ(detector.Detect(img).size(), 2u);
  const auto& in_roi = detector.Detect(img, {{{88, 62}, 6}});
  ASSERT_EQ(in_roi.size(), 1u);
  EXPECT_NEAR(in_roi[0].centroid.x(), 90.5, 0.05);
  // The same detector again over the whole frame: nothing left marked from the last call.
  EXPECT_EQ(detector.Detect(img).size(), 2u);
}

TEST(BlobDetector, SaturationIsFlaggedAndEdgesAreSafe) {
  Image img = Blank(64, 48);
  DrawDisc(&img, 0.2, 0.3, 2.5, 400);    // clipped by the image corner, saturated
  DrawDisc(&img, 63.0, 47.0, 2.5, 200);  // the opposite corner
  const std::vector<Blob> blobs = DetectBlobs(img);
  ASSERT_EQ(blobs.size(), 2u);
  EXPECT_TRUE(blobs[0].saturated);
  EXPECT_FALSE(blobs[1].saturated);
}

TEST(BlobDetector, BadOptionsAreInputErrors) {
  DetectorOptions o;
  o.grow_threshold = 60;  // above the seed threshold
  EXPECT_THROW(BlobDetector{o}, InputError);
  o = {};
  o.min_area_px = 0;
  EXPECT_THROW(BlobDetector{o}, InputError);
}

}  // namespace
}  // namespace mocap::capture
