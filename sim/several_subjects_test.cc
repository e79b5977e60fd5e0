// Several subjects in one model: each a humanoid of its own height wearing the marker set, its
// names prefixed, its configuration one span of qpos; the twin plays each its own motion and
// servos each root in physics mode.

#include <gtest/gtest.h>

#include <random>

#include "sim/humanoid_model.h"
#include "sim/studio.h"
#include "sim/test_support.h"
#include "sim/twin.h"

namespace mocap::sim {
namespace {

std::unique_ptr<HumanoidModel> SubjectsModel(const std::vector<double>& heights) {
  ModelOptions options;
  options.models_dir = RepoRoot() + "/models";
  options.markers = MarkerSet::Load(options.models_dir + "/markers.yaml");
  options.height_m = heights[0];
  options.more_subjects_height_m.assign(heights.begin() + 1, heights.end());
  return HumanoidModel::Build(options);
}

// The highest of subject k's markers at the model's zero pose (its height scales it).
double TopMarker(const HumanoidModel& model, const mjData* d, int k) {
  double top = 0;
  for (int i = 0; i < model.markers().size(); ++i) {
    const int g = model.marker_geom(model.subject_parts(k).first_marker + i);
    top = std::max(top, d->geom_xpos[3 * g + 2]);
  }
  return top;
}

TEST(SeveralSubjects, EachIsAHumanoidOfItsHeightInASpanOfItsOwn) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> height(1.4, 2.1);
  const std::vector<double> heights = {height(rng), height(rng), height(rng)};
  const auto model = SubjectsModel(heights);
  const mjModel* m = model->model();
  ASSERT_EQ(model->num_subjects(), 3);
  EXPECT_EQ(model->num_subject_markers(), 81);
  EXPECT_EQ(model->num_markers(), 81);
  mjData* d = mj_makeData(m);
  mj_forward(m, d);
  for (int k = 0; k < 3; ++k) {
    const SubjectParts& part = model->subject_parts(k);
    EXPECT_EQ(part.prefix, k == 0 ? "" : "S" + std::to_string(k + 1) + "_");
    EXPECT_NEAR(part.scale, heights[k] / kReferenceHeightM, 1e-12);
    EXPECT_EQ(part.first_marker, 27 * k);
    EXPECT_EQ(part.nq, m->nq / 3);
    EXPECT_EQ(part.nv, 34);
    EXPECT_EQ(part.qpos_adr, k * part.nq);
    EXPECT_GE(part.root_target_body, 0);
    for (int i = 0; i < 27; ++i) {
      const int g = model->marker_geom(part.first_marker + i);
      ASSERT_GE(g, 0);
      EXPECT_EQ(mj_name2id(m, mjOBJ_GEOM,
                           (part.prefix + "marker_" + model->markers().markers[i].name).c_str()),
                g);
    }
    // A marker set on a figure of its height: the head's markers near the top of it.
    const double top = TopMarker(*model, d, k);
    EXPECT_GT(top, 0.9 * heights[k]);
    EXPECT_LT(top, 1.05 * heights[k]);
  }
  mj_deleteData(d);
}

// Each subject follows its own motion from its own start, in both modes; in physics mode each
// root is held by its own weld (a subject left unservoed would fall).
TEST(SeveralSubjects, TheTwinPlaysEachItsOwnMotion) {
  const auto model = SubjectsModel({1.6, 1.9});
  const mjModel* m = model->model();
  const std::vector<StartPlacement> starts = {{{-1.0, 0.0}, 0.0}, {{1.0, 0.5}, M_PI}};
  for (const SimMode mode : {SimMode::kKinematic, SimMode::kPhysics}) {
    std::vector<std::unique_ptr<Motion>> motions;
    std::vector<QposSpan> spans;
    for (int k = 0; k < 2; ++k) {
      motions.push_back(MakeMotionSequence(m, {{"walk_line", 1.0, 0.8, 1}}, starts[k],
                                           model->subject_parts(k).prefix));
      spans.push_back({model->subject_parts(k).qpos_adr, model->subject_parts(k).nq});
    }
    TwinOptions options;
    options.mode = mode;
    const recon::Rig rig = MakeRingRig({});
    Twin twin(*model, PlayTogether(m->nq, std::move(motions), std::move(spans)), rig, options);
    EXPECT_NEAR(twin.num_frames(), 2.0 * options.fps + 1, 1.0);
    while (twin.frame_id() < twin.num_frames() - 1) ASSERT_TRUE(twin.Advance());
    const GroundTruthFrame truth = twin.Truth(false);
    ASSERT_EQ(truth.marker_world.size(), 54u);
    for (int k = 0; k < 2; ++k) {
      // 1 s in the start pose, then 0.8 m along the start heading.
      const Eigen::Vector2d heading(std::cos(starts[k].heading_rad),
                                    std::sin(starts[k].heading_rad));
      const Eigen::Vector2d expected = starts[k].position + 0.8 * heading;
      const int pelvis =
          mj_name2id(m, mjOBJ_BODY, (model->subject_parts(k).prefix + "pelvis").c_str());
      const Eigen::Vector2d at(twin.data()->xpos[3 * pelvis], twin.data()->xpos[3 * pelvis + 1]);
      EXPECT_LT((at - expected).norm(), 0.15)
          << "subject " << k << " mode " << static_cast<int>(mode);
      EXPECT_GT(twin.data()->xpos[3 * pelvis + 2], 0.45 * (k == 0 ? 1.6 : 1.9))
          << "subject " << k << " fell";
      Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
      for (int i = 0; i < 27; ++i) centroid += truth.marker_world[27 * k + i] / 27;
      EXPECT_LT((centroid.head<2>() - at).norm(), 0.25)
          << "subject " << k << "'s markers are on it";
    }
  }
}

}  // namespace
}  // namespace mocap::sim
