#include "capture/sim_source.h"

#include <gtest/gtest.h>

#include <map>

#include "capture/blob_detector.h"
#include "capture/sim_source_test_support.h"
#include "sim/studio.h"
#include "sim/test_support.h"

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

namespace mocap::capture {
namespace {

// A pillar between camera 0 and the subject hides markers from that camera: the truth says so
// (mj_ray sees props) and the render shows them dark (GL depth sees props).
TEST(SimSource, APropHidesMarkersInTruthAndRender) {
  const recon::Rig rig = sim::MakeRingRig({});
  const Eigen::Vector3d cam0 = rig.cameras[0].CenterInWorld();
  sim::ModelOptions mo;
  mo.models_dir = sim::RepoRoot() + "/models";
  mo.markers = MarkerSet::Load(mo.models_dir + "/markers.yaml");
  sim::Prop pillar;
  pillar.name = "pillar";
  pillar.position = Eigen::Vector3d(cam0.x() * 0.45, cam0.y() * 0.45, 1.5);
  pillar.size = Eigen::Vector3d(0.35, 1.5, 0);
  mo.props = {pillar};
  const auto model = sim::HumanoidModel::Build(mo);
  SimSourceOptions o;
  o.image.noise = false;
  SimSource source(*model, sim::MakeMotionSequence(model->model(), {{"tpose", 1.0}}, {}), rig, o);
  const std::optional<FrameSet> set = source.Next();
  ASSERT_TRUE(set);
  int hidden_by_pillar = 0;
  for (const sim::MarkerView& v : source.truth().views[0]) {
    if (!v.in_view || v.visible_fraction > 0) continue;
    ++hidden_by_pillar;
    const Image& img = set->frames[0].image;
    const int u = static_cast<int>(std::round(v.pixel.x())),
              w = static_cast<int>(std::round(v.pixel.y()));
    EXPECT_LT(img.at(u, w), 40) << "light at a marker the pillar hides";
  }
  EXPECT_GE(hidden_by_pillar, 20);  // the pillar covers nearly the whole subject from camera 0
  // Other cameras still see most markers.
  int visible_cam3 = 0;
  for (const sim::MarkerView& v : source.truth().views[3]) visible_cam3 += v.visible ? 1 : 0;
  EXPECT_GE(visible_cam3, 18);
}

}  // namespace
}  // namespace mocap::capture
