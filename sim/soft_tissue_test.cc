// The twin's soft-tissue model: markers slide on the skin as their segments turn, the bones do
// not change, and the truth's velocities include the slide.

#include <gtest/gtest.h>

#include "sim/studio.h"
#include "sim/test_support.h"
#include "sim/twin.h"

namespace mocap::sim {
namespace {

TEST(SoftTissue, MarkersSlideAsTheirSegmentsTurnWhileTheBonesStay) {
  const auto model = StandardModel();
  const mjModel* m = model->model();
  const recon::Rig rig = MakeRingRig({});
  TwinOptions rigid{SimMode::kKinematic, 262.0};
  TwinOptions soft = rigid;
  soft.soft_tissue = {10.0, 20.0, 3};
  Twin bone_twin(*model, MakeMotionSequence(m, {{"walk", 1.5, 1.0, 1}}, {}), rig, rigid);
  Twin skin_twin(*model, MakeMotionSequence(m, {{"walk", 1.5, 1.0, 1}}, {}), rig, soft);
  const int markers = model->markers().size();
  std::vector<double> largest(markers, 0.0);
  GroundTruthFrame skin_before = skin_twin.Truth(false), bone_before = bone_twin.Truth(false);
  for (int k = 0; k < markers; ++k) {  // the start pose is where the markers sit
    EXPECT_LT((skin_before.marker_world[k] - bone_before.marker_world[k]).norm(), 1e-12);
  }
  double worst_velocity_error = 0, fastest_slide = 0;
  while (bone_twin.Advance()) {
    ASSERT_TRUE(skin_twin.Advance());
    const GroundTruthFrame bone = bone_twin.Truth(false), skin = skin_twin.Truth(false);
    ASSERT_EQ(bone.qpos, skin.qpos);
    for (int k = 0; k < markers; ++k) {
      const Eigen::Vector3d slide = skin.marker_world[k] - bone.marker_world[k];
      ASSERT_LE(slide.norm(), 0.020 + 1e-12) << model->markers().markers[k].name;
      largest[k] = std::max(largest[k], slide.norm());
      // The truth's velocity holds the slide's: against the slide's change over the frame.
      const Eigen::Vector3d slide_rate =
          (slide - (skin_before.marker_world[k] - bone_before.marker_world[k])) * 262.0;
      const Eigen::Vector3d told =
          0.5 * (skin.marker_velocity[k] - bone.marker_velocity[k] +
                 skin_before.marker_velocity[k] - bone_before.marker_velocity[k]);
      worst_velocity_error = std::max(worst_velocity_error, (told - slide_rate).norm());
      fastest_slide = std::max(fastest_slide, slide_rate.norm());
    }
    skin_before = skin;
    bone_before = bone;
  }
  int sliding = 0;
  for (int k = 0; k < markers; ++k) {
    const int body = m->geom_bodyid[model->marker_geom(k)];
    if (m->body_parentid[body] == 0) {
      EXPECT_EQ(largest[k], 0.0) << model->markers().markers[k].name << " is on the root segment";
    } else if (largest[k] > 0.003) {
      ++sliding;
    }
  }
  EXPECT_GE(sliding, markers / 3);  // walking turns hips, knees and elbows far enough
  EXPECT_GT(fastest_slide, 0.02);   // m/s
  EXPECT_LT(worst_velocity_error, 0.1 * fastest_slide) << fastest_slide;
  std::printf("slide rate up to %.3f m/s, velocity error up to %.4f m/s\n", fastest_slide,
              worst_velocity_error);
}

}  // namespace
}  // namespace mocap::sim
