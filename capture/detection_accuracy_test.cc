// Detection on rendered twin frames at the default noise, scored against the true projections
// of unoccluded, unmerged markers (the detection issue's acceptance test).

#include <gtest/gtest.h>

#include "capture/blob_detector.h"
#include "capture/sim_source_test_support.h"

namespace mocap::capture {
namespace {

TEST(Detection, RenderedFramesAtDefaultNoise) {
  SimFixture f({{"walk", 1.5, 1.0, 11}, {"arm_circles", 1.5, 1.3, 11}}, /*noise=*/true, 1.1);
  BlobDetector detector;
  int truths = 0, found = 0;
  Eigen::Vector2d bias = Eigen::Vector2d::Zero();
  double sum_sq = 0;
  for (int frames = 0; frames < 240; ++frames) {
    const std::optional<FrameSet> set = f.source->Next();
    ASSERT_TRUE(set.has_value());
    for (const Frame& frame : set->frames) {
      const std::vector<Blob>& blobs = detector.Detect(frame.image);
      for (const sim::MarkerView& v : f.source->truth().views[frame.camera]) {
        const bool inside =
            v.pixel.x() > 4 && v.pixel.y() > 4 && v.pixel.x() < 507 && v.pixel.y() < 507;
        if (!v.in_view || v.visible_fraction < 1.0f || v.merged || !inside) continue;
        ++truths;
        const Blob* best = nullptr;
        for (const Blob& b : blobs) {
          if ((b.centroid - v.pixel).norm() < 1.0 &&
              (!best || (b.centroid - v.pixel).norm() < (best->centroid - v.pixel).norm())) {
            best = &b;
          }
        }
        if (best == nullptr || best->merged) continue;
        ++found;
        const Eigen::Vector2d e = best->centroid - v.pixel;
        bias += e;
        sum_sq += e.squaredNorm();
      }
    }
  }
  const double rmse = std::sqrt(sum_sq / found);
  bias /= found;
  const double recall = static_cast<double>(found) / truths;
  std::printf("markers %d, recall %.5f, centroid RMSE %.4f px, bias (%.4f, %.4f) px\n", truths,
              recall, rmse, bias.x(), bias.y());
  EXPECT_GT(truths, 15000);
  EXPECT_LE(rmse, 0.05);
  EXPECT_LE(bias.norm(), 0.02);
  EXPECT_GE(recall, 0.999);
}

}  // namespace
}  // namespace mocap::capture
