// What `mocap plan` writes, read back by the readers that take it: the rig block by the YAML
// reader and the scenario by the scenario loader (random cameras within the millimetre the file
// keeps, the room's obstacles as props), plan.json with null for what has no figure and the
// reason why, and every file written into a new folder (an unwritable one named).

#include "plan/plan_files.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/yaml_util.h"
#include "scenarios/scenario.h"

namespace mocap::plan {
namespace {

std::string PlanFilesRoot() {
  const char* root = std::getenv("MOCAP_ROOT");
  return root != nullptr ? root : ".";
}

Room PlanFilesRoom() {
  Room room;
  room.file = "rooms/test_room.yaml";
  room.name = "test_room";
  room.floor = {{-3, -2.5}, {3, -2.5}, {3, 2.5}, {-3, 2.5}};
  room.height_m = 3;
  room.fps = 180;
  room.mounts = {Mount{Mount::Kind::kWalls, 1.0, 2.9, {}, Eigen::Vector4d::Zero()}};
  room.volume.centre = Eigen::Vector3d(0.25, -0.5, 1);
  room.volume.half_size = Eigen::Vector3d(1.5, 1.2, 1);
  room.lenses = {Lens{"wide", 1280, 1024, 900, 4.8, 0.01}, Lens{"narrow", 640, 480, 500, 6, 0.03}};
  room.obstacles = {
      sim::Prop{"pillar", "cylinder", Eigen::Vector3d(2.2, 1.8, 1.5), Eigen::Vector3d(0.2, 1.5, 0)},
      sim::Prop{"desk", "box", Eigen::Vector3d(-2.4, 2.0, 0.4), Eigen::Vector3d(0.5, 0.3, 0.4)}};
  return room;
}

std::vector<PlannedCamera> PlanFilesCameras(const Room& room, int n, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(0, 1), near(-0.8, 0.8);
  std::vector<PlannedCamera> cameras;
  for (int i = 0; i < n; ++i) {
    PlannedCamera c;
    c.name = "cam" + std::to_string(i);
    c.lens = i % static_cast<int>(room.lenses.size());
    c.position = MountPoint(room, room.mounts[0], Eigen::Vector3d{u(*rng), u(*rng), u(*rng)});
    c.look_at = room.volume.centre + Eigen::Vector3d{near(*rng), near(*rng), near(*rng)};
    cameras.push_back(c);
  }
  return cameras;
}

// A plan as the planner hands it on: a few samples, a finite prediction for the plan and one
// with figures missing for the ring (`ring_worst`: its 99th percentile).
StudioPlan PlanFilesPlan(const Room& room, std::mt19937_64* rng, double ring_mean,
                         double ring_worst) {
  StudioPlan plan;
  plan.cameras = PlanFilesCameras(room, 6, rng);
  plan.ring = PlanFilesCameras(room, 6, rng);
  plan.ring_layout = {3.1, 2.6, 1};
  plan.layouts_tried = 1234;
  plan.wall_s = 2.5;
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 12; ++i) {
    plan.samples.volume.push_back(room.volume.centre +
                                  Eigen::Vector3d{u(*rng) - 0.5, u(*rng) - 0.5, u(*rng) - 0.5});
    MarkerSample m;
    m.position = plan.samples.volume.back();
    m.body_xy = m.position.head<2>();
    plan.samples.markers.push_back(m);
  }
  for (Prediction* p : {&plan.predicted, &plan.ring_predicted}) {
    p->volume_points = 12;
    p->uncovered = 1;
    p->coverage_share = 11.0 / 12;
    p->markers = 12;
    p->unseen_markers = 0;
    p->marker_share = 1;
    p->worst_rmse_mm = 0.4;
    p->max_rmse_mm = 0.5;
    p->mean_rmse_mm = 0.3;
    for (int i = 0; i < 12; ++i) {
      p->volume_views.push_back(i % 5);
      p->marker_rmse_mm.push_back(0.1 + 0.03 * i);
    }
  }
  plan.ring_predicted.mean_rmse_mm = ring_mean;
  plan.ring_predicted.worst_rmse_mm = ring_worst;
  plan.ring_predicted.max_rmse_mm = ring_worst;
  return plan;
}

class PlanFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("plan_files_test_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Read(const std::string& path) const {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  std::filesystem::path dir_;
  const Room room_ = PlanFilesRoom();
};

TEST_F(PlanFiles, RigBlockReadsBackToTheCamerasWithinAMillimetre) {
  std::mt19937_64 rng(131);
  for (int t = 0; t < 20; ++t) {
    const std::vector<PlannedCamera> cameras = PlanFilesCameras(room_, 2 + t % 7, &rng);
    const YamlNode rig = YamlNode::LoadString(RigYaml(room_, cameras), "rig.yaml")["rig"];
    EXPECT_EQ(rig["fps"].AsDouble(), room_.fps);
    const std::vector<YamlNode> list = rig["camera_list"].Elements();
    ASSERT_EQ(list.size(), cameras.size());
    for (size_t i = 0; i < cameras.size(); ++i) {
      const Lens& lens = room_.lenses[cameras[i].lens];
      EXPECT_EQ(list[i]["name"].AsString(), cameras[i].name);
      EXPECT_LE((list[i]["position_m"].AsVector3() - cameras[i].position).cwiseAbs().maxCoeff(),
                0.0005 + 1e-12);
      EXPECT_LE((list[i]["look_at_m"].AsVector3() - cameras[i].look_at).cwiseAbs().maxCoeff(),
                0.0005 + 1e-12);
      EXPECT_EQ(list[i]["width"].AsInt(), lens.width);
      EXPECT_EQ(list[i]["height"].AsInt(), lens.height);
      EXPECT_EQ(list[i]["focal_px"].AsDouble(), lens.focal_px);
    }
  }
}

TEST_F(PlanFiles, ScenarioLoadsWithTheCamerasTheObstaclesAndTheWalkFromTheCentre) {
  std::mt19937_64 rng(132);
  const std::vector<PlannedCamera> cameras = PlanFilesCameras(room_, 5, &rng);
  const std::string models = PlanFilesRoot() + "/models";
  const std::string path = (dir_ / "plan_scenario.yaml").string();
  std::ofstream(path) << ScenarioYaml(room_, cameras, "plan_test_room", models);
  const scenarios::Scenario s = scenarios::LoadScenario(path);
  EXPECT_EQ(s.name, "plan_test_room");
  ASSERT_EQ(s.camera_list.size(), cameras.size());
  EXPECT_EQ(s.rig.fps, room_.fps);
  for (size_t i = 0; i < cameras.size(); ++i) {
    const Lens& lens = room_.lenses[cameras[i].lens];
    EXPECT_EQ(s.camera_list[i].name, cameras[i].name);
    EXPECT_LE((s.camera_list[i].position_m - cameras[i].position).cwiseAbs().maxCoeff(),
              0.0005 + 1e-12);
    EXPECT_LE((s.camera_list[i].look_at_m - cameras[i].look_at).cwiseAbs().maxCoeff(),
              0.0005 + 1e-12);
    EXPECT_EQ(s.camera_list[i].width, lens.width);
    EXPECT_EQ(s.camera_list[i].height, lens.height);
    EXPECT_EQ(s.camera_list[i].focal_px, lens.focal_px);
  }
  ASSERT_EQ(s.props.size(), room_.obstacles.size());
  for (size_t i = 0; i < s.props.size(); ++i) {
    const sim::Prop& o = room_.obstacles[i];
    EXPECT_EQ(s.props[i].name, o.name);
    EXPECT_EQ(s.props[i].shape, o.shape);
    EXPECT_LT((s.props[i].position - o.position).norm(), 1e-9);
    // A cylinder's size is its radius and half height.
    const int n = o.shape == "cylinder" ? 2 : 3;
    EXPECT_LT((s.props[i].size.head(n) - o.size.head(n)).norm(), 1e-9) << o.name;
  }
  ASSERT_EQ(s.subjects.size(), 1u);
  EXPECT_LT((s.subjects[0].start.position - room_.volume.centre.head<2>()).norm(), 1e-9);
  EXPECT_EQ(s.observation.path, scenarios::ObservationPath::kAnalytic);
  EXPECT_EQ(std::filesystem::path(s.models_dir), std::filesystem::path(models).lexically_normal());
}

TEST_F(PlanFiles, ModelsFolderIsWrittenAbsoluteSoThatTheFileMayMove) {
  const std::string text = ScenarioYaml(room_, {}, "x", "some/../models_here");
  const std::string absolute = (std::filesystem::current_path() / "models_here").string();
  EXPECT_NE(text.find("models_dir: " + absolute + ","), std::string::npos) << text;
  EXPECT_NE(text.find("marker_set: " + absolute + "/markers.yaml"), std::string::npos) << text;
  // A room without obstacles has no props.
  Room bare = room_;
  bare.obstacles.clear();
  EXPECT_EQ(ScenarioYaml(bare, {}, "x", "m").find("props:"), std::string::npos);
}

TEST_F(PlanFiles, PlanJsonHoldsBothLayoutsAndNullWithAReasonWhereThereIsNoFigure) {
  std::mt19937_64 rng(133);
  PlanOptions options;
  options.cameras = 6;
  options.seed = 42;
  options.starts = 3;
  const double inf = std::numeric_limits<double>::infinity(),
               nan = std::numeric_limits<double>::quiet_NaN();
  const StudioPlan plan = PlanFilesPlan(room_, &rng, 0.3, inf);
  const nlohmann::json j = PlanJson(room_, plan, options);
  EXPECT_EQ(j["room"], room_.file);
  EXPECT_EQ(j["name"], room_.name);
  EXPECT_EQ(j["cameras"], 6);
  EXPECT_EQ(j["seed"], 42);
  EXPECT_EQ(j["search"]["starts"], 3);
  EXPECT_EQ(j["search"]["layouts_tried"], 1234);
  EXPECT_EQ(j["predicted"]["coverage_share"], plan.predicted.coverage_share);
  EXPECT_EQ(j["predicted"]["worst_rmse_mm"], 0.4);
  EXPECT_EQ(j["predicted"]["min_views"], room_.min_views);
  EXPECT_FALSE(j["predicted"].contains("worst_reason"));
  EXPECT_FALSE(j["predicted"].contains("rmse_reason"));
  // The ring's 99th percentile is infinite (too many markers unseen): null, and why.
  EXPECT_TRUE(j["ring"]["predicted"]["worst_rmse_mm"].is_null());
  EXPECT_TRUE(j["ring"]["predicted"].contains("worst_reason"));
  EXPECT_EQ(j["ring"]["lens"], room_.lenses[1].name);
  EXPECT_EQ(j["ring"]["radius_m"], 3.1);
  ASSERT_EQ(j["camera_list"].size(), plan.cameras.size());
  for (size_t i = 0; i < plan.cameras.size(); ++i) {
    const nlohmann::json& c = j["camera_list"][i];
    const PlannedCamera& p = plan.cameras[i];
    EXPECT_EQ(c["name"], p.name);
    EXPECT_EQ(c["lens"], room_.lenses[p.lens].name);
    EXPECT_EQ(c["focal_px"], room_.lenses[p.lens].focal_px);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(c["position_m"][k].get<double>(), p.position[k]);
      EXPECT_EQ(c["look_at_m"][k].get<double>(), p.look_at[k]);
    }
  }
  ASSERT_EQ(j["ring"]["cameras"].size(), plan.ring.size());
  // No marker seen by two cameras: no RMS either, and the reason says so.
  const nlohmann::json none = PlanJson(room_, PlanFilesPlan(room_, &rng, nan, inf), options);
  EXPECT_TRUE(none["ring"]["predicted"]["mean_rmse_mm"].is_null());
  EXPECT_EQ(none["ring"]["predicted"]["rmse_reason"],
            "no marker on the subjects is seen whole by two cameras");
  EXPECT_FALSE(none["ring"]["predicted"].contains("worst_reason"));
  // What is written is JSON a reader takes back unchanged.
  EXPECT_EQ(nlohmann::json::parse(j.dump(2)), j);
}

