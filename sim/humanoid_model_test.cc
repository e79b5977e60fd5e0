#include "sim/humanoid_model.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "sim/test_support.h"

namespace mocap::sim {
namespace {

TEST(HumanoidModel, HasFifteenLinksThirtyFourDofAndTwentySevenMarkers) {
  const auto model = StandardModel();
  const mjModel* m = model->model();
  EXPECT_EQ(model->link_bodies().size(), 15u);
  EXPECT_EQ(m->nv, 34);
  EXPECT_EQ(model->markers().size(), 27);
  for (int i = 0; i < 27; ++i) {
    const int g = model->marker_geom(i);
    ASSERT_GE(g, 0);
    EXPECT_EQ(m->geom_type[g], mjGEOM_SPHERE);
    EXPECT_EQ(m->geom_contype[g], 0);
    EXPECT_EQ(m->geom_conaffinity[g], 0);
    EXPECT_EQ(m->geom_group[g], kMarkerGeomGroup);
    EXPECT_NEAR(2 * m->geom_size[3 * g], 0.025, 1e-12);
    EXPECT_GT(m->mat_emission[m->geom_matid[g]], 0.99f);
  }
}

TEST(HumanoidModel, EveryJointIsLimitedAndTheFigureIsHumanSized) {
  const auto model = StandardModel();
  const mjModel* m = model->model();
  int limited = 0;
  for (int j = 0; j < m->njnt; ++j) limited += m->jnt_limited[j];
  EXPECT_EQ(limited, m->njnt - 1);  // all but the free root
  mjData* d = mj_makeData(m);
  mj_forward(m, d);
  double top = 0, bottom = 1e9;
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_bodyid[g] == 0 || m->geom_group[g] == kMarkerGeomGroup) continue;
    top = std::max(top, d->geom_xpos[3 * g + 2] + m->geom_rbound[g]);
    bottom = std::min(bottom, d->geom_xpos[3 * g + 2] - m->geom_rbound[g]);
  }
  EXPECT_NEAR(top, 1.70, 0.04);
  double mass = 0;
  for (int b = 0; b < m->nbody; ++b) mass += m->body_mass[b];
  EXPECT_GT(mass, 50);
  EXPECT_LT(mass, 95);
  mj_deleteData(d);
}

TEST(HumanoidModel, ScalesWithSubjectHeight) {
  const auto small = StandardModel(1.5), tall = StandardModel(2.0);
  mjData* ds = mj_makeData(small->model());
  mjData* dt = mj_makeData(tall->model());
  mj_forward(small->model(), ds);
  mj_forward(tall->model(), dt);
  const int head_s = mj_name2id(small->model(), mjOBJ_BODY, "head");
  const int head_t = mj_name2id(tall->model(), mjOBJ_BODY, "head");
  EXPECT_NEAR(dt->xpos[3 * head_t + 2] / ds->xpos[3 * head_s + 2], 2.0 / 1.5, 1e-7);
  // Markers keep their size.
  EXPECT_NEAR(small->model()->geom_size[3 * small->marker_geom(0)], 0.0125, 1e-12);
  mj_deleteData(ds);
  mj_deleteData(dt);
}

std::string ErrorOf(const ModelOptions& o) {
  try {
    HumanoidModel::Build(o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(HumanoidModel, BadInputNamesTheFile) {
  ModelOptions o;
  o.models_dir = RepoRoot() + "/models";
  o.markers = MarkerSet::Load(o.models_dir + "/markers.yaml");
  ModelOptions missing = o;
  missing.models_dir = "/nonexistent";
  EXPECT_NE(ErrorOf(missing).find("/nonexistent/studio.xml: cannot open"), std::string::npos);

  const std::string dir = testing::TempDir() + "/badmodel";
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(o.models_dir + "/studio.xml", dir + "/studio.xml",
                             std::filesystem::copy_options::overwrite_existing);
  std::ofstream(dir + "/humanoid.xml")
      << "<mujoco><default></default><worldbody><body name=\"pelvis\">"
         "<geom size=\"x\"/></body></worldbody></mujoco>";
  ModelOptions bad = o;
  bad.models_dir = dir;
  const std::string msg = ErrorOf(bad);
  EXPECT_NE(msg.find("humanoid.xml"), std::string::npos) << msg;

  ModelOptions wrong_body = o;
  wrong_body.markers.markers[0].body = "tail";
  EXPECT_NE(ErrorOf(wrong_body).find("body 'tail' does not exist"), std::string::npos);
}

TEST(MarkerSet, BadFilesNameFileLineAndKey) {
  const std::string path = testing::TempDir() + "/markers_bad.yaml";
  std::ofstream(path) << "version: 1\nset: x\ndiameter_m: 0.025\nmarkers:\n"
                         "  - {name: A, body: pelvis, offset: [0, 0, 0]}\n"
                         "  - {name: A, body: pelvis, offset: [0, 0]}\n";
  try {
    MarkerSet::Load(path);
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("markers_bad.yaml:6"), std::string::npos) << msg;
    EXPECT_NE(msg.find("markers[1]"), std::string::npos) << msg;
  }
}

}  // namespace
}  // namespace mocap::sim
