#include "sim/calibration_motion.h"

#include <gtest/gtest.h>

#include <set>

#include "core/error.h"
#include "sim/studio.h"
#include "sim/test_support.h"
#include "sim/twin.h"

namespace mocap::sim {
namespace {

std::unique_ptr<HumanoidModel> ToolsModel() {
  ModelOptions o;
  o.models_dir = RepoRoot() + "/models";
  o.subject = Subject::kCalibrationTools;
  o.markers = MarkerSet::Load(o.models_dir + "/calibration_tools.yaml");
  return HumanoidModel::Build(o);
}

// The L-frame lies at its known place while the wand is away; then the wand sweeps the whole
// volume (every sector, low and high), staying inside it, while the L-frame is away.
TEST(CalibrationMotion, LFrameThenAWandWaveThroughTheVolume) {
  const auto model = ToolsModel();
  EXPECT_EQ(model->root_target_body(), -1);
  EXPECT_TRUE(model->link_bodies().empty());
  const recon::Rig rig = MakeRingRig({});
  const CalibrationMotionSpec spec;  // the scenario's: 10 s of wand
  Twin twin(*model, MakeCalibrationMotion(model->model(), spec), rig, {SimMode::kKinematic});
  std::set<int> sectors;
  double low = 10, high = -10;
  int lframe_frames = 0, wand_frames = 0;
  do {
    const GroundTruthFrame t = twin.Truth(/*with_views=*/false);
    const auto& m = t.marker_world;  // W0 W1 W2 L0 L1 L2 L3
    if (t.time_s < spec.lframe_s) {
      ++lframe_frames;
      for (int k = 0; k < 4; ++k)
        EXPECT_LT((m[3 + k] - model->markers().markers[3 + k].offset).norm(), 1e-9);
      for (int k = 0; k < 3; ++k) EXPECT_LT(m[k].z(), -1.0);
    } else if (t.time_s > spec.lframe_s + kCalibrationPhaseGapS) {
      ++wand_frames;
      EXPECT_NEAR((m[2] - m[0]).norm(), 0.5, 1e-9);
      EXPECT_NEAR((m[1] - m[0]).norm(), 0.18, 1e-9);
      for (int k = 0; k < 3; ++k) {
        EXPECT_LE(m[k].head<2>().norm(), kVolumeRadiusM);
        EXPECT_GE(m[k].z(), 0.0);
        EXPECT_LE(m[k].z(), kVolumeHeightM);
      }
      for (int k = 3; k < 7; ++k) EXPECT_LT(m[k].z(), -1.0);
      const Eigen::Vector3d c = (m[0] + m[2]) / 2;
      if (c.head<2>().norm() > 0.6)
        sectors.insert(
            static_cast<int>(std::floor((std::atan2(c.y(), c.x()) + M_PI) / (M_PI / 4))));
      low = std::min(low, c.z());
      high = std::max(high, c.z());
    }
  } while (twin.Advance());
  EXPECT_EQ(lframe_frames, 131);
  EXPECT_GT(wand_frames, 2600);
  EXPECT_EQ(sectors.size(), 8u);
  EXPECT_LT(low, 0.4);
  EXPECT_GT(high, 1.6);
}

TEST(CalibrationMotion, NeedsTheToolsAndKinematicPlay) {
  const auto tools = ToolsModel();
  const recon::Rig rig = MakeRingRig({});
  EXPECT_THROW(Twin(*tools, MakeCalibrationMotion(tools->model(), {}), rig, {SimMode::kPhysics}),
               InputError);
  const auto humanoid = StandardModel();
  EXPECT_THROW(MakeCalibrationMotion(humanoid->model(), {}), InputError);
  CalibrationMotionSpec bad;
  bad.speed = 0;
  EXPECT_THROW(MakeCalibrationMotion(tools->model(), bad), InputError);
}

}  // namespace
}  // namespace mocap::sim
