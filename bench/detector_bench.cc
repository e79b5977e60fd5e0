// Marker detection per 512 x 512 frame, one core, on rendered twin frames at the default noise:
// our BlobDetector beside what a user would assemble from OpenCV (SimpleBlobDetector; threshold
// + findContours + moments), on the same frames. Counters: centroid RMSE against the true
// projections of unoccluded, unmerged markers, and recall.

#include <benchmark/benchmark.h>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/blob_detector.h"
#include "capture/sim_source_test_support.h"

namespace mocap {
namespace {

struct Frames {
  std::vector<Image> images;
  std::vector<std::vector<Eigen::Vector2d>> truths;  // per image: unoccluded, unmerged markers
};

const Frames& GetFrames() {
  static const Frames frames = [] {
    Frames f;
    capture::SimFixture fixture({{"walk", 2.0, 1.0, 4}}, /*noise=*/true, 1.1);
    for (int s = 0; s < 20; ++s) {
      std::optional<capture::FrameSet> set = fixture.source->Next();
      for (capture::Frame& frame : set->frames) {
        std::vector<Eigen::Vector2d> truth;
        for (const sim::MarkerView& v : fixture.source->truth().views[frame.camera]) {
          const bool inside =
              v.pixel.x() > 4 && v.pixel.y() > 4 && v.pixel.x() < 507 && v.pixel.y() < 507;
          if (v.in_view && v.visible_fraction == 1.0f && !v.merged && inside)
            truth.push_back(v.pixel);
        }
        f.images.push_back(std::move(frame.image));
        f.truths.push_back(std::move(truth));
      }
    }
    return f;
  }();
  return frames;
}

// Scores centroids against the truth: nearest within 1 px.
void Score(benchmark::State& state, const std::vector<std::vector<Eigen::Vector2d>>& found) {
  const Frames& f = GetFrames();
  double sum_sq = 0;
  int truths = 0, matched = 0;
  for (size_t i = 0; i < f.truths.size(); ++i) {
    for (const Eigen::Vector2d& t : f.truths[i]) {
      ++truths;
      double best = 1.0;
      for (const Eigen::Vector2d& c : found[i]) best = std::min(best, (c - t).norm());
      if (best < 1.0) {
        ++matched;
        sum_sq += best * best;
      }
    }
  }
  state.counters["rmse_px"] = std::sqrt(sum_sq / std::max(matched, 1));
  state.counters["recall"] = static_cast<double>(matched) / std::max(truths, 1);
}

void BM_MocapBlobDetector(benchmark::State& state) {
  const Frames& f = GetFrames();
  capture::BlobDetector detector;
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(detector.Detect(f.images[i++ % f.images.size()]).size());
  }
  std::vector<std::vector<Eigen::Vector2d>> found;
  for (const Image& img : f.images) {
    found.emplace_back();
    for (const capture::Blob& b : detector.Detect(img)) found.back().push_back(b.centroid);
  }
  Score(state, found);
}
BENCHMARK(BM_MocapBlobDetector)->Unit(benchmark::kMicrosecond);

cv::Mat AsMat(const Image& img) {
  return cv::Mat(img.height, img.width, CV_8UC1, const_cast<uint8_t*>(img.pixels.data()));
}

// threshold + findContours + moments of the contour (what most tutorials do).
std::vector<Eigen::Vector2d> ContourCentroids(const Image& img, cv::Mat* binary) {
  cv::threshold(AsMat(img), *binary, 13, 255, cv::THRESH_BINARY);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(*binary, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  std::vector<Eigen::Vector2d> out;
  for (const auto& c : contours) {
    const cv::Moments m = cv::moments(c);
    if (m.m00 >= 2) out.emplace_back(m.m10 / m.m00, m.m01 / m.m00);
  }
  return out;
}

void BM_OpenCvFindContoursMoments(benchmark::State& state) {
  cv::setNumThreads(1);
  const Frames& f = GetFrames();
  cv::Mat binary;
  size_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(ContourCentroids(f.images[i++ % f.images.size()], &binary));
  std::vector<std::vector<Eigen::Vector2d>> found;
  for (const Image& img : f.images) found.push_back(ContourCentroids(img, &binary));
  Score(state, found);
}
BENCHMARK(BM_OpenCvFindContoursMoments)->Unit(benchmark::kMicrosecond);

void BM_OpenCvSimpleBlobDetector(benchmark::State& state) {
  cv::setNumThreads(1);
  const Frames& f = GetFrames();
  cv::SimpleBlobDetector::Params p;
  p.filterByColor = true;
  p.blobColor = 255;
  p.minThreshold = 14;
  p.maxThreshold = 200;
  p.thresholdStep = 20;
  p.minArea = 3;
  p.filterByInertia = false;
  p.filterByConvexity = false;
  p.filterByCircularity = false;
  p.minDistBetweenBlobs = 2;
  const cv::Ptr<cv::SimpleBlobDetector> detector = cv::SimpleBlobDetector::create(p);
  std::vector<cv::KeyPoint> keypoints;
  size_t i = 0;
  for (auto _ : state) {
    detector->detect(AsMat(f.images[i++ % f.images.size()]), keypoints);
    benchmark::DoNotOptimize(keypoints.size());
  }
  std::vector<std::vector<Eigen::Vector2d>> found;
  for (const Image& img : f.images) {
    detector->detect(AsMat(img), keypoints);
    found.emplace_back();
    for (const cv::KeyPoint& k : keypoints) found.back().emplace_back(k.pt.x, k.pt.y);
  }
  Score(state, found);
}
BENCHMARK(BM_OpenCvSimpleBlobDetector)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace mocap

BENCHMARK_MAIN();
