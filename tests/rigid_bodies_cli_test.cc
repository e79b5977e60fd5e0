// `mocap run` on the prop-and-drone scenario end to end: a box carried in the right hand and a
// drone flying a figure eight, tracked among the subject's markers, scored against the twin.

#include <gtest/gtest.h>
#include <tiny_gltf.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "io/c3d.h"
#include "io/markers_csv.h"
#include "sim/test_support.h"
#include "tests/command.h"

namespace mocap {
namespace {

struct ScenarioRun {
  int status = -1;
  std::string output;
  nlohmann::json metrics;
  std::string dir;
};

// `mocap run SCENARIO --calibration truth` into a folder of this process's own.
ScenarioRun RunScenario(const std::string& scenario, const std::string& name) {
  ScenarioRun r;
  r.dir = testing::TempDir() + "/rigid_bodies_" + name + "_" + std::to_string(getpid());
  std::filesystem::remove_all(r.dir);
  const test::CommandResult c =
      test::Mocap("run " + scenario + " --calibration truth --out " + r.dir);
  r.status = c.status;
  r.output = c.output;
  std::ifstream f(r.dir + "/metrics.json");
  if (f) r.metrics = nlohmann::json::parse(f);
  return r;
}

void ExpectBodyMeetsTargets(const nlohmann::json& body) {
  ASSERT_TRUE(body.is_object());
  EXPECT_LE(body["position_rmse_mm"].get<double>(), 0.5) << body.dump(1);
  EXPECT_LE(body["rotation_rmse_deg"].get<double>(), 0.2) << body.dump(1);
  EXPECT_GE(body["tracked_share"].get<double>(), 0.995) << body.dump(1);
  EXPECT_EQ(body["swaps"].get<int>(), 0);
  EXPECT_EQ(body["wrong_frames"].get<int>(), 0);
}

// figure.glb: the Khronos validator passes it; "bodies" holds a node per body, shown at first in
// its first placed orientation, rigid_bodies.csv's in the file's Y-up axes (file (x, y, z) =
// world (y, z, x): a quaternion's vector part permuted alike), with a bone to each marker.
void ExpectGlbPosesTheBodies(const std::string& path,
                             const std::map<std::string, Eigen::Quaterniond>& first_placed) {
  const test::CommandResult v =
      test::RunCommand("node " + sim::RepoRoot() + "/tools/gltf-validator/validate.mjs " + path);
  EXPECT_EQ(v.status, 0) << v.output;
  EXPECT_NE(v.output.find(": 0 errors, 0 warnings"), std::string::npos) << v.output;
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, path)) << err;
  const auto group = std::find_if(model.nodes.begin(), model.nodes.end(),
                                  [](const tinygltf::Node& n) { return n.name == "bodies"; });
  ASSERT_NE(group, model.nodes.end());
  std::map<std::string, const tinygltf::Node*> bodies;
  for (const int c : group->children) bodies[model.nodes[c].name] = &model.nodes[c];
  ASSERT_EQ(bodies.size(), first_placed.size());
  for (const auto& [name, q] : first_placed) {
    ASSERT_TRUE(bodies.count(name)) << name;
    const tinygltf::Node& node = *bodies[name];
    ASSERT_EQ(node.rotation.size(), 4u) << name;
    const Eigen::Quaterniond in_file(q.w(), q.y(), q.z(), q.x());
    const Eigen::Quaterniond written(node.rotation[3], node.rotation[0], node.rotation[1],
                                     node.rotation[2]);
    EXPECT_GT(std::abs(written.normalized().dot(in_file.normalized())), 1 - 1e-6) << name;
    ASSERT_GE(node.mesh, 0) << name;
    const int bones =
        static_cast<int>(
            model.accessors[model.meshes[node.mesh].primitives.at(0).attributes.at("POSITION")]
                .count) /
        6;
    EXPECT_EQ(bones, name == "box" ? 5 : 4) << name;
  }
}

