#pragma once
// The report tests' helpers: where pictures go, reading them back with OpenCV's decoder (not the
// code that drew them), pixels and colours, and a synthetic camera frame.

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "report/charts.h"
#include "report/frame_overlay.h"

namespace mocap::report {

// Pictures go to the test's temp folder, or where MOCAP_REPORT_EXAMPLES points (to look at them).
std::string OutPath(const std::string& name);
cv::Mat ReadBack(const std::string& path);
Rgb At(const cv::Mat& image, double x, double y);
int Distance(Rgb a, Rgb b);
// Whether a pixel within `radius` of (x, y) has the colour (to within antialiasing).
bool ColourNear(const cv::Mat& image, double x, double y, Rgb colour, int radius = 1,
                int tolerance = 40);
void ExpectWhiteMargins(const cv::Mat& image);
// n times, dt apart, from 0.
std::vector<double> Times(int n, double dt);
// A dark frame with bright round blobs (2 sigma^2 = spread px^2) and, optionally, a faint body.
Image Blobs(int w, int h, const std::vector<ImagePoint2>& centres, double spread = 3.0,
            bool body = false);

}  // namespace mocap::report