TEST_F(PlanFiles, EveryFileIsWrittenIntoANewFolder) {
  std::mt19937_64 rng(134);
  PlanOptions options;
  const StudioPlan plan = PlanFilesPlan(room_, &rng, 0.3, 0.4);
  const std::string out = (dir_ / "new" / "plan").string();
  WritePlanFiles(room_, plan, options, out, PlanFilesRoot() + "/models");
  EXPECT_EQ(nlohmann::json::parse(Read(out + "/plan.json")), PlanJson(room_, plan, options));
  const std::string rig = Read(out + "/rig.yaml");
  EXPECT_EQ(rig.substr(rig.find("rig:")), RigYaml(room_, plan.cameras));
  EXPECT_EQ(Read(out + "/plan_scenario.yaml"),
            ScenarioYaml(room_, plan.cameras, "plan_" + room_.name, PlanFilesRoot() + "/models"));
  EXPECT_EQ(Read(out + "/ring_scenario.yaml"),
            ScenarioYaml(room_, plan.ring, "ring_" + room_.name, PlanFilesRoot() + "/models"));
  for (const std::string png : {"coverage.png", "accuracy.png"}) {
    EXPECT_EQ(Read(out + "/" + png).substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << png;
  }
}

TEST_F(PlanFiles, FileThatCannotBeWrittenIsNamed) {
  std::mt19937_64 rng(135);
  const StudioPlan plan = PlanFilesPlan(room_, &rng, 0.3, 0.4);
  const std::string out = (dir_ / "blocked").string();
  // A folder where plan.json should go.
  std::filesystem::create_directories(out + "/plan.json");
  try {
    WritePlanFiles(room_, plan, {}, out, PlanFilesRoot() + "/models");
    FAIL() << "wrote plan.json over a folder";
  } catch (const RuntimeFailure& e) {
    EXPECT_EQ(std::string(e.what()), out + "/plan.json: cannot write");
  }
}

}  // namespace
}  // namespace mocap::plan
