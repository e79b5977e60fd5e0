#include "report/test_pictures.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

namespace mocap::report {

std::string OutPath(const std::string& name) {
  const char* dir = std::getenv("MOCAP_REPORT_EXAMPLES");
  std::string folder = dir != nullptr && *dir != '\0' ? dir : testing::TempDir();
  std::filesystem::create_directories(folder);
  return folder + "/" + name;
}

// Reads a chart back with OpenCV's PNG decoder (not the code that drew it).
cv::Mat ReadBack(const std::string& path) {
  cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  EXPECT_FALSE(image.empty()) << path;
  return image;
}

Rgb At(const cv::Mat& image, double x, double y) {
  const cv::Vec3b p = image.at<cv::Vec3b>(cvRound(y), cvRound(x));
  return {p[2], p[1], p[0]};
}

int Distance(Rgb a, Rgb b) {
  return std::abs(a.r - b.r) + std::abs(a.g - b.g) + std::abs(a.b - b.b);
}

bool ColourNear(const cv::Mat& image, double x, double y, Rgb colour, int radius, int tolerance) {
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      const int px = cvRound(x) + dx, py = cvRound(y) + dy;
      if (px < 0 || py < 0 || px >= image.cols || py >= image.rows) continue;
      if (Distance(At(image, px, py), colour) <= tolerance) return true;
    }
  }
  return false;
}

void ExpectWhiteMargins(const cv::Mat& image) {
  EXPECT_EQ(At(image, 0, 0), kWhite);
  EXPECT_EQ(At(image, image.cols - 1, 0), kWhite);
  EXPECT_EQ(At(image, 0, image.rows - 1), kWhite);
  EXPECT_EQ(At(image, image.cols - 1, image.rows - 1), kWhite);
}

std::vector<double> Times(int n, double dt) {
  std::vector<double> t(n);
  for (int i = 0; i < n; ++i) t[i] = i * dt;
  return t;
}

Image Blobs(int w, int h, const std::vector<ImagePoint2>& centres, double spread, bool body) {
  Image image(w, h);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      double value = 12;
      if (body) {
        const double du = (u - w / 2.0) / 70, dv = (v - h / 2.0) / 190;
        if (du * du + dv * dv < 1) value += 18;
      }
      for (const auto& c : centres) {
        value += 230 * std::exp(-((u - c.u) * (u - c.u) + (v - c.v) * (v - c.v)) / spread);
      }
      image.at(u, v) = static_cast<uint8_t>(std::min(255.0, value));
    }
  }
  return image;
}

}  // namespace mocap::report