// One test for both bodies: the run takes 8 s.
TEST(CliRigidBodies, TheCarriedBoxAndTheDroneAreTrackedAndTheBoxNeverTakenForTheHandsMarkers) {
  const ScenarioRun run =
      RunScenario(sim::RepoRoot() + "/scenarios/prop_and_drone.yaml", "prop_and_drone");
  EXPECT_EQ(run.status, 0) << run.output;
  ExpectBodyMeetsTargets(run.metrics["rigid_bodies"]["box"]);
  ExpectBodyMeetsTargets(run.metrics["rigid_bodies"]["drone"]);
  // No marker of the subject measured where a box marker is, in any frame.
  const io::MarkerRecording tracked = io::ReadMarkersCsv(run.dir + "/markers.csv", 262);
  const io::MarkerRecording truth = io::ReadMarkersCsv(run.dir + "/truth_markers.csv", 262);
  std::vector<int> box;
  for (size_t l = 0; l < truth.labels.size(); ++l)
    if (truth.labels[l].rfind("box:M", 0) == 0) box.push_back(static_cast<int>(l));
  ASSERT_EQ(box.size(), 5u);
  ASSERT_EQ(tracked.frames.size(), truth.frames.size());
  ASSERT_EQ(tracked.labels, truth.labels);  // the subject's, then box:M1.., drone:M1..
  int taken = 0, box_measured = 0;
  double box_sse = 0;
  for (size_t f = 0; f < tracked.frames.size(); ++f) {
    for (size_t l = 0; l < tracked.labels.size(); ++l) {
      const io::MarkerSample& m = tracked.frames[f].markers[l];
      if (m.state != io::MarkerSampleState::kMeasured) continue;
      if (tracked.labels[l].find(':') != std::string::npos) continue;  // a body's own
      for (int b : box)
        taken += (m.position_m - truth.frames[f].markers[b].position_m).norm() < 0.0125;
    }
    // The box's markers in the marker files, measured where seen.
    for (int b : box) {
      const io::MarkerSample& m = tracked.frames[f].markers[b];
      if (m.state != io::MarkerSampleState::kMeasured) continue;
      ++box_measured;
      box_sse += (m.position_m - truth.frames[f].markers[b].position_m).squaredNorm();
    }
  }
  EXPECT_EQ(taken, 0);
  EXPECT_GT(box_measured, 5 * static_cast<int>(tracked.frames.size()) * 9 / 10);
  EXPECT_LT(1000 * std::sqrt(box_sse / std::max(1, box_measured)), 0.5);
  const io::MarkerRecording c3d = io::ReadC3d(run.dir + "/markers.c3d");
  EXPECT_EQ(c3d.labels, truth.labels);
  // rigid_bodies.csv: a row per frame and body.
  std::ifstream csv(run.dir + "/rigid_bodies.csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "frame,time_s,body,state,x_m,y_m,z_m,qw,qx,qy,qz,residual_mm,markers_seen");
  std::map<std::string, int> rows;
  std::map<std::string, Eigen::Quaterniond> first_placed;  // each body's first placed orientation
  while (std::getline(csv, line)) {
    std::stringstream row(line);
    std::vector<std::string> cells;
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    ASSERT_GE(cells.size(), 4u) << line;
    ++rows[cells[2]];
    if (cells.size() >= 11 && !cells[7].empty() && !first_placed.count(cells[2])) {
      first_placed[cells[2]] = Eigen::Quaterniond(std::stod(cells[7]), std::stod(cells[8]),
                                                  std::stod(cells[9]), std::stod(cells[10]));
    }
  }
  EXPECT_EQ(rows["box"], run.metrics["frames"].get<int>());
  EXPECT_EQ(rows["drone"], run.metrics["frames"].get<int>());
  ExpectGlbPosesTheBodies(run.dir + "/figure.glb", first_placed);
}

// Out of reach so far: flown at the top of the cameras' views, the drone is seen by two cameras
// for stretches; rotation RMSE 0.31 deg, tracked share 94.9 % (docs/rigid_bodies.md).
TEST(CliRigidBodies, DISABLED_TheDroneAtTheTopOfTheViewsIsTracked) {
  const ScenarioRun run = RunScenario(sim::RepoRoot() + "/scenarios/drone_high.yaml", "drone_high");
  ExpectBodyMeetsTargets(run.metrics["rigid_bodies"]["drone"]);
}

// Two bodies of one layout standing side by side, 40 cm apart.
std::string TwinBodiesScenario(const std::string& name, bool start_positions) {
  const std::string dir =
      testing::TempDir() + "/rigid_bodies_scenarios_" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  const std::string models =
      std::filesystem::absolute(sim::RepoRoot() + "/models").lexically_normal().string();
  const std::string layout =
      "markers: [[0.07, 0.05, 0.06], [-0.08, 0.06, 0.04], [0.06, -0.07, 0.07], [-0.05, -0.06, "
      "-0.07]]";
  std::ofstream f(dir + "/" + name + ".yaml");
  f << "name: " << name << "\nrig: {cameras: 8}\n"
    << "subject: {models_dir: " << models << ", marker_set: " << models << "/markers.yaml}\n"
    << "motion: [{type: walk, duration_s: 0.5}]\nobservation: {path: analytic}\nrigid_bodies:\n";
  for (const char* side : {"left", "right"}) {
    const double y = std::string(side) == "left" ? 1.2 : -1.2;
    f << "  - {name: " << side << ", diameter_m: 0.025, " << layout
      << ", path: {type: still, position_m: [1.2, " << y << ", 0.8], rotation_deg: [0, 0, 30]}";
    if (start_positions) f << ", start_position_m: [1.15, " << y + 0.05 << ", 0.8]";
    f << "}\n";
  }
  return dir + "/" + name + ".yaml";
}

TEST(CliRigidBodies, IdenticalBodiesAreToldApartByWhereTheyStartOrRefusedWithTheCause) {
  const ScenarioRun told = RunScenario(TwinBodiesScenario("told_apart", true), "told_apart");
  EXPECT_EQ(told.status, 0) << told.output;
  for (const char* side : {"left", "right"}) {
    const nlohmann::json& b = told.metrics["rigid_bodies"][side];
    EXPECT_GE(b["tracked_share"].get<double>(), 0.995) << b.dump(1);
    EXPECT_EQ(b["swaps"].get<int>(), 0);
    EXPECT_EQ(b["wrong_frames"].get<int>(), 0);
  }
  const ScenarioRun refused =
      RunScenario(TwinBodiesScenario("not_told_apart", false), "not_told_apart");
  EXPECT_EQ(refused.status, 3) << refused.output;  // a block not computed: loud
  EXPECT_NE(refused.output.find("share one layout"), std::string::npos) << refused.output;
  for (const char* side : {"left", "right"}) {
    const nlohmann::json& b = refused.metrics["rigid_bodies"][side];
    EXPECT_TRUE(b["position_rmse_mm"].is_null()) << b.dump(1);
    EXPECT_EQ(b["frames_placed"].get<int>(), 0);
    EXPECT_NE(b["reason"].get<std::string>().find("bodies 'left', 'right' share one layout"),
              std::string::npos)
        << b.dump(1);
  }
}

}  // namespace
}  // namespace mocap
