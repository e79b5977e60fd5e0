#include "capture/sim_source.h"

#include <gtest/gtest.h>

#include <map>

#include "capture/blob_detector.h"
#include "sim/studio.h"
#include "sim/test_support.h"
#include "capture/sim_source_test_support.h"

namespace mocap::capture {
namespace {


// Same scenario and seed: byte-identical frames (threading does not leak into the images);
// another seed: other noise.
TEST(SimSource, SameSeedGivesByteIdenticalFrames) {
  std::vector<std::vector<Image>> runs;
  for (int run = 0; run < 2; ++run) {
    SimFixture f({{"jumping_jacks", 1.0, 1.0, 2}}, /*noise=*/true, 1.1);
    runs.emplace_back();
    for (int i = 0; i < 12; ++i) {
      std::optional<FrameSet> set = f.source->Next();
      ASSERT_TRUE(set.has_value());
      for (Frame& fr : set->frames) runs.back().push_back(std::move(fr.image));
    }
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  for (size_t i = 0; i < runs[0].size(); ++i) EXPECT_TRUE(runs[0][i] == runs[1][i]) << i;
  EXPECT_NE(sim::FrameNoiseSeed(1, 5, 0), sim::FrameNoiseSeed(2, 5, 0));
  EXPECT_NE(sim::FrameNoiseSeed(1, 5, 0), sim::FrameNoiseSeed(1, 5, 1));
}

}  // namespace
}  // namespace mocap::capture
